#pragma once

/// @file
/// The scripted human during a handover: plays a hand trajectory on a HumanHand at every physics
/// step and lets go of the object by HandoverSim's release rule (FACTS.md §2), then withdraws.
///
/// Release rule: the human lets go once both robot fingers have touched the held object, with a
/// contact point inside each finger's box (in the finger link's frame), continuously for hold_s;
/// optionally also once any other robot link has touched it continuously for hold_s. After the
/// release the hand opens and withdraws along a minimum-jerk path, without the object.

#include <Eigen/Geometry>
#include <array>
#include <optional>

#include "humansim/hand_script.h"
#include "humansim/human_hand.h"
#include "twin/sim_robot.h"
#include "twin/sim_world.h"

namespace vfas::humansim {

/// When the human lets go (HandoverSim's rule and its defaults).
struct ReleaseRuleConfig {
  /// The box, in each finger link's frame, that a finger's contact point must lie in, m
  /// (HandoverSim: ±11 mm in x, ±9 mm in y, 0–55 mm in z).
  Eigen::Vector3d finger_box_min_m = {-0.011, -0.009, 0.0};
  Eigen::Vector3d finger_box_max_m = {0.011, 0.009, 0.055};
  /// Both fingers must touch for this long without a break, s (>= 0).
  double hold_s = 0.1;
  /// Also let go when a robot link other than the fingers has touched the object for hold_s.
  bool other_robot_contact_releases = true;
  /// Bodies this near count as touching (Bullet contact distance), m (>= 0).
  double contact_distance_m = 0.001;
};

/// How the hand withdraws after letting go.
struct WithdrawConfig {
  /// Direction of the withdrawal in the hand frame at the release (normalised); default: the
  /// palm pulls back from the object.
  Eigen::Vector3d direction_hand = -Eigen::Vector3d::UnitZ();
  double distance_m = 0.25;  ///< along direction_hand, m (>= 0)
  double lower_m = 0.10;     ///< and straight down (world -z), m
  double duration_s = 1.0;   ///< s (> 0)
  /// The fingers open from the grip to the relaxed posture over this time, s (> 0).
  double open_s = 0.3;
  /// Whether the withdrawing hand collides with the object it let go of: each body of the
  /// hand again once apart from it (HumanHand::AfterRelease::kCollideOnceApart), so a bowl
  /// rests on the opening hand until it withdraws. false: HandoverSim's release, which takes
  /// the hand out of the object's collision filter, so the kinematic hand (which shoves
  /// whatever it meets, where a person's yields to an object the robot holds) cannot knock
  /// the object out of the fingers, nor carry any of its weight once it has let go.
  bool collides_with_object = true;
};

struct HumanSimConfig {
  HumanHandConfig hand;
  ReleaseRuleConfig release;
  WithdrawConfig withdraw;
};

/// The release rule's view of the contacts at the last step (for logging).
struct HandoverContactState {
  /// Finger i touches the held object with a contact point inside its box.
  std::array<bool, 2> finger_in_box = {false, false};
  /// Finger i touches the held object anywhere.
  std::array<bool, 2> finger_touching = {false, false};
  /// How long both fingers have been in their boxes without a break, s.
  double both_fingers_s = 0.0;
  /// A robot link other than the fingers touches the held object.
  bool other_robot_contact = false;
  /// How long some other robot link has touched it without a break, s.
  double other_contact_s = 0.0;
};

/// Plays a hand trajectory and hands the object over. A PhysicsListener that registers itself
/// with the world; destroy it before the world, the robot and the object.
class HumanSim final : public twin::PhysicsListener {
 public:
  /// Builds the hand at the trajectory's first pose and has it take `object` into `grip`
  /// (placing the object there). The trajectory's time 0 is the world's current time.
  /// Throws std::invalid_argument, printing the value, on a bad release or withdraw setting,
  /// and what HumanHand and HumanHand::Grasp throw.
  HumanSim(twin::SimWorld& world, const twin::SimRobot& robot, twin::SimObject& object,
           const HumanSimConfig& config, const Grip& grip, HandTrajectory trajectory);
  ~HumanSim() override;
  HumanSim(const HumanSim&) = delete;
  HumanSim& operator=(const HumanSim&) = delete;

  /// The human has let go.
  bool released() const { return release_time_s_.has_value(); }
  /// World time of the release, s.
  std::optional<double> release_time_s() const { return release_time_s_; }
  /// The human still holds the object (for EpisodeJudge::SetHumanGripping).
  bool gripping() const { return hand_.is_holding(); }
  const HandoverContactState& contact_state() const { return contact_state_; }
  HumanHand& hand() { return hand_; }
  const HumanHand& hand() const { return hand_; }
  const HumanSimConfig& config() const { return config_; }
  /// World time the script started, s.
  double start_time_s() const { return start_time_s_; }
  /// The hand's scripted pose (with tremor) at world time t: the script before the release,
  /// the withdrawal after it.
  Eigen::Isometry3d T_world_hand_scripted(double t_s) const;

  // PhysicsListener
  void BeforeStep(double t_s, double dt_s) override;
  void AfterStep(double t_s) override;

 private:
  // (contacts of the last step) -> contact_state_
  void UpdateContacts(double dt_s);

  std::vector<twin::ContactPoint> contacts_;  // reused by UpdateContacts
  void LetGo(double t_s);

  twin::SimWorld& world_;
  const twin::SimRobot& robot_;
  twin::SimObject& object_;
  HumanSimConfig config_;
  FingerPosture grip_posture_;
  HandTrajectory script_;
  std::optional<HandTrajectory> withdrawal_;
  double start_time_s_;
  HumanHand hand_;
  HandoverContactState contact_state_;
  std::optional<double> release_time_s_;
};

}  // namespace vfas::humansim
