// `vfas track` on a small recording made here, and the scenario's backend sections.

#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>

#include <sys/wait.h>
#include <unistd.h>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "app/scenario.h"
#include "app/track_runner.h"
#include "core/grasp_scoring.h"
#include "hw/live_backend.h"
#include "hw/tum_recording.h"
#include "tests/core/synthetic_scene.h"
#include "tests/app/vfas_cli.h"
#include "tests/support/expect_throw.h"

namespace vfas::app {
namespace {

namespace fs = std::filesystem;
using core::synthetic::Pose;
using core::synthetic::TabletopScene;

using vfas::test::CliResult;
using vfas::test::RunVfas;
using vfas::test::ThrowsWithMessage;
using Result = CliResult;

std::string PoseText(const Eigen::Isometry3d& T) {
  const Eigen::Quaterniond q(T.linear());
  char text[256];
  std::snprintf(text, sizeof(text), "%.9f %.9f %.9f %.12f %.12f %.12f %.12f", T.translation().x(),
                T.translation().y(), T.translation().z(), q.x(), q.y(), q.z(), q.w());
  return text;
}

// A 12-frame recording of the tracker tests' tabletop box, the wrist camera at the pre-grasp
// of the box's best grasp (table frame = base frame), written with hw::RecordingWriter.
class TrackCliTest : public ::testing::Test {
 protected:
  TrackCliTest()
      : dir_(fs::temp_directory_path() / ("vfas_track_cli_" + std::to_string(::getpid()) + "_" +
                                          ::testing::UnitTest::GetInstance()->current_test_info()->name())) {
    fs::remove_all(dir_);
    const core::CameraIntrinsics k{320, 240, 230.0, 230.0, 159.5, 119.5};
    hw::RecordingWriter writer(dir_ / "rec", k, {});
    const Eigen::Isometry3d T_camera = TabletopScene::CameraAtPreGrasp(scene_.T_base_best);
    for (int i = 0; i < 12; ++i) {
      writer.WriteFrame(core::synthetic::RenderFrame(k, T_camera, {scene_.box}, scene_.table_z_m, 2.0 + i / 15.0,
                                                     0.0005, 100 + static_cast<std::uint64_t>(i)));
    }
  }
  ~TrackCliTest() override { fs::remove_all(dir_); }

  const TabletopScene scene_;
  const fs::path dir_;
};

TEST_F(TrackCliTest, TracksTheRecordingAndWritesTheTrajectoryAndTheVideo) {
  const Eigen::Isometry3d T_seed = scene_.T_base_best * Pose({0.012, 0.008, -0.005}, 0.06, {0.0, 1.0, 1.0});
  const fs::path json = dir_ / "track.json";
  const fs::path video = dir_ / "track.mp4";
  const Result r = RunVfas("track " + (dir_ / "rec").string() + " --seed-pose \"" + PoseText(T_seed) + "\" --json " +
                           json.string() + " --video " + video.string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("12 of 12 frames tracked"), std::string::npos) << r.output;
  ASSERT_TRUE(fs::is_regular_file(video));
  EXPECT_GT(fs::file_size(video), 1000u);

  std::ifstream in(json);
  const nlohmann::json summary = nlohmann::json::parse(in);
  EXPECT_EQ(summary["evaluator"], "learned");
  EXPECT_EQ(summary["camera"]["width"], 320);
  EXPECT_EQ(summary["reader"]["camera_poses"], "per frame");
  ASSERT_EQ(summary["frames"].size(), 12u);
  const nlohmann::json& last = summary["frames"].back();
  EXPECT_EQ(last["status"], "ok");
  EXPECT_NEAR(last["timestamp_s"].get<double>(), 2.0 + 11 / 15.0, 1e-6);
  for (const char* key : {"pose", "pose_raw", "seed", "score", "region_scale", "velocity_mps", "timings_ms"}) {
    EXPECT_TRUE(last.contains(key)) << key;
  }
  const std::vector<double> xyz = last["pose"]["xyz"].get<std::vector<double>>();
  const Eigen::Vector3d p(xyz[0], xyz[1], xyz[2]);
  EXPECT_LT((p - scene_.T_base_best.translation()).norm(), (T_seed.translation() - scene_.T_base_best.translation()).norm())
      << "the goal moved towards the best grasp";
  EXPECT_GT(summary["mean_score"].get<double>(), 0.3);
}

TEST_F(TrackCliTest, BadInputExitsWithTwoAndSaysWhy) {
  const std::string rec = (dir_ / "rec").string();
  Result r = RunVfas("track " + rec + " --seed-pose \"0 0 0 0 0 0\"");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.output.find("bad seed pose"), std::string::npos) << r.output;
  r = RunVfas("track " + (dir_ / "nowhere").string() + " --seed-pose \"0 0 0.3 0 0 0 1\"");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.output.find("no such recording folder"), std::string::npos) << r.output;
  fs::remove(dir_ / "rec" / "camera.yaml");
  r = RunVfas("track " + rec + " --seed-pose \"0 0 0.3 0 0 0 1\"");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.output.find("camera.yaml: no such file"), std::string::npos) << r.output;
  r = RunVfas("track " + rec + " --seed-pose \"0 0 0.3 0 0 0 1\" --evaluator magic");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.output.find("unknown evaluator"), std::string::npos) << r.output;
}

TEST_F(TrackCliTest, FixedSeedAndMaxFramesThroughTheLibrary) {
  TrackOptions options;
  options.recording_dir = (dir_ / "rec").string();
  options.T_base_seed = scene_.T_base_best;
  options.follow = false;
  options.tracker.motion_compensation = false;  // the seed as given, not shifted by the motion field
  options.max_frames = 3;
  const nlohmann::json summary = RunTrack(options);
  EXPECT_EQ(summary["frames_stepped"], 3);
  for (const auto& frame : summary["frames"]) {
    const std::vector<double> seed = frame["seed"]["xyz"].get<std::vector<double>>();
    EXPECT_NEAR(seed[0], scene_.T_base_best.translation().x(), 1e-9) << "every frame around the first seed";
  }
  EXPECT_THROW(ParseSeedPose("1 2 3"), std::invalid_argument);
  EXPECT_THROW(ParseSeedPose("0 0 0 0 0 0 2"), std::invalid_argument);  // not a unit quaternion
  EXPECT_THROW(ParseSeedPose("0 0 0 0 0 0 1 x"), std::invalid_argument);
  EXPECT_TRUE(ParseSeedPose("1 2 3 0 0 0 1").translation().isApprox(Eigen::Vector3d(1, 2, 3)));
}

// ---- the scenario's `backend`, `replay` and `live` ----

std::string ErrorOf(const std::string& yaml) {
  try {
    LoadScenarioFromString(yaml, "backend.yaml");
  } catch (const ScenarioError& e) {
    return e.what();
  }
  return "";
}

TEST_F(TrackCliTest, ScenarioSelectsTheBackend) {
  EXPECT_EQ(LoadScenarioFromString("{}", "x.yaml").backend.kind, BackendKind::kTwin);
  const Scenario replay = LoadScenarioFromString(
      "backend: replay\nreplay:\n  path: " + (dir_ / "rec").string() + "\n  rate: fast\n", "replay.yaml");
  EXPECT_EQ(replay.backend.kind, BackendKind::kReplay);
  EXPECT_EQ(replay.backend.replay.path, (dir_ / "rec").string());
  EXPECT_EQ(replay.backend.replay.rate, hw::ReplayRate::kFast);
  EXPECT_EQ(LoadScenarioFromString("backend: replay\nreplay: {path: " + (dir_ / "rec").string() + "}\n", "r.yaml")
                .backend.replay.rate,
            hw::ReplayRate::kRecorded);

  const Scenario live = LoadScenarioFromString(
      "backend: live\nlive:\n  robot_ip: 172.16.0.2\n  fps: 60\n  max_frame_age_s: 0.1\n", "live.yaml");
  EXPECT_EQ(live.backend.kind, BackendKind::kLive);
  EXPECT_EQ(live.backend.live.franka.robot_ip, "172.16.0.2");
  EXPECT_TRUE(live.backend.live.dry_run) << "dry run unless asked otherwise";
  EXPECT_EQ(live.backend.live.realsense.fps, 60);
  EXPECT_EQ(live.backend.live.watchdog.max_frame_age_s, 0.1);
  // selecting live without the libraries: the runner's first check says how to enable them
  if (!hw::RealSenseBuiltIn() || !hw::FrankaBuiltIn()) {
    EXPECT_TRUE(ThrowsWithMessage<std::runtime_error>(
        [&] { hw::RequireLiveBackend(live.backend.live.camera, live.backend.live.robot); },
        {"docs/hardware.md"}));
  }
}

TEST_F(TrackCliTest, ScenarioBackendErrorsNameTheKey) {
  EXPECT_NE(ErrorOf("backend: cloud\n").find("backend.yaml:1:10: backend: unknown backend 'cloud' (known: twin, "
                                             "replay, live)"),
            std::string::npos)
      << ErrorOf("backend: cloud\n");
  EXPECT_NE(ErrorOf("backend: replay\n").find("needs a `replay` section"), std::string::npos);
  EXPECT_NE(ErrorOf("replay: {path: x}\n").find("backend.yaml:1:9: replay: only `backend: replay`"), std::string::npos)
      << ErrorOf("replay: {path: x}\n");
  EXPECT_NE(ErrorOf("backend: replay\nreplay: {path: /nonexistent/rec}\n").find("cannot find recording folder"),
            std::string::npos);
  EXPECT_NE(ErrorOf("backend: replay\nreplay: {path: " + dir_.string() + "}\n").find("is not a recording"),
            std::string::npos);
  EXPECT_NE(ErrorOf("backend: replay\nreplay: {path: " + (dir_ / "rec").string() + ", rate: slow}\n")
                .find("unknown replay rate 'slow'"),
            std::string::npos);
  EXPECT_NE(ErrorOf("backend: live\nlive: {dry_run: true}\n").find("missing key 'robot_ip'"), std::string::npos);
  EXPECT_NE(ErrorOf("backend: live\nlive: {robot_ip: 1.2.3.4, camera: kinect}\n").find("unknown camera 'kinect'"),
            std::string::npos);
  EXPECT_NE(ErrorOf("backend: live\nlive: {robot_ip: 1.2.3.4, dry_run: yes}\n").find("live.dry_run"),
            std::string::npos);
}

}  // namespace
}  // namespace vfas::app
