// A recording made without our writer, as a user brings one from another camera: TUM layout
// written by hand with OpenCV, a 424 x 240 camera with its own intrinsics, depth in millimetres
// (scale 1000), epoch timestamps with depth 4 ms after colour, and either no extrinsics (a
// static camera at the origin) or a motion-capture style trajectory at another rate named in
// camera.yaml. It replays, and the tracker tracks the box in it.

#include <cmath>
#include <cstdio>
#include <numbers>
#include <string>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "core/geometric_evaluator.h"
#include "core/grasp_scoring.h"
#include "core/vfas_tracker.h"
#include "hw/replay_backend.h"
#include "tests/core/synthetic_scene.h"
#include "tests/hw/recording_test_util.h"

namespace vfas::hw {
namespace {

namespace fs = std::filesystem;
using core::synthetic::Pose;
using core::synthetic::TabletopScene;
using test::ScratchDir;
using test::WriteText;

constexpr double kDeg = std::numbers::pi / 180.0;
constexpr double kT0 = 1305031102.175304;  // a TUM-like epoch timestamp, s
constexpr int kFrames = 24;

// Not our camera: 424 x 240, fx != fy, principal point off centre (about 69° x 43°).
core::CameraIntrinsics OtherCamera() { return core::CameraIntrinsics{424, 240, 308.5, 306.25, 209.75, 121.5}; }

std::string Stamp(double t) {
  char buffer[32];
  std::snprintf(buffer, sizeof(buffer), "%.6f", t);
  return buffer;
}

// Writes the hand-made recording of the tabletop box seen by OtherCamera() at the pre-grasp of
// the box's best grasp. `T_base_camera` is the true camera pose in the table frame.
void WriteForeignRecording(const fs::path& dir, const TabletopScene& scene, const Eigen::Isometry3d& T_base_camera) {
  fs::create_directories(dir / "rgb");
  fs::create_directories(dir / "depth");
  std::string rgb = "# color images\n# file: 'another_camera.bag'\n# timestamp filename\n";
  std::string depth = "# depth maps\n# file: 'another_camera.bag'\n# timestamp filename\n";
  for (int i = 0; i < kFrames; ++i) {
    const double t = kT0 + i / 15.0;
    const core::RgbdFrame f = core::synthetic::RenderFrame(OtherCamera(), T_base_camera, {scene.box}, scene.table_z_m,
                                                           t, 0.0005, 40 + static_cast<std::uint64_t>(i));
    cv::Mat bgr, mm;
    cv::cvtColor(f.color, bgr, cv::COLOR_RGB2BGR);
    f.depth.convertTo(mm, CV_16UC1, 1000.0);  // millimetres, the way many drivers write them
    const std::string tc = Stamp(t), td = Stamp(t + 0.004);
    ASSERT_TRUE(cv::imwrite((dir / "rgb" / (tc + ".png")).string(), bgr));
    ASSERT_TRUE(cv::imwrite((dir / "depth" / (td + ".png")).string(), mm));
    rgb += tc + " rgb/" + tc + ".png\n";
    depth += td + " depth/" + td + ".png\n";
  }
  WriteText(dir / "rgb.txt", rgb);
  WriteText(dir / "depth.txt", depth);
  const core::CameraIntrinsics k = OtherCamera();
  WriteText(dir / "camera.yaml", "# another camera\nwidth: 424\nheight: 240\nfx: " + std::to_string(k.fx) +
                                     "\nfy: " + std::to_string(k.fy) + "\ncx: " + std::to_string(k.cx) +
                                     "\ncy: " + std::to_string(k.cy) + "\ndepth_scale: 1000  # mm\n");
}

double PositionError(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b) {
  return (a.translation() - b.translation()).norm();
}

// Tracks through the whole recording from `T_seed`, the goal fed back as the seed; returns the
// last goal. Every step must be valid.
Eigen::Isometry3d Track(const RecordingReader& reader, Eigen::Isometry3d T_seed, std::uint64_t seed) {
  core::GeometricEvaluator evaluator;
  core::VfasTrackerConfig config;
  config.seed = seed;
  core::VfasTracker tracker(config, evaluator);
  ReplaySource source(reader, ReplayRate::kFast);
  int steps = 0;
  while (const auto frame = source.Next()) {
    const core::VfasStepResult& r = tracker.Step(*frame, T_seed);
    EXPECT_TRUE(r.valid()) << core::ToString(r.status) << " at frame " << steps;
    T_seed = r.T_base_grasp;
    ++steps;
  }
  EXPECT_EQ(steps, kFrames);
  return T_seed;
}

TEST(ForeignRecordingTest, StaticCameraAtTheOriginReplaysAndTracks) {
  const ScratchDir dir("foreign_static");
  const TabletopScene scene;
  const Eigen::Isometry3d T_table_camera = TabletopScene::CameraAtPreGrasp(scene.T_base_best);
  WriteForeignRecording(dir.path(), scene, T_table_camera);

  const RecordingReader reader(dir.path());
  ASSERT_EQ(reader.num_frames(), kFrames);
  EXPECT_EQ(reader.stats().unpaired_rgb, 0);
  EXPECT_FALSE(reader.stats().has_poses);
  const core::RgbdFrame first = reader.ReadFrame(0);
  EXPECT_EQ(first.depth.cols, 424);
  EXPECT_EQ(first.depth.rows, 240);
  EXPECT_EQ(first.intrinsics.fx, 308.5);
  EXPECT_TRUE(first.T_base_camera.isApprox(Eigen::Isometry3d::Identity()));
  EXPECT_NEAR(first.timestamp_s, kT0, 1e-6);
  // millimetres read back as metres: the box top is about 0.1 m in front
  const float centre = first.depth.at<float>(120, 210);
  EXPECT_GT(centre, 0.05f);
  EXPECT_LT(centre, 0.3f);
  EXPECT_NEAR(centre * 1000.0, std::round(centre * 1000.0), 1e-3);  // whole millimetres

  // without extrinsics the base frame is the camera's: the box's best grasp, seen from there
  const Eigen::Isometry3d T_camera_best = T_table_camera.inverse() * scene.T_base_best;
  for (std::uint64_t draw = 0; draw < 3; ++draw) {
    const Eigen::Vector3d offset = 0.015 * Eigen::Vector3d(std::cos(2.1 * draw), std::sin(2.1 * draw), 0.4).normalized();
    const Eigen::Isometry3d T_seed = T_camera_best * Pose(offset, 4.0 * kDeg, Eigen::Vector3d(1.0, 0.0, 1.0));
    const Eigen::Isometry3d T_end = Track(reader, T_seed, 7 + draw);
    EXPECT_LT(PositionError(T_end, T_camera_best), 0.008) << "offset " << draw;
    EXPECT_LT(core::RotationDistance(T_end.linear(), T_camera_best.linear()), 6.0 * kDeg) << "offset " << draw;
    EXPECT_LT(PositionError(T_end, T_camera_best), PositionError(T_seed, T_camera_best)) << "offset " << draw;
  }
}

TEST(ForeignRecordingTest, PosesFromATrajectoryFileAtAnotherRate) {
  const ScratchDir dir("foreign_poses");
  const TabletopScene scene;
  const Eigen::Isometry3d T_table_camera = TabletopScene::CameraAtPreGrasp(scene.T_base_best);
  WriteForeignRecording(dir.path(), scene, T_table_camera);
  // a 100 Hz "motion capture" trajectory of the (static) camera in the table frame, starting
  // 30 ms before the first image and named in camera.yaml
  const Eigen::Quaterniond q(T_table_camera.linear());
  const Eigen::Vector3d p = T_table_camera.translation();
  std::string trajectory = "# ground truth trajectory\n# timestamp tx ty tz qx qy qz qw\n";
  char line[256];
  for (int j = 0; j < 2 + kFrames * 100 / 15; ++j) {
    std::snprintf(line, sizeof(line), "%.4f %.9f %.9f %.9f %.12f %.12f %.12f %.12f\n", kT0 - 0.03 + 0.01 * j, p.x(),
                  p.y(), p.z(), q.x(), q.y(), q.z(), q.w());
    trajectory += line;
  }
  WriteText(dir.path() / "groundtruth.txt", trajectory);
  std::ifstream in(dir.path() / "camera.yaml");
  const std::string yaml((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  WriteText(dir.path() / "camera.yaml", yaml + "poses: groundtruth.txt\n");

  const RecordingReader reader(dir.path());
  EXPECT_TRUE(reader.stats().has_poses);
  ASSERT_EQ(reader.num_frames(), kFrames);
  EXPECT_TRUE(reader.ReadFrame(5).T_base_camera.isApprox(T_table_camera, 1e-7));
  // now the base frame is the table's, and so is the grasp
  const Eigen::Isometry3d T_seed = scene.T_base_best * Pose({0.012, -0.008, 0.004}, 4.0 * kDeg, {0.0, 1.0, 1.0});
  const Eigen::Isometry3d T_end = Track(reader, T_seed, 3);
  EXPECT_LT(PositionError(T_end, scene.T_base_best), 0.008);
  EXPECT_LT(core::RotationDistance(T_end.linear(), scene.T_base_best.linear()), 6.0 * kDeg);
}

}  // namespace
}  // namespace vfas::hw
