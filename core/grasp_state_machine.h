#pragma once

/// @file
/// The grasp state machine of VFAS-Grasp: it turns the tracker's best grasp, tick by tick, into
/// a Cartesian goal for the TCP and gripper commands, and says when the attempt has ended and
/// how. It knows nothing of where frames or estimates come from, so the same machine runs in
/// the twin, on replayed logs and on the robot.
///
/// All poses are in the robot base frame; T_base_tcp and T_base_grasp follow the grasp
/// convention of core/grasp_types.h (z approach, y closing).

#include <deque>
#include <limits>
#include <numbers>
#include <optional>
#include <string_view>

#include <Eigen/Geometry>

#include "core/grasp_types.h"
#include "core/robot_ports.h"

namespace vfas::core {

/// Where the machine is in one grasp attempt.
enum class GraspPhase {
  kHandoverInit,   ///< seed fixed ahead of the gripper; waiting for a first good grasp
  kTracking,       ///< seed follows the best grasp; robot holds; waiting to start servoing
  kPreGrasp,       ///< servoing to the pre-grasp of the tracked grasp (closed loop)
  kFinalApproach,  ///< moving to the frozen grasp (open loop: the camera cannot see)
  kClosing,        ///< gripper closing, waiting for it to report grasped
  kLifting,        ///< object held; moving to the lift (or retreat) goal
  kBackOff,        ///< retreating to a safe pose before re-acquiring the grasp
  kDone,           ///< finished; GraspCommand::outcome says how
};

/// How an attempt ended (kRunning until it has).
enum class GraspOutcome {
  kRunning,          ///< not finished
  kSuccess,          ///< object grasped and lifted (or retreated with)
  kTimeout,          ///< the whole-attempt budget (timeout_s) ran out
  kPreGraspTimeout,  ///< the pre-grasp was not tracked within pregrasp_timeout_s of servo start
  kGraspDeadline,    ///< not grasped within grasp_deadline_s of tracking start (handover)
  kLostTrack,        ///< the track was lost once more than max_reacquisitions allows
  kApproachTimeout,  ///< the open-loop final approach did not reach the grasp in time
  kCloseTimeout,     ///< the gripper did not report grasped within close_timeout_s, retries used up
  kEmptyGrasp,       ///< the gripper closed on nothing more often than max_empty_grasp_retries
  kDropped,          ///< the gripper stopped reporting grasped while lifting
};

/// Short lowercase names ("pre_grasp", "empty_grasp", ...) for logs and reports.
std::string_view to_string(GraspPhase phase);
std::string_view to_string(GraspOutcome outcome);

/// Parameters of the grasp state machine. Defaults from FACTS.md §1 where it gives them
/// (marked "FACTS"); the others are this project's choices.
struct GraspStateMachineConfig {
  /// Where the robot goes when the track is lost, or after an empty close.
  enum class BackOffMode {
    kAlongApproach,  ///< back_off_distance_m along the TCP's −z from where it was
    kHomePose,       ///< to the fixed Cartesian pose T_base_home
  };
  /// Where the robot goes once the gripper reports grasped.
  enum class LiftMode {
    kRaise,         ///< lift_height_m straight up (+z of the base frame) from the TCP pose
    kRetreatPose,   ///< to the fixed Cartesian pose T_base_retreat
    /// lift_height_m back along the grasp's approach (−z of the TCP frame), the way the hand
    /// came: a handover's object leaves the person's hand towards the robot, not up into the
    /// fingers that held it from above
    kBackOut,
  };

  // handover init (FACTS)
  double handover_seed_distance_m = 0.15;  ///< seed this far along the TCP's +z at start
  double handover_init_min_score = 0.5;    ///< a score above this ends handover init

  // tracking and servo start
  double servo_start_min_score = 0.75;  ///< FACTS: a score above this starts servoing
  /// A valid estimate scoring above this is "tracked": it updates the seed and the goal and
  /// keeps the track alive. (FACTS' "good" threshold.)
  double track_min_score = 0.5;
  /// No tracked estimate for longer than this while servoing: the track is lost, s.
  double lost_track_timeout_s = 1.0;
  int max_reacquisitions = 3;  ///< lost tracks allowed (each backs off and re-acquires)

  // pre-grasp (FACTS)
  double pregrasp_offset_m = 0.08;  ///< pre-grasp: this far back along the grasp's −z
  double reached_tolerance_m = 0.025;  ///< TCP to goal position error counted as reached
  double reached_tolerance_rad = 5.0 * std::numbers::pi / 180.0;  ///< and rotation error
  double reached_min_score = 0.85;  ///< a tick counts as tracked-within-tolerance above this
  int reached_iterations = 5;       ///< consecutive such ticks that start the final approach
  /// A tick counts as reached only while the tracked grasp has moved no faster than this over
  /// the last still_window_s (its net displacement over that window, from the tracked
  /// estimates of this pre-grasp), m/s; +infinity (default) does not wait. The paper's
  /// turntable protocol: the robot tracks the moving object from the pre-grasp and grasps it
  /// once it has come to a stop (ours: from what the tracker sees, not from the turntable).
  double still_max_speed_mps = std::numeric_limits<double>::infinity();
  double still_window_s = 0.5;  ///< the window of still_max_speed_mps, s

  // final approach (open loop)
  double final_tolerance_m = 0.01;  ///< TCP this close to the frozen grasp: close the gripper
  double final_tolerance_rad = 5.0 * std::numbers::pi / 180.0;
  double final_approach_timeout_s = 5.0;  ///< the grasp must be reached within this, s
  /// While the TCP is farther than this from the grasp, m, a tracked estimate (score above
  /// track_min_score) still moves the final approach's grasp (ours; 0: frozen at the pre-grasp,
  /// the paper's open-loop final approach). A person keeps moving and turning the object during
  /// the 8 cm approach; the wrist camera sees it until the fingers are nearly around it. In the
  /// handover campaign this took the bowl, bottle and small box from 49 % to 62 % success.
  double final_track_distance_m = 0.03;
  /// While the final approach's grasp still follows the tracker (the TCP farther than
  /// final_track_distance_m from it), a tracked grasp this far off the TCP's approach line (its
  /// offset in the grasp's x–y plane), m, sends the hand back to the pre-grasp (ours; +infinity:
  /// never). A person moving the object faster than the approach follows leaves the open
  /// fingers beside it, where they hit it and the person, feeling the robot, lets go.
  double final_max_offset_m = std::numeric_limits<double>::infinity();
  /// Handover()'s final_max_offset_m. With the fingers open to 80 mm, a grasp 5 cm off the line
  /// has a finger into the object or past it (the handover campaign at a fixed latency: 89 of
  /// 96 against 86 with 40 ms, where one drop became a robot–human contact; 82 against 77
  /// with 20 ms, no episode worse; at 4 cm, 86 with 40 ms).
  static constexpr double kHandoverFinalMaxOffsetM = 0.05;

  // gripper
  double gripper_open_width_m = 0.08;    ///< opened to this at start and after an empty close
  double gripper_open_speed_mps = 0.1;
  /// GripperPort::Grasp speed, the rate at which the opening narrows, m/s. On a support the
  /// first finger to touch pushes the object until the second arrives; 0.1 m/s keeps that
  /// push gentle (the static campaign at a fixed latency: VFAS 29 of 30 against 27 at
  /// 0.2 m/s: two empty closes on scene 02's cracker box). Handover() closes at
  /// kHandoverGraspSpeedMps instead.
  double grasp_speed_mps = 0.1;
  /// Handover()'s grasp speed: the Franka Hand's 0.2 m/s (FACTS.md). A person lets go 0.1 s
  /// after both fingers touch (HandoverSim's rule), whether or not the pads squeeze yet; at
  /// twice the speed the close ends sooner after the first touch (the handover campaign at a
  /// fixed 40 ms latency: 86 of 96 against 76 at 0.1 m/s, no episode worse; at 20 ms: 77
  /// against 70).
  static constexpr double kHandoverGraspSpeedMps = 0.2;
  double grasp_force_n = 40.0;           ///< GripperPort::Grasp force
  double close_timeout_s = 3.0;          ///< the gripper must report grasped within this, s
  /// Stopped, not grasped and no wider than this: the close found nothing ("width ≈ 0").
  double empty_grasp_max_width_m = 0.005;
  /// Failed closes that are retried (open, back off, re-track): empty, or neither holding nor
  /// empty within close_timeout_s (a finger stopped on a mug's rim, the other on nothing).
  int max_empty_grasp_retries = 2;

  /// While lifting, the gripper must stop reporting grasped for this long before the object
  /// counts as dropped: a grasp flag that blinks for a tick (fingers jolted by the arm's
  /// acceleration) is no drop, s (0: the first tick without it).
  double drop_confirm_s = 0.2;

  // lift
  LiftMode lift_mode = LiftMode::kRaise;
  double lift_height_m = 0.15;  ///< used by LiftMode::kRaise and kBackOut
  Eigen::Isometry3d T_base_retreat = Eigen::Isometry3d::Identity();  ///< LiftMode::kRetreatPose

  // back-off
  BackOffMode back_off_mode = BackOffMode::kAlongApproach;
  double back_off_distance_m = 0.10;  ///< used by BackOffMode::kAlongApproach
  /// A back-off that has not reached its pose within this returns to tracking from where it
  /// is (a pose out of reach, or blocked), s.
  double back_off_timeout_s = 3.0;
  Eigen::Isometry3d T_base_home = Eigen::Isometry3d::Identity();  ///< BackOffMode::kHomePose

  // time budgets, s; +infinity disables one
  double timeout_s = 60.0;           ///< FACTS: whole attempt, from Start*()
  double pregrasp_timeout_s = 40.0;  ///< FACTS: from each entry into kPreGrasp to the final approach
  /// The gripper must report grasped within this of tracking start (FACTS, handover: 20 s).
  double grasp_deadline_s = std::numeric_limits<double>::infinity();

  // goal speed hints for the Cartesian controller, m/s
  double servo_speed_mps = 0.25;     ///< kPreGrasp
  double approach_speed_mps = 0.05;  ///< kFinalApproach and kClosing
  /// Add the object's speed (the last measured GraspEstimate::v_base_mps) to
  /// approach_speed_mps, up to servo_speed_mps (ours; false: the fixed approach speed, which a
  /// turntable's object faster than 5 cm/s outruns).
  bool approach_adds_object_speed = true;
  double lift_speed_mps = 0.10;      ///< kLifting
  double back_off_speed_mps = 0.15;  ///< kBackOff

  /// The defaults with the paper's handover success window (grasp_deadline_s = 20),
  /// LiftMode::kBackOut, the gripper's full closing speed (kHandoverGraspSpeedMps) and a final
  /// approach that turns back when the person moves the object off it
  /// (kHandoverFinalMaxOffsetM).
  static GraspStateMachineConfig Handover();

  /// Throws std::invalid_argument listing every field that is out of range, with its value.
  void Validate() const;
};

/// What the machine asks for after one tick.
struct GraspCommand {
  GraspPhase phase = GraspPhase::kDone;  ///< the phase after this tick
  GraspOutcome outcome = GraspOutcome::kRunning;
  /// True: keep the TCP where it is (T_base_goal is then the TCP pose given to this tick).
  bool hold = true;
  Eigen::Isometry3d T_base_goal = Eigen::Isometry3d::Identity();  ///< TCP goal, base frame
  double max_speed_mps = 0.0;  ///< speed limit for moving to T_base_goal; 0 while holding
  /// The seed the tracker should sample around on its next iteration, base frame.
  Eigen::Isometry3d T_base_seed = Eigen::Isometry3d::Identity();

  bool finished() const { return outcome != GraspOutcome::kRunning; }
};

/// The grasp state machine. Start it with StartHandover() or StartFromSeed(), then call Step()
/// once per control tick with the tick's inputs; read the seed for the tracker's next
/// iteration from the returned command (or seed()). At most one transition happens per tick.
///
/// Gripper commands go out through the GripperPort given at construction: Move(open) when an
/// attempt starts and after an empty close, Grasp(grasp_speed_mps, grasp_force_n) when the
/// final approach arrives. Finishing commands nothing.
///
/// Transitions, checked in this order each tick ("tracked" = valid estimate with score >
/// track_min_score; "reached" = TCP within the named tolerance of the current goal):
///
/// | from                | condition                                          | to                 | action |
/// |---------------------|----------------------------------------------------|--------------------|--------|
/// | any but kDone       | t − t_start > timeout_s                            | kDone, kTimeout    | hold |
/// | kTracking … kClosing, kBackOff | t − t_tracking_start > grasp_deadline_s | kDone, kGraspDeadline | hold |
/// | kPreGrasp           | t − t_servo_start > pregrasp_timeout_s             | kDone, kPreGraspTimeout | hold |
/// | kHandoverInit       | valid, score > handover_init_min_score             | kTracking          | seed ← estimate; t_tracking_start ← t |
/// | kTracking           | valid, score > servo_start_min_score               | kPreGrasp          | seed ← estimate; goal ← pre-grasp; t_servo_start ← t |
/// | kPreGrasp           | no tracked estimate for > lost_track_timeout_s, fewer than max_reacquisitions so far | kBackOff | goal ← safe pose |
/// | kPreGrasp           | the same, max_reacquisitions used up               | kDone, kLostTrack  | hold |
/// | kPreGrasp           | reached (reached_tolerance_*) with score > reached_min_score, the grasp still (still_max_speed_mps), for reached_iterations ticks in a row | kFinalApproach | goal ← this tick's grasp, frozen once the TCP is within final_track_distance_m of it (tracked estimates move it until then) |
/// | kFinalApproach      | the goal still following, a tracked grasp off the TCP's approach line by > final_max_offset_m | kPreGrasp | goal ← pre-grasp of that grasp |
/// | kFinalApproach      | reached (final_tolerance_*)                        | kClosing           | Grasp(speed, force) |
/// | kFinalApproach      | t − t_enter > final_approach_timeout_s             | kDone, kApproachTimeout | hold |
/// | kClosing            | gripper is_grasped                                 | kLifting           | goal ← lift or retreat pose |
/// | kClosing            | not grasped, not moving, width ≤ empty_grasp_max_width_m, fewer than max_empty_grasp_retries so far | kBackOff | Move(open); goal ← safe pose |
/// | kClosing            | the same, retries used up                          | kDone, kEmptyGrasp | Move(open); hold |
/// | kClosing            | t − t_enter > close_timeout_s, fewer than max_empty_grasp_retries failed closes so far | kBackOff | Move(open); goal ← safe pose |
/// | kClosing            | the same, retries used up                          | kDone, kCloseTimeout | Move(open); hold |
/// | kLifting            | gripper not is_grasped                             | kDone, kDropped    | hold |
/// | kLifting            | reached (reached_tolerance_*)                      | kDone, kSuccess    | hold |
/// | kBackOff            | reached (reached_tolerance_*)                      | kTracking          | hold |
/// | kBackOff            | t − t_enter > back_off_timeout_s                   | kTracking          | hold |
///
/// Within a phase: in kTracking, kPreGrasp and kBackOff every tracked estimate replaces the
/// seed (and, in kPreGrasp, the goal: the pre-grasp of the new seed), so a brief dropout holds
/// the last good goal rather than lunging; the count of ticks within tolerance restarts from
/// zero on any tick that is not within tolerance with score > reached_min_score. From the
/// final approach on, tracked estimates still move the seed and the grasp while the TCP is
/// farther than final_track_distance_m from it; after that, and from the close on, estimates
/// are ignored and the seed stays the frozen grasp. Goals per
/// phase: kHandoverInit, kTracking, kDone hold; kPreGrasp the pre-grasp (servo_speed_mps);
/// kFinalApproach and kClosing the (tracked, then frozen) grasp (approach_speed_mps); kLifting the lift goal
/// (lift_speed_mps); kBackOff the safe pose (back_off_speed_mps).
class GraspStateMachine final {
 public:
  /// @param gripper receives the gripper commands; not owned, must outlive this machine.
  /// Throws std::invalid_argument if `config` is invalid or `gripper` is null.
  GraspStateMachine(const GraspStateMachineConfig& config, GripperPort* gripper);

  /// Starts (or restarts) a handover attempt at `time_s`: the seed is fixed
  /// handover_seed_distance_m along the +z of `T_base_tcp` until a grasp scores above
  /// handover_init_min_score. Opens the gripper. Throws std::invalid_argument on a non-finite
  /// time or a pose that is not a finite rigid transform.
  void StartHandover(double time_s, const Eigen::Isometry3d& T_base_tcp);

  /// Starts (or restarts) a static-scene attempt at `time_s` directly in kTracking around
  /// `T_base_seed` (e.g. a global planner's grasp). Opens the gripper. Throws as StartHandover.
  void StartFromSeed(double time_s, const Eigen::Isometry3d& T_base_seed);

  /// Advances one tick. `time_s` must not decrease between calls; `estimate` is the tracker's
  /// best grasp this tick (its pose and score are ignored when it is not valid);
  /// `T_base_tcp` is the measured TCP pose; `gripper_state` the gripper's measured state.
  /// Once finished, returns the same outcome on every call and commands nothing.
  /// Throws std::logic_error before a Start*() call, std::invalid_argument on a non-finite or
  /// decreasing time, a non-finite or non-rigid pose, a non-finite score or width.
  GraspCommand Step(double time_s, const GraspEstimate& estimate,
                    const Eigen::Isometry3d& T_base_tcp, const GripperState& gripper_state);

  const GraspStateMachineConfig& config() const { return config_; }
  GraspPhase phase() const { return phase_; }
  GraspOutcome outcome() const { return outcome_; }
  /// The seed for the tracker's next iteration, base frame.
  const Eigen::Isometry3d& seed() const { return T_base_seed_; }
  int num_reacquisitions() const { return num_reacquisitions_; }
  /// Final approaches sent back to the pre-grasp by final_max_offset_m so far.
  int num_final_aborts() const { return num_final_aborts_; }
  /// In kTracking and kPreGrasp: the time of the last tracked estimate (score above
  /// track_min_score), or of the phase's start when none has come since.
  double last_tracked_time_s() const { return last_tracked_time_s_; }
  /// Failed closes so far: empty, or neither holding nor empty within close_timeout_s.
  int num_failed_closes() const { return num_failed_closes_; }

 private:
  void Start(double time_s);
  void StepPreGrasp(double time_s, const GraspEstimate& estimate,
                    const Eigen::Isometry3d& T_base_tcp);
  void StepClosing(double time_s, const Eigen::Isometry3d& T_base_tcp,
                   const GripperState& gripper_state);
  void EnterPhase(GraspPhase phase, double time_s);
  // servo to the pre-grasp of T_base_grasp (the new seed), the reached count from zero
  void EnterPreGrasp(double time_s, const Eigen::Isometry3d& T_base_grasp);
  void EnterBackOff(double time_s, const Eigen::Isometry3d& T_base_tcp);
  void Finish(GraspOutcome outcome, double time_s);
  bool IsTracked(const GraspEstimate& estimate) const;
  /// Whether the tracked grasp of this pre-grasp has been still (still_max_speed_mps) up to
  /// time_s.
  bool IsStill(double time_s) const;
  Eigen::Isometry3d PreGraspOf(const Eigen::Isometry3d& T_base_grasp) const;
  GraspCommand MakeCommand(const Eigen::Isometry3d& T_base_tcp) const;

  GraspStateMachineConfig config_;
  GripperPort* gripper_;

  bool started_ = false;
  GraspPhase phase_ = GraspPhase::kDone;
  GraspOutcome outcome_ = GraspOutcome::kRunning;
  Eigen::Isometry3d T_base_seed_ = Eigen::Isometry3d::Identity();
  Eigen::Isometry3d T_base_goal_ = Eigen::Isometry3d::Identity();  // unused while holding

  double last_time_s_ = 0.0;
  double start_time_s_ = 0.0;
  double tracking_start_time_s_ = 0.0;  // meaningful once tracking has started
  double phase_start_time_s_ = 0.0;
  double last_tracked_time_s_ = 0.0;
  double object_speed_mps_ = 0.0;  // the last measured |v_base_mps| of a valid estimate
  std::optional<double> not_grasped_since_s_;  // kLifting: since when the gripper has not reported grasped
  // kPreGrasp: (time, position) of the tracked estimates, from the last one at least
  // still_window_s old on
  std::deque<std::pair<double, Eigen::Vector3d>> pregrasp_track_;
  int reached_count_ = 0;
  int num_reacquisitions_ = 0;
  int num_failed_closes_ = 0;
  int num_final_aborts_ = 0;
};

}  // namespace vfas::core
