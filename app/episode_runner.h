#pragma once

/// @file
/// `vfas run`: one closed-loop grasp or handover episode on the twin, and the scene setup it
/// shares with `vfas sim`.
///
/// One episode (method vfas):
///
///   wrist camera (frame due at its fps, taken when the tracker is free)
///     -> VfasTracker::Step around the state machine's seed          (wall time measured)
///     -> the result applies `latency` later in simulated time: the measured Step time, or a
///        fixed figure; physics keeps stepping meanwhile with the previous joint targets
///     -> [predictor] -> GraspStateMachine::Step (once per applied result)
///   control tick (planner.control_rate_hz)
///     -> the state machine's goal -> planner::GoalWrapper::Tick (human capsules, objects, the
///        table, obstacles and turntable in its CollisionWorld, updated every tick; the target
///        may touch the fingers from the final approach on) -> joint targets, interpolated to
///        the physics rate -> SimRobot::CommandJointPositions
///   physics step (physics.time_step_s) -> HumanSim, turntable, EpisodeJudge
///
/// The state machine also steps at every control tick from the final approach on (it ignores
/// estimates there, and the gripper and reached checks run at the control rate). Method
/// open_loop replaces the tracker by the seed proposal itself, fed to the state machine at the
/// camera's rate with score 1: the robot executes the seed blind (pre-grasp, approach, close,
/// lift). Static and turntable episodes (grasp.mode static) start from the seed proposal of
/// the scene camera (app/seed_proposal.h); handovers from the paper's handover init.
///
/// The episode ends when the judge decides, grasp.settle_s after the state machine finished,
/// or at duration_s. "outcome" is the judge's verdict when it gave one, else the state
/// machine's failure kind, else "timeout".

#include <cstdint>
#include <memory>
#include <optional>
#include <string>

#include <nlohmann/json.hpp>

#include "app/scenario.h"
#include "humansim/human_sim.h"
#include "humansim/judge.h"
#include "humansim/turntable.h"
#include "twin/twin_scene.h"

namespace vfas::app {

/// The twin world of one scenario episode, as `vfas sim` and `vfas run` both build it: the
/// scene (table, objects, robot), the obstacles, the turntable, the scripted human and the
/// judge (the table, obstacles and turntable its supports), when the scenario has them. Members are destroyed in reverse order (judge, human, turntable, scene).
class EpisodeScene final {
 public:
  /// `duration_s`: the human's script length; `seed`: the scenario seed the human's and the
  /// turntable's are derived from. Throws what the twin and humansim throw on bad configuration.
  EpisodeScene(const Scenario& scenario, double duration_s, std::uint64_t seed);
  EpisodeScene(const EpisodeScene&) = delete;
  EpisodeScene& operator=(const EpisodeScene&) = delete;

  twin::SimWorld& world() { return scene_.world(); }
  const twin::SimWorld& world() const { return scene_.world(); }
  twin::SimRobot& robot() { return scene_.robot(); }
  humansim::Turntable* turntable() { return turntable_.get(); }
  humansim::HumanSim* human() { return human_.get(); }
  humansim::EpisodeJudge* judge() { return judge_.get(); }
  /// The judge's target (nullptr without a judge).
  twin::SimObject* target() { return target_; }

  /// One physics step; first tells the judge whether the human still grips the object.
  void Step();

 private:
  twin::TwinScene scene_;
  std::unique_ptr<humansim::Turntable> turntable_;
  std::unique_ptr<humansim::HumanSim> human_;
  std::unique_ptr<humansim::EpisodeJudge> judge_;
  twin::SimObject* target_ = nullptr;
};

/// {"xyz": [x, y, z], "quat_xyzw": [x, y, z, w]}.
nlohmann::json PoseJson(const Eigen::Isometry3d& T);
/// The judge's verdict and evidence (outcome, times, failure detail).
nlohmann::json JudgeJson(const humansim::JudgeResult& result);

/// The evaluator `kind` names: kLearned loads `weights_path` (empty: the shipped model,
/// core::learned::DefaultEvaluatorWeightsPath()). Throws what LearnedEvaluator throws.
std::unique_ptr<core::GraspEvaluator> MakeGraspEvaluator(EvaluatorKind kind, const std::string& weights_path);
/// "geometric" or "learned".
const char* EvaluatorName(EvaluatorKind kind);
/// The tracker of an episode of `scenario` run with `seed`: the scenario's tracker settings and
/// a seed derived from `seed` (a replay of the episode's recording uses the same).
core::VfasTrackerConfig EpisodeTrackerConfig(const Scenario& scenario, std::uint64_t seed);

/// What `vfas run` writes and overrides.
struct EpisodeOptions {
  /// MP4: third-person view | wrist RGB with candidates and the tracked grasp | wrist depth |
  /// score, region scale and speed over time; empty: none.
  std::string video_path;
  std::string json_path;  ///< the summary; empty: none
  /// Overrides the scenario's seed. Callers that load from a file should rather set the
  /// scenario's `seed` through an override, so that the seeds the loader derives follow.
  std::optional<std::uint64_t> seed;
  std::optional<LatencyModel> latency;  ///< overrides the scenario's `latency`
  std::optional<EpisodeMethod> method;  ///< overrides the scenario's `method`
  /// Ends the run after this much simulated time instead of the scenario's `duration_s` (the
  /// human's script keeps the scenario's length).
  std::optional<double> duration_s;
  bool traces = true;  ///< per-iteration traces in the summary
  /// A recording folder (hw/tum_recording.h, docs/hardware.md) for the frames the tracker
  /// steps on (after the gripper self-filter), their tracker seeds (tracker_seeds.txt) and the
  /// robot's joint states at the control rate; empty: none. The tracker is then fed the frames
  /// and seeds as the recording gives them back (hw::QuantizeFrame, hw::QuantizePose), so that
  /// a replay of the recording (`backend: replay`) steps on the same input.
  std::string record_dir;
};

/// Runs one episode (see the file comment) and returns its summary, also written to
/// options.json_path when set: "outcome", "judge_outcome", "state_machine_outcome", the
/// method, latency and seed, times (time_to_grasp_s, time_to_success_s, phase durations),
/// loop-rate statistics (tracker Step wall time mean / p50 / p95 / max, Hz; simulated loop
/// period), controller statistics, robot–human contacts, the seed proposal, the final robot
/// and object poses, and per-iteration traces. Throws std::invalid_argument for a scenario
/// `vfas run` cannot use (no judge, no target) or configuration the twin or planner rejects,
/// std::runtime_error for I/O and evaluator loading failures.
nlohmann::json RunEpisode(const Scenario& scenario, const EpisodeOptions& options);

}  // namespace vfas::app
