// Records a twin episode and replays it: the tracker's output on the replay is bit-identical to
// its output in the live run.
//
// The honest part is the depth: a 16-bit PNG cannot hold the twin's float depth, so the live
// run feeds the tracker what the recording will give back (hw::QuantizeFrame: depth to
// 1/depth_scale m, time to the microsecond, the pose through its quaternion), the way a real
// camera's driver hands out quantised depth too. The episode itself is the real thing: the twin
// steps physics at 1 kHz, the robot follows a scripted joint motion under its PD control while
// the wrist camera renders at its frame rate, and the tracker runs on each frame as it arrives,
// its goal fed back as the next seed. (The scripted motion does not depend on the tracker, as
// under a fixed latency, so the replay sees the same frames.)

#include <cmath>
#include <vector>

#include <gtest/gtest.h>

#include "core/geometric_evaluator.h"
#include "core/vfas_tracker.h"
#include "hw/replay_backend.h"
#include "hw/tum_recording.h"
#include "tests/hw/recording_test_util.h"
#include "twin/sim_camera.h"
#include "twin/twin_scene.h"

namespace vfas::hw {
namespace {

using test::ScratchDir;

constexpr double kDepthScale = 10000.0;

// Every field of a step result but its wall-clock timings.
void ExpectIdentical(const core::VfasStepResult& a, const core::VfasStepResult& b, int step) {
  SCOPED_TRACE("step " + std::to_string(step));
  EXPECT_EQ(a.status, b.status);
  EXPECT_TRUE(a.T_base_grasp.matrix() == b.T_base_grasp.matrix());
  EXPECT_TRUE(a.T_base_grasp_raw.matrix() == b.T_base_grasp_raw.matrix());
  EXPECT_TRUE(a.T_base_seed.matrix() == b.T_base_seed.matrix());
  EXPECT_EQ(a.score, b.score);
  EXPECT_EQ(a.quality_mean, b.quality_mean);
  EXPECT_EQ(a.quality_spread, b.quality_spread);
  EXPECT_EQ(a.region_scale, b.region_scale);
  EXPECT_EQ(a.num_draws, b.num_draws);
  EXPECT_EQ(a.motion.valid, b.motion.valid);
  EXPECT_TRUE(a.motion.v_base_mps == b.motion.v_base_mps);
  EXPECT_EQ(a.motion.num_points, b.motion.num_points);
  EXPECT_EQ(a.motion.dt_s, b.motion.dt_s);
  EXPECT_TRUE(a.seed_shift_m == b.seed_shift_m);
  EXPECT_EQ(a.depth_stride, b.depth_stride);
  EXPECT_EQ(a.num_scene_points, b.num_scene_points);
  EXPECT_EQ(a.num_crop_points, b.num_crop_points);
  EXPECT_EQ(a.best_index, b.best_index);
  EXPECT_EQ(a.timestamp_s, b.timestamp_s);
  ASSERT_EQ(a.candidates.size(), b.candidates.size());
  for (std::size_t i = 0; i < a.candidates.size(); ++i) {
    EXPECT_TRUE(a.candidates[i].T_base_grasp.matrix() == b.candidates[i].T_base_grasp.matrix()) << "candidate " << i;
    EXPECT_EQ(a.candidates[i].score.score, b.candidates[i].score.score) << "candidate " << i;
  }
}

TEST(RecordReplayTwinTest, TrackerOutputOnTheReplayIsIdenticalToTheLiveRun) {
  const ScratchDir dir("twin");
  // a can on the table below the wrist camera of the ready pose
  twin::ObjectConfig can;
  can.name = "can";
  can.model = "can";
  can.T_world_object.translation() = Eigen::Vector3d(0.42, 0.0, 0.0);
  twin::TwinScene scene({}, {}, {}, {can});
  twin::SimWorld& world = scene.world();
  twin::SimRobot& robot = scene.robot();
  twin::SceneRenderer renderer(world, {});
  twin::WristCameraConfig camera_config;
  camera_config.width = 320;
  camera_config.height = 240;
  camera_config.fps = 15.0;
  camera_config.max_range_m = 1.0;
  twin::SimWristCamera camera(renderer, world, robot, camera_config, 5);

  // the seed: a top-down grasp 2 cm below the can's top, closing along y
  Eigen::Isometry3d T_seed = Eigen::Isometry3d::Identity();
  T_seed.linear().col(0) = Eigen::Vector3d(-1.0, 0.0, 0.0);
  T_seed.linear().col(1) = Eigen::Vector3d(0.0, 1.0, 0.0);
  T_seed.linear().col(2) = Eigen::Vector3d(0.0, 0.0, -1.0);
  T_seed.translation() = Eigen::Vector3d(0.43, 0.01, 0.085);
  T_seed = robot.T_world_base().inverse() * T_seed;

  core::GeometricEvaluator evaluator;
  core::VfasTrackerConfig tracker_config;
  tracker_config.seed = 11;

  // (live) physics at 1 kHz, scripted motion, frames recorded and tracked as they come
  const Eigen::VectorXd q0 = robot.q();
  Eigen::VectorXd dq = Eigen::VectorXd::Zero(q0.size());
  dq[0] = 0.12;  // base yaw, rad over the episode
  dq[3] = 0.08;  // elbow
  std::vector<core::VfasStepResult> live;
  std::vector<core::RgbdFrame> live_frames;  // what the live tracker saw
  std::vector<core::JointState> states_at_frames;
  {
    RecordingWriterConfig writer_config;
    writer_config.depth_scale = kDepthScale;
    RecordingWriter writer(dir.path() / "rec", camera.intrinsics(), writer_config);
    core::VfasTracker tracker(tracker_config, evaluator);
    Eigen::Isometry3d seed = T_seed;
    const int steps = 1000;
    for (int i = 0; i < steps; ++i) {
      const double s = 0.5 - 0.5 * std::cos(M_PI * std::min(1.0, world.time_s() / 0.9));
      robot.CommandJointPositions(q0 + s * dq);
      world.Step();
      writer.WriteJointState(robot.ReadState(), robot.gripper().ReadState().width_m);  // 1 kHz, as libfranka's
      if (const auto frame = camera.Next()) {
        writer.WriteFrame(*frame);
        states_at_frames.push_back(robot.ReadState());
        live_frames.push_back(QuantizeFrame(*frame, kDepthScale));
        const core::VfasStepResult& r = tracker.Step(live_frames.back(), seed);
        live.push_back(r);
        if (r.valid()) seed = r.T_base_grasp;
      }
    }
  }
  ASSERT_GE(live.size(), 14u);
  int valid = 0;
  for (const auto& r : live) valid += r.valid();
  EXPECT_GE(valid, static_cast<int>(live.size()) - 2) << "the can stays in view and is tracked";

  // (replay) the same tracker configuration on the recording, as fast as possible
  const RecordingReader reader(dir.path() / "rec");
  ASSERT_EQ(reader.num_frames(), static_cast<int>(live.size()));
  ReplaySource source(reader, ReplayRate::kFast);
  ReplayRobotPort replay_robot(reader, source);
  core::VfasTracker tracker(tracker_config, evaluator);
  Eigen::Isometry3d seed = T_seed;
  int step = 0;
  while (const auto frame = source.Next()) {
    // the replayed frame is the one the live tracker saw, byte for byte
    const core::RgbdFrame& seen = live_frames[static_cast<std::size_t>(step)];
    EXPECT_TRUE(test::SameImage(frame->color, seen.color)) << "step " << step;
    EXPECT_TRUE(test::SameImage(frame->depth, seen.depth)) << "step " << step;
    EXPECT_TRUE(frame->T_base_camera.matrix() == seen.T_base_camera.matrix()) << "step " << step;
    EXPECT_EQ(frame->timestamp_s, seen.timestamp_s) << "step " << step;
    const core::VfasStepResult& r = tracker.Step(*frame, seed);
    ExpectIdentical(live[static_cast<std::size_t>(step)], r, step);
    if (r.valid()) seed = r.T_base_grasp;
    // the robot's state at each frame is in the recording too
    const core::JointState& expected = states_at_frames[static_cast<std::size_t>(step)];
    EXPECT_LT((replay_robot.ReadState().q - expected.q).norm(), 1e-12) << "step " << step;
    ++step;
  }
  EXPECT_EQ(step, static_cast<int>(live.size()));
}

}  // namespace
}  // namespace vfas::hw
