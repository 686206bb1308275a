#include "humansim/human_sim.h"

#include <btBulletDynamicsCommon.h>

#include <cmath>
#include <sstream>
#include <stdexcept>
#include <string>
#include <utility>

namespace vfas::humansim {
namespace {

const HumanSimConfig& Checked(const HumanSimConfig& config) {
  const ReleaseRuleConfig& r = config.release;
  if (!r.finger_box_min_m.allFinite() || !r.finger_box_max_m.allFinite() ||
      (r.finger_box_min_m.array() > r.finger_box_max_m.array()).any()) {
    std::ostringstream s;
    s << "ReleaseRuleConfig: finger box must be finite with min <= max, got min ("
      << r.finger_box_min_m.transpose() << "), max (" << r.finger_box_max_m.transpose() << ")";
    throw std::invalid_argument(s.str());
  }
  if (!(std::isfinite(r.hold_s) && r.hold_s >= 0.0)) {
    throw std::invalid_argument("ReleaseRuleConfig: hold_s must be >= 0, got " + std::to_string(r.hold_s));
  }
  if (!(std::isfinite(r.contact_distance_m) && r.contact_distance_m >= 0.0)) {
    throw std::invalid_argument("ReleaseRuleConfig: contact_distance_m must be >= 0, got " +
                                std::to_string(r.contact_distance_m));
  }
  const WithdrawConfig& w = config.withdraw;
  if (!w.direction_hand.allFinite() || w.direction_hand.norm() < 1e-9) {
    std::ostringstream s;
    s << "WithdrawConfig: direction_hand must be finite and non-zero, got (" << w.direction_hand.transpose()
      << ")";
    throw std::invalid_argument(s.str());
  }
  if (!(std::isfinite(w.distance_m) && w.distance_m >= 0.0) || !std::isfinite(w.lower_m) ||
      !(std::isfinite(w.duration_s) && w.duration_s > 0.0) || !(std::isfinite(w.open_s) && w.open_s > 0.0)) {
    std::ostringstream s;
    s << "WithdrawConfig: need distance_m >= 0, finite lower_m, duration_s > 0 and open_s > 0, got "
      << w.distance_m << ", " << w.lower_m << ", " << w.duration_s << ", " << w.open_s;
    throw std::invalid_argument(s.str());
  }
  return config;
}

}  // namespace

HumanSim::HumanSim(twin::SimWorld& world, const twin::SimRobot& robot, twin::SimObject& object,
                   const HumanSimConfig& config, const Grip& grip, HandTrajectory trajectory)
    : world_(world),
      robot_(robot),
      object_(object),
      config_(Checked(config)),
      grip_posture_(grip.posture),
      script_(std::move(trajectory)),
      start_time_s_(world.time_s()),
      hand_(world, config_.hand, script_.T_world_hand(0.0)) {
  hand_.Grasp(object_, grip);
  world_.AddListener(this);
}

HumanSim::~HumanSim() { world_.RemoveListener(this); }

Eigen::Isometry3d HumanSim::T_world_hand_scripted(double t_s) const {
  const double tau = t_s - start_time_s_;
  return withdrawal_ ? withdrawal_->T_world_hand(tau) : script_.T_world_hand(tau);
}

void HumanSim::BeforeStep(double t_s, double dt_s) {
  // the pose at the end of the coming step: Bullet moves the bodies there during it
  const double t_end = t_s + dt_s;
  if (!withdrawal_) {
    hand_.SetPose(T_world_hand_scripted(t_end));
    return;
  }
  const double opened = MinimumJerk((t_end - *release_time_s_) / config_.withdraw.open_s);
  hand_.SetPose(T_world_hand_scripted(t_end),
                FingerPosture::Interpolate(grip_posture_, FingerPosture::Relaxed(), opened));
}

void HumanSim::AfterStep(double t_s) {
  if (released()) return;
  UpdateContacts(world_.time_step_s());
  const double needed = config_.release.hold_s - 0.5 * world_.time_step_s();
  if (contact_state_.both_fingers_s >= needed ||
      (config_.release.other_robot_contact_releases && contact_state_.other_contact_s >= needed)) {
    LetGo(t_s);
  }
}

void HumanSim::UpdateContacts(double dt_s) {
  const ReleaseRuleConfig& rule = config_.release;
  const btCollisionObject* held = object_.body();
  HandoverContactState& s = contact_state_;
  for (int i = 0; i < 2; ++i) {
    const btCollisionObject* finger = robot_.finger_collider(i);
    const Eigen::Isometry3d T_link_world = robot_.T_world_link(robot_.LinkOfCollider(finger)).inverse();
    const auto k = static_cast<std::size_t>(i);
    s.finger_touching[k] = false;
    s.finger_in_box[k] = false;
    world_.Contacts(finger, held, rule.contact_distance_m, &contacts_);
    for (const twin::ContactPoint& c : contacts_) {
      s.finger_touching[k] = true;
      const Eigen::Vector3d p_link = T_link_world * c.p_world_on_a;
      if ((p_link.array() >= rule.finger_box_min_m.array()).all() &&
          (p_link.array() <= rule.finger_box_max_m.array()).all()) {
        s.finger_in_box[k] = true;
      }
    }
  }
  s.other_robot_contact = false;
  for (const btCollisionObject* link : robot_.colliders()) {
    if (link == robot_.finger_collider(0) || link == robot_.finger_collider(1)) continue;
    if (world_.Touching(link, held, rule.contact_distance_m)) {
      s.other_robot_contact = true;
      break;
    }
  }
  s.both_fingers_s = s.finger_in_box[0] && s.finger_in_box[1] ? s.both_fingers_s + dt_s : 0.0;
  s.other_contact_s = s.other_robot_contact ? s.other_contact_s + dt_s : 0.0;
}

void HumanSim::LetGo(double t_s) {
  release_time_s_ = t_s;
  hand_.Release(config_.withdraw.collides_with_object ? HumanHand::AfterRelease::kCollideOnceApart
                                                   : HumanHand::AfterRelease::kPassThrough);
  // withdraw from where the script had the hand, the tremor going on
  const double tau = t_s - start_time_s_;
  const Eigen::Isometry3d T_from = script_.T_world_hand_smooth(tau);
  const WithdrawConfig& w = config_.withdraw;
  Eigen::Isometry3d T_to = T_from;
  T_to.translation() += w.distance_m * (T_from.rotation() * w.direction_hand.normalized()) -
                        w.lower_m * Eigen::Vector3d::UnitZ();
  withdrawal_.emplace(std::vector<HandWaypoint>{{tau, T_from}, {tau + w.duration_s, T_to}},
                      script_.p_hand_pivot_m(), script_.tremor());
}

}  // namespace vfas::humansim
