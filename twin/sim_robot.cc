#include "twin/sim_robot.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <functional>
#include <sstream>
#include <stdexcept>

#include <BulletDynamics/Featherstone/btMultiBody.h>
#include <BulletDynamics/Featherstone/btMultiBodyDynamicsWorld.h>
#include <BulletDynamics/Featherstone/btMultiBodyGearConstraint.h>
#include <BulletDynamics/Featherstone/btMultiBodyJointLimitConstraint.h>
#include <BulletDynamics/Featherstone/btMultiBodyJointMotor.h>
#include <BulletDynamics/Featherstone/btMultiBodyLinkCollider.h>
#include <Eigen/Eigenvalues>
#include <urdf_parser/urdf_parser.h>

#include "twin/bullet_conversions.h"
#include "twin/object_model.h"

namespace vfas::twin {

using internal::ToBullet;
using internal::ToBulletQuat;
using internal::ToEigen;

namespace {

// Time constant of the joint position servo: the motor removes a position error at this rate.
constexpr double kServoTimeConstantS = 0.005;
// A finger slower than this while grasping counts as stopped by the object.
constexpr double kFingerStallSpeedMps = 0.002;
constexpr double kGraspSettleS = 0.05;
constexpr double kClosedWidthM = 0.003;  // fingers this close are closed on nothing (they stop ~1.5 mm apart)
constexpr double kFingerSpeedFilterS = 0.02;
// A finger this near another body touches it (Bullet contact distance), m.
constexpr double kFingerContactDistanceM = 0.001;
constexpr double kFingerFriction = 1.2;
// Torsional friction of a finger pad, m. Bullet combines it as this times the other body's
// friction (plus the reverse) into the torque about the contact normal per newton of normal
// force: 0.012 m on a 0.6-friction object, what a flat patch of radius a = 2.5 cm gives at
// μ 0.72 ((2/3) μ a), a little more than the Franka fingertip's 2 cm pad. With Bullet's point
// contacts alone (0.002) a bottle grasped 8 cm off its centre swung down about the closing
// axis as soon as the person let go (tests/twin/sim_robot_test.cc).
constexpr double kFingerSpinningFriction = 0.02;
constexpr double kLinkFriction = 0.5;

Eigen::Isometry3d ToEigen(const urdf::Pose& p) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = Eigen::Quaterniond(p.rotation.w, p.rotation.x, p.rotation.y, p.rotation.z)
                   .normalized()
                   .toRotationMatrix();
  T.translation() = Eigen::Vector3d(p.position.x, p.position.y, p.position.z);
  return T;
}

std::string DefaultUrdfPath() {
#ifdef VFAS_SOURCE_DIR
  return std::string(VFAS_SOURCE_DIR) + "/assets/panda/panda.urdf";
#else
  return "assets/panda/panda.urdf";
#endif
}

// Resolves a URDF mesh reference: plain or file:// paths relative to the URDF's folder;
// package://NAME/rest against ROS_PACKAGE_PATH, then the URDF's ancestors holding NAME/.
std::string ResolveMeshPath(const std::string& uri, const std::filesystem::path& urdf_dir) {
  namespace fs = std::filesystem;
  const std::string kFile = "file://", kPackage = "package://";
  if (uri.rfind(kFile, 0) == 0) return uri.substr(kFile.size());
  if (uri.rfind(kPackage, 0) != 0) {
    const fs::path p(uri);
    return p.is_absolute() ? uri : (urdf_dir / p).string();
  }
  const std::string rest = uri.substr(kPackage.size());
  const std::string package = rest.substr(0, rest.find('/'));
  const std::string inside = rest.substr(std::min(rest.size(), package.size() + 1));
  std::vector<fs::path> roots;
  if (const char* env = std::getenv("ROS_PACKAGE_PATH")) {
    std::stringstream ss(env);
    for (std::string item; std::getline(ss, item, ':');) {
      if (!item.empty()) roots.emplace_back(item);
    }
  }
  for (fs::path d = urdf_dir; !d.empty(); d = d.parent_path()) {
    roots.push_back(d);
    if (d == d.parent_path()) break;
  }
  for (const fs::path& root : roots) {
    const fs::path candidate = root / package / inside;
    if (fs::exists(candidate)) return candidate.string();
    if (root.filename() == package && fs::exists(root / inside)) return (root / inside).string();
  }
  throw std::runtime_error("cannot resolve mesh '" + uri + "' (package '" + package +
                           "' not found on ROS_PACKAGE_PATH or above " + urdf_dir.string() + ")");
}

Shape ToShape(const urdf::Geometry& geometry, const Eigen::Isometry3d& T_link_geometry,
              const Rgba& color, const std::filesystem::path& urdf_dir) {
  switch (geometry.type) {
    case urdf::Geometry::BOX: {
      const auto& box = static_cast<const urdf::Box&>(geometry);
      return Shape::Box(0.5 * Eigen::Vector3d(box.dim.x, box.dim.y, box.dim.z), T_link_geometry, color);
    }
    case urdf::Geometry::SPHERE:
      return Shape::Sphere(static_cast<const urdf::Sphere&>(geometry).radius, T_link_geometry, color);
    case urdf::Geometry::CYLINDER: {
      const auto& cylinder = static_cast<const urdf::Cylinder&>(geometry);
      return Shape::Cylinder(cylinder.radius, cylinder.length, T_link_geometry, color);
    }
    case urdf::Geometry::MESH: {
      const auto& mesh = static_cast<const urdf::Mesh&>(geometry);
      if (std::abs(mesh.scale.x - mesh.scale.y) > 1e-12 || std::abs(mesh.scale.x - mesh.scale.z) > 1e-12) {
        throw std::runtime_error("mesh '" + mesh.filename + "': only uniform scale is supported");
      }
      auto triangles = std::make_shared<const TriangleMesh>(
          LoadTriangleMesh(ResolveMeshPath(mesh.filename, urdf_dir), mesh.scale.x));
      return Shape::Mesh(std::move(triangles), T_link_geometry, color);
    }
  }
  throw std::runtime_error("unsupported URDF geometry type");
}

// Mass, principal inertia and principal frame (in the link frame) of a URDF inertial.
struct PrincipalInertia {
  double mass = 0.0;
  Eigen::Vector3d diagonal = Eigen::Vector3d::Zero();
  Eigen::Isometry3d T_link_com = Eigen::Isometry3d::Identity();
};

PrincipalInertia Principal(const urdf::Inertial& inertial) {
  PrincipalInertia p;
  p.mass = inertial.mass;
  Eigen::Matrix3d I;
  I << inertial.ixx, inertial.ixy, inertial.ixz, inertial.ixy, inertial.iyy, inertial.iyz,
      inertial.ixz, inertial.iyz, inertial.izz;
  const Eigen::Isometry3d T_link_inertial = ToEigen(inertial.origin);
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(I);
  Eigen::Matrix3d axes = eig.eigenvectors();
  if (axes.determinant() < 0) axes.col(2) = -axes.col(2);
  p.diagonal = eig.eigenvalues().cwiseMax(1e-9);
  p.T_link_com = T_link_inertial;
  p.T_link_com.linear() = T_link_inertial.linear() * axes;
  return p;
}

}  // namespace

// One movable joint and its servo.
struct SimRobot::Joint {
  enum class Mode { kPosition, kVelocity, kForce };
  std::string name;
  int link = 0;
  bool prismatic = false;
  JointLimits limits;
  std::unique_ptr<btMultiBodyJointMotor> motor;
  std::unique_ptr<btMultiBodyJointLimitConstraint> limit;  // null for unlimited joints
  Mode mode = Mode::kPosition;
  double q_target = 0.0;
  double qd_target = 0.0;
  double q_ref = 0.0;   // the limited reference the motor tracks
  double qd_ref = 0.0;
  double force = 0.0;   // kForce: push at qd_target with at most this effort
  std::string mimic_of;  // the URDF <mimic> leader, if any
  double mimic_multiplier = 1.0;

  // Advances the reference toward the target within the velocity and acceleration limits.
  void AdvanceReference(double dt) {
    double qd_desired = qd_target;
    if (mode == Mode::kPosition) {
      const double error = q_target - q_ref;
      // fastest speed from which the joint can still stop at the target
      const double stop_speed = std::sqrt(2.0 * limits.acceleration * std::abs(error));
      qd_desired = std::copysign(std::min({limits.velocity, stop_speed, std::abs(error) / dt}), error);
    }
    qd_desired = std::clamp(qd_desired, -limits.velocity, limits.velocity);
    // stop at the position limits
    const double to_upper = limits.upper - q_ref, to_lower = q_ref - limits.lower;
    qd_desired = std::min(qd_desired, std::sqrt(2.0 * limits.acceleration * std::max(0.0, to_upper)));
    qd_desired = std::max(qd_desired, -std::sqrt(2.0 * limits.acceleration * std::max(0.0, to_lower)));
    const double max_dv = limits.acceleration * dt;
    qd_ref += std::clamp(qd_desired - qd_ref, -max_dv, max_dv);
    q_ref = std::clamp(q_ref + qd_ref * dt, limits.lower, limits.upper);
    if (q_ref == limits.lower || q_ref == limits.upper) qd_ref = 0.0;
  }
};

SimRobot::SimRobot(SimWorld& world, const RobotConfig& config)
    : world_(world), T_world_base_(config.T_world_base) {
  if (!T_world_base_.matrix().allFinite()) throw std::invalid_argument("SimRobot: non-finite base pose");
  Load(config);
  world_.AddListener(this);
  Eigen::VectorXd q0(static_cast<int>(config.q_initial.size()));
  for (int i = 0; i < q0.size(); ++i) q0[i] = config.q_initial[static_cast<size_t>(i)];
  ResetState(q0, config.gripper_width_initial_m);
}

SimRobot::~SimRobot() {
  world_.RemoveListener(this);
  btMultiBodyDynamicsWorld& bw = world_.bullet();
  for (auto& g : gears_) bw.removeMultiBodyConstraint(g.get());
  for (auto& j : joints_) {
    bw.removeMultiBodyConstraint(j->motor.get());
    if (j->limit) bw.removeMultiBodyConstraint(j->limit.get());
  }
  for (auto& c : collider_owners_) bw.removeCollisionObject(c.get());
  bw.removeMultiBody(multibody_);
}

void SimRobot::Load(const RobotConfig& config) {
  namespace fs = std::filesystem;
  const std::string path = config.urdf_path.empty() ? DefaultUrdfPath() : config.urdf_path;
  if (!fs::exists(path)) throw std::runtime_error("SimRobot: URDF file '" + path + "' does not exist");
  const urdf::ModelInterfaceSharedPtr model = urdf::parseURDFFile(path);
  if (!model || !model->getRoot()) throw std::runtime_error("SimRobot: cannot parse URDF '" + path + "'");
  const fs::path urdf_dir = fs::absolute(path).parent_path();

  // (URDF tree) -> (Bullet bodies): links with mass become bodies; massless links on fixed
  // joints become frames of the body they hang from.
  struct BodySpec {
    std::string link;
    int parent = -1;
    urdf::JointConstSharedPtr joint;  // null for the base
    PrincipalInertia inertia;
    Eigen::Isometry3d T_parentCom_joint = Eigen::Isometry3d::Identity();
    std::vector<Shape> collision;  // in this body's COM frame
  };
  std::vector<BodySpec> bodies;
  std::vector<std::pair<std::string, Shape>> visuals;  // (link, shape in the link frame)

  auto collect_geometry = [&](const urdf::Link& link, BodySpec& body, const Eigen::Isometry3d& T_body_link) {
    for (const auto& c : link.collision_array) {
      if (!c || !c->geometry) continue;
      Shape s = ToShape(*c->geometry, ToEigen(c->origin), {}, urdf_dir);
      s.T_body_shape = T_body_link * s.T_body_shape;
      body.collision.push_back(std::move(s));
    }
    for (const auto& v : link.visual_array) {
      if (!v || !v->geometry) continue;
      Rgba color;
      if (v->material) {
        const urdf::Color& c = v->material->color;
        color = {c.r, c.g, c.b, c.a};
      }
      visuals.emplace_back(link.name, ToShape(*v->geometry, ToEigen(v->origin), color, urdf_dir));
    }
  };

  std::function<void(const urdf::Link&)> visit = [&](const urdf::Link& link) {
    for (const auto& child : link.child_links) {
      const urdf::Joint& joint = *child->parent_joint;
      const Frame parent_frame = frames_.at(link.name);
      const Eigen::Isometry3d T_parentCom_joint =
          parent_frame.T_body_frame * ToEigen(joint.parent_to_joint_origin_transform);
      const bool has_mass = child->inertial && child->inertial->mass > 0.0;
      if (!has_mass) {
        if (joint.type != urdf::Joint::FIXED) {
          throw std::runtime_error("SimRobot: URDF '" + path + "': link '" + child->name +
                                   "' moves on joint '" + joint.name + "' but has no mass");
        }
        frames_[child->name] = {parent_frame.body, T_parentCom_joint};
        collect_geometry(*child, bodies[static_cast<size_t>(parent_frame.body + 1)], T_parentCom_joint);
      } else {
        BodySpec spec;
        spec.link = child->name;
        spec.parent = parent_frame.body;
        spec.joint = child->parent_joint;
        spec.inertia = Principal(*child->inertial);
        spec.T_parentCom_joint = T_parentCom_joint;
        const int index = static_cast<int>(bodies.size()) - 1;
        frames_[child->name] = {index, spec.inertia.T_link_com.inverse()};
        bodies.push_back(std::move(spec));
        collect_geometry(*child, bodies.back(), frames_[child->name].T_body_frame);
      }
      visit(*child);
    }
  };

  const urdf::Link& root = *model->getRoot();
  BodySpec base;
  base.link = root.name;
  if (root.inertial) base.inertia = Principal(*root.inertial);
  frames_[root.name] = {-1, base.inertia.T_link_com.inverse()};
  bodies.push_back(std::move(base));
  collect_geometry(root, bodies[0], frames_[root.name].T_body_frame);
  visit(root);

  // (bodies) -> btMultiBody
  const int num_links = static_cast<int>(bodies.size()) - 1;
  multibody_owner_ = std::make_unique<btMultiBody>(num_links, std::max(bodies[0].inertia.mass, 1.0),
                                                   ToBullet(bodies[0].inertia.diagonal), true, false);
  multibody_ = multibody_owner_.get();
  multibody_->setBaseWorldTransform(ToBullet(T_world_base_ * bodies[0].inertia.T_link_com));
  for (int i = 0; i < num_links; ++i) {
    const BodySpec& b = bodies[static_cast<size_t>(i + 1)];
    const urdf::Joint& joint = *b.joint;
    const Eigen::Matrix3d R_parentCom_thisCom = b.T_parentCom_joint.linear() * b.inertia.T_link_com.linear();
    const btQuaternion rot_parent_to_this = ToBulletQuat(R_parentCom_thisCom.transpose());
    const Eigen::Matrix3d R_com_link = b.inertia.T_link_com.linear().transpose();
    const btVector3 parent_com_to_pivot = ToBullet(Eigen::Vector3d(b.T_parentCom_joint.translation()));
    const btVector3 pivot_to_com = ToBullet(Eigen::Vector3d(R_com_link * b.inertia.T_link_com.translation()));
    const Eigen::Vector3d axis_link(joint.axis.x, joint.axis.y, joint.axis.z);
    const btVector3 axis = ToBullet(Eigen::Vector3d(R_com_link * axis_link.normalized()));
    const btVector3 inertia = ToBullet(b.inertia.diagonal);
    switch (joint.type) {
      case urdf::Joint::REVOLUTE:
      case urdf::Joint::CONTINUOUS:
        multibody_->setupRevolute(i, b.inertia.mass, inertia, b.parent, rot_parent_to_this, axis,
                                  parent_com_to_pivot, pivot_to_com, true);
        break;
      case urdf::Joint::PRISMATIC:
        multibody_->setupPrismatic(i, b.inertia.mass, inertia, b.parent, rot_parent_to_this, axis,
                                   parent_com_to_pivot, pivot_to_com, true);
        break;
      case urdf::Joint::FIXED:
        multibody_->setupFixed(i, b.inertia.mass, inertia, b.parent, rot_parent_to_this,
                               parent_com_to_pivot, pivot_to_com);
        break;
      default:
        throw std::runtime_error("SimRobot: URDF '" + path + "': joint '" + joint.name +
                                 "' has an unsupported type (floating and planar joints are not)");
    }
    if (joint.type == urdf::Joint::FIXED) continue;
    auto j = std::make_unique<Joint>();
    j->name = joint.name;
    j->link = i;
    j->prismatic = joint.type == urdf::Joint::PRISMATIC;
    if (joint.type == urdf::Joint::CONTINUOUS || !joint.limits) {
      j->limits.lower = -1e9;
      j->limits.upper = 1e9;
    } else {
      j->limits.lower = joint.limits->lower;
      j->limits.upper = joint.limits->upper;
    }
    j->limits.velocity = joint.limits && joint.limits->velocity > 0 ? joint.limits->velocity : 1.0;
    j->limits.effort = joint.limits && joint.limits->effort > 0 ? joint.limits->effort : 100.0;
    if (joint.mimic) {
      j->mimic_of = joint.mimic->joint_name;
      j->mimic_multiplier = joint.mimic->multiplier;
    }
    joints_.push_back(std::move(j));
  }
  multibody_->setLinearDamping(0.0);
  multibody_->setAngularDamping(0.0);
  multibody_->setUseGyroTerm(true);
  multibody_->setCanSleep(false);
  multibody_->setHasSelfCollision(false);
  multibody_->finalizeMultiDof();
  btMultiBodyDynamicsWorld& bw = world_.bullet();
  bw.addMultiBody(multibody_);

  // arm and finger joints
  for (const std::string& name : config.finger_joints) {
    auto it = std::find_if(joints_.begin(), joints_.end(), [&](const auto& j) { return j->name == name; });
    if (it == joints_.end() || !(*it)->prismatic) {
      throw std::invalid_argument("SimRobot: finger joint '" + name + "' is not a prismatic joint of '" + path + "'");
    }
    fingers_.push_back(it->get());
  }
  if (fingers_.size() != 2) {
    throw std::invalid_argument("SimRobot: need exactly 2 finger joints, got " + std::to_string(fingers_.size()));
  }
  for (auto& j : joints_) {
    if (std::find(fingers_.begin(), fingers_.end(), j.get()) == fingers_.end()) {
      arm_.push_back(j.get());
      arm_names_.push_back(j->name);
    }
  }
  if (config.acceleration_limits.size() != arm_.size()) {
    throw std::invalid_argument("SimRobot: acceleration_limits has " +
                                std::to_string(config.acceleration_limits.size()) + " entries, the arm has " +
                                std::to_string(arm_.size()) + " joints");
  }
  for (size_t i = 0; i < arm_.size(); ++i) arm_[i]->limits.acceleration = config.acceleration_limits[i];
  for (Joint* f : fingers_) f->limits.acceleration = 20.0;

  // servos and limits
  const double dt = world_.time_step_s();
  for (auto& j : joints_) {
    j->motor = std::make_unique<btMultiBodyJointMotor>(multibody_, j->link, 0.0, j->limits.effort * dt);
    j->motor->setPositionTarget(0.0, std::min(1.0, dt / kServoTimeConstantS));
    j->motor->setVelocityTarget(0.0, 1.0);
    bw.addMultiBodyConstraint(j->motor.get());
    if (j->limits.upper - j->limits.lower < 1e8) {
      j->limit = std::make_unique<btMultiBodyJointLimitConstraint>(multibody_, j->link, j->limits.lower,
                                                                   j->limits.upper);
      bw.addMultiBodyConstraint(j->limit.get());
    }
  }

  // mimic joints (the Franka hand's fingers move as one): a gear constraint holds
  // qd_follower = multiplier * qd_leader
  for (auto& j : joints_) {
    if (j->mimic_of.empty()) continue;
    auto leader = std::find_if(joints_.begin(), joints_.end(), [&](const auto& o) { return o->name == j->mimic_of; });
    if (leader == joints_.end()) {
      throw std::runtime_error("SimRobot: URDF '" + path + "': joint '" + j->name + "' mimics unknown joint '" +
                               j->mimic_of + "'");
    }
    auto gear = std::make_unique<btMultiBodyGearConstraint>(multibody_, (*leader)->link, multibody_, j->link,
                                                            btVector3(0, 0, 0), btVector3(0, 0, 0),
                                                            btMatrix3x3::getIdentity(), btMatrix3x3::getIdentity());
    gear->setGearRatio(-j->mimic_multiplier);
    gear->setErp(0.2);
    gear->setMaxAppliedImpulse(j->limits.effort * dt);
    bw.addMultiBodyConstraint(gear.get());
    gears_.push_back(std::move(gear));
  }

  // colliders
  const int finger_links[2] = {fingers_[0]->link, fingers_[1]->link};
  for (int body = -1; body < num_links; ++body) {
    BodySpec& b = bodies[static_cast<size_t>(body + 1)];
    if (b.collision.empty()) continue;
    btCollisionShape* shape = world_.MakeCollisionShape(b.collision, Eigen::Isometry3d::Identity());
    auto collider = std::make_unique<btMultiBodyLinkCollider>(multibody_, body);
    collider->setCollisionShape(shape);
    const bool is_finger = body == finger_links[0] || body == finger_links[1];
    collider->setFriction(is_finger ? kFingerFriction : kLinkFriction);
    collider->setRollingFriction(is_finger ? 0.001 : 0.0);
    collider->setSpinningFriction(is_finger ? kFingerSpinningFriction : 0.0);
    // the fixed base never needs to touch the static scene
    const int mask = (body == -1 ? 0 : kGroupStatic) | kGroupObject | kGroupHuman;
    bw.addCollisionObject(collider.get(), kGroupRobot, mask);
    if (body == -1) {
      multibody_->setBaseCollider(collider.get());
    } else {
      multibody_->getLink(body).m_collider = collider.get();
    }
    colliders_.push_back(collider.get());
    collider_links_[collider.get()] = b.link;
    if (body == finger_links[0]) finger_colliders_[0] = collider.get();
    if (body == finger_links[1]) finger_colliders_[1] = collider.get();
    collider_owners_.push_back(std::move(collider));
  }
  if (!finger_colliders_[0] || !finger_colliders_[1]) {
    throw std::invalid_argument("SimRobot: the finger links of '" + path + "' need collision geometry");
  }

  // visuals, attached to the collider of their body when it has one
  T_world_bodies_.assign(static_cast<size_t>(num_links + 1), Eigen::Isometry3d::Identity());
  for (auto& [link, shape] : visuals) {
    const Frame& f = frames_.at(link);
    const btCollisionObject* body = f.body == -1 ? multibody_->getBaseCollider()
                                                 : multibody_->getLink(f.body).m_collider;
    if (!body) continue;  // a visual on a body without collision geometry is not drawn
    shape.T_body_shape = f.T_body_frame * shape.T_body_shape;
    world_.AddVisual({body, shape.T_body_shape, shape});
  }
}

void SimRobot::ResetState(const Eigen::VectorXd& q, double gripper_width_m) {
  if (q.size() != num_joints()) {
    throw std::invalid_argument("SimRobot: expected " + std::to_string(num_joints()) +
                                " joint positions, got " + std::to_string(q.size()));
  }
  for (int i = 0; i < q.size(); ++i) {
    const Joint& j = *arm_[static_cast<size_t>(i)];
    if (!std::isfinite(q[i]) || q[i] < j.limits.lower - 1e-9 || q[i] > j.limits.upper + 1e-9) {
      std::ostringstream s;
      s << "SimRobot: joint '" << j.name << "' position " << q[i] << " rad is outside ["
        << j.limits.lower << ", " << j.limits.upper << "]";
      throw std::invalid_argument(s.str());
    }
  }
  if (!std::isfinite(gripper_width_m) || gripper_width_m < 0.0 || gripper_width_m > gripper_.max_width_m() + 1e-9) {
    throw std::invalid_argument("SimRobot: gripper width " + std::to_string(gripper_width_m) +
                                " m is outside [0, " + std::to_string(gripper_.max_width_m()) + "]");
  }
  auto place = [&](Joint& j, double value) {
    multibody_->setJointPos(j.link, value);
    multibody_->setJointVel(j.link, 0.0);
    j.mode = Joint::Mode::kPosition;
    j.q_target = j.q_ref = value;
    j.qd_target = j.qd_ref = 0.0;
  };
  for (int i = 0; i < q.size(); ++i) place(*arm_[static_cast<size_t>(i)], q[i]);
  for (Joint* f : fingers_) place(*f, 0.5 * gripper_width_m);
  gripper_.mode_ = SimGripper::Mode::kMove;
  gripper_.target_width_m_ = gripper_width_m;
  gripper_.stalled_s_ = 0.0;
  gripper_.latched_ = false;
  gripper_.squeezing_ = false;
  // a teleport: move the colliders too (a physics step does that itself)
  btAlignedObjectArray<btQuaternion> world_to_local;
  btAlignedObjectArray<btVector3> local_origin;
  multibody_->forwardKinematics(world_to_local, local_origin);
  multibody_->updateCollisionObjectWorldTransforms(world_to_local, local_origin);
  kinematics_stale_ = true;
}

core::JointState SimRobot::ReadState() const {
  core::JointState s;
  const int n = num_joints();
  s.q.resize(n);
  s.qd.resize(n);
  s.tau.resize(n);
  const double dt = world_.time_step_s();
  for (int i = 0; i < n; ++i) {
    const Joint& j = *arm_[static_cast<size_t>(i)];
    s.q[i] = multibody_->getJointPos(j.link);
    s.qd[i] = multibody_->getJointVel(j.link);
    // the motors' impulse buffers exist from the first step on
    s.tau[i] = world_.step_count() > 0 ? j.motor->getAppliedImpulse(0) / dt : 0.0;
  }
  s.timestamp_s = world_.time_s();
  return s;
}

Eigen::VectorXd SimRobot::q() const {
  Eigen::VectorXd q(num_joints());
  for (int i = 0; i < q.size(); ++i) q[i] = multibody_->getJointPos(arm_[static_cast<size_t>(i)]->link);
  return q;
}

std::vector<JointLimits> SimRobot::arm_limits() const {
  std::vector<JointLimits> out;
  for (const Joint* j : arm_) out.push_back(j->limits);
  return out;
}

void SimRobot::CommandJointPositions(const Eigen::VectorXd& q_target) {
  if (q_target.size() != num_joints() || !q_target.allFinite()) {
    std::ostringstream s;
    s << "SimRobot::CommandJointPositions: expected " << num_joints() << " finite values, got ["
      << q_target.transpose() << "]";
    throw std::invalid_argument(s.str());
  }
  for (int i = 0; i < q_target.size(); ++i) {
    Joint& j = *arm_[static_cast<size_t>(i)];
    j.mode = Joint::Mode::kPosition;
    j.q_target = std::clamp(q_target[i], j.limits.lower, j.limits.upper);
  }
}

void SimRobot::CommandJointVelocities(const Eigen::VectorXd& qd_target) {
  if (qd_target.size() != num_joints() || !qd_target.allFinite()) {
    std::ostringstream s;
    s << "SimRobot::CommandJointVelocities: expected " << num_joints() << " finite values, got ["
      << qd_target.transpose() << "]";
    throw std::invalid_argument(s.str());
  }
  for (int i = 0; i < qd_target.size(); ++i) {
    Joint& j = *arm_[static_cast<size_t>(i)];
    j.mode = Joint::Mode::kVelocity;
    j.qd_target = std::clamp(qd_target[i], -j.limits.velocity, j.limits.velocity);
  }
}

void SimRobot::BeforeStep(double /*t_s*/, double dt_s) {
  const double kp = std::min(1.0, dt_s / kServoTimeConstantS);
  for (auto& j : joints_) {
    if (j->mode == Joint::Mode::kForce) {
      j->motor->setPositionTarget(0.0, 0.0);
      j->motor->setVelocityTarget(j->qd_target, 1.0);
      if (gripper_.squeezing_) {
        // both fingers blocked by something: press with exactly the commanded force. A
        // velocity motor pushing into a contact settles where the contact's penetration
        // recovery balances it, not at its force limit (~15 N whatever the command).
        j->motor->setMaxAppliedImpulse(0.0);
        multibody_->addJointTorque(j->link, -j->force);
      } else {
        // close at the commanded speed with at most the commanded force
        j->motor->setMaxAppliedImpulse(j->force * dt_s);
      }
      continue;
    }
    j->AdvanceReference(dt_s);
    j->motor->setPositionTarget(j->q_ref, kp);
    j->motor->setVelocityTarget(j->qd_ref, 1.0);
    j->motor->setMaxAppliedImpulse(j->limits.effort * dt_s);
  }
}

void SimRobot::AfterStep(double /*t_s*/) {
  kinematics_stale_ = true;  // the step moved the colliders; link poses are recomputed on demand
  // finger speed, low-passed: contact solving makes the instantaneous speed of a finger
  // squeezing an object jitter around zero
  const double dt = world_.time_step_s();
  const double speed = multibody_->getJointVel(fingers_[0]->link) + multibody_->getJointVel(fingers_[1]->link);
  const double alpha = dt / (kFingerSpeedFilterS + dt);
  gripper_.filtered_speed_mps_ += alpha * (speed - gripper_.filtered_speed_mps_);
  if (gripper_.mode_ == SimGripper::Mode::kGrasp) {
    gripper_.squeezing_ = FingersBlocked();
    // stopped by an object, or closed on nothing: fingers pressed against each other jitter
    // faster than the stall speed, but they have nowhere left to go
    const bool stopped = std::abs(gripper_.filtered_speed_mps_) < kFingerStallSpeedMps || FingerWidth() < kClosedWidthM;
    gripper_.stalled_s_ = stopped ? gripper_.stalled_s_ + dt : 0.0;
    if (gripper_.stalled_s_ >= kGraspSettleS && FingerWidth() >= kClosedWidthM) gripper_.latched_ = true;
  }
}

void SimRobot::UpdateKinematics() const {
  btAlignedObjectArray<btQuaternion> world_to_local;
  btAlignedObjectArray<btVector3> local_origin;
  multibody_->forwardKinematics(world_to_local, local_origin);
  T_world_bodies_[0] = ToEigen(multibody_->getBaseWorldTransform());
  for (int i = 0; i < multibody_->getNumLinks(); ++i) {
    T_world_bodies_[static_cast<size_t>(i + 1)] = ToEigen(multibody_->getLink(i).m_cachedWorldTransform);
  }
  kinematics_stale_ = false;
}

Eigen::Isometry3d SimRobot::T_world_body(int body) const {
  if (kinematics_stale_) UpdateKinematics();
  return T_world_bodies_[static_cast<size_t>(body + 1)];
}

Eigen::Isometry3d SimRobot::T_world_link(const std::string& link) const {
  auto it = frames_.find(link);
  if (it == frames_.end()) throw std::invalid_argument("SimRobot: the robot has no link '" + link + "'");
  return T_world_body(it->second.body) * it->second.T_body_frame;
}

Eigen::Isometry3d SimRobot::T_base_link(const std::string& link) const {
  return T_world_base_.inverse() * T_world_link(link);
}

const std::string& SimRobot::LinkOfCollider(const btCollisionObject* collider) const {
  static const std::string kNone;
  auto it = collider_links_.find(collider);
  return it == collider_links_.end() ? kNone : it->second;
}

double SimRobot::FingerWidth() const {
  return multibody_->getJointPos(fingers_[0]->link) + multibody_->getJointPos(fingers_[1]->link);
}

bool SimRobot::FingerTouchesSomethingElse(int finger) const {
  for (const ContactPoint& c : world_.Contacts(finger_colliders_[finger], nullptr, kFingerContactDistanceM)) {
    if (!collider_links_.count(c.b)) return true;
  }
  return false;
}

bool SimRobot::FingersBlocked() const {
  // no faster than the commanded closing speed (a finger sliding off an object is not
  // blocked), and both fingers on something other than the robot
  const double limit = gripper_.speed_mps_ + kFingerStallSpeedMps;
  for (const Joint* f : fingers_) {
    if (std::abs(multibody_->getJointVel(f->link)) > 0.5 * limit) return false;
  }
  return FingerTouchesSomethingElse(0) && FingerTouchesSomethingElse(1);
}

void SimRobot::SetFingerTargets(double width_m) {
  for (Joint* f : fingers_) {
    f->mode = Joint::Mode::kPosition;
    f->q_target = std::clamp(0.5 * width_m, f->limits.lower, f->limits.upper);
    f->limits.velocity = 0.5 * gripper_.speed_mps_;
    // continue from where the finger is, not from a stale reference
    f->q_ref = multibody_->getJointPos(f->link);
    f->qd_ref = 0.0;
  }
}

// ---------------------------------------------------------------------------------------------
// SimGripper

double SimGripper::max_width_m() const {
  double w = 0.0;
  for (const SimRobot::Joint* f : robot_->fingers_) w += f->limits.upper;
  return w;
}

void SimGripper::Move(double width_m, double speed_mps) {
  if (!std::isfinite(width_m) || !std::isfinite(speed_mps)) {
    throw std::invalid_argument("SimGripper::Move: width and speed must be finite, got " +
                                std::to_string(width_m) + ", " + std::to_string(speed_mps));
  }
  mode_ = Mode::kMove;
  target_width_m_ = std::clamp(width_m, 0.0, max_width_m());
  speed_mps_ = std::clamp(speed_mps, 1e-3, kMaxSpeedMps);
  stalled_s_ = 0.0;
  latched_ = false;
  squeezing_ = false;
  robot_->SetFingerTargets(target_width_m_);
}

void SimGripper::Grasp(double speed_mps, double force_n) {
  if (!std::isfinite(speed_mps) || !std::isfinite(force_n)) {
    throw std::invalid_argument("SimGripper::Grasp: speed and force must be finite, got " +
                                std::to_string(speed_mps) + ", " + std::to_string(force_n));
  }
  mode_ = Mode::kGrasp;
  speed_mps_ = std::clamp(speed_mps, 1e-3, kMaxSpeedMps);
  force_n_ = std::clamp(force_n, 0.0, kMaxForceN);
  stalled_s_ = 0.0;
  latched_ = false;
  squeezing_ = false;
  for (SimRobot::Joint* f : robot_->fingers_) {
    f->mode = SimRobot::Joint::Mode::kForce;
    f->qd_target = -0.5 * speed_mps_;
    f->force = force_n_;
  }
}

core::GripperState SimGripper::ReadState() const {
  core::GripperState s;
  s.width_m = robot_->FingerWidth();
  if (mode_ == Mode::kMove) {
    s.is_moving = std::abs(s.width_m - target_width_m_) > 5e-4 || filtered_speed_mps_ > kFingerStallSpeedMps;
    return s;
  }
  s.is_moving = stalled_s_ < kGraspSettleS;
  if ((s.is_moving && !latched_) || s.width_m < kClosedWidthM) return s;
  // grasped: both fingers stopped on something other than the robot (as a Franka Hand reports a
  // grasp when its fingers stop short of closing: it cannot tell an object from a hand)
  s.is_grasped = robot_->FingerTouchesSomethingElse(0) && robot_->FingerTouchesSomethingElse(1);
  return s;
}

}  // namespace vfas::twin
