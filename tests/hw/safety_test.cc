#include "hw/safety.h"

#include <cmath>
#include <vector>

#include <gtest/gtest.h>

#include "tests/twin/panda_reference.h"

namespace vfas::hw {
namespace {

using Vector7d = Eigen::Matrix<double, 7, 1>;

constexpr double kDt = 0.004;
constexpr double kTol = 1e-9;

Eigen::VectorXd Ready() {
  Eigen::VectorXd q(7);
  q << 0.0, -0.785398, 0.0, -2.356194, 0.0, 1.570796, 0.785398;
  return q;
}

ForwardKinematics PandaTcp() {
  return [](const Eigen::VectorXd& q) { return vfas::test::CalcPandaReferencePoses(Vector7d(q)).T_base_tcp; };
}

// The TCP's linear and angular velocity between two configurations dt apart.
std::pair<Eigen::Vector3d, Eigen::Vector3d> Twist(const Eigen::VectorXd& q0, const Eigen::VectorXd& q1, double dt) {
  const Eigen::Isometry3d a = PandaTcp()(q0), b = PandaTcp()(q1);
  const Eigen::AngleAxisd r(a.linear().transpose() * b.linear());
  return {(b.translation() - a.translation()) / dt, a.linear() * r.axis() * (r.angle() / dt)};
}

// Checks one step of the filter against every joint limit (times the fraction).
void ExpectWithinJointLimits(const SafetyConfig& c, const Eigen::VectorXd& q_prev, const Eigen::VectorXd& qd_prev,
                             const SafetyStep& step, double dt) {
  const JointLimitSet& l = c.joints;
  for (int i = 0; i < 7; ++i) {
    EXPECT_LE(step.q_rad[i], l.q_max_rad[i] + kTol) << "joint " << i;
    EXPECT_GE(step.q_rad[i], l.q_min_rad[i] - kTol) << "joint " << i;
    EXPECT_LE(std::abs(step.qd_radps[i]), c.limit_fraction * l.qd_max_radps[i] + kTol) << "joint " << i;
    EXPECT_LE(std::abs(step.qd_radps[i] - qd_prev[i]), c.limit_fraction * l.qdd_max_radps2[i] * dt + kTol)
        << "joint " << i;
    EXPECT_NEAR(step.q_rad[i], q_prev[i] + step.qd_radps[i] * dt, kTol);
  }
}

TEST(SafetyFilterTest, AFarTargetIsApproachedWithinTheJointLimitsAlongItsDirection) {
  const SafetyConfig config;
  SafetyFilter filter(config);
  filter.Reset(Ready());
  Eigen::VectorXd delta(7);
  delta << 1.2, 0.6, -0.9, 0.5, 1.5, -0.4, 1.0;
  const Eigen::VectorXd target = Ready() + delta;
  unsigned seen = 0;
  for (int k = 0; k < 1500; ++k) {
    const Eigen::VectorXd q = filter.q_rad(), qd = filter.qd_radps();
    const SafetyStep& step = filter.FilterPosition(target, kDt);
    ExpectWithinJointLimits(config, q, qd, step, kDt);
    seen |= step.limited;
    if (k == 150) {
      // cruising: the velocity is still along the straight line to the target
      const Eigen::VectorXd v = step.qd_radps;
      EXPECT_GT(v.normalized().dot((target - q).normalized()), 0.999);
      // at the velocity limit of the joint that needs it most (joint 5: 1.5 rad at 2.61 rad/s)
      EXPECT_NEAR(std::abs(v[4]), 0.9 * 2.61, 1e-6);
    }
  }
  EXPECT_TRUE(seen & kLimitJointVelocity);
  EXPECT_TRUE(seen & kLimitJointAcceleration);
  EXPECT_LT((filter.q_rad() - target).norm(), 1e-9) << "reached, without oscillating";
  EXPECT_TRUE(filter.at_rest());
}

TEST(SafetyFilterTest, ASmoothlyFollowedTargetPassesUnchanged) {
  SafetyFilter filter(SafetyConfig{}, PandaTcp());
  filter.Reset(Ready());
  for (int k = 1; k < 300; ++k) {
    Eigen::VectorXd target = Ready();
    target[0] += 0.2 * std::sin(2.0 * M_PI * 0.5 * k * kDt) * std::min(1.0, k * kDt);  // eased in
    target[3] += 0.1 * (1.0 - std::cos(2.0 * M_PI * 0.5 * k * kDt));
    const SafetyStep& step = filter.FilterPosition(target, kDt);
    EXPECT_EQ(step.limited, kLimitNone) << "tick " << k;
    // the first ticks close the lag of the start (the target's velocity is known from tick 2)
    if (k >= 10) {
      EXPECT_LT((step.q_rad - target).norm(), 1e-12) << "tick " << k;
    }
  }
}

TEST(SafetyFilterTest, StopsBeforeAPositionLimit) {
  const SafetyConfig config;
  SafetyFilter filter(config);
  Eigen::VectorXd q = Ready();
  q[0] = 2.5;
  filter.Reset(q, Eigen::VectorXd::Unit(7, 0) * 1.5);  // moving towards q_max = 2.8973 at 1.5 rad/s
  Eigen::VectorXd beyond = q;
  beyond[0] = 4.0;
  unsigned seen = 0;
  for (int k = 0; k < 400; ++k) {
    const Eigen::VectorXd qp = filter.q_rad(), qdp = filter.qd_radps();
    const SafetyStep& step = filter.FilterPosition(beyond, kDt);
    ExpectWithinJointLimits(config, qp, qdp, step, kDt);
    seen |= step.limited;
  }
  EXPECT_TRUE(seen & kLimitJointPosition);
  EXPECT_NEAR(filter.q_rad()[0], 2.8973, 0.01);
  EXPECT_NEAR(filter.qd_radps()[0], 0.0, 1e-9);
}

TEST(SafetyFilterTest, CartesianVelocityAndAccelerationOfTheTcpAreLimited) {
  SafetyConfig config;
  config.cartesian.linear_velocity_mps = 0.25;  // tighter than the joints allow, so it binds
  config.cartesian.linear_acceleration_mps2 = 4.0;
  config.cartesian.angular_velocity_radps = 1.0;
  config.cartesian.angular_acceleration_radps2 = 10.0;
  SafetyFilter filter(config, PandaTcp());
  filter.Reset(Ready());
  Eigen::VectorXd target = Ready();
  target[0] += 0.8;
  target[1] += 0.4;
  target[3] += 0.5;
  unsigned seen = 0;
  Eigen::Vector3d v_prev = Eigen::Vector3d::Zero(), w_prev = Eigen::Vector3d::Zero();
  double top_speed = 0.0;
  for (int k = 0; k < 1500; ++k) {
    const Eigen::VectorXd q = filter.q_rad(), qd = filter.qd_radps();
    const SafetyStep& step = filter.FilterPosition(target, kDt);
    ExpectWithinJointLimits(config, q, qd, step, kDt);
    seen |= step.limited;
    const auto [v, w] = Twist(q, step.q_rad, kDt);
    // 0.9 of each limit, to the bisection's accuracy (2^-14 of a step)
    EXPECT_LE(v.norm(), 0.9 * 0.25 * (1 + 1e-3)) << "tick " << k;
    EXPECT_LE(w.norm(), 0.9 * 1.0 * (1 + 1e-3)) << "tick " << k;
    EXPECT_LE((v - v_prev).norm(), 0.9 * 4.0 * kDt * (1 + 1e-3) + 1e-6) << "tick " << k;
    EXPECT_LE((w - w_prev).norm(), 0.9 * 10.0 * kDt * (1 + 1e-3) + 1e-6) << "tick " << k;
    EXPECT_NEAR(step.tcp_speed_mps, v.norm(), 1e-9);
    top_speed = std::max(top_speed, v.norm());
    v_prev = v;
    w_prev = w;
  }
  EXPECT_TRUE(seen & kLimitCartesianVelocity);
  EXPECT_TRUE(seen & kLimitCartesianAcceleration);
  EXPECT_GT(top_speed, 0.8 * 0.9 * 0.25) << "the TCP limit binds, not something else";
  EXPECT_LT((filter.q_rad() - target).norm(), 1e-6);
}

TEST(SafetyFilterTest, BrakesToRestAtTheAccelerationLimits) {
  const SafetyConfig config;
  SafetyFilter filter(config);
  filter.Reset(Ready(), Eigen::VectorXd::Constant(7, 1.0));
  int ticks = 0;
  while (!filter.at_rest() && ticks < 1000) {
    const Eigen::VectorXd q = filter.q_rad(), qd = filter.qd_radps();
    ExpectWithinJointLimits(config, q, qd, filter.Brake(kDt), kDt);
    ++ticks;
  }
  // the slowest joint (2: 7.5 rad/s² · 0.9) needs 1 / 6.75 s
  EXPECT_NEAR(ticks * kDt, 1.0 / 6.75, 2 * kDt);
}

TEST(SafetyFilterTest, MisuseThrows) {
  SafetyConfig bad;
  bad.limit_fraction = 1.5;
  EXPECT_THROW(SafetyFilter{bad}, std::invalid_argument);
  bad = SafetyConfig{};
  bad.joints.qd_max_radps[2] = 0.0;
  EXPECT_THROW(SafetyFilter{bad}, std::invalid_argument);
  SafetyFilter filter(SafetyConfig{});
  EXPECT_THROW(filter.FilterPosition(Ready(), kDt), std::logic_error);
  filter.Reset(Ready());
  EXPECT_THROW(filter.FilterPosition(Eigen::VectorXd::Zero(6), kDt), std::invalid_argument);
  EXPECT_THROW(filter.FilterPosition(Ready(), 0.0), std::invalid_argument);
  Eigen::VectorXd nan = Ready();
  nan[1] = NAN;
  EXPECT_THROW(filter.FilterVelocity(nan, kDt), std::invalid_argument);
  EXPECT_EQ(SafetyLimitNames(kLimitJointVelocity | kLimitCartesianAcceleration), "joint_velocity|cartesian_acceleration");
  EXPECT_EQ(SafetyLimitNames(kLimitNone), "none");
}

// ---- watchdog and ports ----

class FakeRobot final : public core::RobotPort {
 public:
  int num_joints() const override { return 7; }
  core::JointState ReadState() const override {
    core::JointState s;
    s.q = q;
    s.qd = Eigen::VectorXd::Zero(7);
    s.tau = Eigen::VectorXd::Zero(7);
    return s;
  }
  void CommandJointPositions(const Eigen::VectorXd& target) override {
    positions.push_back(target);
    q = target;
  }
  void CommandJointVelocities(const Eigen::VectorXd& target) override { velocities.push_back(target); }

  Eigen::VectorXd q = Ready();
  std::vector<Eigen::VectorXd> positions;
  std::vector<Eigen::VectorXd> velocities;
};

class FakeGripper final : public core::GripperPort {
 public:
  void Move(double, double) override { ++moves; }
  void Grasp(double, double) override { ++grasps; }
  core::GripperState ReadState() const override { return {}; }
  int moves = 0;
  int grasps = 0;
};

TEST(WatchdogTest, TripsOnAStaleFrameOrAStalledTrackerAndLatches) {
  Watchdog watchdog;  // 200 ms, 500 ms
  EXPECT_EQ(watchdog.Check(0.0), WatchdogStatus::kOk) << "not armed";
  watchdog.Arm(10.0);
  EXPECT_EQ(watchdog.Check(10.15), WatchdogStatus::kOk);
  EXPECT_EQ(watchdog.Check(10.25), WatchdogStatus::kStaleFrame) << "no frame since arming";
  EXPECT_NE(watchdog.detail().find("none since arming"), std::string::npos);

  watchdog.Arm(20.0);
  for (double t = 20.0; t < 21.0; t += 0.033) {
    watchdog.FrameReceived(t - 0.01);  // captured 10 ms before it arrives
    watchdog.TrackerStepped(t);
    EXPECT_EQ(watchdog.Check(t), WatchdogStatus::kOk) << t;
  }
  // the frames stop
  EXPECT_EQ(watchdog.Check(21.1), WatchdogStatus::kOk);
  EXPECT_EQ(watchdog.Check(21.25), WatchdogStatus::kStaleFrame);
  EXPECT_NE(watchdog.detail().find("limit 0.2 s"), std::string::npos);
  watchdog.FrameReceived(21.3);
  EXPECT_EQ(watchdog.Check(21.3), WatchdogStatus::kStaleFrame) << "latched until armed again";

  // a frame that arrives on time but was captured 300 ms ago (a backlog in the driver)
  watchdog.Arm(40.0);
  watchdog.FrameReceived(39.7);
  watchdog.TrackerStepped(40.0);
  EXPECT_EQ(watchdog.Check(40.0), WatchdogStatus::kStaleFrame);

  watchdog.Arm(30.0);
  double last_step = 30.0;
  for (int k = 0; k < 30; ++k) {
    const double t = 30.0 + 0.033 * k;
    watchdog.FrameReceived(t);
    if (t < 30.4) {
      watchdog.TrackerStepped(t);
      last_step = t;
    }
    const WatchdogStatus s = watchdog.Check(t);
    if (t - last_step <= 0.5) {
      EXPECT_EQ(s, WatchdogStatus::kOk) << t;
    } else {
      EXPECT_EQ(s, WatchdogStatus::kTrackerStalled) << t;
    }
  }
  EXPECT_EQ(watchdog.status(), WatchdogStatus::kTrackerStalled);
  EXPECT_THROW(Watchdog(WatchdogConfig{0.0, 0.5}), std::invalid_argument);
}

TEST(SafeRobotPortTest, AStaleFrameTriggersTheWatchdogsStop) {
  FakeRobot robot;
  Watchdog watchdog;
  double now = 0.0;
  SafeRobotPortConfig config;
  SafeRobotPort port(robot, config, PandaTcp(), &watchdog, [&] { return now; });
  watchdog.Arm(now);
  Eigen::VectorXd target = Ready();
  // the controller moves joint 1 at 0.5 rad/s while 30 Hz frames arrive
  for (int k = 0; k < 100; ++k) {
    now = k * kDt;
    if (k % 8 == 0) watchdog.FrameReceived(now);
    watchdog.TrackerStepped(now);
    target[0] = Ready()[0] + 0.5 * now;
    port.CommandJointPositions(target);
    ASSERT_FALSE(port.stopping()) << "tick " << k;
  }
  const double moving = port.filter().qd_radps()[0];
  EXPECT_GT(moving, 0.4);
  // the camera stops: no frame after t = 0.384 s; the controller keeps commanding
  int ticks_to_rest = 0;
  for (int k = 100; k < 400; ++k) {
    now = k * kDt;
    watchdog.TrackerStepped(now);
    target[0] = Ready()[0] + 0.5 * now;
    port.CommandJointPositions(target);
    if (k <= 145) {  // the newest frame at most 0.2 s old (tick 146 is the boundary)
      EXPECT_FALSE(port.stopping()) << "tick " << k;
    } else if (k >= 147 && !port.stopped()) {
      EXPECT_TRUE(port.stopping());
      ++ticks_to_rest;
    }
  }
  EXPECT_EQ(watchdog.status(), WatchdogStatus::kStaleFrame);
  EXPECT_NE(port.stop_reason().find("stale frame"), std::string::npos);
  EXPECT_TRUE(port.stopped());
  // braked at the joint's acceleration limit (0.9 · 15 rad/s²), and the robot holds still since
  EXPECT_NEAR(ticks_to_rest * kDt, moving / (0.9 * 15.0), 3 * kDt);
  const Eigen::VectorXd held = robot.positions.back();
  port.CommandJointPositions(Ready() + Eigen::VectorXd::Ones(7));
  EXPECT_TRUE(robot.positions.back() == held) << "commands are ignored once stopped";
  // and the gripper does not move either
  FakeGripper hand;
  SafeGripperPort gripper(hand, false, &watchdog);
  gripper.Grasp(0.05, 30.0);
  EXPECT_EQ(hand.grasps, 0);
  EXPECT_EQ(gripper.commands_suppressed(), 1);
  // Resume re-arms and starts from the measured state
  port.Resume();
  EXPECT_FALSE(port.stopping());
  watchdog.FrameReceived(now);
  watchdog.TrackerStepped(now);
  port.CommandJointPositions(held);
  EXPECT_FALSE(port.stopping());
}

TEST(SafeRobotPortTest, DryRunSendsNothing) {
  FakeRobot robot;
  double now = 0.0;
  SafeRobotPortConfig config;
  config.dry_run = true;
  SafeRobotPort port(robot, config, PandaTcp(), nullptr, [&] { return now; });
  FakeGripper hand;
  SafeGripperPort gripper(hand, true);
  Eigen::VectorXd target = Ready();
  for (int k = 0; k < 50; ++k) {
    now = k * kDt;
    target[1] = Ready()[1] + 0.2 * now;
    port.CommandJointPositions(target);
    port.CommandJointVelocities(Eigen::VectorXd::Constant(7, 0.1));
  }
  gripper.Move(0.08, 0.1);
  gripper.Grasp(0.05, 20.0);
  EXPECT_TRUE(robot.positions.empty());
  EXPECT_TRUE(robot.velocities.empty());
  EXPECT_EQ(hand.moves + hand.grasps, 0);
  EXPECT_EQ(port.commands_sent(), 0);
  EXPECT_EQ(port.commands_suppressed(), 100);
  EXPECT_EQ(gripper.commands_suppressed(), 2);
  ASSERT_TRUE(port.last_step());  // everything else ran
  EXPECT_TRUE(port.dry_run());
}

TEST(SafeRobotPortTest, EveryCommandLeavesThroughTheFilter) {
  FakeRobot robot;
  double now = 0.0;
  SafeRobotPort port(robot, SafeRobotPortConfig{}, PandaTcp(), nullptr, [&] { return now; });
  Eigen::VectorXd jump = Ready();
  jump[4] += 1.0;  // a planner bug: a 1 rad jump in one tick
  for (int k = 0; k < 5; ++k) {
    now = k * kDt;
    port.CommandJointPositions(jump);
  }
  ASSERT_EQ(robot.positions.size(), 5u);
  EXPECT_NEAR(robot.positions[0][4] - Ready()[4], 0.9 * 15.0 * kDt * kDt, 1e-12);  // one step of acceleration
  EXPECT_EQ(port.commands_limited(), 5);
  port.CommandJointVelocities(Eigen::VectorXd::Constant(7, 10.0));
  ASSERT_EQ(robot.velocities.size(), 1u);
  EXPECT_LE(robot.velocities[0].cwiseAbs().maxCoeff(), 0.9 * 2.61);
  EXPECT_THROW(port.CommandJointPositions(Eigen::VectorXd::Zero(3)), std::invalid_argument);
  // a pause of a second does not allow a longer stride than two periods
  now += 1.0;
  const Eigen::VectorXd before = port.filter().q_rad();
  port.CommandJointPositions(jump);
  EXPECT_LE((port.filter().q_rad() - before).cwiseAbs().maxCoeff(), 0.9 * 2.61 * 2.0 * 0.004 + 1e-12);
  // limits that do not fit the robot
  SafeRobotPortConfig six;
  six.safety.joints.q_min_rad.conservativeResize(6);
  EXPECT_THROW(SafeRobotPort(robot, six), std::invalid_argument);
}

}  // namespace
}  // namespace vfas::hw
