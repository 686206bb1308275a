#include "app/live_runner.h"

#include <chrono>
#include <cmath>
#include <condition_variable>
#include <exception>
#include <limits>
#include <map>
#include <mutex>
#include <stdexcept>
#include <thread>
#include <vector>

#include <spdlog/spdlog.h>

#include "app/loop_parts.h"
#include "app/plan_runner.h"
#include "app/summary_json.h"
#include "core/grasp_state_machine.h"
#include "core/vfas_tracker.h"
#include "hw/live_backend.h"
#include "hw/safety.h"
#include "planner/collision_world.h"
#include "planner/goal_wrapper.h"
#include "planner/kinematics.h"
#include "twin/mirror_robot.h"
#include "twin/twin_scene.h"

namespace vfas::app {

// ---------------------------------------------------------------------------------------------
// SteadyLoopClock

double SteadyLoopClock::Now() const {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

void SteadyLoopClock::SleepUntil(double t_s) {
  const std::chrono::steady_clock::time_point at(std::chrono::duration_cast<std::chrono::steady_clock::duration>(
      std::chrono::duration<double>(t_s)));
  std::this_thread::sleep_until(at);
}

// ---------------------------------------------------------------------------------------------
// RunLiveLoop

namespace {

using core::GraspPhase;

constexpr double kRestSpeedRadps = 0.01;  // a measured arm this slow (every joint) is at rest
constexpr double kStopSettleS = 1.0;      // ... or, after a stop, this long

/// The arm as the loop last measured it, for the tracker thread's self filter and arm penalty.
struct ArmSnapshot {
  Eigen::Isometry3d T_base_tcp = Eigen::Isometry3d::Identity();
  double width_m = 0.0;
  Eigen::VectorXd q;  ///< the measured joints
};

/// One tracker step and the frame it stepped on.
struct TrackerOutput {
  core::VfasStepResult result;
  double capture_time_s = 0.0;
  double wall_ms = 0.0;
  double apply_time_s = 0.0;  ///< on the loop's clock: when the result is (or was) due
};

/// One tracker step on `frame` around `T_base_seed`, the gripper filtered out of it first and
/// the arm penalty's reference set to the arm's joints (apply_time_s is the caller's to set).
TrackerOutput StepTracker(core::VfasTracker& tracker, GripperSelfFilter& filter, ArmReference& reference,
                          const ArmSnapshot& arm, const Eigen::Isometry3d& T_base_seed, core::RgbdFrame frame) {
  filter.Apply(arm.T_base_tcp, arm.width_m, &frame);
  reference.q = arm.q;
  const auto start = std::chrono::steady_clock::now();
  TrackerOutput out;
  out.result = tracker.Step(frame, T_base_seed);
  out.wall_ms = MillisecondsSince(start);
  out.capture_time_s = frame.timestamp_s;
  return out;
}

/// The tracker in real time: on its own thread, the newest frame at a time, around the seed
/// the control loop last set; the newest result waits for the loop to take it.
class TrackerThread final {
 public:
  /// `reference` is the tracker's arm penalty's (LoopCandidatePenalty), which this thread sets
  /// and reads alone.
  TrackerThread(core::RgbdSource& camera, core::VfasTracker& tracker, ArmReference& reference, LoopClock& clock)
      : camera_(camera), tracker_(tracker), reference_(reference), clock_(clock) {}
  ~TrackerThread() { Stop(); }
  TrackerThread(const TrackerThread&) = delete;
  TrackerThread& operator=(const TrackerThread&) = delete;

  void Start(const Eigen::Isometry3d& T_base_seed, const ArmSnapshot& arm) {
    Update(T_base_seed, arm);
    thread_ = std::thread([this] { Run(); });
  }
  void Stop() {
    stop_ = true;
    if (thread_.joinable()) thread_.join();
  }
  /// The seed of the next step and the arm for its self filter.
  void Update(const Eigen::Isometry3d& T_base_seed, const ArmSnapshot& arm) {
    std::lock_guard lock(mutex_);
    T_base_seed_ = T_base_seed;
    arm_ = arm;
  }
  /// The newest result not taken yet.
  std::optional<TrackerOutput> Take() {
    std::lock_guard lock(mutex_);
    std::optional<TrackerOutput> out = std::move(result_);
    result_.reset();
    return out;
  }
  /// Capture time of the newest frame received, NaN before the first.
  double last_frame_time_s() const { return last_frame_s_.load(); }
  /// The exception that ended the thread, if one did ("" otherwise).
  std::string error() const {
    std::lock_guard lock(mutex_);
    return error_;
  }

 private:
  void Run() {
    try {
      while (!stop_) {
        std::optional<core::RgbdFrame> frame = camera_.Next();  // waits up to the camera's timeout
        if (!frame) {
          // a source that answers at once (an ended recording) must not spin the core
          std::this_thread::sleep_for(std::chrono::milliseconds(1));
          continue;
        }
        last_frame_s_ = frame->timestamp_s;
        Eigen::Isometry3d T_base_seed;
        ArmSnapshot arm;
        {
          std::lock_guard lock(mutex_);
          T_base_seed = T_base_seed_;
          arm = arm_;
        }
        TrackerOutput out = StepTracker(tracker_, filter_, reference_, arm, T_base_seed, std::move(*frame));
        out.apply_time_s = clock_.Now();
        std::lock_guard lock(mutex_);
        result_ = std::move(out);
      }
    } catch (const std::exception& e) {
      std::lock_guard lock(mutex_);
      error_ = e.what();
    }
  }

  core::RgbdSource& camera_;
  core::VfasTracker& tracker_;
  ArmReference& reference_;
  LoopClock& clock_;
  GripperSelfFilter filter_;
  std::thread thread_;
  std::atomic<bool> stop_ = false;
  std::atomic<double> last_frame_s_ = std::numeric_limits<double>::quiet_NaN();
  mutable std::mutex mutex_;
  Eigen::Isometry3d T_base_seed_ = Eigen::Isometry3d::Identity();
  ArmSnapshot arm_;
  std::optional<TrackerOutput> result_;
  std::string error_;
};

void RequireDevices(const LiveDevices& d) {
  if (!d.camera) throw std::invalid_argument("RunLiveLoop: no camera");
  if (!d.robot) throw std::invalid_argument("RunLiveLoop: no robot");
  if (!d.gripper) throw std::invalid_argument("RunLiveLoop: no gripper (the state machine closes the hand)");
  if (!d.clock) throw std::invalid_argument("RunLiveLoop: no clock");
}

}  // namespace

nlohmann::json RunLiveLoop(const Scenario& scenario, const LiveOptions& options, LiveDevices& devices) {
  RequireDevices(devices);
  LoopClock& clock = *devices.clock;
  const LiveSpec& live = scenario.backend.live;
  const GraspSpec& grasp = scenario.grasp;
  const double duration_s = options.duration_s.value_or(scenario.duration_s);
  const bool handover_init = grasp.mode == GraspMode::kHandover;
  if (!handover_init && !live.T_base_seed) {
    throw std::invalid_argument(
        "backend live starts from the paper's handover init (grasp.mode: handover) or from a seed grasp the "
        "scenario gives (live.seed_pose); this one has neither");
  }
  if (scenario.method != EpisodeMethod::kVfas) {
    throw std::invalid_argument("backend live runs method vfas only (open_loop needs the scene camera's proposal)");
  }
  // real time: the tracker's own wall time is the latency; a fixed one is for simulated clocks
  const LatencyModel latency = clock.simulated() ? options.latency.value_or(scenario.latency) : LatencyModel{};
  CheckRunTiming(duration_s, latency);

  // (mirror) the twin following the measured joints: the camera's pose, the TCP, the planner
  twin::TwinScene mirror_scene(scenario.physics, scenario.robot, scenario.table, {});
  for (const ObstacleBox& o : scenario.replan.obstacles) {
    mirror_scene.world().AddStaticBox(o.size_m, o.T_world_box, o.friction, o.color);
  }
  twin::SimRobot& mirror_robot = mirror_scene.robot();
  twin::MirrorRobot mirror(mirror_scene.world(), mirror_robot);

  // (safety) limits, watchdog, dry run: the one place every command passes
  const planner::Kinematics kinematics(MakeKinematicsConfig(scenario));
  hw::SafeRobotPortConfig safe_config;
  safe_config.safety.limit_fraction = live.limit_fraction;
  safe_config.command_period_s = 1.0 / scenario.replan.planner.control_rate_hz;
  safe_config.dry_run = live.dry_run;
  hw::Watchdog watchdog(live.watchdog);
  hw::SafeRobotPort robot(
      *devices.robot, safe_config, [&kinematics](const Eigen::VectorXd& q) { return kinematics.ForwardKinematics(q); },
      &watchdog, [&clock] { return clock.Now(); });
  hw::SafeGripperPort gripper(*devices.gripper, live.dry_run, &watchdog);

  // (tracker, state machine, planner)
  std::unique_ptr<core::GraspEvaluator> evaluator =
      MakeGraspEvaluator(scenario.tracker.evaluator, scenario.tracker.weights_path);
  core::VfasTracker tracker(EpisodeTrackerConfig(scenario, scenario.seed), *evaluator);
  core::GraspStateMachine machine(grasp.config, &gripper);
  LoopWrappers wrappers(kinematics, scenario, latency);
  AddStaticScene(scenario, &wrappers.world(false));
  AddStaticScene(scenario, &wrappers.world(true));
  // as in the twin: a grasp whose gripper reaches into the table or an obstacle, or whose arm on
  // its branch would, loses (the live loop models no person and no other objects, so their
  // penalties find nothing). The tracker thread's tool clearance queries only read the worlds'
  // boxes and the tool's capsules, which nothing changes from here on, while the control loop's
  // checks write their own scratch; the arm's are placed in a world of the tracker's own.
  planner::CollisionWorld arm_world(kinematics, wrappers.world(true).config());
  AddStaticScene(scenario, &arm_world);
  ArmReference arm_reference;
  tracker.SetCandidatePenalty(LoopCandidatePenalty(wrappers, scenario.tracker, grasp.config.pregrasp_offset_m, false,
                                                   arm_world, arm_reference));
  GripperSelfFilter self_filter;

  const double control_dt = 1.0 / scenario.replan.planner.control_rate_hz;
  const auto measure = [&] {
    const core::JointState state = robot.ReadState();
    mirror.Follow(state, gripper.ReadState().width_m);
    return state;
  };
  const auto tcp = [&mirror_robot] { return mirror_robot.T_base_link("panda_hand_tcp"); };

  // episode state
  const auto wall_start = std::chrono::steady_clock::now();
  const double t_start = clock.Now();
  core::JointState state = measure();
  if (handover_init) {
    machine.StartHandover(t_start, tcp());
  } else {
    machine.StartFromSeed(t_start, *live.T_base_seed);
  }
  GraspPhase last_phase = machine.phase();
  std::optional<double> tracking_start_s, machine_end_s, stop_time_s;
  std::string stop_reason;  // why the robot was stopped (with stop_time_s)
  if (last_phase == GraspPhase::kTracking) tracking_start_s = t_start;
  core::GraspCommand command;
  command.hold = true;
  std::optional<TrackerOutput> pending;  // simulated clock: stepped, due later
  std::vector<double> step_ms, apply_times, control_ms, frame_ages;
  std::map<std::string, double> phase_s;
  std::map<std::string, int> wrapper_status;
  nlohmann::json traces = nlohmann::json::array();
  int iterations = 0;
  std::int64_t ticks = 0;
  std::string thread_error;

  std::optional<TrackerThread> worker;
  const auto snapshot = [&] { return ArmSnapshot{tcp(), gripper.ReadState().width_m, state.q}; };
  if (!clock.simulated()) worker.emplace(*devices.camera, tracker, arm_reference, clock);
  watchdog.Arm(t_start);
  if (worker) worker->Start(machine.seed(), snapshot());

  const auto after_machine_step = [&](double t) {
    const GraspPhase phase = machine.phase();
    if (phase != last_phase) {
      if (last_phase == GraspPhase::kHandoverInit && phase == GraspPhase::kTracking) {
        tracking_start_s = t;
        if (devices.tracking_started) devices.tracking_started(t);
      }
      spdlog::info("t = {:.3f} s: {} -> {}", t - t_start, core::to_string(last_phase), core::to_string(phase));
      last_phase = phase;
    }
    if (machine.outcome() != core::GraspOutcome::kRunning && !machine_end_s) machine_end_s = t;
  };
  const auto apply = [&](const TrackerOutput& out, double t) {
    const GraspPhase before = machine.phase();
    command = machine.Step(t, out.result.estimate(), tcp(), gripper.ReadState());
    watchdog.TrackerStepped(t);
    apply_times.push_back(t);
    step_ms.push_back(out.wall_ms);
    ++iterations;
    after_machine_step(t);
    if (options.traces) {
      const core::VfasStepResult& r = out.result;
      traces.push_back({{"t_capture_s", out.capture_time_s - t_start},
                        {"t_apply_s", t - t_start},
                        {"status", std::string(core::ToString(r.status))},
                        {"phase_before", std::string(core::to_string(before))},
                        {"phase", std::string(core::to_string(machine.phase()))},
                        {"score", r.score},
                        {"region_scale", r.region_scale},
                        {"seed", PoseJson(r.T_base_seed)},
                        {"best", PoseJson(r.T_base_grasp)},
                        {"tcp", PoseJson(tcp())},
                        {"timings_ms", TimingsJson(r.timings)}});
    }
  };

  double t_tick = t_start;
  while (true) {
    const double t = clock.Now();
    state = measure();

    // (tracker) results due now -> state machine; a new step on the newest frame
    if (worker) {
      const double last_frame = worker->last_frame_time_s();
      if (std::isfinite(last_frame)) watchdog.FrameReceived(last_frame);
      if (std::optional<TrackerOutput> out = worker->Take()) {
        frame_ages.push_back(t - out->capture_time_s);
        if (machine.phase() != GraspPhase::kDone) apply(*out, t);
      }
      worker->Update(machine.seed(), snapshot());
      thread_error = worker->error();
    } else {
      if (pending && t + 1e-9 >= pending->apply_time_s) {
        frame_ages.push_back(t - pending->capture_time_s);
        if (machine.phase() != GraspPhase::kDone) apply(*pending, t);
        pending.reset();
      }
      std::optional<core::RgbdFrame> frame = devices.camera->Next();
      if (frame) watchdog.FrameReceived(frame->timestamp_s);
      if (frame && !pending && machine.phase() != GraspPhase::kDone) {
        TrackerOutput out =
            StepTracker(tracker, self_filter, arm_reference, snapshot(), machine.seed(), std::move(*frame));
        const double latency_s = latency.kind == LatencyModel::Kind::kFixed ? latency.fixed_s : 1e-3 * out.wall_ms;
        out.apply_time_s = t + latency_s;
        pending = std::move(out);
      }
    }

    // (state machine at the control rate from the final approach on) -> goal -> wrapper -> safety
    if (StepsAtControlRate(machine.phase())) {
      command = machine.Step(t, core::GraspEstimate{}, tcp(), gripper.ReadState());
      after_machine_step(t);
    }
    const core::GripperState g = gripper.ReadState();
    // the watchdog guards the loop while the tracker steers it (not while a finished machine holds)
    const hw::WatchdogStatus status = machine_end_s ? watchdog.status() : watchdog.Check(t);
    if (status != hw::WatchdogStatus::kOk || !thread_error.empty()) {
      if (!stop_time_s) {
        stop_time_s = t;
        stop_reason = thread_error.empty() ? watchdog.detail() : "the tracker failed: " + thread_error;
        spdlog::warn("t = {:.3f} s: stopping the robot: {}", t - t_start, stop_reason);
      }
      robot.Stop(stop_reason);
    } else {
      planner::TickOptions tick;
      tick.hold = command.hold;
      Eigen::Isometry3d T_base_goal = command.hold ? tcp() : command.T_base_goal;
      if (!command.hold) tick.max_speed_mps = command.max_speed_mps;
      tick.contact = TargetMayTouch(machine.phase(), g.is_grasped) ? planner::TargetContact::kBetweenFingers
                                                                   : planner::TargetContact::kForbidden;
      const bool near = ClosingIn(machine.phase(), g.is_grasped);
      const auto tick_start = std::chrono::steady_clock::now();
      const planner::TickResult result = wrappers.Tick(near, T_base_goal, state, control_dt, tick);
      control_ms.push_back(MillisecondsSince(tick_start));
      ++wrapper_status[std::string(planner::to_string(result.status))];
      robot.CommandJointPositions(result.q_target);
    }
    phase_s[std::string(core::to_string(machine.phase()))] += control_dt;
    ++ticks;

    // end of the run
    const bool plant_done = devices.plant_done && devices.plant_done();
    // a stop ends the run once the commands are at rest and the measured arm has followed
    // (or kStopSettleS after the stop)
    const bool at_rest = stop_time_s && robot.stopped() &&
                         (state.qd.size() == 0 || state.qd.cwiseAbs().maxCoeff() < kRestSpeedRadps ||
                          t - *stop_time_s >= kStopSettleS);
    if (plant_done || t - t_start >= duration_s - 1e-9 || at_rest ||
        (machine_end_s && t >= *machine_end_s + grasp.settle_s)) {
      break;
    }
    t_tick += control_dt;
    clock.SleepUntil(t_tick);
  }
  if (worker) worker->Stop();
  const double t_end = clock.Now();
  const double wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start).count();

  const std::string machine_outcome(core::to_string(machine.outcome()));
  std::string outcome;
  if (stop_time_s) {
    outcome = "watchdog_stop";
  } else if (machine.outcome() != core::GraspOutcome::kRunning) {
    outcome = machine_outcome;
  } else {
    outcome = "timeout";
  }
  const auto time_or_null = [&](const std::optional<double>& t) {
    return t ? nlohmann::json(*t - t_start) : nlohmann::json();
  };
  nlohmann::json summary;
  summary["scenario"] = scenario.name;
  summary["backend"] = "live";
  summary["camera"] = live.camera;
  summary["robot_port"] = live.robot;
  summary["clock"] = clock.simulated() ? "simulated" : "steady";
  summary["mode"] = handover_init ? "handover" : "static";
  summary["latency"] = latency.ToString();
  summary["evaluator"] = EvaluatorName(scenario.tracker.evaluator);
  summary["outcome"] = outcome;
  summary["state_machine_outcome"] = machine_outcome;
  summary["tracking_start_s"] = time_or_null(tracking_start_s);
  summary["state_machine_end_s"] = time_or_null(machine_end_s);
  summary["duration_s"] = t_end - t_start;
  summary["wall_s"] = wall_s;
  summary["phases_s"] = phase_s;
  summary["watchdog"] = {{"status", std::string(hw::ToString(watchdog.status()))},
                         {"detail", stop_time_s ? stop_reason : watchdog.detail()},
                         {"stop_time_s", time_or_null(stop_time_s)},
                         {"max_frame_age_s", live.watchdog.max_frame_age_s},
                         {"max_tracker_stall_s", live.watchdog.max_tracker_stall_s}};
  summary["safety"] = {{"dry_run", live.dry_run},
                       {"limit_fraction", live.limit_fraction},
                       {"commands_sent", robot.commands_sent()},
                       {"commands_suppressed", robot.commands_suppressed()},
                       {"commands_limited", robot.commands_limited()},
                       {"gripper_commands_sent", gripper.commands_sent()},
                       {"gripper_commands_suppressed", gripper.commands_suppressed()},
                       {"stopped", robot.stopped()}};
  std::vector<double> periods;
  for (std::size_t i = 1; i < apply_times.size(); ++i) periods.push_back(apply_times[i] - apply_times[i - 1]);
  summary["loop"] = {{"iterations", iterations},
                     {"step_ms", Stats(step_ms)},
                     {"period_s", Stats(periods)},
                     {"frame_age_s", Stats(frame_ages)},
                     {"control_ticks", ticks},
                     {"control_rate_hz", 1.0 / control_dt},
                     {"tick_ms", Stats(control_ms)},
                     {"status_ticks", wrapper_status},
                     {"replans", wrappers.num_replans()}};
  summary["robot"] = {{"joints", mirror_robot.arm_joint_names()},
                      {"q", std::vector<double>(state.q.data(), state.q.data() + state.q.size())},
                      {"tcp", PoseJson(tcp())},
                      {"clamped_joints", mirror.clamped_joints()}};
  const core::GripperState g = gripper.ReadState();
  summary["gripper"] = {{"width_m", g.width_m}, {"is_grasped", g.is_grasped}};
  if (options.traces) summary["traces"] = std::move(traces);
  return summary;
}

// ---------------------------------------------------------------------------------------------
// TwinPlant

TwinPlant::TwinPlant(const Scenario& scenario, std::uint64_t seed)
    : scene_(scenario, scenario.duration_s, seed),
      renderer_(scene_.world(), scenario.render),
      camera_(renderer_, scene_.world(), scene_.robot(), scenario.wrist_camera, seed) {}

double TwinPlant::Now() const { return scene_.world().time_s(); }

void TwinPlant::SleepUntil(double t_s) {
  twin::SimWorld& world = scene_.world();
  const double dt = world.time_step_s();
  while (world.time_s() + 0.5 * dt <= t_s && !(scene_.judge() && scene_.judge()->done())) scene_.Step();
}

LiveDevices TwinPlant::Devices() {
  LiveDevices d;
  d.camera = &camera_;
  d.robot = &scene_.robot();
  d.gripper = &scene_.robot().gripper();
  d.clock = this;
  if (humansim::EpisodeJudge* judge = scene_.judge()) {
    d.tracking_started = [judge](double t) { judge->SetStartTime(t); };
    d.plant_done = [judge] { return judge->done(); };
  }
  return d;
}

nlohmann::json TwinPlant::Summary() {
  nlohmann::json j;
  if (const humansim::EpisodeJudge* judge = scene_.judge()) j["judge"] = JudgeJson(judge->result());
  if (const humansim::HumanSim* human = scene_.human()) {
    j["human"] = {{"released", human->released()},
                  {"release_time_s", human->release_time_s() ? nlohmann::json(*human->release_time_s()) : nlohmann::json()}};
  }
  nlohmann::json objects = nlohmann::json::array();
  for (const auto& o : scene_.world().objects()) {
    nlohmann::json pose = PoseJson(o->T_world_object());
    pose["name"] = o->name();
    objects.push_back(pose);
  }
  j["objects"] = objects;
  j["simulated_s"] = scene_.world().time_s();
  return j;
}

// ---------------------------------------------------------------------------------------------
// RunLiveEpisode

nlohmann::json RunLiveEpisode(const Scenario& scenario, const LiveOptions& options) {
  const LiveSpec& live = scenario.backend.live;
  nlohmann::json summary;
  if (live.camera == "twin" || live.robot == "twin") {
    if (live.camera != "twin" || live.robot != "twin") {
      throw std::invalid_argument("live: the twin plant is camera and robot together (camera: twin, robot: twin); "
                                  "got camera " + live.camera + ", robot " + live.robot);
    }
    TwinPlant plant(scenario, scenario.seed);
    LiveDevices devices = plant.Devices();
    summary = RunLiveLoop(scenario, options, devices);
    summary["plant"] = plant.Summary();
    if (plant.scene().judge() && plant.scene().judge()->done()) {
      summary["outcome"] = plant.scene().judge()->result().outcome_name;
    }
  } else {
    hw::RequireLiveBackend(live.camera, live.robot);
    SteadyLoopClock clock;
    hw::FrankaPorts ports = hw::MakeFrankaPorts(live.franka);
    if (!ports.gripper) {
      throw std::invalid_argument("live.gripper is false, but the state machine closes the hand: set it true");
    }
    // the camera's pose: a mirror's wrist camera link at the robot's measured state
    twin::TwinScene pose_scene(scenario.physics, scenario.robot, scenario.table, {});
    twin::MirrorRobot pose_mirror(pose_scene.world(), pose_scene.robot());
    std::mutex pose_mutex;
    const std::string camera_link = scenario.wrist_camera.frame;
    core::RobotPort* arm = ports.robot.get();
    std::unique_ptr<core::RgbdSource> camera =
        hw::MakeRealSenseSource(live.realsense, [&](double) {
          std::lock_guard lock(pose_mutex);
          pose_mirror.Follow(arm->ReadState());
          return pose_scene.robot().T_base_link(camera_link);
        });
    LiveDevices devices;
    devices.camera = camera.get();
    devices.robot = ports.robot.get();
    devices.gripper = ports.gripper.get();
    devices.clock = &clock;
    summary = RunLiveLoop(scenario, options, devices);
  }
  if (!options.json_path.empty()) WriteSummaryJson(options.json_path, summary);
  return summary;
}

}  // namespace vfas::app
