#include "twin/sim_robot.h"

#include <random>

#include <algorithm>
#include <cmath>
#include <BulletDynamics/Dynamics/btRigidBody.h>
#include <gtest/gtest.h>

#include "tests/support/expect_throw.h"
#include "tests/twin/panda_test_util.h"

#include "tests/twin/panda_reference.h"
#include "twin/sim_world.h"
#include "twin/twin_scene.h"

namespace vfas::twin {
namespace {

using Vector7d = Eigen::Matrix<double, 7, 1>;

using test::NoTable;
using test::PitchIk;
using test::ThrowsWithMessage;
const Vector7d kReady = test::kPandaReady;


// Lifts the TCP from T_tcp 20 cm straight up in 2 s (minimum jerk), IK on `kinematics`.
void LiftTcp(SimRobot& kinematics, const Eigen::Isometry3d& T_tcp, SimRobot& robot, SimWorld& world) {
  const Vector7d q_start = robot.q();
  const Vector7d q_lifted = PitchIk(kinematics, q_start, T_tcp.translation() + Eigen::Vector3d(0, 0, 0.2));
  for (int step = 0; step <= 2000; ++step) {
    const double s = step / 2000.0;
    robot.CommandJointPositions(q_start + (3 * s * s - 2 * s * s * s) * (q_lifted - q_start));
    world.Step();
  }
}

double RotationError(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b) {
  return Eigen::AngleAxisd(a.rotation().transpose() * b.rotation()).angle();
}

// a 4 x 5 x 6 cm box, its 5 cm across the fingers of a hand at T_tcp, its centre 1 cm above the
// TCP (the finger pads span the 4.5 cm above it), on a small pedestal
struct BoxOnAPedestal {
  Eigen::Vector3d half;
  TableConfig pedestal;
  ObjectModel box;
  Eigen::Isometry3d T_world_box;
};

BoxOnAPedestal BoxBetweenTheFingers(const Eigen::Isometry3d& T_tcp) {
  BoxOnAPedestal s;
  s.half = {0.02, 0.025, 0.03};
  const Eigen::Vector3d y_closing = T_tcp.linear().col(1);
  s.T_world_box = Eigen::Isometry3d::Identity();
  s.T_world_box.linear().col(2) = Eigen::Vector3d::UnitZ();
  s.T_world_box.linear().col(1) = Eigen::Vector3d(y_closing.x(), y_closing.y(), 0).normalized();
  s.T_world_box.linear().col(0) = s.T_world_box.linear().col(1).cross(Eigen::Vector3d::UnitZ());
  s.T_world_box.translation() = T_tcp.translation() + Eigen::Vector3d(0, 0, 0.01);
  s.pedestal.size_m = {0.12, 0.12, 0.05};
  s.pedestal.top_center_m = s.T_world_box.translation() - Eigen::Vector3d(0, 0, s.half.z());
  s.box.name = "box";
  s.box.collision = {Shape::Box(s.half, Eigen::Isometry3d::Identity())};
  s.box.visual = s.box.collision;
  s.box.mass_kg = 0.3;
  s.box.friction = 0.8;
  return s;
}

TEST(SimRobotTest, ForwardKinematicsMatchesThePublishedChain) {
  TwinScene scene({}, {}, NoTable(), {});
  SimRobot& robot = scene.robot();
  ASSERT_EQ(robot.num_joints(), 7);
  std::mt19937 rng(42);
  for (int trial = 0; trial < 50; ++trial) {
    Vector7d q;
    for (int i = 0; i < 7; ++i) {
      std::uniform_real_distribution<double> u(test::kPandaQMin[i], test::kPandaQMax[i]);
      q[i] = u(rng);
    }
    robot.ResetState(q, 0.04);
    const test::PandaReferencePoses ref = test::CalcPandaReferencePoses(q);
    for (int i = 0; i < 7; ++i) {
      const Eigen::Isometry3d T = robot.T_base_link("panda_link" + std::to_string(i + 1));
      EXPECT_LT((T.translation() - ref.T_base_link[i].translation()).norm(), 1e-6) << "link " << i + 1;
      EXPECT_LT(RotationError(T, ref.T_base_link[i]), 1e-6) << "link " << i + 1;
    }
    const Eigen::Isometry3d T_tcp = robot.T_base_link("panda_hand_tcp");
    EXPECT_LT((T_tcp.translation() - ref.T_base_tcp.translation()).norm(), 1e-6) << "trial " << trial;
    EXPECT_LT(RotationError(T_tcp, ref.T_base_tcp), 1e-6) << "trial " << trial;
  }
}

TEST(SimRobotTest, BaseFrameFollowsTheConfiguredBasePose) {
  RobotConfig config;
  config.T_world_base.translation() = Eigen::Vector3d(0.61, -0.50, 0.875);
  config.T_world_base.linear() = Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  TwinScene scene({}, config, NoTable(), {});
  const test::PandaReferencePoses ref = test::CalcPandaReferencePoses(kReady);
  const Eigen::Isometry3d expected = config.T_world_base * ref.T_base_tcp;
  EXPECT_LT((scene.robot().T_world_link("panda_hand_tcp").translation() - expected.translation()).norm(), 1e-6);
}

TEST(SimRobotTest, JointLimitsHoldUnderAggressiveTargets) {
  TwinScene scene({}, {}, NoTable(), {});
  SimRobot& robot = scene.robot();
  const std::vector<JointLimits> limits = robot.arm_limits();
  Vector7d q_far_high, q_far_low;
  for (int i = 0; i < 7; ++i) {
    q_far_high[i] = test::kPandaQMax[i] + 1.0;  // beyond the limit: clamped
    q_far_low[i] = test::kPandaQMin[i] - 1.0;
  }
  Vector7d max_speed = Vector7d::Zero();
  Vector7d q_min_seen = kReady, q_max_seen = kReady;
  for (const Vector7d& target : {q_far_high, q_far_low, Vector7d(kReady)}) {
    robot.CommandJointPositions(target);
    for (int step = 0; step < 4000; ++step) {
      scene.world().Step();
      const core::JointState s = robot.ReadState();
      max_speed = max_speed.cwiseMax(s.qd.cwiseAbs());
      q_min_seen = q_min_seen.cwiseMin(s.q);
      q_max_seen = q_max_seen.cwiseMax(s.q);
    }
  }
  for (int i = 0; i < 7; ++i) {
    EXPECT_LE(max_speed[i], test::kPandaQdMax[i] * 1.02) << "joint " << i + 1;
    EXPECT_GT(max_speed[i], test::kPandaQdMax[i] * 0.5) << "joint " << i + 1 << " hardly moved";
    EXPECT_GE(q_min_seen[i], test::kPandaQMin[i] - 0.005) << "joint " << i + 1;
    EXPECT_LE(q_max_seen[i], test::kPandaQMax[i] + 0.005) << "joint " << i + 1;
    EXPECT_DOUBLE_EQ(limits[static_cast<size_t>(i)].upper, test::kPandaQMax[i]);
  }
  // and it settles back at the ready pose
  EXPECT_LT((robot.q() - kReady).cwiseAbs().maxCoeff(), 2e-3);
}

TEST(SimRobotTest, VelocityCommandsAreClampedAndStopAtTheLimits) {
  TwinScene scene({}, {}, NoTable(), {});
  SimRobot& robot = scene.robot();
  Vector7d qd = Vector7d::Zero();
  qd[0] = 100.0;  // far beyond 2.175 rad/s
  robot.CommandJointVelocities(qd);
  double max_speed = 0.0;
  for (int step = 0; step < 3000; ++step) {
    scene.world().Step();
    max_speed = std::max(max_speed, std::abs(robot.ReadState().qd[0]));
  }
  EXPECT_LE(max_speed, test::kPandaQdMax[0] * 1.02);
  EXPECT_NEAR(robot.q()[0], test::kPandaQMax[0], 0.01);
}

TEST(SimRobotTest, RejectsBadCommandsAndStates) {
  TwinScene scene({}, {}, NoTable(), {});
  SimRobot& robot = scene.robot();
  Vector7d bad = kReady;
  bad[3] = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(robot.CommandJointPositions(bad), std::invalid_argument);
  EXPECT_THROW(robot.CommandJointVelocities(Eigen::VectorXd::Zero(3)), std::invalid_argument);
  Vector7d outside = kReady;
  outside[3] = 0.5;  // joint 4 must stay below -0.0698
  EXPECT_TRUE(ThrowsWithMessage<std::invalid_argument>([&] { robot.ResetState(outside, 0.08); }, {"panda_joint4"}));
  EXPECT_THROW(robot.gripper().Move(std::numeric_limits<double>::infinity(), 0.1), std::invalid_argument);
}

TEST(SimRobotTest, MissingUrdfIsAClearError) {
  RobotConfig config;
  config.urdf_path = "/nonexistent/robot.urdf";
  EXPECT_TRUE(ThrowsWithMessage<std::runtime_error>(
      [&] { TwinScene scene({}, config, NoTable(), {}); },
      {"/nonexistent/robot.urdf"}));
}


TEST(SimRobotTest, GripperClosesOnABoxHoldsItThroughALiftAndDropsItWhenOpened) {
  // a kinematic copy of the arm for the test's IK
  TwinScene kinematics({}, {}, NoTable(), {});
  kinematics.robot().ResetState(kReady, 0.08);
  const Eigen::Isometry3d T_tcp = kinematics.robot().T_world_link("panda_hand_tcp");

  const auto [half, pedestal, box, T_world_box] = BoxBetweenTheFingers(T_tcp);
  TwinScene scene({}, {}, pedestal, {});
  SimWorld& world = scene.world();
  SimRobot& robot = scene.robot();
  SimObject& object = world.AddObject("box", box, T_world_box);
  // settle on the pedestal long enough to fall asleep: the closing fingers must wake it
  world.StepFor(2.5);
  const double z_rest = object.T_world_object().translation().z();
  EXPECT_NEAR(z_rest, T_world_box.translation().z(), 2e-3);

  robot.gripper().Grasp(0.1, 40.0);
  world.StepFor(0.8);
  core::GripperState g = robot.gripper().ReadState();
  EXPECT_TRUE(g.is_grasped);
  EXPECT_NEAR(g.width_m, 2.0 * half.y(), 2e-3);

  // lift 20 cm in 2 s
  LiftTcp(kinematics.robot(), T_tcp, robot, world);
  world.StepFor(0.5);
  const double z_lifted = object.T_world_object().translation().z();
  EXPECT_GT(z_lifted - z_rest, 0.19);
  g = robot.gripper().ReadState();
  EXPECT_TRUE(g.is_grasped);
  const Eigen::Vector3d p_tcp_box = robot.T_world_link("panda_hand_tcp").inverse() * object.T_world_object().translation();
  EXPECT_LT((p_tcp_box - Eigen::Vector3d(0, 0, -0.01)).norm(), 0.01) << p_tcp_box.transpose();

  // open: it falls back onto the pedestal
  robot.gripper().Move(0.08, 0.1);
  world.StepFor(1.0);
  EXPECT_LT(object.T_world_object().translation().z(), z_rest + 0.02);
  EXPECT_FALSE(robot.gripper().ReadState().is_grasped);
}

TEST(SimRobotTest, AGraspPressesWithTheCommandedForce) {
  // a Franka Hand's grasp closes at its speed until the fingers are blocked and then presses
  // with its force: each pad's normal force on a box held between them is the command, and the
  // box's weight and friction do not change that (a velocity motor pushing into the contact
  // settled at ~15 N whatever the command)
  TwinScene kinematics({}, {}, NoTable(), {});
  kinematics.robot().ResetState(kReady, 0.08);
  const Eigen::Isometry3d T_tcp = kinematics.robot().T_world_link("panda_hand_tcp");
  const auto [half, pedestal, box, T_world_box] = BoxBetweenTheFingers(T_tcp);

  for (const double force_n : {20.0, 40.0, 70.0}) {
    TwinScene scene({}, {}, pedestal, {});
    SimWorld& world = scene.world();
    SimRobot& robot = scene.robot();
    SimObject& object = world.AddObject("box", box, T_world_box);
    world.StepFor(0.5);
    robot.gripper().Grasp(0.1, force_n);
    world.StepFor(0.8);
    ASSERT_TRUE(robot.gripper().ReadState().is_grasped) << force_n << " N";
    for (int finger = 0; finger < 2; ++finger) {
      double impulse_ns = 0.0;
      for (const ContactPoint& c : world.Contacts(robot.finger_collider(finger), object.body(), 0.001)) {
        impulse_ns += c.impulse_ns;
      }
      EXPECT_NEAR(impulse_ns / world.time_step_s(), force_n, 0.1 * force_n) << "finger " << finger;
    }
    EXPECT_NEAR(robot.gripper().ReadState().width_m, 2.0 * half.y(), 2e-3) << force_n << " N";
  }
}

TEST(SimRobotTest, FingerPadsHoldABottleGraspedOffItsCentreLevel) {
  // a 0.5 kg bottle (r 3 cm, 20 cm long) lying across the fingers' approach, grasped 8 cm from
  // its centre: lifted, its weight turns it about the closing axis with 0.39 N m, which only the
  // pads' torsional friction resists (a point contact has none)
  TwinScene kinematics({}, {}, NoTable(), {});
  kinematics.robot().ResetState(kReady, 0.08);
  const Eigen::Isometry3d T_tcp = kinematics.robot().T_world_link("panda_hand_tcp");
  const Eigen::Vector3d y_closing = T_tcp.linear().col(1);
  const Eigen::Vector3d along = Eigen::Vector3d(y_closing.y(), -y_closing.x(), 0.0).normalized();
  const double radius = 0.03, length = 0.2, offset = 0.08;
  const Eigen::Vector3d p_world_bottle = T_tcp.translation() + Eigen::Vector3d(0, 0, 0.01) + offset * along;
  TableConfig pedestal;
  pedestal.size_m = {0.3, 0.3, 0.05};
  pedestal.top_center_m = p_world_bottle - Eigen::Vector3d(0, 0, radius);
  ObjectModel bottle;
  bottle.name = "bottle";
  bottle.collision = {Shape::Cylinder(radius, length, Eigen::Isometry3d::Identity())};
  bottle.visual = bottle.collision;
  bottle.mass_kg = 0.5;
  bottle.friction = 0.6;
  Eigen::Isometry3d T_world_bottle = Eigen::Isometry3d::Identity();
  T_world_bottle.linear().col(2) = along;  // the cylinder's axis
  T_world_bottle.linear().col(0) = Eigen::Vector3d::UnitZ();
  T_world_bottle.linear().col(1) = along.cross(Eigen::Vector3d::UnitZ()).normalized();
  T_world_bottle.translation() = p_world_bottle;
  ASSERT_NEAR(T_world_bottle.linear().determinant(), 1.0, 1e-9);

  TwinScene scene({}, {}, pedestal, {});
  SimWorld& world = scene.world();
  SimRobot& robot = scene.robot();
  SimObject& object = world.AddObject("bottle", bottle, T_world_bottle);
  world.StepFor(1.0);
  robot.gripper().Grasp(0.1, 40.0);
  world.StepFor(0.8);
  ASSERT_TRUE(robot.gripper().ReadState().is_grasped)
      << "width " << robot.gripper().ReadState().width_m << ", bottle at "
      << object.T_world_object().translation().transpose() << " (placed at " << p_world_bottle.transpose() << ")";
  const Eigen::Vector3d axis_grasped = object.T_world_object().linear().col(2);

  LiftTcp(kinematics.robot(), T_tcp, robot, world);
  world.StepFor(1.0);
  EXPECT_TRUE(robot.gripper().ReadState().is_grasped);
  EXPECT_GT(object.T_world_object().translation().z() - p_world_bottle.z(), 0.15) << "lifted";
  const double tilt_deg = std::acos(std::clamp(axis_grasped.dot(object.T_world_object().linear().col(2)), -1.0, 1.0)) * 180.0 / M_PI;
  EXPECT_LT(tilt_deg, 15.0) << "the bottle swung about the closing axis";
}

TEST(SimRobotTest, AGraspHoldsWhileTheObjectTurnsInTheFingers) {
  // the catalogue bowl pinched at its rim from straight down, the TCP 1.5 cm below the rim:
  // its 30° flared wall meets the pads at two edges, and lifted it turns about 30° in the
  // fingers until the wall lies flat against them; the fingers close on it as it turns. A
  // Franka Hand keeps reporting the grasp while the width stays in its epsilon band, and so
  // must the twin, or the state machine takes the turning for a drop
  TwinScene kinematics({}, {}, NoTable(), {});
  kinematics.robot().ResetState(kReady, 0.08);
  const Eigen::Isometry3d T_tcp = kinematics.robot().T_world_link("panda_hand_tcp");
  const Eigen::Vector3d y_closing = T_tcp.linear().col(1);
  const Eigen::Vector3d radial = Eigen::Vector3d(y_closing.x(), y_closing.y(), 0.0).normalized();
  const double rim_radius = 0.078, rim_height = 0.055;  // the rim's middle, as the tracker grasps it
  Eigen::Isometry3d T_world_bowl = Eigen::Isometry3d::Identity();
  T_world_bowl.translation() = T_tcp.translation() - rim_radius * radial - Eigen::Vector3d(0, 0, rim_height - 0.015);
  TableConfig pedestal;
  pedestal.size_m = {0.3, 0.3, 0.05};
  pedestal.top_center_m = T_world_bowl.translation();

  TwinScene scene({}, {}, pedestal, {});
  SimWorld& world = scene.world();
  SimRobot& robot = scene.robot();
  SimObject& bowl = world.AddObject("bowl", MakeCatalogObject("bowl"), T_world_bowl);
  world.StepFor(0.5);
  robot.gripper().Grasp(0.1, 40.0);
  world.StepFor(0.8);
  ASSERT_TRUE(robot.gripper().ReadState().is_grasped) << "width " << robot.gripper().ReadState().width_m;
  const double width_grasped = robot.gripper().ReadState().width_m;

  // lift 20 cm in 2 s: the grasp reported throughout, bar contacts that blink for a step or
  // two as the wall slides over the pads' edges (the state machine needs 0.2 s for a drop)
  const Vector7d q_start = robot.q();
  const Vector7d q_lifted = PitchIk(kinematics.robot(), q_start, T_tcp.translation() + Eigen::Vector3d(0, 0, 0.2));
  int run_not_grasped = 0, longest_not_grasped = 0;
  for (int step = 0; step <= 2000; ++step) {
    const double s = step / 2000.0;
    robot.CommandJointPositions(q_start + (3 * s * s - 2 * s * s * s) * (q_lifted - q_start));
    world.Step();
    run_not_grasped = robot.gripper().ReadState().is_grasped ? 0 : run_not_grasped + 1;
    longest_not_grasped = std::max(longest_not_grasped, run_not_grasped);
  }
  world.StepFor(0.5);
  EXPECT_LE(longest_not_grasped * world.time_step_s(), 0.01);
  EXPECT_TRUE(robot.gripper().ReadState().is_grasped);
  EXPECT_GT(bowl.T_world_object().translation().z() - T_world_bowl.translation().z(), 0.15) << "lifted";
  const double tilt_deg = std::acos(std::clamp(bowl.T_world_object().linear()(2, 2), -1.0, 1.0)) * 180.0 / M_PI;
  EXPECT_GT(tilt_deg, 20.0) << "the bowl turned in the fingers";
  EXPECT_LT(robot.gripper().ReadState().width_m, width_grasped - 0.003) << "the fingers closed as it turned";
}

TEST(SimRobotTest, GripperClosingOnNothingIsNotAGrasp) {
  TwinScene scene({}, {}, NoTable(), {});
  scene.robot().gripper().Grasp(0.1, 40.0);
  scene.world().StepFor(1.0);
  const core::GripperState g = scene.robot().gripper().ReadState();
  EXPECT_FALSE(g.is_grasped);
  EXPECT_LT(g.width_m, 0.003);  // closed, as far as the finger limits' solver rows converge
  // and done: fingers pressed against each other jitter, but the gripper has stopped (the
  // state machine then sees an empty grasp, not a close that never ends)
  EXPECT_FALSE(g.is_moving) << g.width_m;
  for (int i = 0; i < 200; ++i) {
    scene.world().Step();
    ASSERT_FALSE(scene.robot().gripper().ReadState().is_moving) << "step " << i << " width " << scene.robot().gripper().ReadState().width_m;
  }
}

TEST(SimRobotTest, SameCommandsGiveBitIdenticalStates) {
  auto run = []() {
    std::vector<ObjectConfig> objects(2);
    objects[0].name = "can";
    objects[0].model = "can";
    objects[0].T_world_object.translation() = Eigen::Vector3d(0.5, 0.1, 0.0);
    objects[1].name = "mug";
    objects[1].model = "mug";
    objects[1].T_world_object.translation() = Eigen::Vector3d(0.45, -0.15, 0.0);
    TwinScene scene({}, {}, {}, objects);
    Vector7d target = kReady;
    target[0] = 0.4;
    target[3] = -2.0;
    scene.robot().CommandJointPositions(target);
    scene.robot().gripper().Grasp(0.05, 30.0);
    scene.world().StepFor(1.0);
    std::vector<double> state;
    const core::JointState s = scene.robot().ReadState();
    state.insert(state.end(), s.q.data(), s.q.data() + 7);
    state.insert(state.end(), s.qd.data(), s.qd.data() + 7);
    for (const auto& o : scene.world().objects()) {
      const Eigen::Isometry3d T = o->T_world_object();
      state.insert(state.end(), T.data(), T.data() + 16);
    }
    return state;
  };
  const std::vector<double> a = run(), b = run();
  ASSERT_EQ(a.size(), b.size());
  for (size_t i = 0; i < a.size(); ++i) EXPECT_EQ(a[i], b[i]) << "entry " << i;
}

}  // namespace
}  // namespace vfas::twin
