#pragma once

/// @file
/// `backend: live`: the closed loop of `vfas run` on devices behind core/'s ports.
///
///   camera frame (the newest; real time: on the tracker's own thread)
///     -> GripperSelfFilter -> VfasTracker::Step around the state machine's seed
///   control tick (planner.control_rate_hz, on the loop's clock)
///     -> the mirror twin follows the measured joints and finger width (twin/mirror_robot.h)
///     -> the newest tracker result -> GraspStateMachine (its gripper commands through
///        hw::SafeGripperPort)
///     -> planner::GoalWrapper on the collision world the loop knows: the table, the
///        scenario's obstacles, the robot itself (no human and no objects: nothing senses them)
///     -> hw::SafeRobotPort: joint and Cartesian limits, then the robot (nothing in dry run)
///   hw::Watchdog on every tick: a stale frame (live.max_frame_age_s) or a stalled tracker
///     (live.max_tracker_stall_s) brakes the robot to rest and ends the run ("watchdog_stop")
///
/// The loop starts the state machine with the paper's handover init (grasp.mode handover) or
/// from `live.seed_pose` (a grasp the user gives, in the robot's base frame) and ends when the
/// state machine has finished (plus grasp.settle_s), when the watchdog stopped the robot, or
/// after duration_s.
///
/// Devices (`live.camera`, `live.robot`): the RealSense and the Panda (hw/live_backend.h), on
/// the steady clock in real time; or `twin` and `twin`: the scenario's twin (scene, human,
/// turntable, judge) as the plant, with its wrist camera and robot behind the same ports and a
/// simulated clock that steps its physics. The plant rehearses exactly the loop the robot runs
/// (safety layer, watchdog, mirror) and makes it testable; its judge's verdict is reported too.
/// On a simulated clock the tracker steps inline and its result applies `latency` later (as
/// on the twin backend); in real time it runs on its own thread and a result applies when it
/// is ready.

#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>

#include <nlohmann/json.hpp>

#include "app/episode_runner.h"
#include "app/scenario.h"
#include "core/robot_ports.h"
#include "twin/sim_camera.h"

namespace vfas::app {

/// The clock the live loop ticks on, s.
class LoopClock {
 public:
  virtual ~LoopClock() = default;
  virtual double Now() const = 0;
  /// Returns at `t_s` (at once when it has passed).
  virtual void SleepUntil(double t_s) = 0;
  /// True when time advances only in SleepUntil (a plant's physics), not by itself.
  virtual bool simulated() const = 0;
};

/// The host's steady clock (the clock live RealSense frames are stamped on).
class SteadyLoopClock final : public LoopClock {
 public:
  double Now() const override;
  void SleepUntil(double t_s) override;
  bool simulated() const override { return false; }
};

/// What one live run drives. None may be null.
struct LiveDevices {
  core::RgbdSource* camera = nullptr;    ///< wrist frames, stamped on `clock`
  core::RobotPort* robot = nullptr;      ///< the arm; commands leave through hw::SafeRobotPort
  core::GripperPort* gripper = nullptr;  ///< the hand; commands leave through hw::SafeGripperPort
  LoopClock* clock = nullptr;
  /// Called once when the state machine starts tracking (a plant's judge starts its window).
  std::function<void(double t_s)> tracking_started;
  /// Checked every tick: true ends the run (a plant's judge has decided).
  std::function<bool()> plant_done;
};

/// What `vfas run` overrides and writes for a live run.
struct LiveOptions {
  std::string json_path;                ///< the summary; empty: none
  std::optional<double> duration_s;     ///< overrides the scenario's duration_s
  std::optional<LatencyModel> latency;  ///< simulated clocks only; overrides the scenario's
  bool traces = true;                   ///< per-iteration traces in the summary
};

/// Runs the loop of the file comment on `devices` and returns its summary: "outcome" (the
/// state machine's outcome name, "watchdog_stop", or "timeout"), "state_machine_outcome",
/// "watchdog" (status, detail, time), "safety" (commands sent, suppressed in dry run, shaped by
/// a limit; dry_run), times, loop-rate statistics, the measured robot state, traces. Throws
/// std::invalid_argument for a scenario the loop cannot start (no handover init and no
/// live.seed_pose) or configuration the planner or the safety layer rejects.
nlohmann::json RunLiveLoop(const Scenario& scenario, const LiveOptions& options, LiveDevices& devices);

/// The twin as the plant of a live run (`live.camera: twin`, `live.robot: twin`): the
/// scenario's EpisodeScene, its wrist camera (frames due at its fps on the plant's time) and
/// its robot behind core/'s ports, and the plant's physics as the loop's clock: SleepUntil(t)
/// steps the scene to t, the robot tracking the last joint target commanded.
class TwinPlant final : public LoopClock {
 public:
  /// Throws what EpisodeScene and the renderer throw.
  TwinPlant(const Scenario& scenario, std::uint64_t seed);

  double Now() const override;
  void SleepUntil(double t_s) override;
  bool simulated() const override { return true; }

  /// Devices on the plant; tracking_started and plant_done talk to its judge (when it has one).
  LiveDevices Devices();
  EpisodeScene& scene() { return scene_; }
  twin::SimWristCamera& camera() { return camera_; }
  /// The judge's verdict (null without a judge), the human's release, the final object poses.
  nlohmann::json Summary();

 private:
  EpisodeScene scene_;
  twin::SceneRenderer renderer_;
  twin::SimWristCamera camera_;
};

/// `backend: live`: opens the devices the scenario's `live` section names (the twin plant, or
/// the RealSense and the Panda: std::runtime_error when not built in or not reachable) and runs
/// RunLiveLoop; with the plant the summary adds "plant" (TwinPlant::Summary) and "outcome" is
/// its judge's verdict when it gave one. Writes options.json_path when set.
nlohmann::json RunLiveEpisode(const Scenario& scenario, const LiveOptions& options);

}  // namespace vfas::app
