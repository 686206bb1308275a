#include "twin/mirror_robot.h"

#include <cmath>

#include <gtest/gtest.h>

#include "tests/support/expect_throw.h"
#include "twin/twin_scene.h"

namespace vfas::twin {
namespace {

using vfas::test::ThrowsWithMessage;

// A "real" robot (a twin of its own, driven through its port under physics) and the mirror.
class MirrorRobotTest : public ::testing::Test {
 protected:
  // the real robot has run one physics step, so that its measured torques exist
  MirrorRobotTest() : real_({}, {}, {}, {}), mirror_scene_({}, {}, {}, {}) { real_.world().Step(); }
  TwinScene real_;
  TwinScene mirror_scene_;
};

TEST_F(MirrorRobotTest, FollowsTheMeasuredJointsAndStaysThereWhenTheWorldSteps) {
  MirrorRobot mirror(mirror_scene_.world(), mirror_scene_.robot());
  SimRobot& real = real_.robot();
  const Eigen::VectorXd q0 = real.q();
  for (int i = 0; i < 400; ++i) {
    Eigen::VectorXd target = q0;
    target[0] += 0.3 * std::sin(0.01 * i);
    target[3] += 0.2 * (1.0 - std::cos(0.01 * i));
    real.CommandJointPositions(target);
    if (i == 10) real.gripper().Move(0.03, 0.2);
    real_.world().Step();
    mirror.Follow(real, &real.gripper());
    mirror_scene_.world().Step();  // the mirror's world steps too: the arm must not move by itself
    if (i % 50 != 49) continue;
    for (const char* link : {"panda_link3", "panda_hand_tcp", "camera_optical_frame"}) {
      const Eigen::Isometry3d a = real.T_base_link(link);
      const Eigen::Isometry3d b = mirror_scene_.robot().T_base_link(link);
      EXPECT_LT((a.translation() - b.translation()).norm(), 1e-9) << link << " at step " << i;
      EXPECT_TRUE(a.linear().isApprox(b.linear(), 1e-9)) << link << " at step " << i;
    }
    // the fingers follow the measured width, split evenly (the real ones differ by < 1 µm)
    const Eigen::Vector3d finger_a = real.T_base_link("panda_leftfinger").translation();
    const Eigen::Vector3d finger_b = mirror_scene_.robot().T_base_link("panda_leftfinger").translation();
    EXPECT_LT((finger_a - finger_b).norm(), 1e-6) << "step " << i;
    EXPECT_LT((mirror_scene_.robot().q() - real.q()).norm(), 1e-12);
    EXPECT_NEAR(mirror.gripper_width_m(), real.gripper().ReadState().width_m, 1e-12);
  }
  // the measured velocities are kept, the twin's own read zero
  EXPECT_GT(mirror.measured().qd.norm(), 0.0);
  EXPECT_LT(mirror_scene_.robot().ReadState().qd.norm(), 1e-6);
  EXPECT_NEAR(mirror.gripper_width_m(), 0.03, 2e-3);
}

TEST_F(MirrorRobotTest, ClampsEncoderNoiseAtALimitAndRefusesMore) {
  MirrorRobot mirror(mirror_scene_.world(), mirror_scene_.robot());
  const std::vector<JointLimits> limits = mirror_scene_.robot().arm_limits();
  core::JointState s = real_.robot().ReadState();
  s.q[3] = limits[3].upper + 0.004;
  mirror.Follow(s);
  EXPECT_EQ(mirror.clamped_joints(), 1);
  EXPECT_DOUBLE_EQ(mirror_scene_.robot().q()[3], limits[3].upper);
  s.q[3] = limits[3].upper + 0.05;
  EXPECT_TRUE(ThrowsWithMessage<std::invalid_argument>([&] { mirror.Follow(s); }, {"panda_joint4"}));
  s.q.conservativeResize(6);
  EXPECT_THROW(mirror.Follow(s), std::invalid_argument);
  EXPECT_THROW(mirror.Follow(real_.robot().ReadState(), 0.5), std::invalid_argument);  // wider than the hand
  EXPECT_THROW(MirrorRobot(mirror_scene_.world(), mirror_scene_.robot(), MirrorConfig{-1.0}), std::invalid_argument);
}

}  // namespace
}  // namespace vfas::twin
