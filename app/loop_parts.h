#pragma once

/// @file
/// Parts of the closed loop that `vfas run` shares between the twin (app/episode_runner.h) and
/// live devices (app/live_runner.h): which phases close in on the target, the gripper's self
/// filter, the goal wrapper's configuration, and the summary's statistics.

#include <chrono>
#include <vector>

#include <Eigen/Geometry>
#include <nlohmann/json.hpp>

#include "app/scenario.h"
#include "core/grasp_state_machine.h"
#include "core/rgbd_frame.h"
#include "core/vfas_tracker.h"
#include "planner/collision_world.h"
#include "planner/goal_wrapper.h"
#include "planner/kinematics.h"

namespace vfas::app {

/// From the final approach on the fingers close in on the target (and in a handover on the
/// hand holding it) by design; a back-off leaves it the way they came in (after an empty grasp
/// the hand starts touching the target: with the target an obstacle the arm could not move).
bool ClosingIn(core::GraspPhase phase, bool grasped);
/// Whether the grasp target may be between the fingers in `phase`: from the pre-grasp on (the
/// planner's finger envelope reaches past the finger tips, so the pre-grasp 8 cm back already
/// touches it with margin).
bool TargetMayTouch(core::GraspPhase phase, bool grasped);
/// The state machine ignores estimates in these phases and steps at the control rate there.
bool StepsAtControlRate(core::GraspPhase phase);

/// Throws std::invalid_argument unless a run's `duration_s` is finite and positive and a fixed
/// latency is positive.
void CheckRunTiming(double duration_s, const LatencyModel& latency);

/// The goal wrapper of an episode: the scenario's `planner:` settings, made iteration-bounded
/// (so reproducible) under a fixed latency.
planner::GoalWrapperConfig WrapperConfig(const Scenario& scenario, const LatencyModel& latency);

/// The two collision worlds and goal wrappers of a closed loop: the far pair (the planner's
/// margins; the target an obstacle) until the fingers close in on the target (ClosingIn), then
/// the near pair (grasp.final_human_margin_m and final_scene_margin_m, no slowdown: near the
/// object by design; the caller leaves the target out of its world). Switching restarts the
/// wrapper switched to from the measured state.
class LoopWrappers final {
 public:
  /// `kinematics` must outlive this. Throws what the planner throws on bad configuration.
  LoopWrappers(const planner::Kinematics& kinematics, const Scenario& scenario, const LatencyModel& latency);
  LoopWrappers(const LoopWrappers&) = delete;
  LoopWrappers& operator=(const LoopWrappers&) = delete;

  planner::CollisionWorld& world(bool near) { return near ? near_world_ : far_world_; }
  const planner::CollisionWorld& world(bool near) const { return near ? near_world_ : far_world_; }
  /// One tick of the far (near = false) or near wrapper.
  planner::TickResult Tick(bool near, const Eigen::Isometry3d& T_base_goal, const core::JointState& measured,
                           double dt_s, const planner::TickOptions& options);
  int num_replans() const { return far_.num_replans() + near_.num_replans(); }

 private:
  planner::CollisionWorld far_world_;
  planner::CollisionWorld near_world_;
  planner::GoalWrapper far_;
  planner::GoalWrapper near_;
  bool near_active_ = false;
};

/// The tracker's candidate penalty near a person (core::VfasTracker::SetCandidatePenalty): the
/// gripper's clearance (CollisionWorld::ToolClearanceToHuman) to the human's capsules in `world`
/// at the grasp and halfway back to its pre-grasp (needed: spec.grasp_clearance_m), and at the
/// pre-grasp, `pregrasp_offset_m` back along the approach (needed: spec.pregrasp_clearance_m);
/// the penalty is spec.weight × the largest shortfall, max(0, 1 − clearance / needed). A grasp
/// through the fingers holding the object, or one whose way in passes them, loses to any
/// clear one; the planner would stop the arm short of it. `world` must outlive the penalty and
/// is read when the tracker steps (its human capsules as last set).
core::VfasTracker::CandidatePenalty HumanClearancePenalty(const planner::CollisionWorld& world,
                                                          const ClearancePenaltySpec& spec, double pregrasp_offset_m);
/// The same against the objects of `world` (CollisionWorld::ToolClearanceToObjects), which is
/// to be the final approach's world that leaves the target out: in clutter a grasp whose
/// gripper reaches into a neighbour, or whose pre-grasp is within the planner's scene margin of
/// one, loses to a clear one (the planner found no way to it or stopped the arm short of it).
core::VfasTracker::CandidatePenalty ObjectClearancePenalty(const planner::CollisionWorld& world,
                                                           const ClearancePenaltySpec& spec, double pregrasp_offset_m);
/// The same against the static boxes of `world` (CollisionWorld::ToolClearanceToStatic: the
/// table, shelves, a turntable's disc): a low grasp whose fingers would reach into the disc
/// under a bowl is one the final approach stops short of until it times out.
core::VfasTracker::CandidatePenalty SceneClearancePenalty(const planner::CollisionWorld& world,
                                                          const ClearancePenaltySpec& spec, double pregrasp_offset_m);
/// The joints the arm penalty's inverse kinematics starts from: the loop sets them to the
/// measured joints before each tracker step.
struct ArmReference {
  Eigen::VectorXd q;
};
/// The same for the arm's links before the tool (CollisionWorld::ArmClearance) against the
/// static boxes and objects of `world` (the final approach's, which leaves the target out), the
/// arm placed by local inverse kinematics from `reference` (Kinematics::SolveIkFrom: the branch
/// the arm is on, the one the final approach's servo stays on). A grasp that branch reaches
/// only with the wrist on a neighbour's top loses: the planner would find only another branch,
/// radians away, and swing the hand off the object. A pose the local IK does not converge to
/// (far from the joints, or past a limit) is not penalised: the planner may still reach it, and
/// scoring it as blocked reshuffled reachable grasps (turntable bottles). Before the loop sets
/// `reference` (empty q) it is 0. `world` and `reference` must outlive the penalty,
/// are read when the tracker steps, and serve one thread (the IK places the arm in the world's
/// scratch).
core::VfasTracker::CandidatePenalty ArmClearancePenalty(const planner::CollisionWorld& world,
                                                        const ClearancePenaltySpec& spec, double pregrasp_offset_m,
                                                        const ArmReference& reference);
/// Two of them: their sum.
core::VfasTracker::CandidatePenalty SumOfPenalties(core::VfasTracker::CandidatePenalty a,
                                                   core::VfasTracker::CandidatePenalty b);
/// A loop's candidate penalties, as the twin episode and the live loop set them: the objects'
/// and the static scene's (the near world of `wrappers`, which leaves the target out), the
/// arm's (in `arm_world`, from `arm`) and, with a person (`with_human`), the human's (the far
/// world's capsules), summed. Everything named must outlive the penalty; `arm_world` is the
/// near world itself where the tracker steps on the loop's thread (the twin), its own copy of
/// it where it steps on another (the live loop).
core::VfasTracker::CandidatePenalty LoopCandidatePenalty(const LoopWrappers& wrappers, const TrackerSpec& tracker,
                                                         double pregrasp_offset_m, bool with_human,
                                                         const planner::CollisionWorld& arm_world,
                                                         const ArmReference& arm);

/// The motion predictor's feed-forward of the goal from the final approach on (the goal is the
/// grasp the state machine last took from the tracker; Start again whenever it takes a new one):
/// the goal moves with the predictor's velocity estimate integrated
/// tick by tick, plus the estimate times the look-ahead. It stops moving when the object stops
/// or the estimate goes stale (the predictor reports zero), where extrapolating the velocity
/// frozen at the start ran the goal away from a turntable that had stopped.
class ApproachFeedForward final {
 public:
  /// The final approach starts at `time_s`: no shift yet.
  void Start(double time_s);
  /// The shift of the goal at `time_s` (>= the last call's), given the velocity estimate now,
  /// m/s, and the look-ahead, s.
  Eigen::Vector3d Advance(double time_s, const Eigen::Vector3d& velocity_mps, double lead_s);

 private:
  Eigen::Vector3d shift_m_ = Eigen::Vector3d::Zero();
  double time_s_ = 0.0;
};

/// The robot's own gripper in its wrist camera's view: the open fingers (at the measured width)
/// and the hand's front, boxes in the TCP frame grown by a margin. A real setup removes them
/// the same way, from the gripper's known geometry and its measured width (a self filter);
/// left in, the fingers seen at the pre-grasp sit inside every candidate's finger volume.
class GripperSelfFilter final {
 public:
  /// Zeroes the depth of `frame`'s pixels whose point lies in the gripper's boxes.
  void Apply(const Eigen::Isometry3d& T_base_tcp, double width_m, core::RgbdFrame* frame);

 private:
  std::vector<Eigen::AlignedBox3d> boxes_;
};

/// Wall milliseconds since `start` (steady clock).
double MillisecondsSince(std::chrono::steady_clock::time_point start);
/// mean, p50, p95, max and count of `values` (null when empty).
nlohmann::json Stats(std::vector<double> values);
/// A tracker step's stage timings, ms.
nlohmann::json TimingsJson(const core::StepTimings& t);

}  // namespace vfas::app
