#include "humansim/judge.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <sstream>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include <btBulletDynamicsCommon.h>

#include "twin/bullet_conversions.h"

namespace vfas::humansim {

using twin::internal::ToEigen;

namespace {

constexpr double kTimeEpsilonS = 1e-9;
// Default floor: this far below the lowest support's bounding box, m.
constexpr double kFloorBelowSupportsM = 0.05;

void CheckNonNegative(const char* field, double value) {
  if (!(std::isfinite(value) && value >= 0.0)) {
    std::ostringstream s;
    s << "EpisodeJudge: " << field << " must be >= 0 and finite, got " << value;
    throw std::invalid_argument(s.str());
  }
}

void CheckConfig(const JudgeConfig& c) {
  if (!(std::isfinite(c.timeout_s) && c.timeout_s > 0.0)) {
    throw std::invalid_argument("EpisodeJudge: timeout_s must be positive and finite, got " +
                                std::to_string(c.timeout_s));
  }
  if (!std::isfinite(c.start_time_s)) {
    throw std::invalid_argument("EpisodeJudge: start_time_s must be finite, got " +
                                std::to_string(c.start_time_s));
  }
  CheckNonNegative("hold_s", c.hold_s);
  CheckNonNegative("held_confirm_s", c.held_confirm_s);
  CheckNonNegative("contact_distance_m", c.contact_distance_m);
  CheckNonNegative("min_finger_force_n", c.min_finger_force_n);
  CheckNonNegative("link_support_force_n", c.link_support_force_n);
  CheckNonNegative("finger_support_force_n", c.finger_support_force_n);
  CheckNonNegative("support_force_window_s", c.support_force_window_s);
  if (!(c.finger_normal_tolerance_deg >= 0.0 && c.finger_normal_tolerance_deg < 90.0)) {
    throw std::invalid_argument("EpisodeJudge: finger_normal_tolerance_deg must be in [0, 90), got " +
                                std::to_string(c.finger_normal_tolerance_deg));
  }
  if (c.floor_z_m && !std::isfinite(*c.floor_z_m)) {
    throw std::invalid_argument("EpisodeJudge: floor_z_m must be finite, got " +
                                std::to_string(*c.floor_z_m));
  }
}

// Centre of a collider's shape in its own frame (its local bounding box's centre).
Eigen::Vector3d LocalCentre(const btCollisionObject& body) {
  btVector3 lo, hi;
  body.getCollisionShape()->getAabb(btTransform::getIdentity(), lo, hi);
  return ToEigen(0.5 * (lo + hi));
}

}  // namespace

const char* OutcomeName(EpisodeOutcome outcome) {
  switch (outcome) {
    case EpisodeOutcome::kRunning:
      return "running";
    case EpisodeOutcome::kSuccess:
      return "success";
    case EpisodeOutcome::kRobotHumanContact:
      return "human_contact";
    case EpisodeOutcome::kDropped:
      return "dropped";
    case EpisodeOutcome::kRobotSceneCollision:
      return "scene_collision";
    case EpisodeOutcome::kTimeout:
      return "timeout";
  }
  return "unknown";
}

EpisodeJudge::EpisodeJudge(twin::SimWorld& world, const twin::SimRobot& robot, const twin::SimObject& object,
                           std::vector<const btCollisionObject*> supports,
                           std::vector<const btCollisionObject*> human, const JudgeConfig& config)
    : world_(world),
      robot_(robot),
      object_(object),
      supports_(std::move(supports)),
      human_(std::move(human)),
      config_(config) {
  CheckConfig(config_);
  if (!robot_.HasLink(config_.hand_link)) {
    throw std::invalid_argument("EpisodeJudge: hand_link '" + config_.hand_link +
                                "' is not a link of the robot");
  }
  const auto& colliders = robot_.colliders();
  auto check_bodies = [&](const std::vector<const btCollisionObject*>& bodies, const char* what) {
    for (std::size_t i = 0; i < bodies.size(); ++i) {
      const btCollisionObject* b = bodies[i];
      std::string problem;
      if (b == nullptr) {
        problem = "is null";
      } else if (std::find(colliders.begin(), colliders.end(), b) != colliders.end()) {
        problem = "is a robot collider (link '" + robot_.LinkOfCollider(b) + "')";
      } else if (b == object_.body()) {
        problem = "is the judged object '" + object_.name() + "'";
      } else if (std::count(supports_.begin(), supports_.end(), b) +
                     std::count(human_.begin(), human_.end(), b) >
                 1) {
        problem = "is listed twice (as a support and a human body, or twice in one list)";
      }
      if (!problem.empty()) {
        throw std::invalid_argument("EpisodeJudge: " + std::string(what) + " " + std::to_string(i) + " " +
                                    problem);
      }
    }
  };
  check_bodies(supports_, "support");
  check_bodies(human_, "human body");

  if (config_.floor_z_m) {
    floor_z_m_ = *config_.floor_z_m;
  } else if (supports_.empty()) {
    floor_z_m_ = -std::numeric_limits<double>::infinity();
  } else {
    floor_z_m_ = std::numeric_limits<double>::infinity();
    for (const btCollisionObject* s : supports_) {
      btVector3 lo, hi;
      s->getCollisionShape()->getAabb(s->getWorldTransform(), lo, hi);
      floor_z_m_ = std::min(floor_z_m_, lo.z() - kFloorBelowSupportsM);
    }
  }
  for (int i = 0; i < 2; ++i) p_finger_centre_[i] = LocalCentre(*robot_.finger_collider(i));
  cos_normal_tolerance_ = std::cos(config_.finger_normal_tolerance_deg * std::numbers::pi / 180.0);
  result_.start_time_s = config_.start_time_s;
  window_steps_ =
      std::max(1, static_cast<int>(std::lround(config_.support_force_window_s / world_.time_step_s())));
  const std::size_t pairs = robot_.colliders().size() * supports_.size();
  support_impulse_history_ns_.assign(pairs * static_cast<std::size_t>(window_steps_), 0.0);
  support_impulse_sum_ns_.assign(pairs, 0.0);
  world_.AddListener(this);
}

EpisodeJudge::~EpisodeJudge() { world_.RemoveListener(this); }

void EpisodeJudge::SetStartTime(double t_s) {
  if (!std::isfinite(t_s)) {
    throw std::invalid_argument("EpisodeJudge::SetStartTime: time must be finite, got " +
                                std::to_string(t_s));
  }
  result_.start_time_s = t_s;
}

EpisodeJudge::PairContact EpisodeJudge::Summarise(const std::vector<twin::ContactPoint>& contacts,
                                                  const btCollisionObject* other) const {
  PairContact pair;
  for (const twin::ContactPoint& c : contacts) {
    if (c.b != other) continue;
    pair.touching = true;
    pair.impulse_ns += c.impulse_ns;
    if (c.impulse_ns > pair.max_impulse_ns) {
      pair.max_impulse_ns = c.impulse_ns;
      pair.p_world_m = c.p_world_on_a;
    }
  }
  pair.force_n = pair.impulse_ns / world_.time_step_s();
  return pair;
}

double EpisodeJudge::WindowedSupportForce(std::size_t c, std::size_t s, double impulse_ns) {
  const std::size_t pair = c * supports_.size() + s;
  double& slot = support_impulse_history_ns_[pair * static_cast<std::size_t>(window_steps_) +
                                             static_cast<std::size_t>(window_slot_)];
  double& sum = support_impulse_sum_ns_[pair];
  sum += impulse_ns - slot;
  slot = impulse_ns;
  return std::max(0.0, sum) / (window_steps_ * world_.time_step_s());
}

void EpisodeJudge::Observe(double t_s) {
  JudgeObservation& o = observation_;
  o = JudgeObservation{};
  o.time_s = t_s;
  o.human_gripping = human_gripping_;
  o.object_z_m = object_.T_world_object().translation().z();

  // closing direction of each finger: along the hand's y, towards the other finger
  const Eigen::Vector3d y_hand = robot_.T_world_link(config_.hand_link).linear().col(1);
  const btCollisionObject* fingers[2] = {robot_.finger_collider(0), robot_.finger_collider(1)};
  const Eigen::Vector3d p_world_centre[2] = {ToEigen(fingers[0]->getWorldTransform()) * p_finger_centre_[0],
                                             ToEigen(fingers[1]->getWorldTransform()) * p_finger_centre_[1]};
  const double side = y_hand.dot(p_world_centre[1] - p_world_centre[0]) >= 0.0 ? 1.0 : -1.0;
  const Eigen::Vector3d closing[2] = {side * y_hand, -side * y_hand};

  // (object contacts) -> finger holds, supports, human
  const double dt = world_.time_step_s();
  world_.Contacts(object_.body(), nullptr, config_.contact_distance_m, &contacts_);
  for (const twin::ContactPoint& c : contacts_) {
    for (int i = 0; i < 2; ++i) {
      // normal_world_on_b points from the finger (b) towards the object (a)
      if (c.b == fingers[i] && c.normal_world_on_b.dot(closing[i]) >= cos_normal_tolerance_) {
        o.finger_force_n[i] += c.impulse_ns / dt;
      }
    }
    if (std::find(supports_.begin(), supports_.end(), c.b) != supports_.end()) o.on_support = true;
    if (std::find(human_.begin(), human_.end(), c.b) != human_.end()) o.touching_human = true;
  }
  for (int i = 0; i < 2; ++i) {
    // a touching contact with no push (within the contact distance) does not hold
    o.finger_holds[i] = o.finger_force_n[i] > 0.0 && o.finger_force_n[i] >= config_.min_finger_force_n;
  }
  o.two_finger_hold = o.finger_holds[0] && o.finger_holds[1];
  o.held = o.two_finger_hold && !o.on_support && !o.touching_human && !o.human_gripping;
}

bool EpisodeJudge::CheckRobotContacts() {
  // the worst robot-human pair, and the worst robot-support pair over its threshold
  PairContact worst_human, worst_scene;
  std::string human_link, human_body, scene_link, scene_body;
  const btCollisionObject* fingers[2] = {robot_.finger_collider(0), robot_.finger_collider(1)};
  const auto& colliders = robot_.colliders();
  for (std::size_t c = 0; c < colliders.size(); ++c) {
    const btCollisionObject* collider = colliders[c];
    world_.Contacts(collider, nullptr, config_.contact_distance_m, &contacts_);
    const std::vector<twin::ContactPoint>& contacts = contacts_;
    for (std::size_t h = 0; h < human_.size(); ++h) {
      const PairContact pair = Summarise(contacts, human_[h]);
      if (pair.touching && (!worst_human.touching || pair.force_n > worst_human.force_n)) {
        worst_human = pair;
        human_link = robot_.LinkOfCollider(collider);
        human_body = "human " + std::to_string(h);
      }
    }
    const bool is_finger = collider == fingers[0] || collider == fingers[1];
    const double threshold_n = is_finger
                                   ? config_.finger_support_force_n
                                   : std::min(config_.link_support_force_n, config_.finger_support_force_n);
    for (std::size_t s = 0; s < supports_.size(); ++s) {
      PairContact pair = Summarise(contacts, supports_[s]);
      pair.force_n = WindowedSupportForce(c, s, pair.impulse_ns);
      if (pair.touching && pair.force_n > threshold_n && pair.force_n > worst_scene.force_n) {
        worst_scene = pair;
        scene_link = robot_.LinkOfCollider(collider);
        scene_body = "support " + std::to_string(s);
      }
    }
  }
  window_slot_ = (window_slot_ + 1) % window_steps_;
  if (worst_human.touching) {
    result_.max_human_contact_force_n = std::max(result_.max_human_contact_force_n, worst_human.force_n);
    result_.failure_robot_link = human_link;
    result_.failure_other_body = human_body;
    result_.failure_point_world_m = worst_human.p_world_m;
    result_.failure_force_n = worst_human.force_n;
    std::ostringstream s;
    s << "robot link '" << human_link << "' touched " << human_body << " at ("
      << worst_human.p_world_m.transpose() << ") m with " << worst_human.force_n << " N";
    Decide(EpisodeOutcome::kRobotHumanContact, s.str());
    return true;
  }
  if (worst_scene.touching) {
    result_.failure_robot_link = scene_link;
    result_.failure_other_body = scene_body;
    result_.failure_point_world_m = worst_scene.p_world_m;
    result_.failure_force_n = worst_scene.force_n;
    std::ostringstream s;
    s << "robot link '" << scene_link << "' pressed on " << scene_body << " at ("
      << worst_scene.p_world_m.transpose() << ") m with " << worst_scene.force_n << " N (mean over "
      << window_steps_ * world_.time_step_s() << " s)";
    Decide(EpisodeOutcome::kRobotSceneCollision, s.str());
    return true;
  }
  return false;
}

bool EpisodeJudge::CheckDrop() {
  const JudgeObservation& o = observation_;
  if (o.object_z_m < floor_z_m_) {
    result_.failure_other_body = "floor";
    result_.failure_point_world_m = object_.T_world_object().translation();
    std::ostringstream s;
    s << "object fell below the floor (z " << o.object_z_m << " m < " << floor_z_m_ << " m)";
    Decide(EpisodeOutcome::kDropped, s.str());
    return true;
  }
  const bool released_by_human = human_ever_gripped_ && !human_gripping_;
  if (!(result_.object_was_held || released_by_human) || !o.on_support || o.two_finger_hold) return false;
  world_.Contacts(object_.body(), nullptr, config_.contact_distance_m, &contacts_);
  const std::vector<twin::ContactPoint>& contacts = contacts_;
  for (std::size_t s = 0; s < supports_.size(); ++s) {
    const PairContact pair = Summarise(contacts, supports_[s]);
    if (!pair.touching) continue;
    result_.failure_other_body = "support " + std::to_string(s);
    result_.failure_point_world_m = pair.p_world_m;
    result_.failure_force_n = pair.force_n;
    break;
  }
  std::ostringstream s;
  s << "object touched " << result_.failure_other_body << " after it was "
    << (result_.object_was_held ? "held" : "released by the human") << ", with "
    << (o.finger_holds[0] || o.finger_holds[1] ? "one finger" : "no finger") << " holding it";
  Decide(EpisodeOutcome::kDropped, s.str());
  return true;
}

void EpisodeJudge::Decide(EpisodeOutcome outcome, std::string detail) {
  result_.outcome = outcome;
  result_.outcome_name = OutcomeName(outcome);
  result_.failure_detail = std::move(detail);
}

void EpisodeJudge::AfterStep(double t_s) {
  if (done()) return;
  human_ever_gripped_ = human_ever_gripped_ || human_gripping_;
  Observe(t_s);
  result_.end_time_s = t_s;
  result_.total_time_s = t_s - result_.start_time_s;
  if (observation_.two_finger_hold && !grasp_time_s_) grasp_time_s_ = t_s;
  if (grasp_time_s_) result_.time_to_grasp_s = *grasp_time_s_ - result_.start_time_s;

  if (CheckRobotContacts() || CheckDrop()) return;

  if (observation_.held) {
    if (!hold_since_s_) hold_since_s_ = t_s;
    if (t_s - *hold_since_s_ >= config_.held_confirm_s - kTimeEpsilonS) result_.object_was_held = true;
    if (t_s - *hold_since_s_ >= config_.hold_s - kTimeEpsilonS) {
      result_.time_to_success_s = t_s - result_.start_time_s;
      Decide(EpisodeOutcome::kSuccess, "");
      return;
    }
  } else {
    hold_since_s_.reset();
  }
  if (t_s - result_.start_time_s >= config_.timeout_s - kTimeEpsilonS) {
    std::ostringstream s;
    s << "no success within " << config_.timeout_s << " s of the start at " << result_.start_time_s << " s";
    Decide(EpisodeOutcome::kTimeout, s.str());
  }
}

}  // namespace vfas::humansim
