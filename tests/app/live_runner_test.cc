// `backend: live` on the twin as the plant: the hardware loop (mirror, safety layer, watchdog)
// takes a bottle from the human and is reproducible; in dry run it sends nothing and the arm
// stays; a camera that stops delivering trips the watchdog, which brakes the arm to rest; the
// configuration errors of a live scenario.

#include "app/live_runner.h"

#include <cmath>
#include <filesystem>
#include <fstream>
#include <optional>
#include <stdexcept>
#include <string>

#include <unistd.h>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "app/scenario.h"
#include "hw/replay_backend.h"
#include "hw/tum_recording.h"
#include "tests/app/vfas_cli.h"

namespace vfas::app {
namespace {

namespace fs = std::filesystem;

const std::string kRehearsal = std::string(VFAS_SOURCE_DIR) + "/scenarios/live/rehearsal_handover.yaml";

bool Contains(const std::string& text, const std::string& part) { return text.find(part) != std::string::npos; }

std::string InvalidArgumentOf(const Scenario& scenario) {
  try {
    RunLiveEpisode(scenario, {});
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "";
}

std::string ScenarioErrorOf(const std::string& yaml) {
  try {
    LoadScenarioFromString(yaml, "live.yaml");
  } catch (const ScenarioError& e) {
    return e.what();
  }
  return "";
}

/// The plant's camera until `until_s` of the plant's time, then nothing: a camera that stops
/// delivering (a pulled cable, a crashed driver).
class CameraThatStops final : public core::RgbdSource {
 public:
  CameraThatStops(core::RgbdSource& camera, const LoopClock& clock, double until_s)
      : camera_(camera), clock_(clock), until_s_(until_s) {}
  std::optional<core::RgbdFrame> Next() override {
    std::optional<core::RgbdFrame> frame = camera_.Next();
    if (!frame) return std::nullopt;
    if (clock_.Now() > until_s_) return std::nullopt;
    last_frame_s_ = frame->timestamp_s;
    return frame;
  }
  double last_frame_s() const { return last_frame_s_; }

 private:
  core::RgbdSource& camera_;
  const LoopClock& clock_;
  double until_s_;
  double last_frame_s_ = 0.0;
};

TEST(LiveRunnerTest, TheHardwareLoopTakesTheBottleFromTheHumanOnThePlantAndIsReproducible) {
  const Scenario scenario = LoadScenario(kRehearsal);
  ASSERT_EQ(scenario.backend.kind, BackendKind::kLive);
  ASSERT_EQ(scenario.backend.live.camera, "twin");
  ASSERT_FALSE(scenario.backend.live.dry_run);
  const nlohmann::json run = RunLiveEpisode(scenario, {});
  EXPECT_EQ(run["outcome"], "success") << run["plant"].dump();
  EXPECT_EQ(run["plant"]["judge"]["outcome"], "success");
  EXPECT_EQ(run["plant"]["judge"]["max_human_contact_force_n"], 0.0);
  EXPECT_TRUE(run["plant"]["human"]["released"].get<bool>());
  EXPECT_EQ(run["clock"], "simulated");
  EXPECT_EQ(run["watchdog"]["status"], "ok");
  EXPECT_GT(run["safety"]["commands_sent"].get<int>(), 100);
  EXPECT_EQ(run["safety"]["commands_suppressed"], 0);
  EXPECT_EQ(run["safety"]["gripper_commands_sent"].get<int>(), 2) << "open, then grasp";
  EXPECT_TRUE(run["gripper"]["is_grasped"].get<bool>());
  EXPECT_GT(run["loop"]["iterations"].get<int>(), 20);
  // the fixed latency: every result applies 50 ms after its frame
  EXPECT_NEAR(run["loop"]["frame_age_s"]["max"].get<double>(), 0.05, 1e-6);

  // the same run through the command line: the same traces, bit for bit
  const fs::path json = fs::temp_directory_path() / ("live_rehearsal_" + std::to_string(::getpid()) + ".json");
  const test::CliResult cli = test::RunVfas("run " + kRehearsal + " --json " + json.string());
  ASSERT_EQ(cli.exit_code, 0) << cli.output;
  EXPECT_TRUE(Contains(cli.output, "live: camera twin, robot twin, simulated clock")) << cli.output;
  EXPECT_TRUE(Contains(cli.output, "success")) << cli.output;
  std::ifstream in(json);
  const nlohmann::json again = nlohmann::json::parse(in);
  ASSERT_EQ(again["traces"].size(), run["traces"].size());
  for (std::size_t i = 0; i < run["traces"].size(); ++i) {
    nlohmann::json a = again["traces"][i], b = run["traces"][i];
    a.erase("timings_ms");  // wall time
    b.erase("timings_ms");
    ASSERT_EQ(a, b) << "trace " << i;
  }
  EXPECT_EQ(again["robot"]["q"], run["robot"]["q"]);
  fs::remove(json);
}

TEST(LiveRunnerTest, DryRunSendsNoCommandAndTheArmStays) {
  Scenario scenario = LoadScenario(kRehearsal);
  scenario.backend.live.dry_run = true;
  LiveOptions options;
  options.duration_s = 4.0;
  TwinPlant plant(scenario, scenario.seed);
  const Eigen::Isometry3d T_tcp_before = plant.scene().robot().T_base_link("panda_hand_tcp");
  LiveDevices devices = plant.Devices();
  const nlohmann::json run = RunLiveLoop(scenario, options, devices);
  EXPECT_EQ(run["safety"]["commands_sent"], 0);
  EXPECT_GT(run["safety"]["commands_suppressed"].get<int>(), 300);
  EXPECT_TRUE(run["safety"]["dry_run"].get<bool>());
  // the loop ran: it tracked, planned and filtered; the arm did not move
  EXPECT_GT(run["loop"]["iterations"].get<int>(), 20);
  const Eigen::Isometry3d T_tcp_after = plant.scene().robot().T_base_link("panda_hand_tcp");
  EXPECT_LT((T_tcp_after.translation() - T_tcp_before.translation()).norm(), 0.005);
  EXPECT_NE(run["outcome"], "success");
}

TEST(LiveRunnerTest, ACameraThatStopsDeliveringTripsTheWatchdogAndTheArmBrakesToRest) {
  const Scenario scenario = LoadScenario(kRehearsal);
  TwinPlant plant(scenario, scenario.seed);
  LiveDevices devices = plant.Devices();
  constexpr double kCameraStopsS = 2.5;  // during the pre-grasp servo: the arm is moving
  CameraThatStops camera(*devices.camera, plant, kCameraStopsS);
  devices.camera = &camera;
  const nlohmann::json run = RunLiveLoop(scenario, {}, devices);
  ASSERT_EQ(run["outcome"], "watchdog_stop") << run["watchdog"].dump();
  EXPECT_EQ(run["watchdog"]["status"], "stale_frame");
  EXPECT_TRUE(Contains(run["watchdog"]["detail"].get<std::string>(), "stale frame")) << run["watchdog"].dump();
  // tripped at the first tick past 200 ms after the last frame
  const double stop_s = run["watchdog"]["stop_time_s"].get<double>();
  EXPECT_GT(stop_s, camera.last_frame_s() + 0.2 - 1e-9);
  EXPECT_LE(stop_s, camera.last_frame_s() + 0.2 + 0.01 + 1e-9);
  EXPECT_TRUE(run["safety"]["stopped"].get<bool>());
  // braked: the plant's arm is at rest, and the gripper got no command after the stop
  const core::JointState state = plant.scene().robot().ReadState();
  EXPECT_LT(state.qd.cwiseAbs().maxCoeff(), 0.02) << state.qd.transpose();
  EXPECT_NE(run["state_machine_outcome"], "success");
}

/// Frames of a recording at its recorded rate, stamped with their delivery time on `clock`: a
/// camera in real time, without the camera.
class RestampedReplay final : public core::RgbdSource {
 public:
  RestampedReplay(const hw::RecordingReader& reader, const LoopClock& clock)
      : replay_(reader, hw::ReplayRate::kRecorded), clock_(clock) {}
  std::optional<core::RgbdFrame> Next() override {
    std::optional<core::RgbdFrame> frame = replay_.Next();
    if (frame) frame->timestamp_s = clock_.Now();
    return frame;
  }

 private:
  hw::ReplaySource replay_;
  const LoopClock& clock_;
};

TEST(LiveRunnerTest, InRealTimeTheTrackerRunsOnItsOwnThreadAndAnEndedStreamTripsTheWatchdog) {
  // the wrist frames of the rehearsal's first 1.5 s (the person carries the bottle in), recorded
  // from the plant; then the loop on the steady clock, in dry run, fed them at their rate
  Scenario scenario = LoadScenario(kRehearsal);
  scenario.tracker.evaluator = EvaluatorKind::kGeometric;  // light: the test runs beside others
  scenario.backend.live.dry_run = true;
  scenario.backend.live.watchdog.max_frame_age_s = 0.5;      // generous under a loaded CI machine
  scenario.backend.live.watchdog.max_tracker_stall_s = 2.0;
  TwinPlant plant(scenario, scenario.seed);
  const fs::path dir = fs::temp_directory_path() / ("live_realtime_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  {
    hw::RecordingWriter writer(dir, plant.camera().intrinsics());
    for (int i = 0; i < 45; ++i) {
      plant.SleepUntil(i / 30.0);
      writer.WriteFrame(plant.camera().Capture());
    }
  }
  const hw::RecordingReader reader(dir);
  SteadyLoopClock clock;
  RestampedReplay camera(reader, clock);
  LiveDevices devices = plant.Devices();
  devices.camera = &camera;
  devices.clock = &clock;
  devices.tracking_started = nullptr;
  devices.plant_done = nullptr;
  LiveOptions options;
  options.duration_s = 5.0;
  const nlohmann::json run = RunLiveLoop(scenario, options, devices);
  fs::remove_all(dir);

  EXPECT_EQ(run["clock"], "steady");
  EXPECT_EQ(run["latency"], "measured");
  // the thread stepped on the stream while it lasted (1.5 s at 30 fps)
  EXPECT_GE(run["loop"]["iterations"].get<int>(), 5);
  EXPECT_LE(run["loop"]["iterations"].get<int>(), 45);
  EXPECT_EQ(run["safety"]["commands_sent"], 0);
  EXPECT_GT(run["safety"]["commands_suppressed"].get<int>(), 20);
  // then the stream ended: the newest frame grew older than 0.5 s and the watchdog stopped the arm
  EXPECT_EQ(run["outcome"], "watchdog_stop") << run["watchdog"].dump();
  EXPECT_EQ(run["watchdog"]["status"], "stale_frame");
  const double stop_s = run["watchdog"]["stop_time_s"].get<double>();
  EXPECT_GT(stop_s, 1.5 + 0.5 - 0.1);
  EXPECT_LT(stop_s, options.duration_s);
}

TEST(LiveRunnerTest, ALiveRunNeedsAWayToStart) {
  Scenario scenario = LoadScenario(kRehearsal);
  scenario.grasp.mode = GraspMode::kStatic;
  EXPECT_TRUE(Contains(InvalidArgumentOf(scenario), "live.seed_pose")) << InvalidArgumentOf(scenario);
  scenario = LoadScenario(kRehearsal);
  scenario.method = EpisodeMethod::kOpenLoop;
  EXPECT_TRUE(Contains(InvalidArgumentOf(scenario), "method vfas only")) << InvalidArgumentOf(scenario);
}

TEST(LiveRunnerTest, LiveSectionErrorsNameTheKey) {
  EXPECT_TRUE(Contains(ScenarioErrorOf("backend: live\nlive: {camera: twin, robot: franka, robot_ip: 1.2.3.4}\n"),
                       "camera and robot together"));
  EXPECT_TRUE(Contains(ScenarioErrorOf("backend: live\nlive: {camera: twin, robot: twin, robot_ip: 1.2.3.4}\n"),
                       "only robot franka takes robot_ip"));
  EXPECT_TRUE(Contains(ScenarioErrorOf("backend: live\nlive: {camera: twin, robot: twin, seed_pose: {xyz: [0.5, 0, .nan]}}\n"),
                       "live.seed_pose"));
  const Scenario seeded = LoadScenarioFromString(
      "backend: live\nlive: {camera: twin, robot: twin, seed_pose: {xyz: [0.5, 0.0, 0.1], rpy: [3.14159, 0, 0]}}\n",
      "live.yaml");
  ASSERT_TRUE(seeded.backend.live.T_base_seed.has_value());
  EXPECT_NEAR(seeded.backend.live.T_base_seed->translation().x(), 0.5, 1e-12);
  EXPECT_EQ(ScenarioErrorOf("backend: live\nlive: {camera: twin, robot: twin}\n"), "");
}

}  // namespace
}  // namespace vfas::app
