// `vfas run --record` and `backend: replay | live` as a user runs them: a closed-loop twin
// episode recorded under a fixed latency and replayed gives the tracker's output of the run,
// bit for bit; bad recordings and a live backend that is not built in exit with 2 and say why.

#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>

#include <sys/wait.h>
#include <unistd.h>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "tests/app/vfas_cli.h"

namespace {

namespace fs = std::filesystem;

using vfas::test::CliResult;
using vfas::test::RunVfas;
using Result = CliResult;

nlohmann::json ReadJson(const fs::path& path) {
  std::ifstream in(path);
  return nlohmann::json::parse(in);
}

bool Contains(const std::string& text, const std::string& needle) { return text.find(needle) != std::string::npos; }

const std::string kDemo = std::string(VFAS_SOURCE_DIR) + "/scenarios/demo_handover.yaml";

class RecordReplayCliTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("vfas_record_replay_" + std::to_string(::getpid()) + "_" +
                                        ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  fs::path dir_;
};

TEST_F(RecordReplayCliTest, TheReplayOfARecordedHandoverGivesTheRunsTrackerOutput) {
  const fs::path rec = dir_ / "rec";
  // the candidate penalty near the person reads the twin's human model, which a recording does
  // not hold: off in the run, so that the replay can give the same output
  const Result live = RunVfas("run " + kDemo + " --latency fixed:50ms --set tracker.human_penalty=0 --record " +
                              rec.string() + " --json " + (dir_ / "live.json").string());
  ASSERT_EQ(live.exit_code, 0) << live.output;
  for (const char* file : {"camera.yaml", "rgb.txt", "depth.txt", "camera_poses.txt", "joint_states.csv",
                           "tracker_seeds.txt"}) {
    EXPECT_TRUE(fs::is_regular_file(rec / file)) << file;
  }
  const nlohmann::json run = ReadJson(dir_ / "live.json");
  ASSERT_EQ(run["outcome"], "success") << live.output;

  // every frame, as fast as the tracker takes them (at the recorded rate a loaded machine drops frames)
  const Result replay = RunVfas("run " + kDemo + " --set tracker.human_penalty=0 --set backend=replay --set replay.path=" + rec.string() +
                                " --set replay.rate=fast --json " + (dir_ / "replay.json").string());
  ASSERT_EQ(replay.exit_code, 0) << replay.output;
  EXPECT_TRUE(Contains(replay.output, "replay of")) << replay.output;
  const nlohmann::json again = ReadJson(dir_ / "replay.json");
  EXPECT_EQ(again["backend"], "replay");
  EXPECT_EQ(again["rate"], "fast");
  EXPECT_EQ(again["evaluator"], run["evaluator"]);

  // every iteration the run applied was stepped on a recorded frame (the last may still have
  // been in flight when the run ended) and gave the same result, bit for bit
  const nlohmann::json& traces = run["traces"];
  const nlohmann::json& frames = again["frames"];
  ASSERT_GT(traces.size(), 20u);
  ASSERT_GE(frames.size(), traces.size());
  ASSERT_LE(frames.size(), traces.size() + 1);
  for (std::size_t i = 0; i < traces.size(); ++i) {
    SCOPED_TRACE("iteration " + std::to_string(i));
    EXPECT_EQ(frames[i]["status"], traces[i]["status"]);
    EXPECT_EQ(frames[i]["seed"], traces[i]["seed"]);
    EXPECT_EQ(frames[i]["pose"], traces[i]["best"]);
    EXPECT_EQ(frames[i]["score"], traces[i]["score"]);
    EXPECT_EQ(frames[i]["quality_mean"], traces[i]["q_mean"]);
    EXPECT_EQ(frames[i]["quality_spread"], traces[i]["q_spread"]);
    EXPECT_EQ(frames[i]["region_scale"], traces[i]["region_scale"]);
    EXPECT_EQ(frames[i]["num_draws"], traces[i]["num_draws"]);
    EXPECT_EQ(frames[i]["velocity_mps"], traces[i]["velocity_mps"]);
  }

  // recording into a recording is refused; the recording is left as it was
  const Result twice = RunVfas("run " + kDemo + " --latency fixed:50ms --record " + rec.string());
  EXPECT_EQ(twice.exit_code, 2) << twice.output;
  EXPECT_TRUE(Contains(twice.output, "--record")) << twice.output;
  EXPECT_TRUE(Contains(twice.output, rec.string())) << twice.output;

  // a recording without tracker seeds (another camera's log, say) replays through `vfas track`
  fs::remove(rec / "tracker_seeds.txt");
  const Result seedless = RunVfas("run " + kDemo + " --set backend=replay --set replay.path=" + rec.string());
  EXPECT_EQ(seedless.exit_code, 2) << seedless.output;
  EXPECT_TRUE(Contains(seedless.output, "tracker_seeds.txt: no tracker seeds")) << seedless.output;
}

TEST_F(RecordReplayCliTest, ReplayingWhatIsNoRecordingSaysWhatIsMissing) {
  const Result missing = RunVfas("run " + kDemo + " --set backend=replay --set replay.path=" + (dir_ / "none").string());
  EXPECT_EQ(missing.exit_code, 2) << missing.output;
  EXPECT_TRUE(Contains(missing.output, "replay.path")) << missing.output;
  const Result video = RunVfas("run " + kDemo + " --set backend=replay --set replay.path=" + dir_.string() +
                               " --video " + (dir_ / "x.mp4").string());
  EXPECT_EQ(video.exit_code, 2) << video.output;
}

#if !(defined(VFAS_HAVE_REALSENSE) && defined(VFAS_HAVE_FRANKA))
TEST_F(RecordReplayCliTest, ALiveBackendThatIsNotBuiltInSaysHowToEnableIt) {
  const Result r = RunVfas("run " + kDemo + " --set backend=live --set live.robot_ip=172.16.0.2");
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_TRUE(Contains(r.output, "backend live")) << r.output;
  EXPECT_TRUE(Contains(r.output, "docs/hardware.md")) << r.output;
}
#endif

}  // namespace
