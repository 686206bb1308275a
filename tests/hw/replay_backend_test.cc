#include "hw/replay_backend.h"

#include <gtest/gtest.h>

#include "tests/hw/recording_test_util.h"

namespace vfas::hw {
namespace {

using test::RandomFrame;
using test::ScratchDir;

core::CameraIntrinsics SmallCamera() { return core::CameraIntrinsics{32, 24, 30.0, 30.0, 16.0, 12.0}; }

// A recording of `n` frames at 10 Hz from t = 5 s, joint states at 100 Hz, q1 = t.
void MakeRecording(const std::filesystem::path& dir, int n) {
  RecordingWriter writer(dir, SmallCamera(), {});
  for (int i = 0; i < n * 10; ++i) {
    const double t = 5.0 + 0.01 * i;
    if (i % 10 == 0) writer.WriteFrame(RandomFrame(SmallCamera(), t, static_cast<std::uint64_t>(i)));
    core::JointState s;
    s.timestamp_s = t;
    s.q = Eigen::VectorXd::Constant(7, t);
    s.qd = Eigen::VectorXd::Ones(7);
    s.tau = Eigen::VectorXd::Zero(7);
    writer.WriteJointState(s, 0.01 * i);
  }
}

// A clock that only moves when told to, or when someone sleeps on it.
struct FakeClock {
  double now_s = 100.0;
  std::vector<double> sleeps;
  ReplayClock Clock() {
    return {[this] { return now_s; }, [this](double until_s) {
              sleeps.push_back(until_s);
              if (until_s > now_s) now_s = until_s;
            }};
  }
};

TEST(ReplaySourceTest, FastDeliversEveryFrameInOrderThenNothing) {
  const ScratchDir dir("fast");
  MakeRecording(dir.path(), 5);
  const RecordingReader reader(dir.path());
  FakeClock clock;
  ReplaySource source(reader, ReplayRate::kFast, clock.Clock());
  for (int i = 0; i < 5; ++i) {
    const auto frame = source.Next();
    ASSERT_TRUE(frame);
    EXPECT_NEAR(frame->timestamp_s, 5.0 + 0.1 * i, 1e-9);
    EXPECT_NEAR(source.recording_time_s(), 5.0 + 0.1 * i, 1e-9);
  }
  EXPECT_TRUE(source.finished());
  EXPECT_FALSE(source.Next());
  EXPECT_TRUE(clock.sleeps.empty());
  EXPECT_EQ(source.frames_delivered(), 5);
}

TEST(ReplaySourceTest, RecordedRateWaitsForEachFrameAndSkipsWhenTheCallerIsLate) {
  const ScratchDir dir("paced");
  MakeRecording(dir.path(), 6);
  const RecordingReader reader(dir.path());
  FakeClock clock;
  ReplaySource source(reader, ReplayRate::kRecorded, clock.Clock());
  EXPECT_NEAR(source.Next()->timestamp_s, 5.0, 1e-9);  // at once
  EXPECT_TRUE(clock.sleeps.empty());
  EXPECT_NEAR(source.Next()->timestamp_s, 5.1, 1e-9);  // waited 0.1 s
  ASSERT_EQ(clock.sleeps.size(), 1u);
  EXPECT_NEAR(clock.sleeps[0], 100.1, 1e-9);
  clock.now_s += 0.25;  // the caller took 250 ms: frames 2 and 3 are due, 2 is dropped
  EXPECT_NEAR(source.Next()->timestamp_s, 5.3, 1e-9);
  EXPECT_EQ(source.frames_skipped(), 1);
  EXPECT_NEAR(source.recording_time_s(), 5.35, 1e-9);
  EXPECT_NEAR(source.Next()->timestamp_s, 5.4, 1e-9);
  EXPECT_NEAR(clock.now_s, 100.4, 1e-9);
  EXPECT_TRUE(source.Next());
  EXPECT_FALSE(source.Next());
}

TEST(ReplayRobotPortTest, ReportsTheRecordedStateAndExecutesNothing) {
  const ScratchDir dir("robot");
  MakeRecording(dir.path(), 3);
  const RecordingReader reader(dir.path());
  FakeClock clock;
  ReplaySource source(reader, ReplayRate::kFast, clock.Clock());
  ReplayRobotPort robot(reader, source);
  ReplayGripperPort gripper(reader, source);
  EXPECT_EQ(robot.num_joints(), 7);
  source.Next();
  source.Next();
  const core::JointState s = robot.ReadState();
  EXPECT_NEAR(s.q[3], 5.1, 1e-9);
  EXPECT_NEAR(gripper.ReadState().width_m, 0.1, 1e-9);
  robot.CommandJointPositions(Eigen::VectorXd::Zero(7));
  EXPECT_NEAR(robot.ReadState().q[3], 5.1, 1e-9);  // commands change nothing
  ASSERT_TRUE(robot.last_position_command());
  EXPECT_EQ(robot.commands_received(), 1);
  EXPECT_THROW(robot.CommandJointPositions(Eigen::VectorXd::Zero(6)), std::invalid_argument);
  EXPECT_THROW(robot.CommandJointVelocities(Eigen::VectorXd::Constant(7, NAN)), std::invalid_argument);
  gripper.Grasp(0.05, 20.0);
  EXPECT_EQ(gripper.commands_received(), 1);
}

TEST(ReplayRobotPortTest, NeedsJointStates) {
  const ScratchDir dir("nojoints");
  {
    RecordingWriter writer(dir.path(), SmallCamera(), {});
    writer.WriteFrame(RandomFrame(SmallCamera(), 0.0, 1));
  }
  const RecordingReader reader(dir.path());
  ReplaySource source(reader, ReplayRate::kFast);
  EXPECT_THROW(ReplayRobotPort(reader, source), RecordingError);
}

TEST(ReplayRateTest, Names) {
  EXPECT_EQ(ParseReplayRate("fast"), ReplayRate::kFast);
  EXPECT_EQ(ParseReplayRate(ReplayRateName(ReplayRate::kRecorded)), ReplayRate::kRecorded);
  EXPECT_THROW(ParseReplayRate("slow"), std::invalid_argument);
}

}  // namespace
}  // namespace vfas::hw
