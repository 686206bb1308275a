#pragma once

/// @file
/// The episode judge: decides success or failure of a grasp or handover episode from the
/// physics alone (contacts, impulses, poses), never from what a controller believes.
///
/// Its success rule is stricter than HandoverSim's "both fingers touch the object" (whose
/// issue #20 counts failed grasps as successes, FACTS.md §2): the object must be squeezed
/// between the inner faces of both fingers, off every support, out of the human's hand and not
/// touching the human, continuously for a hold time.

#include <optional>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "twin/sim_robot.h"
#include "twin/sim_world.h"

class btCollisionObject;

namespace vfas::humansim {

/// How an episode ended (or that it has not).
enum class EpisodeOutcome {
  kRunning,
  kSuccess,
  kRobotHumanContact,
  kDropped,
  kRobotSceneCollision,
  kTimeout,
};

/// The outcome's name in reports: "running", "success", "human_contact", "dropped",
/// "scene_collision", "timeout".
const char* OutcomeName(EpisodeOutcome outcome);

/// Thresholds and timing of the judge. Times are world times or durations in s.
struct JudgeConfig {
  /// The episode fails with kTimeout when it has not succeeded this long after the start time.
  /// Paper handovers: 20 s from tracking start; HandoverSim: 13 s from the episode start.
  double timeout_s = 20.0;
  /// World time the timeout counts from (the tracking start); SetStartTime() moves it.
  double start_time_s = 0.0;
  /// Success needs the object held (see JudgeObservation::held) continuously this long; it is
  /// decided at the end of the hold.
  double hold_s = 0.5;
  /// The object counts as having been held (so that putting it back on a support is a drop)
  /// once held this long without a break, s: fingers that tip an object while closing, so that
  /// it rests on them for a step or two before it settles back, have not dropped it.
  double held_confirm_s = 0.1;
  /// Bodies nearer than this count as touching (Bullet contact distance, margins included), m.
  double contact_distance_m = 0.001;
  /// A finger holds the object only where a contact normal (finger towards object) is within
  /// this angle of the finger's closing direction (the hand's ±y towards the other finger), deg.
  double finger_normal_tolerance_deg = 45.0;
  /// ... and only when its inner contacts push with at least this normal force in total, N.
  double min_finger_force_n = 0.5;
  /// A robot link other than the fingers pressing on a support with a mean normal force
  /// (summed over the pair's contact points, averaged over support_force_window_s) above this
  /// is a scene collision, N.
  double link_support_force_n = 5.0;
  /// Any robot link, the fingers included, pressing on a support this hard (same mean) is a
  /// scene collision, N (fingers brushing the table while grasping are allowed below it).
  double finger_support_force_n = 50.0;
  /// Window of the robot–support mean force, s (rounded to whole steps, at least one): a
  /// single step's impulse / dt of a light tap can read hundreds of newtons.
  double support_force_window_s = 0.02;
  /// The object has fallen off when its frame's origin is below this world height, m.
  /// Unset: 5 cm below the lowest support's bounding box (no floor check without supports).
  std::optional<double> floor_z_m;
  /// The robot link whose y axis is the gripper's closing axis.
  std::string hand_link = "panda_hand";
};

/// What the judge saw at one step.
struct JudgeObservation {
  double time_s = 0.0;
  /// Normal force of the object's inner-face contacts with finger 0 and 1, N.
  double finger_force_n[2] = {0.0, 0.0};
  /// Whether finger 0 and 1 hold the object (inner contacts, force at least the minimum).
  bool finger_holds[2] = {false, false};
  bool two_finger_hold = false;  ///< both fingers hold it
  bool on_support = false;       ///< it touches a support surface
  bool touching_human = false;   ///< it touches a human body
  bool human_gripping = false;   ///< as last told by SetHumanGripping()
  /// two_finger_hold, not on_support, not touching_human and not human_gripping.
  bool held = false;
  /// Height of the object frame's origin, world z, m.
  double object_z_m = 0.0;
};

/// The verdict and its evidence, in plain fields for a JSON writer.
struct JudgeResult {
  EpisodeOutcome outcome = EpisodeOutcome::kRunning;
  std::string outcome_name = "running";  ///< OutcomeName(outcome)
  /// World time the timeout counts from, s.
  double start_time_s = 0.0;
  /// World time of the decision (while running: of the last judged step), s.
  double end_time_s = 0.0;
  /// end_time_s − start_time_s, s (HandoverSim's total time).
  double total_time_s = 0.0;
  /// First time both fingers held the object (on a support or not), from the start time, s.
  std::optional<double> time_to_grasp_s;
  /// Time success was decided (end of the hold), from the start time, s.
  std::optional<double> time_to_success_s;
  /// The object was held (JudgeObservation::held) for JudgeConfig::held_confirm_s without a
  /// break: lifted off its support or taken from the human.
  bool object_was_held = false;
  /// Failures: a sentence saying what happened ("" while running and on success).
  std::string failure_detail;
  /// Contact failures (human contact, scene collision, drop onto a support): the robot link
  /// involved ("" for a drop), the other body ("human 0", "support 1"; "floor" for a fall),
  /// the contact point with the largest impulse (world, m) and the pair's normal force (N:
  /// impulse / dt of the deciding step; for a scene collision the windowed mean).
  std::string failure_robot_link;
  std::string failure_other_body;
  Eigen::Vector3d failure_point_world_m = Eigen::Vector3d::Zero();
  double failure_force_n = 0.0;
  /// Largest robot–human normal force seen, N (the failure's, when there was contact).
  double max_human_contact_force_n = 0.0;
};

/// Judges one episode: a PhysicsListener that looks at the world after every step until the
/// outcome is decided, then keeps it. Registers itself with the world; destroy it before the
/// world, the robot and the bodies it watches.
///
/// Rules, checked in this order at each step while running:
/// 1. robot–human contact: any robot collider within contact_distance_m of a human body.
/// 2. robot–scene collision: a non-finger robot link pressing on a support with a mean force
///    (over support_force_window_s) above link_support_force_n, or any robot link above
///    finger_support_force_n.
/// 3. dropped: the object below the floor; or, once it was held for held_confirm_s (lifted off
///    its support or taken from the human) or the human let go of it (SetHumanGripping true, then false), on
///    a support without both fingers holding it.
/// 4. success: held (JudgeObservation::held) continuously for hold_s.
/// 5. timeout: timeout_s after the start time.
class EpisodeJudge final : public twin::PhysicsListener {
 public:
  /// `supports`: the surfaces the object may rest on (table, turntable disc, pedestal...);
  /// `human`: the human's collision objects (may be empty). None may be null, a robot
  /// collider, the object, or listed twice. Throws std::invalid_argument naming the bad
  /// argument or config field and its value.
  EpisodeJudge(twin::SimWorld& world, const twin::SimRobot& robot, const twin::SimObject& object,
               std::vector<const btCollisionObject*> supports, std::vector<const btCollisionObject*> human,
               const JudgeConfig& config);
  ~EpisodeJudge() override;
  EpisodeJudge(const EpisodeJudge&) = delete;
  EpisodeJudge& operator=(const EpisodeJudge&) = delete;

  /// Moves the time the timeout counts from (the tracking start), world time, s.
  /// Throws std::invalid_argument when not finite.
  void SetStartTime(double t_s);
  /// Tells the judge whether the human still grips the object (from the human script); while
  /// they do, the object is not held by the robot.
  void SetHumanGripping(bool gripping) { human_gripping_ = gripping; }

  EpisodeOutcome outcome() const { return result_.outcome; }
  bool done() const { return result_.outcome != EpisodeOutcome::kRunning; }
  const JudgeResult& result() const { return result_; }
  /// What the judge saw at the last step it judged.
  const JudgeObservation& last_observation() const { return observation_; }

  // PhysicsListener
  void BeforeStep(double /*t_s*/, double /*dt_s*/) override {}
  void AfterStep(double t_s) override;

 private:
  // The largest-impulse point and total normal force of one body pair's contacts.
  struct PairContact {
    bool touching = false;
    double impulse_ns = 0.0;
    double force_n = 0.0;  // impulse_ns / dt
    double max_impulse_ns = -1.0;
    Eigen::Vector3d p_world_m = Eigen::Vector3d::Zero();
  };

  // (contacts) -> observation of the object
  void Observe(double t_s);
  // each returns true when it decided the outcome
  bool CheckRobotContacts();
  std::vector<twin::ContactPoint> contacts_;  // reused by each step's contact queries
  bool CheckDrop();
  void Decide(EpisodeOutcome outcome, std::string detail);
  PairContact Summarise(const std::vector<twin::ContactPoint>& contacts,
                        const btCollisionObject* other) const;
  // Adds this step's impulse of robot collider `c` on support `s` to its window and returns the
  // window's mean force, N.
  double WindowedSupportForce(std::size_t c, std::size_t s, double impulse_ns);

  twin::SimWorld& world_;
  const twin::SimRobot& robot_;
  const twin::SimObject& object_;
  std::vector<const btCollisionObject*> supports_;
  std::vector<const btCollisionObject*> human_;
  JudgeConfig config_;
  double floor_z_m_;  // -inf: no floor check
  double cos_normal_tolerance_;
  Eigen::Vector3d p_finger_centre_[2];  // centre of each finger's shape, in its collider frame
  bool human_gripping_ = false;
  bool human_ever_gripped_ = false;
  std::optional<double> grasp_time_s_;  // world time both fingers first held the object
  std::optional<double> hold_since_s_;  // world time the current hold began
  // robot-support impulses of the last window_steps_ steps, per (collider, support) pair:
  // pair p's history at [p * window_steps_, (p + 1) * window_steps_), written at window_slot_
  int window_steps_ = 1;
  int window_slot_ = 0;
  std::vector<double> support_impulse_history_ns_;
  std::vector<double> support_impulse_sum_ns_;
  JudgeObservation observation_;
  JudgeResult result_;
};

}  // namespace vfas::humansim
