// `vfas run` episodes: a short closed-loop handover and a static tabletop grasp succeed under a
// fixed latency and are reproducible; the scenario sections of closed-loop episodes; bad input.

#include "app/episode_runner.h"

#include <cstdio>
#include <filesystem>
#include <numbers>
#include <stdexcept>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <gtest/gtest.h>
#include <opencv2/videoio.hpp>

#include "app/scenario.h"
#include "tests/app/scenario_errors.h"
#include "tests/support/expect_throw.h"

namespace vfas::app {
namespace {

namespace fs = std::filesystem;
using vfas::test::ExpectScenarioError;
using vfas::test::ThrowsWithMessage;

const std::string kSource = VFAS_SOURCE_DIR;

/// A can alone on the table in front of the robot in its ready pose: the static grasp.
constexpr char kStaticCan[] = R"(
name: static_can
seed: 2
duration_s: 20.0
objects:
  - {name: can, model: can, pose: {xyz: [0.5, 0.05, 0.0]}}
judge:
  target: can
  timeout_s: 20.0
latency: fixed:50ms
)";

EpisodeOptions Deterministic() {
  EpisodeOptions options;
  options.latency = LatencyModel::Parse("fixed:50ms");
  return options;
}

void ExpectSameEpisode(const nlohmann::json& a, const nlohmann::json& b) {
  EXPECT_EQ(a["outcome"], b["outcome"]);
  EXPECT_EQ(a["state_machine_outcome"], b["state_machine_outcome"]);
  EXPECT_EQ(a["steps"], b["steps"]);
  EXPECT_EQ(a["robot"]["q"], b["robot"]["q"]);
  EXPECT_EQ(a["robot"]["tcp"], b["robot"]["tcp"]);
  EXPECT_EQ(a["objects"], b["objects"]);
  EXPECT_EQ(a["loop"]["iterations"], b["loop"]["iterations"]);
}

void ExpectSuccess(const nlohmann::json& s) {
  EXPECT_EQ(s["outcome"], "success") << s["judge"].dump(2) << "\nstate machine: " << s["state_machine_outcome"]
                                     << "\nphases: " << s["phases_s"].dump() << "\ncontrol: " << s["control"].dump();
  EXPECT_EQ(s["judge_outcome"], "success");
  EXPECT_EQ(s["robot_human_contacts"], 0);
  EXPECT_TRUE(s["time_to_success_s"].is_number());
  EXPECT_TRUE(s["judge"]["object_was_held"].get<bool>());
}

TEST(EpisodeRunnerTest, ShortHandoverSucceedsAndIsReproducible) {
  Scenario scenario = LoadScenario(kSource + "/scenarios/demo_handover.yaml");
  ASSERT_EQ(scenario.grasp.mode, GraspMode::kHandover);
  ASSERT_EQ(scenario.tracker.evaluator, EvaluatorKind::kLearned);  // the default: the shipped network
  const nlohmann::json a = RunEpisode(scenario, Deterministic());
  EXPECT_EQ(a["evaluator"], "learned");
  ExpectSuccess(a);
  EXPECT_EQ(a["latency"], "fixed:50ms");
  EXPECT_EQ(a["method"], "vfas");
  EXPECT_TRUE(a["human"]["released"].get<bool>());
  EXPECT_TRUE(a["tracking_start_s"].is_number());
  // every iteration applied 50 ms after its frame
  ASSERT_GT(a["traces"].size(), 10u);
  for (const nlohmann::json& trace : a["traces"]) {
    EXPECT_NEAR(trace["t_apply_s"].get<double>() - trace["t_capture_s"].get<double>(), 0.05, 1e-9);
    EXPECT_TRUE(trace["goal"]["xyz"].is_array());
    EXPECT_TRUE(trace["wrapper"].is_string());
  }
  // the target's true pose at each capture: once lifted, it moves with the hand
  const auto xyz = [](const nlohmann::json& pose) {
    return Eigen::Vector3d(pose["xyz"][0].get<double>(), pose["xyz"][1].get<double>(), pose["xyz"][2].get<double>());
  };
  std::vector<const nlohmann::json*> lifting;
  for (const nlohmann::json& trace : a["traces"]) {
    if (trace["phase_before"] == "lifting") lifting.push_back(&trace);
  }
  ASSERT_GE(lifting.size(), 2u);
  const nlohmann::json& first = *lifting.front();
  const nlohmann::json& last = *lifting.back();
  // (the TCP is read when the result applies, 50 ms after the capture: compare displacements)
  const Eigen::Vector3d hand_moved = xyz(last["tcp"]) - xyz(first["tcp"]);
  const Eigen::Vector3d target_moved = xyz(last["target_at_capture"]) - xyz(first["target_at_capture"]);
  EXPECT_GT(hand_moved.norm(), 0.02);
  EXPECT_LT((target_moved - hand_moved).norm(), 0.3 * hand_moved.norm())
      << "hand " << hand_moved.transpose() << ", target " << target_moved.transpose();
  const nlohmann::json b = RunEpisode(scenario, Deterministic());
  ExpectSameEpisode(a, b);
}

TEST(EpisodeRunnerTest, StaticTabletopGraspSucceedsAndIsReproducible) {
  const Scenario scenario = LoadScenarioFromString(kStaticCan, "static_can.yaml");
  ASSERT_EQ(scenario.grasp.mode, GraspMode::kStatic);
  ASSERT_EQ(scenario.tracker.evaluator, EvaluatorKind::kLearned);
  const nlohmann::json a = RunEpisode(scenario, {});  // the scenario's latency: fixed:50ms
  ExpectSuccess(a);
  ASSERT_TRUE(a["seed_proposal"].is_object());
  EXPECT_TRUE(a["seed_proposal"]["found"].get<bool>());
  EXPECT_GT(a["seed_proposal"]["calibration_error_m"].get<double>(), 0.0);
  // lifted off the table
  EXPECT_GT(a["objects"][0]["xyz"][2].get<double>(), 0.05);
  // every search of the goal wrapper is listed (up to 20), each with why and how far
  const nlohmann::json& control = a["control"];
  ASSERT_TRUE(control["plans"].is_array());
  EXPECT_EQ(control["plans"].size(), std::min<std::size_t>(control["replans"].get<std::size_t>(), 20));
  for (const nlohmann::json& plan : control["plans"]) {
    EXPECT_TRUE(plan["status"].is_string());
    EXPECT_GE(plan["path_rad"].get<double>(), 0.0);
    EXPECT_TRUE(plan["nearest_robot_link"].is_string());
  }
  EXPECT_EQ(a["state_machine"]["final_approach_aborts"], 0);  // off on a table
  const nlohmann::json b = RunEpisode(scenario, {});
  ExpectSameEpisode(a, b);
}

// The same two episodes with the training-free geometric evaluator.
Scenario WithGeometricEvaluator(Scenario scenario) {
  scenario.tracker.evaluator = EvaluatorKind::kGeometric;
  scenario.tracker.weights_path.clear();
  return scenario;
}

TEST(EpisodeRunnerTest, ShortHandoverSucceedsWithTheGeometricEvaluator) {
  Scenario scenario = WithGeometricEvaluator(LoadScenario(kSource + "/scenarios/demo_handover.yaml"));
  // The geometric evaluator holds the demo's bottle in 3 of the seeds 1-8 at fixed latency (the
  // learned one in all 8); the demo's own seed 4 drops it since the bottle carries its print.
  scenario.seed = 1;
  const nlohmann::json s = RunEpisode(scenario, Deterministic());
  EXPECT_EQ(s["evaluator"], "geometric");
  ExpectSuccess(s);
}

TEST(EpisodeRunnerTest, StaticTabletopGraspSucceedsWithTheGeometricEvaluator) {
  const Scenario scenario = WithGeometricEvaluator(LoadScenarioFromString(kStaticCan, "static_can.yaml"));
  const nlohmann::json s = RunEpisode(scenario, {});
  EXPECT_EQ(s["evaluator"], "geometric");
  ExpectSuccess(s);
}

TEST(EpisodeRunnerTest, OpenLoopBaselineExecutesTheSeedBlind) {
  Scenario scenario = LoadScenarioFromString(kStaticCan, "static_can.yaml");
  EpisodeOptions options;
  options.method = EpisodeMethod::kOpenLoop;
  options.traces = false;
  const nlohmann::json s = RunEpisode(scenario, options);
  EXPECT_EQ(s["method"], "open_loop");
  EXPECT_EQ(s["loop"]["step_ms"], nullptr);  // the tracker never ran
  EXPECT_FALSE(s.contains("traces"));
  EXPECT_NE(s["phases_s"].value("final_approach", 0.0), 0.0) << s["phases_s"].dump();
}

// A blind grasp beside the can (a 2 cm calibration error) closes on nothing with the hand
// touching the can; the back-off must still leave it (it used to stop for safety there, the
// target an obstacle again, until the episode timed out) and the retries run out.
TEST(EpisodeRunnerTest, BackOffAfterAnEmptyGraspLeavesTheTarget) {
  Scenario scenario = LoadScenarioFromString(kStaticCan, "static_can.yaml");
  scenario.seed_proposal.calibration_translation_sigma_m = 0.02;
  EpisodeOptions options;
  options.method = EpisodeMethod::kOpenLoop;
  options.traces = false;
  const nlohmann::json s = RunEpisode(scenario, options);
  EXPECT_EQ(s["state_machine_outcome"], "empty_grasp") << s["phases_s"].dump() << "\n" << s["control"].dump();
  // three closes (two retries), the first two followed by a back-off of 10 cm at 15 cm/s
  EXPECT_GT(s["phases_s"].value("closing", 0.0), 2.0);
  EXPECT_LT(s["phases_s"].value("back_off", 0.0), 2.0);
  for (const nlohmann::json& stop : s["control"]["stops"]) EXPECT_NE(stop["phase"], "back_off") << stop.dump();
}

// The first 0.2 s of an episode, deterministic and without traces: enough for its seed proposal.
nlohmann::json RunUpToTheProposal(const Scenario& scenario) {
  EpisodeOptions options = Deterministic();
  options.duration_s = 0.2;
  options.traces = false;
  return RunEpisode(scenario, options);
}

// The bowl on the turntable: its bounding box reaches the open fingers of every pre-grasp 8 cm
// above its rim. The loop lets the target between the fingers from the pre-grasp on, so the
// proposal's feasibility check does too (it used to forbid it there: all 256 checks failed).
TEST(EpisodeRunnerTest, TheSeedProposalChecksThePreGraspAsTheLoopDoes) {
  const Scenario scenario = LoadScenario(kSource + "/scenarios/turntable_bowl.yaml",
                                         {{"turntable.riders[0].radius_m", "0.06"},
                                          {"seed", "1"},
                                          {"seed_proposal.thin_wall_max_m", "0"}});  // the candidates of before
  const nlohmann::json s = RunUpToTheProposal(scenario);
  EXPECT_TRUE(s["seed_proposal"]["found"].get<bool>()) << s["seed_proposal"].dump();
  EXPECT_NE(s["outcome"], "no_seed");
}

// The grasp itself is checked in the final approach's world (the target left out, the scene's
// margin final_scene_margin_m): a rim grasp on the turntable's bowl brings the fingertips
// within the far world's 2 cm of the disc, and with that margin all 256 checks failed here.
TEST(EpisodeRunnerTest, TheSeedProposalChecksTheGraspAsTheFinalApproachDoes) {
  const Scenario scenario = LoadScenario(kSource + "/scenarios/turntable_bowl.yaml",
                                         {{"turntable.riders[0].radius_m", "0.10"}, {"seed", "1"}});
  const nlohmann::json s = RunUpToTheProposal(scenario);
  ASSERT_TRUE(s["seed_proposal"]["found"].get<bool>()) << s["seed_proposal"].dump();
  EXPECT_NE(s["outcome"], "no_seed");
  // a rim grasp from above, its TCP below the rim (5.5 cm above the 5 cm disc)
  const nlohmann::json& xyz = s["seed_proposal"]["best"]["pose"]["xyz"];
  EXPECT_LT(xyz[2].get<double>(), 0.105);
  EXPECT_GT(xyz[2].get<double>(), 0.06);
}

// A proposal 10 cm off the can (the global planner's own scatter, 6 cm per axis): the tracker
// finds nothing around it. After repropose_after_s the scene camera looks again (new scatter,
// the same calibration) and the attempt restarts from there and succeeds; without it the
// episode tracks empty space until it times out.
TEST(EpisodeRunnerTest, AnAttemptThatTracksNothingRestartsFromANewProposal) {
  std::string yaml = kStaticCan;
  yaml.replace(yaml.find("seed: 2"), 7, "seed: 3");
  Scenario scenario = LoadScenarioFromString(yaml, "static_can.yaml");
  scenario.seed_proposal.grasp_translation_sigma_m = 0.06;
  EpisodeOptions options;
  options.duration_s = 12.0;
  options.traces = false;
  const nlohmann::json s = RunEpisode(scenario, options);
  const Eigen::Vector3d can(0.5, 0.05, 0.06);
  const auto seed_offset = [&can](const nlohmann::json& proposal) {
    const nlohmann::json& xyz = proposal["seed"]["xyz"];
    return (Eigen::Vector3d(xyz[0], xyz[1], 0.0) - Eigen::Vector3d(can.x(), can.y(), 0.0)).norm();
  };
  ASSERT_TRUE(s["seed_proposal"]["found"].get<bool>());
  EXPECT_GT(seed_offset(s["seed_proposal"]), 0.09);
  ASSERT_EQ(s["reproposals"].size(), 1u) << s["reproposals"].dump();
  EXPECT_NEAR(s["reproposals"][0]["time_s"].get<double>(), 2.0, 0.02);  // repropose_after_s after the start
  EXPECT_EQ(s["reproposals"][0]["calibration_error_m"], s["seed_proposal"]["calibration_error_m"]);
  ExpectSuccess(s);

  scenario.seed_proposal.repropose_after_s = 0.0;
  options.duration_s = 6.0;  // three times the wait
  const nlohmann::json never = RunEpisode(scenario, options);
  EXPECT_EQ(never["outcome"], "timeout");
  EXPECT_TRUE(never["reproposals"].empty());
}

TEST(EpisodeRunnerTest, APreGraspOutOfReachRestartsFromANewProposal) {
  // the fast turntable's mug, seed 2: the mug stops where the pre-grasp of the grasp tracked on
  // it has no IK solution; the wrapper reports `unreachable` from 2.6 s on (without the new
  // proposal the robot waits there until the episode times out). The penalty for the disc's
  // clearance, off here, steers this episode's tracker to a grasp whose pre-grasp is reachable.
  const Scenario scenario = LoadScenario(kSource + "/scenarios/turntable_mug.yaml",
                                         {{"turntable.riders[0].radius_m", "0.10"},
                                          {"turntable.angular_acceleration_radps2", "4.0"},
                                          {"turntable.goal_deg", "[180.0, 360.0]"},
                                          {"turntable.angular_speed_radps", "1.5"},
                                          {"tracker.predictor", "motion_field"},
                                          {"tracker.scene_penalty", "0"},
                                          {"seed", "2"}});
  EpisodeOptions options = Deterministic();
  options.latency = LatencyModel::Parse("fixed:40ms");
  options.traces = false;
  const nlohmann::json s = RunEpisode(scenario, options);
  ASSERT_GE(s["reproposals"].size(), 1u) << s["control"].dump();
  EXPECT_EQ(s["reproposals"][0]["reason"], "pregrasp_unreachable");
  EXPECT_NEAR(s["reproposals"][0]["time_s"].get<double>(), 2.6 + 2.0, 0.5) << "repropose_after_s after the stop";
  ExpectSuccess(s);
}

TEST(EpisodeRunnerTest, WritesTheVideoAndTheJson) {
  const fs::path dir = fs::temp_directory_path() / ("vfas_episode_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  Scenario scenario = LoadScenario(kSource + "/scenarios/demo_handover.yaml");
  scenario.output.video_fps = 10.0;
  EpisodeOptions options = Deterministic();
  options.duration_s = 1.0;
  options.video_path = (dir / "run.mp4").string();
  options.json_path = (dir / "run.json").string();
  const nlohmann::json s = RunEpisode(scenario, options);
  EXPECT_EQ(s["outcome"], "timeout");  // 1 s is too short to hand anything over
  EXPECT_TRUE(fs::exists(options.json_path));
  cv::VideoCapture video(options.video_path);
  ASSERT_TRUE(video.isOpened());
  EXPECT_EQ(static_cast<int>(video.get(cv::CAP_PROP_FRAME_COUNT)), 11);  // t = 0, 0.1, ..., 1.0
  cv::Mat frame;
  ASSERT_TRUE(video.read(frame));
  EXPECT_GT(frame.cols, 3 * frame.rows);  // four panels side by side
  fs::remove_all(dir);
}

TEST(EpisodeRunnerTest, ScenarioSectionsMapOntoTheConfigs) {
  const Scenario s = LoadScenarioFromString(R"(
objects:
  - {name: can, model: can}
judge: {target: can}
method: open_loop
latency: fixed:0.02s
tracker: {adaptive_sampling: false, motion_compensation: false, num_draws: 24, predictor: kalman,
          pitch_range_deg: 10.0}
grasp: {mode: static, settle_s: 2.0, reached_iterations: 3, reached_tolerance_deg: 8.0,
        grasp_deadline_s: 30.0, still_max_speed_mps: 0.02, still_window_s: 0.4, lift_mode: back_out,
        back_off_timeout_s: 2.5, final_max_offset_m: 0.04}
seed_proposal: {calibration_translation_sigma_m: 0.0, num_points: 10, depths_m: [0.02], time_s: 0.5,
                camera: {eye_m: [1.0, 0.0, 1.0], target_m: [0.5, 0.0, 0.0]}, thin_wall_max_m: 0.005,
                hand_collision_depth_m: 0.004, repropose_after_s: 3.5, max_reproposals: 1}
)",
                                            "sections.yaml");
  EXPECT_EQ(s.method, EpisodeMethod::kOpenLoop);
  EXPECT_EQ(s.latency.kind, LatencyModel::Kind::kFixed);
  EXPECT_DOUBLE_EQ(s.latency.fixed_s, 0.02);
  EXPECT_FALSE(s.tracker.config.adaptive_sampling);
  EXPECT_FALSE(s.tracker.config.motion_compensation);
  EXPECT_EQ(s.tracker.config.sampler.nominal_draws, 24);
  EXPECT_NEAR(s.tracker.config.sampler.pitch_range_rad, 10.0 * std::numbers::pi / 180.0, 1e-12);
  EXPECT_EQ(s.tracker.predictor, PredictorKind::kKalman);
  const Scenario m = LoadScenarioFromString(R"(
objects:
  - {name: can, model: can}
judge: {target: can}
tracker: {predictor: motion_field, predictor_velocity_smoothing_s: 0.25}
)",
                                            "motion_field.yaml");
  EXPECT_EQ(m.tracker.predictor, PredictorKind::kMotionField);
  EXPECT_DOUBLE_EQ(m.tracker.predictor_velocity_smoothing_s, 0.25);
  EXPECT_EQ(s.grasp.mode, GraspMode::kStatic);
  EXPECT_DOUBLE_EQ(s.grasp.settle_s, 2.0);
  EXPECT_EQ(s.grasp.config.reached_iterations, 3);
  EXPECT_NEAR(s.grasp.config.reached_tolerance_rad, 8.0 * std::numbers::pi / 180.0, 1e-12);
  EXPECT_DOUBLE_EQ(s.grasp.config.grasp_deadline_s, 30.0);
  EXPECT_DOUBLE_EQ(s.grasp.config.still_max_speed_mps, 0.02);
  EXPECT_DOUBLE_EQ(s.grasp.config.still_window_s, 0.4);
  EXPECT_DOUBLE_EQ(s.grasp.config.back_off_timeout_s, 2.5);
  EXPECT_DOUBLE_EQ(s.grasp.config.final_max_offset_m, 0.04);
  EXPECT_EQ(s.grasp.config.lift_mode, core::GraspStateMachineConfig::LiftMode::kBackOut);
  EXPECT_DOUBLE_EQ(s.seed_proposal.proposer.hand_collision_depth_m, 0.004);
  EXPECT_DOUBLE_EQ(s.seed_proposal.calibration_translation_sigma_m, 0.0);
  EXPECT_EQ(s.seed_proposal.proposer.num_points, 10);
  EXPECT_EQ(s.seed_proposal.proposer.depths_m, std::vector<double>{0.02});
  EXPECT_DOUBLE_EQ(s.seed_proposal.time_s, 0.5);
  EXPECT_EQ(s.seed_proposal.camera.eye_m, Eigen::Vector3d(1.0, 0.0, 1.0));
  EXPECT_DOUBLE_EQ(s.seed_proposal.proposer.thin_wall_max_m, 0.005);
  EXPECT_DOUBLE_EQ(s.seed_proposal.repropose_after_s, 3.5);
  EXPECT_EQ(s.seed_proposal.max_reproposals, 1);

  // defaults: a scenario with a human is a handover with the paper's 20 s window
  const Scenario handover = LoadScenario(kSource + "/scenarios/handover_bottle.yaml");
  EXPECT_EQ(handover.grasp.mode, GraspMode::kHandover);
  EXPECT_DOUBLE_EQ(handover.grasp.config.grasp_deadline_s, 20.0);
  EXPECT_EQ(handover.grasp.config.lift_mode, core::GraspStateMachineConfig::LiftMode::kBackOut);
  EXPECT_DOUBLE_EQ(handover.grasp.config.grasp_speed_mps, 0.2);  // closed before the person lets go
  EXPECT_DOUBLE_EQ(handover.grasp.config.final_max_offset_m, 0.05);  // turns back when outrun
  EXPECT_TRUE(std::isinf(handover.grasp.config.still_max_speed_mps));  // a handover does not wait
  const Scenario turntable = LoadScenario(kSource + "/scenarios/turntable_can.yaml");
  EXPECT_DOUBLE_EQ(turntable.grasp.config.still_max_speed_mps, 0.01);  // the paper's protocol
  EXPECT_EQ(turntable.grasp.config.lift_mode, core::GraspStateMachineConfig::LiftMode::kRaise);
  EXPECT_DOUBLE_EQ(turntable.grasp.config.grasp_speed_mps, 0.1);
  EXPECT_TRUE(std::isinf(turntable.grasp.config.final_max_offset_m));
  EXPECT_EQ(handover.method, EpisodeMethod::kVfas);
  EXPECT_EQ(handover.latency.kind, LatencyModel::Kind::kMeasured);
  // the person's withdrawal: colliding with the object by default, HandoverSim's on request
  EXPECT_TRUE(EpisodeScene(handover, 5.0, 1).human()->config().withdraw.collides_with_object);
  Scenario handover_sim = handover;
  handover_sim.human->withdraw_collides = false;
  EXPECT_FALSE(EpisodeScene(handover_sim, 5.0, 1).human()->config().withdraw.collides_with_object);
}

TEST(EpisodeRunnerTest, EveryShippedScenarioLoadsForRun) {
  for (const char* name : {"demo_handover", "handover_bottle", "handover_bowl", "handover_mustard", "handover_small_box",
                           "turntable_bottle", "turntable_bowl", "turntable_can", "turntable_mug"}) {
    const Scenario s = LoadScenario(kSource + "/scenarios/" + name + ".yaml");
    EXPECT_TRUE(s.judge.has_value()) << name;
  }
  for (int i = 1; i <= 10; ++i) {
    char name[64];
    std::snprintf(name, sizeof(name), "/scenarios/tabletop/scene_%02d.yaml", i);
    const Scenario s = LoadScenario(kSource + name);
    EXPECT_TRUE(s.judge.has_value()) << name;
    EXPECT_EQ(s.grasp.mode, GraspMode::kStatic) << name;
  }
}

// Bad input names what is wrong.

TEST(EpisodeRunnerTest, BadInputGivesClearErrors) {
  ExpectScenarioError("method: blind\n", "unknown method 'blind' (known: vfas, open_loop)");
  ExpectScenarioError("latency: fast\n", "bad latency 'fast'");
  ExpectScenarioError("latency: fixed:50\n", "fixed:50ms");
  ExpectScenarioError("tracker: {evaluator: learned, weights: /nonexistent/model.pt}\n", "cannot find file '/nonexistent/model.pt'");
  ExpectScenarioError("tracker: {evaluator: geometric, weights: x.pt}\n", "only the learned evaluator takes weights");
  ExpectScenarioError("tracker: {weights: x.pt}\n", "tracker.weights: cannot find file 'x.pt'");
  ExpectScenarioError("tracker: {evaluator: neural}\n", "unknown evaluator 'neural'");
  ExpectScenarioError("tracker: {predictor: psychic}\n", "unknown predictor 'psychic'");
  ExpectScenarioError("tracker: {predictor_velocity_smoothing_s: 0}\n", "predictor_velocity_smoothing_s");
  ExpectScenarioError("grasp: {mode: handover}\n", "mode handover needs a `human` section");
  ExpectScenarioError("grasp: {reached_iterations: 0}\n", "grasp.reached_iterations");
  ExpectScenarioError("grasp: {servo_start_min_score: 1.0}\n", "servo_start_min_score");
  ExpectScenarioError("grasp: {lift_mode: fling}\n", "unknown lift_mode 'fling' (known: raise, back_out)");
  ExpectScenarioError("grasp: {still_max_speed_mps: 0}\n", "grasp.still_max_speed_mps");
  ExpectScenarioError("grasp: {final_max_offset_m: 0}\n", "grasp.final_max_offset_m");
  ExpectScenarioError("seed_proposal: {hand_collision_depth_m: -0.001}\n", "seed_proposal.hand_collision_depth_m");
  ExpectScenarioError("seed_proposal: {min_range_m: 2.0, max_range_m: 1.0}\n", "must be greater than min_range_m");
  ExpectScenarioError("seed_proposal: {depths_m: []}\n", "seed_proposal.depths_m");
  ExpectScenarioError("seed_proposal: {thin_wall_max_m: 0.1}\n", "seed_proposal.thin_wall_max_m");
  ExpectScenarioError("seed_proposal: {repropose_after_s: -1}\n", "seed_proposal.repropose_after_s");
  ExpectScenarioError("seed_proposal: {max_reproposals: 1.5}\n", "seed_proposal.max_reproposals");

  EXPECT_THROW(LatencyModel::Parse("fixed:0ms"), std::invalid_argument);
  EXPECT_THROW(LatencyModel::Parse("fixed:1e-3s"), std::invalid_argument);
  EXPECT_THROW(ParseEpisodeMethod("vfas2"), std::invalid_argument);
  EXPECT_DOUBLE_EQ(LatencyModel::Parse("fixed:50ms").fixed_s, 0.05);
  EXPECT_EQ(LatencyModel::Parse("fixed:0.25s").ToString(), "fixed:250ms");
  EXPECT_EQ(LatencyModel::Parse("measured").kind, LatencyModel::Kind::kMeasured);

  // no judge: nothing says what to grasp
  const Scenario no_judge = LoadScenarioFromString("objects:\n  - {name: can, model: can}\n", "no_judge.yaml");
  EXPECT_TRUE(ThrowsWithMessage<std::invalid_argument>([&] { RunEpisode(no_judge, {}); }, {"judge"}));
}

}  // namespace
}  // namespace vfas::app
