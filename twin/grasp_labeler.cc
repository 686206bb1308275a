#include "twin/grasp_labeler.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <exception>
#include <numbers>
#include <sstream>
#include <stdexcept>
#include <thread>

#include <btBulletDynamicsCommon.h>
#include <BulletDynamics/Featherstone/btMultiBodyDynamicsWorld.h>

#include "twin/bullet_conversions.h"
#include "twin/sim_robot.h"
#include "twin/sim_world.h"

namespace vfas::twin {

using internal::ToBullet;
using internal::ToEigen;

namespace {

constexpr char kTcpLink[] = "panda_hand_tcp";
constexpr int kNumShakePhases = 6;  // linear z, x, y; angular x, y, z
// Fingers closed to less than this hold nothing (they met each other), m.
constexpr double kMinHeldWidthM = 0.001;

template <typename T>
void Require(bool ok, const char* field, T value, const char* rule) {
  if (ok) return;
  std::ostringstream s;
  s << "GraspLabelerConfig: " << field << " must be " << rule << ", got " << value;
  throw std::invalid_argument(s.str());
}

RobotConfig HandConfig(const std::string& urdf_path) {
  RobotConfig config;
  config.urdf_path = urdf_path;
  config.q_initial = {};
  config.acceleration_limits = {};
  config.gripper_width_initial_m = 0.08;
  return config;
}

PhysicsConfig LabelPhysics(const GraspLabelerConfig& c) {
  PhysicsConfig physics;
  physics.time_step_s = c.time_step_s;
  physics.solver_iterations = c.solver_iterations;
  physics.gravity_mps2 = Eigen::Vector3d::Zero();
  return physics;
}

/// The deepest penetration (positive, m) of any of `colliders` into `object`; 0 if none.
double DeepestPenetration(const SimWorld& world, const std::vector<const btCollisionObject*>& colliders,
                          const btCollisionObject* object) {
  double depth = 0.0;
  for (const btCollisionObject* c : colliders) depth = std::max(depth, world.Penetration(c, object));
  return depth;
}

/// How far (m) finger `collider` can move along `direction` (unit, world) before it touches an
/// object, sweeping at most `max_travel_m`; max_travel_m when it touches none.
double FreeTravel(btCollisionWorld& world, const btCollisionObject* collider, const Eigen::Vector3d& direction,
                  double max_travel_m) {
  const btCollisionShape* shape = collider->getCollisionShape();
  const btTransform from = collider->getWorldTransform();
  double travel = max_travel_m;
  auto sweep = [&](const btConvexShape* convex, const btTransform& T_from) {
    btTransform T_to = T_from;
    T_to.setOrigin(T_from.getOrigin() + ToBullet(Eigen::Vector3d(max_travel_m * direction)));
    btCollisionWorld::ClosestConvexResultCallback hit(T_from.getOrigin(), T_to.getOrigin());
    hit.m_collisionFilterGroup = kGroupRobot;
    hit.m_collisionFilterMask = kGroupObject;
    world.convexSweepTest(convex, T_from, T_to, hit, 0.0);
    if (hit.hasHit()) travel = std::min(travel, hit.m_closestHitFraction * max_travel_m);
  };
  if (shape->isConvex()) {
    sweep(static_cast<const btConvexShape*>(shape), from);
  } else if (shape->isCompound()) {
    const auto* compound = static_cast<const btCompoundShape*>(shape);
    for (int i = 0; i < compound->getNumChildShapes(); ++i) {
      const btCollisionShape* child = compound->getChildShape(i);
      if (child->isConvex()) sweep(static_cast<const btConvexShape*>(child), from * compound->getChildTransform(i));
    }
  } else {
    return 0.0;  // unknown geometry: no pre-closing
  }
  return travel;
}

/// Applies the shake's inertial loads to the object before every step.
class Shaker final : public PhysicsListener {
 public:
  Shaker(const GraspLabelerConfig& config, btRigidBody* body, const Eigen::Isometry3d& T_world_tcp)
      : config_(config), body_(body), T_world_tcp_(T_world_tcp) {}

  /// Starts phase `phase` (0..5) at simulated time `t_s`; -1 stops shaking.
  void Start(int phase, double t_s) {
    phase_ = phase;
    t0_s_ = t_s;
  }

  /// From now on the object also feels `g_world` (m/s², world frame; zero: none).
  void SetGravity(const Eigen::Vector3d& g_world) { g_world_ = g_world; }

  void BeforeStep(double t_s, double /*dt_s*/) override {
    // the object's load this step: its weight (if any) plus the shake's inertial load (if shaking)
    Eigen::Vector3d force = g_world_ / body_->getInvMass(), torque = Eigen::Vector3d::Zero();
    if (phase_ >= 0) {
      const double c = std::cos(2.0 * std::numbers::pi * (t_s - t0_s_) / config_.shake_period_s);
      const Eigen::Vector3d axis = T_world_tcp_.linear().col(phase_ % 3 == 0 ? 2 : phase_ % 3 - 1);
      const double mass = 1.0 / body_->getInvMass();
      if (phase_ < 3) {
        force += -mass * config_.shake_linear_mps2 * c * axis;  // phases 0..2: along z, x, y
      } else {
        // phases 3..5: about x, y, z through the TCP
        const Eigen::Vector3d alpha = config_.shake_angular_radps2 * c * T_world_tcp_.linear().col(phase_ - 3);
        const Eigen::Vector3d r = ToEigen(body_->getCenterOfMassPosition()) - T_world_tcp_.translation();
        force += -mass * alpha.cross(r);
        const Eigen::Matrix3d I_world = ToEigen(body_->getInvInertiaTensorWorld()).inverse();
        torque = -I_world * alpha;
      }
    } else if (g_world_.isZero()) {
      return;  // held still and weightless: nothing acts on the object
    }
    body_->activate(true);
    body_->applyCentralForce(ToBullet(force));
    body_->applyTorque(ToBullet(torque));
  }

 private:
  const GraspLabelerConfig& config_;
  btRigidBody* body_;
  Eigen::Isometry3d T_world_tcp_;
  int phase_ = -1;
  double t0_s_ = 0.0;
  Eigen::Vector3d g_world_ = Eigen::Vector3d::Zero();
};

}  // namespace

std::string_view to_string(GraspOutcome outcome) {
  switch (outcome) {
    case GraspOutcome::kSuccess: return "success";
    case GraspOutcome::kSlipped: return "slipped";
    case GraspOutcome::kMissed: return "missed";
    case GraspOutcome::kCollision: return "collision";
  }
  return "unknown";
}

std::string DefaultHandUrdfPath() {
#ifdef VFAS_SOURCE_DIR
  return std::string(VFAS_SOURCE_DIR) + "/assets/panda/panda_hand.urdf";
#else
  return "assets/panda/panda_hand.urdf";
#endif
}

void GraspLabelerConfig::Validate() const {
  Require(std::isfinite(time_step_s) && time_step_s >= 1e-5 && time_step_s <= 0.005, "time_step_s", time_step_s,
          "in [1e-5, 0.005] s");
  Require(solver_iterations >= 1 && solver_iterations <= 10000, "solver_iterations", solver_iterations,
          "in [1, 10000]");
  Require(std::isfinite(collision_tolerance_m) && collision_tolerance_m >= 0.0, "collision_tolerance_m",
          collision_tolerance_m, ">= 0");
  Require(std::isfinite(preclose_clearance_m) && preclose_clearance_m >= 0.0, "preclose_clearance_m",
          preclose_clearance_m, ">= 0");
  Require(std::isfinite(grasp_speed_mps) && grasp_speed_mps > 0.0 && grasp_speed_mps <= SimGripper::kMaxSpeedMps,
          "grasp_speed_mps", grasp_speed_mps, "in (0, 0.2] m/s");
  Require(std::isfinite(grasp_force_n) && grasp_force_n > 0.0 && grasp_force_n <= SimGripper::kMaxForceN,
          "grasp_force_n", grasp_force_n, "in (0, 70] N");
  Require(std::isfinite(close_timeout_s) && close_timeout_s > 0.0, "close_timeout_s", close_timeout_s, "> 0");
  Require(std::isfinite(shake_linear_mps2) && shake_linear_mps2 >= 0.0, "shake_linear_mps2", shake_linear_mps2,
          ">= 0");
  Require(std::isfinite(shake_angular_radps2) && shake_angular_radps2 >= 0.0, "shake_angular_radps2",
          shake_angular_radps2, ">= 0");
  Require(std::isfinite(shake_period_s) && shake_period_s >= 10.0 * time_step_s, "shake_period_s", shake_period_s,
          ">= 10 time steps");
  Require(std::isfinite(settle_s) && settle_s >= 0.0, "settle_s", settle_s, ">= 0");
  Require(std::isfinite(contact_distance_m) && contact_distance_m >= 0.0, "contact_distance_m",
          contact_distance_m, ">= 0");
  Require(std::isfinite(gravity_mps2) && gravity_mps2 >= 0.0, "gravity_mps2", gravity_mps2, ">= 0");
  Require(std::isfinite(hang_s) && hang_s >= 0.0, "hang_s", hang_s, ">= 0");
  Require(max_slip_m > 0.0, "max_slip_m", max_slip_m, "> 0 (+inf: no limit)");
}

GraspLabeler::GraspLabeler(ObjectModel object, const GraspLabelerConfig& config)
    : object_(std::move(object)), config_(config) {
  config_.Validate();
  if (object_.collision.empty()) {
    throw std::invalid_argument("GraspLabeler: object '" + object_.name + "' has no collision parts");
  }
  if (!(std::isfinite(object_.mass_kg) && object_.mass_kg > 0.0)) {
    throw std::invalid_argument("GraspLabeler: object '" + object_.name + "' needs a positive mass");
  }
  hand_urdf_path_ = config_.hand_urdf_path.empty() ? DefaultHandUrdfPath() : config_.hand_urdf_path;
  // load the hand once: a bad file or a hand without a TCP fails here, not in Label()
  SimWorld world(LabelPhysics(config_));
  SimRobot hand(world, HandConfig(hand_urdf_path_));
  if (!hand.HasLink(kTcpLink)) {
    throw std::invalid_argument("GraspLabeler: hand URDF '" + hand_urdf_path_ + "' has no link '" + kTcpLink + "'");
  }
}

GraspLabel GraspLabeler::Label(const Eigen::Isometry3d& T_object_grasp) const {
  if (!T_object_grasp.matrix().allFinite()) throw std::invalid_argument("GraspLabeler::Label: non-finite grasp pose");
  GraspLabel label;
  SimWorld world(LabelPhysics(config_));
  SimRobot hand(world, HandConfig(hand_urdf_path_));
  const Eigen::Isometry3d T_world_tcp = hand.T_world_link(kTcpLink);
  SimObject& object = world.AddObject("object", object_, T_world_tcp * T_object_grasp.inverse());
  btMultiBodyDynamicsWorld& bullet = world.bullet();

  // (placed) -> rejected when the open hand is in the object
  if (DeepestPenetration(world, hand.colliders(), object.body()) > config_.collision_tolerance_m) {
    label.outcome = GraspOutcome::kCollision;
    return label;
  }

  // (open) -> pre-closed short of the first contact
  const double open_half_m = 0.5 * hand.gripper().max_width_m();
  double travel_m = open_half_m;
  for (int i = 0; i < 2; ++i) {
    const btCollisionObject* finger = hand.finger_collider(i);
    const Eigen::Vector3d offset = ToEigen(finger->getWorldTransform().getOrigin()) - T_world_tcp.translation();
    const Eigen::Vector3d y = T_world_tcp.linear().col(1);
    const Eigen::Vector3d closing = offset.dot(y) > 0.0 ? Eigen::Vector3d(-y) : y;
    travel_m = std::min(travel_m, FreeTravel(bullet, finger, closing, open_half_m));
  }
  const double half_m = std::clamp(open_half_m - travel_m + config_.preclose_clearance_m, 0.0, open_half_m);
  hand.ResetState(Eigen::VectorXd(0), 2.0 * half_m);
  label.preclosed_width_m = 2.0 * half_m;

  // (pre-closed) -> closed: until the gripper stops, or for close_timeout_s (a squeezed object
  // may keep the fingers jittering above the gripper's stall speed)
  const auto holding = [&] {
    return world.Touching(hand.finger_collider(0), object.body(), config_.contact_distance_m) &&
           world.Touching(hand.finger_collider(1), object.body(), config_.contact_distance_m);
  };
  hand.gripper().Grasp(config_.grasp_speed_mps, config_.grasp_force_n);
  const double t_close_end = world.time_s() + config_.close_timeout_s;
  do {
    world.Step();
  } while (hand.gripper().ReadState().is_moving && world.time_s() < t_close_end - 1e-9);
  label.closed_width_m = hand.gripper().ReadState().width_m;
  if (label.closed_width_m < kMinHeldWidthM || !holding()) {
    label.outcome = GraspOutcome::kMissed;
    label.simulated_s = world.time_s();
    return label;
  }

  // (held) -> shaken, phase by phase, both fingers checked after each
  Shaker shaker(config_, object.body(), T_world_tcp);
  world.AddListener(&shaker);
  // the object's weight from here on, towards its own -z as placed (an upright object lifted)
  if (config_.gravity_mps2 > 0.0) {
    shaker.SetGravity(-config_.gravity_mps2 * object.T_world_object().linear().col(2));
  }
  // the hand's base is the world frame, so how far the object moved in the hand is how far it
  // moved in the world
  const Eigen::Vector3d held_at = object.T_world_object().translation();
  const auto slipped = [&] { return (object.T_world_object().translation() - held_at).norm() > config_.max_slip_m; };
  label.outcome = GraspOutcome::kSuccess;
  for (int phase = 0; phase <= kNumShakePhases + 1; ++phase) {
    if (phase < kNumShakePhases) {
      shaker.Start(phase, world.time_s());
      world.StepFor(config_.shake_period_s);
    } else {
      shaker.Start(-1, world.time_s());
      world.StepFor(phase == kNumShakePhases ? config_.settle_s : config_.hang_s);
    }
    if (!holding() || slipped()) {
      label.outcome = GraspOutcome::kSlipped;
      label.shake_phase_lost = phase;
      break;
    }
  }
  world.RemoveListener(&shaker);
  label.simulated_s = world.time_s();
  return label;
}

HandCollisionChecker::HandCollisionChecker(const GraspLabeler& labeler)
    : tolerance_m_(labeler.config().collision_tolerance_m),
      world_(std::make_unique<SimWorld>(LabelPhysics(labeler.config()))),
      hand_(std::make_unique<SimRobot>(*world_, HandConfig(labeler.hand_urdf_path()))) {
  T_world_tcp_ = hand_->T_world_link(kTcpLink);
  object_ = &world_->AddObject("object", labeler.object(), Eigen::Isometry3d::Identity());
}

HandCollisionChecker::~HandCollisionChecker() = default;

double HandCollisionChecker::Penetration(const Eigen::Isometry3d& T_object_grasp) {
  if (!T_object_grasp.matrix().allFinite()) {
    throw std::invalid_argument("HandCollisionChecker::Penetration: non-finite grasp pose");
  }
  object_->SetPose(T_world_tcp_ * T_object_grasp.inverse());
  return DeepestPenetration(*world_, hand_->colliders(), object_->body());
}

std::vector<GraspLabel> GraspLabeler::LabelAll(std::span<const Eigen::Isometry3d> T_object_grasps, int jobs) const {
  if (jobs < 1) throw std::invalid_argument("GraspLabeler::LabelAll: jobs must be >= 1, got " + std::to_string(jobs));
  std::vector<GraspLabel> labels(T_object_grasps.size());
  std::atomic<std::size_t> next{0};
  std::exception_ptr error;
  std::atomic<bool> failed{false};
  auto work = [&] {
    try {
      for (std::size_t i = next++; i < labels.size() && !failed; i = next++) labels[i] = Label(T_object_grasps[i]);
    } catch (...) {
      if (!failed.exchange(true)) error = std::current_exception();
    }
  };
  std::vector<std::thread> threads;
  const int n = std::min<int>(jobs, static_cast<int>(std::max<std::size_t>(1, labels.size())));
  for (int t = 1; t < n; ++t) threads.emplace_back(work);
  work();
  for (std::thread& t : threads) t.join();
  if (error) std::rethrow_exception(error);
  return labels;
}

}  // namespace vfas::twin
