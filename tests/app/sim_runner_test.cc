#include "app/sim_runner.h"

#include <filesystem>

#include <gtest/gtest.h>
#include <opencv2/videoio.hpp>

#include "app/joint_script.h"
#include "app/video.h"
#include "tests/support/expect_throw.h"

namespace vfas::app {
namespace {

namespace fs = std::filesystem;
using vfas::test::ThrowsWithMessage;

const std::string kDefault = std::string(VFAS_SOURCE_DIR) + "/scenarios/default.yaml";

fs::path TempDir(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() / ("vfas_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

TEST(SimRunnerTest, SameScenarioAndSeedGiveIdenticalTrajectories) {
  const Scenario scenario = LoadScenario(kDefault);
  SimOptions options;
  options.duration_s = 1.5;
  const nlohmann::json a = RunSim(scenario, options);
  const nlohmann::json b = RunSim(scenario, options);
  EXPECT_EQ(a["robot"], b["robot"]);
  EXPECT_EQ(a["objects"], b["objects"]);
  EXPECT_EQ(a["gripper"], b["gripper"]);
  EXPECT_EQ(a["steps"].get<int>(), 1500);
}

TEST(SimRunnerTest, TheRobotFollowsTheScript) {
  Scenario scenario = LoadScenario(kDefault);
  SimOptions options;
  options.duration_s = scenario.trajectory.waypoints.back().time_s + 1.0;
  const nlohmann::json summary = RunSim(scenario, options);
  const std::vector<double> q = summary["robot"]["q"];
  const Eigen::VectorXd q_end = SampleTrajectory(scenario.trajectory, 1e9);
  for (int i = 0; i < q_end.size(); ++i) EXPECT_NEAR(q[static_cast<size_t>(i)], q_end[i], 2e-3) << "joint " << i + 1;
}

TEST(SimRunnerTest, WritesAVideoFramesAndJson) {
  const fs::path dir = TempDir("sim_outputs");
  Scenario scenario = LoadScenario(kDefault);
  scenario.output.video_fps = 10.0;
  SimOptions options;
  options.duration_s = 0.5;
  options.video_path = (dir / "run.mp4").string();
  options.frames_dir = (dir / "frames").string();
  options.json_path = (dir / "run.json").string();
  const nlohmann::json summary = RunSim(scenario, options);
  EXPECT_EQ(summary["frames"].get<int>(), 6);  // t = 0, 0.1, ..., 0.5
  cv::VideoCapture video(options.video_path);
  ASSERT_TRUE(video.isOpened());
  EXPECT_EQ(static_cast<int>(video.get(cv::CAP_PROP_FRAME_COUNT)), 6);
  cv::Mat frame;
  ASSERT_TRUE(video.read(frame));
  EXPECT_EQ(frame.rows, 480);
  EXPECT_EQ(frame.cols, 3 * 640);
  EXPECT_TRUE(fs::exists(dir / "frames" / "wrist_depth_00005.png"));
  EXPECT_TRUE(fs::exists(options.json_path));
  fs::remove_all(dir);
}

TEST(SimRunnerTest, UnwritableVideoPathIsAClearError) {
  Scenario scenario = LoadScenario(kDefault);
  SimOptions options;
  options.duration_s = 0.1;
  options.video_path = "/nonexistent_dir/x.mp4";
  EXPECT_TRUE(ThrowsWithMessage<std::runtime_error>([&] { RunSim(scenario, options); }, {"/nonexistent_dir"}));
}

TEST(JointScriptTest, MinimumJerkBetweenWaypoints) {
  JointTrajectory t;
  t.waypoints = {{0.0, {0.0, 1.0}, {}}, {2.0, {1.0, -1.0}, {}}};
  EXPECT_DOUBLE_EQ(SampleTrajectory(t, -1.0)[0], 0.0);
  EXPECT_DOUBLE_EQ(SampleTrajectory(t, 1.0)[0], 0.5);   // symmetric profile: half way at half time
  EXPECT_DOUBLE_EQ(SampleTrajectory(t, 1.0)[1], 0.0);
  EXPECT_NEAR(SampleTrajectory(t, 0.2)[0], 10 * 1e-3 - 15 * 1e-4 + 6 * 1e-5, 1e-12);  // tau = 0.1
  EXPECT_DOUBLE_EQ(SampleTrajectory(t, 5.0)[1], -1.0);
  EXPECT_THROW(SampleTrajectory(JointTrajectory{}, 0.0), std::invalid_argument);
}

}  // namespace
}  // namespace vfas::app
