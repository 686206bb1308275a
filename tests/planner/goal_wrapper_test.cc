// planner::GoalWrapper: servoing to a free goal within the joint velocity and acceleration
// limits, planning around a wall, stopping for a human that steps into the way, holding, an
// unreachable goal, input validation, and the property that over 1000 random moving-goal
// episodes among obstacles it never commands a configuration in collision (checked with the
// independent reference of planner_test_util.h).

#include <random>
#include <stdexcept>

#include <gtest/gtest.h>

#include "planner/goal_wrapper.h"
#include "tests/planner/planner_test_util.h"
#include "tests/support/expect_throw.h"

namespace vfas::planner {
namespace {

using test::AxisBox;
using test::PandaReady;
using vfas::test::ThrowsWithMessage;

constexpr double kDt = 0.01;  // 100 Hz

core::JointState StateAt(const Eigen::VectorXd& q) {
  core::JointState s;
  s.q = q;
  s.qd = Eigen::VectorXd::Zero(q.size());
  s.tau = Eigen::VectorXd::Zero(q.size());
  return s;
}

// Runs ticks with perfect tracking (measured = last command) and checks every command against
// the joint limits: positions, velocities and (between ticks) accelerations, with a small
// allowance for the clamp at a segment's end.
class Episode {
 public:
  Episode(GoalWrapper* wrapper, const Kinematics& kinematics, Eigen::VectorXd q)
      : wrapper_(wrapper), kinematics_(kinematics), q_(std::move(q)), qd_(Eigen::VectorXd::Zero(q_.size())) {}

  TickResult Tick(const Eigen::Isometry3d& T_goal, const TickOptions& options = {}) {
    const TickResult r = wrapper_->Tick(T_goal, StateAt(q_), kDt, options);
    const JointLimits& l = kinematics_.limits();
    EXPECT_TRUE((r.q_target.array() >= l.lower.array() - 1e-12).all()) << r.q_target.transpose();
    EXPECT_TRUE((r.q_target.array() <= l.upper.array() + 1e-12).all()) << r.q_target.transpose();
    const Eigen::VectorXd qd = (r.q_target - q_) / kDt;
    EXPECT_TRUE((qd.cwiseAbs().array() <= l.velocity.array() * (1.0 + 1e-9)).all()) << qd.transpose();
    max_acceleration_ratio_ = std::max(max_acceleration_ratio_, ((qd - qd_) / kDt).cwiseAbs().cwiseQuotient(l.acceleration).maxCoeff());
    q_ = r.q_target;
    qd_ = qd;
    statuses_.push_back(r.status);
    return r;
  }

  const Eigen::VectorXd& q() const { return q_; }
  double max_acceleration_ratio() const { return max_acceleration_ratio_; }
  bool Saw(WrapperStatus status) const { return std::count(statuses_.begin(), statuses_.end(), status) > 0; }

 private:
  GoalWrapper* wrapper_;
  const Kinematics& kinematics_;
  Eigen::VectorXd q_;
  Eigen::VectorXd qd_;
  double max_acceleration_ratio_ = 0.0;
  std::vector<WrapperStatus> statuses_;
};

class GoalWrapperTest : public ::testing::Test {
 protected:
  void SetUp() override { SilenceOmplInfo(); }
  Eigen::Isometry3d ReadyTcp() const { return kinematics_.ForwardKinematics(PandaReady()); }
  Kinematics kinematics_;
};

TEST_F(GoalWrapperTest, ServosToAFreeGoalWithinTheLimits) {
  CollisionWorld world(kinematics_);
  world.AddStaticBox(test::DefaultTable());
  GoalWrapper wrapper(world);
  Episode episode(&wrapper, kinematics_, PandaReady());
  Eigen::Isometry3d goal = ReadyTcp();
  goal.translation() += Eigen::Vector3d(0.15, 0.1, -0.2);
  goal.linear() = goal.linear() * Eigen::AngleAxisd(0.5, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  for (int i = 0; i < 300; ++i) EXPECT_EQ(episode.Tick(goal).status, WrapperStatus::kServo);
  const Eigen::Matrix<double, 6, 1> e = PoseError(kinematics_.ForwardKinematics(episode.q()), goal);
  EXPECT_LT(e.head<3>().norm(), 1e-3);
  EXPECT_LT(e.tail<3>().norm(), 1e-2);
  EXPECT_LE(episode.max_acceleration_ratio(), 1.0 + 1e-9);
  EXPECT_EQ(wrapper.num_replans(), 0);
}

TEST_F(GoalWrapperTest, ToolSpeedStaysUnderTheRequestedLimit) {
  CollisionWorld world(kinematics_);
  GoalWrapper wrapper(world);
  Episode episode(&wrapper, kinematics_, PandaReady());
  Eigen::Isometry3d goal = ReadyTcp();
  goal.translation() += Eigen::Vector3d(0.0, 0.3, 0.0);
  TickOptions slow;
  slow.max_speed_mps = 0.05;
  Eigen::Vector3d p = ReadyTcp().translation();
  for (int i = 0; i < 100; ++i) {
    episode.Tick(goal, slow);
    const Eigen::Vector3d p_next = kinematics_.ForwardKinematics(episode.q()).translation();
    EXPECT_LE((p_next - p).norm() / kDt, 0.05 * 1.02) << "tick " << i;
    p = p_next;
  }
}

TEST_F(GoalWrapperTest, PlansAroundAWallToAGoalBehindIt) {
  CollisionWorld world(kinematics_);
  world.AddStaticBox(test::DefaultTable());
  world.AddStaticBox(AxisBox({0.5, 0.0, 0.175}, {0.04, 0.6, 0.35}));
  GoalWrapperConfig config;
  config.replanner.max_time_s = 0.2;
  GoalWrapper wrapper(world, config);
  Eigen::Isometry3d front = ReadyTcp();
  front.translation() = Eigen::Vector3d(0.35, 0.0, 0.25);
  Episode episode(&wrapper, kinematics_, PandaReady());
  for (int i = 0; i < 200; ++i) episode.Tick(front);
  Eigen::Isometry3d behind = front;
  behind.translation() = Eigen::Vector3d(0.65, 0.05, 0.22);
  for (int i = 0; i < 800; ++i) {
    episode.Tick(behind);
    ASSERT_TRUE(world.IsValid(episode.q())) << "tick " << i;
  }
  EXPECT_TRUE(episode.Saw(WrapperStatus::kFollowingPlan));
  EXPECT_GE(wrapper.num_replans(), 1);
  const Eigen::Matrix<double, 6, 1> e = PoseError(kinematics_.ForwardKinematics(episode.q()), behind);
  EXPECT_LT(e.head<3>().norm(), 1e-3);
  // known limitation: the discrete trapezoid's last step onto a corner can exceed the
  // acceleration limit by a fraction of one tick's change
  EXPECT_LE(episode.max_acceleration_ratio(), 1.25);
}

TEST_F(GoalWrapperTest, ADetourMayGoFasterAwayFromTheGoal) {
  CollisionWorld world(kinematics_);
  world.AddStaticBox(test::DefaultTable());
  world.AddStaticBox(AxisBox({0.5, 0.0, 0.175}, {0.04, 0.6, 0.35}));
  GoalWrapperConfig config;  // 5 cm/s within 5 cm of the goal
  config.replanner.max_time_s = 0.2;
  Eigen::Isometry3d front = ReadyTcp();
  front.translation() = Eigen::Vector3d(0.35, 0.0, 0.25);
  Eigen::Isometry3d behind = front;
  behind.translation() = Eigen::Vector3d(0.65, 0.05, 0.22);
  // ticks to reach the goal behind the wall at 5 cm/s, with and without a 25 cm/s detour; the
  // fastest tool speed while following the plan near the goal (within 5 cm) and farther out
  struct Run {
    int ticks = -1;
    double near_mps = 0.0, far_mps = 0.0;
  };
  const auto run = [&](double detour_speed_mps) {
    GoalWrapper wrapper(world, config);
    Episode episode(&wrapper, kinematics_, PandaReady());
    for (int i = 0; i < 200; ++i) episode.Tick(front);
    TickOptions options;
    options.max_speed_mps = 0.05;
    options.detour_speed_mps = detour_speed_mps;
    Run r;
    Eigen::Vector3d p = kinematics_.ForwardKinematics(episode.q()).translation();
    for (int i = 0; i < 6000; ++i) {
      const WrapperStatus status = episode.Tick(behind, options).status;
      EXPECT_TRUE(world.IsValid(episode.q())) << "tick " << i;
      const Eigen::Vector3d p_next = kinematics_.ForwardKinematics(episode.q()).translation();
      const double speed = (p_next - p).norm() / kDt;
      if (status == WrapperStatus::kFollowingPlan) {
        double& max = (p - behind.translation()).norm() <= config.detour_slow_distance_m ? r.near_mps : r.far_mps;
        max = std::max(max, speed);
      }
      p = p_next;
      if ((p - behind.translation()).norm() < 1e-3) {
        r.ticks = i;
        break;
      }
    }
    return r;
  };
  const Run slow = run(0.0), fast = run(0.25);
  ASSERT_GT(slow.ticks, 0);
  ASSERT_GT(fast.ticks, 0);
  EXPECT_LE(slow.far_mps, 0.05 * 1.02);
  EXPECT_GT(fast.far_mps, 0.15) << "away from the goal at up to 25 cm/s";
  EXPECT_LE(fast.far_mps, 0.25 * 1.02);
  EXPECT_LE(fast.near_mps, 0.05 * 1.05) << "the last 5 cm into the goal at 5 cm/s";
  EXPECT_LT(fast.ticks, 0.6 * slow.ticks);
}

TEST_F(GoalWrapperTest, StopsForAHumanArmThatStepsIntoTheWay) {
  CollisionWorld world(kinematics_);
  GoalWrapper wrapper(world);
  Episode episode(&wrapper, kinematics_, PandaReady());
  Eigen::Isometry3d goal = ReadyTcp();
  goal.translation() += Eigen::Vector3d(0.0, 0.0, -0.3);
  for (int i = 0; i < 20; ++i) episode.Tick(goal);
  // a forearm appears 8 cm below the moving hand, across its path
  const Eigen::Vector3d p = kinematics_.ForwardKinematics(episode.q()).translation() - Eigen::Vector3d(0, 0, 0.08);
  const Capsule arm{p - Eigen::Vector3d(0.3, 0.2, 0), p + Eigen::Vector3d(0.3, 0.2, 0), 0.035};
  world.SetHumanCapsules(std::span(&arm, 1));
  test::ReferenceScene scene;
  scene.capsules = {arm};
  for (int i = 0; i < 100; ++i) {
    const TickResult r = episode.Tick(goal);
    EXPECT_GT(test::ReferenceSceneClearance(world, r.q_target, scene), 0.0) << "tick " << i;
  }
  EXPECT_TRUE(episode.Saw(WrapperStatus::kStoppedForSafety) || episode.Saw(WrapperStatus::kPlanning));
}

// A turntable carries the object into the hand waiting at the pre-grasp: the hand is within
// the object's margin, where every motion fails the checks. It steps out of it (each step
// widening the clearance, never into the object), then servos again.
TEST_F(GoalWrapperTest, EscapesFromAnObjectThatCameIntoItsMargin) {
  CollisionWorld world(kinematics_);  // 2 cm margin
  GoalWrapper wrapper(world);
  Episode episode(&wrapper, kinematics_, PandaReady());
  const Eigen::Isometry3d goal = ReadyTcp();
  for (int i = 0; i < 5; ++i) EXPECT_EQ(episode.Tick(goal).status, WrapperStatus::kServo);
  // a 6 cm box slides in along −y until 8 mm from the robot
  const Eigen::Vector3d tcp = ReadyTcp().translation();
  Eigen::Vector3d centre = tcp + Eigen::Vector3d(0.0, 0.3, 0.0);
  const auto place = [&](const Eigen::Vector3d& c) {
    Box box;
    box.T_base_box.translation() = c;
    box.size_m = Eigen::Vector3d::Constant(0.06);
    world.SetObject(0, box);
  };
  place(centre);
  while (world.Clearance(episode.q()) > 0.008) {
    centre.y() -= 0.001;
    place(centre);
  }
  ASSERT_FALSE(world.IsValid(episode.q()));
  double clearance = world.Clearance(episode.q());
  int escaping = 0;
  for (int i = 0; i < 200 && !world.IsValid(episode.q()); ++i) {
    const TickResult r = episode.Tick(goal);
    ASSERT_EQ(r.status, WrapperStatus::kEscaping) << "tick " << i;
    const double next = world.Clearance(r.q_target);
    EXPECT_GT(next, clearance) << "tick " << i;
    clearance = next;
    ++escaping;
  }
  EXPECT_TRUE(world.IsValid(episode.q()));
  EXPECT_GT(escaping, 1);
  EXPECT_LT(episode.max_acceleration_ratio(), 1.0 + 1e-6);
  // out of the margin it servos (or plans) towards the goal again, never into the margin
  for (int i = 0; i < 50; ++i) {
    const TickResult r = episode.Tick(goal);
    EXPECT_NE(r.status, WrapperStatus::kEscaping) << "tick " << i;
    EXPECT_TRUE(world.IsValid(r.q_target)) << "tick " << i;
  }

  // pushed 1 cm into the hand (distance 0 every way it could go): it backs out along the
  // direction away from the box, touching nothing else, until out of the margin
  const Eigen::Vector3d tcp_before = kinematics_.ForwardKinematics(episode.q()).translation();
  centre = tcp_before + Eigen::Vector3d(0.0, 0.3, 0.0);
  place(centre);
  for (int mm = 0; mm < 400 && world.Clearance(episode.q()) > 0.0; ++mm) {
    centre.y() -= 0.001;
    place(centre);
  }
  ASSERT_EQ(world.Clearance(episode.q()), 0.0);
  centre.y() -= 0.01;
  place(centre);
  int ticks = 0;
  while (!world.IsValid(episode.q()) && ticks < 300) {
    ASSERT_EQ(episode.Tick(goal).status, WrapperStatus::kEscaping) << "tick " << ticks;
    ++ticks;
  }
  EXPECT_TRUE(world.IsValid(episode.q())) << ticks << " ticks";
  // the box came from +y: the hand left towards −y
  EXPECT_LT(kinematics_.ForwardKinematics(episode.q()).translation().y(), tcp_before.y() - 0.02);
}

TEST_F(GoalWrapperTest, HoldBrakesToAStop) {
  CollisionWorld world(kinematics_);
  GoalWrapper wrapper(world);
  Episode episode(&wrapper, kinematics_, PandaReady());
  Eigen::Isometry3d goal = ReadyTcp();
  goal.translation() += Eigen::Vector3d(0.2, 0.0, 0.0);
  for (int i = 0; i < 30; ++i) episode.Tick(goal);
  TickOptions hold;
  hold.hold = true;
  TickResult r;
  for (int i = 0; i < 50; ++i) r = episode.Tick(goal, hold);
  EXPECT_EQ(r.status, WrapperStatus::kHolding);
  EXPECT_TRUE(r.qd_target.isZero(0.0));
  EXPECT_LE(episode.max_acceleration_ratio(), 1.0 + 1e-9);
}

TEST_F(GoalWrapperTest, UnreachableGoalHoldsAndSaysSo) {
  CollisionWorld world(kinematics_);
  GoalWrapper wrapper(world);
  Episode episode(&wrapper, kinematics_, PandaReady());
  Eigen::Isometry3d far = ReadyTcp();
  far.translation() = Eigen::Vector3d(1.6, 0.0, 0.4);
  TickResult r;
  for (int i = 0; i < 200; ++i) r = episode.Tick(far);
  EXPECT_EQ(r.status, WrapperStatus::kUnreachable);
  EXPECT_TRUE(r.qd_target.isZero(0.0));
  EXPECT_LE(wrapper.num_replans(), 12);  // retried every retry_period_s, not every tick
}

TEST_F(GoalWrapperTest, RejectsBadInputNamingIt) {
  CollisionWorld world(kinematics_);
  GoalWrapper wrapper(world);
  Eigen::Isometry3d nan_goal = ReadyTcp();
  nan_goal(2, 3) = std::nan("");
  EXPECT_TRUE(ThrowsWithMessage<std::invalid_argument>(
      [&] { wrapper.Tick(nan_goal, StateAt(PandaReady()), kDt); },
      {"T_base_goal"}));
  EXPECT_THROW(wrapper.Tick(ReadyTcp(), StateAt(Eigen::VectorXd::Zero(6)), kDt), std::invalid_argument);
  EXPECT_THROW(wrapper.Tick(ReadyTcp(), StateAt(PandaReady()), 0.0), std::invalid_argument);
  TickOptions nan_speed;
  nan_speed.max_speed_mps = std::nan("");
  EXPECT_THROW(wrapper.Tick(ReadyTcp(), StateAt(PandaReady()), kDt, nan_speed), std::invalid_argument);
  TickOptions bad_detour;
  bad_detour.detour_speed_mps = -0.1;
  EXPECT_THROW(wrapper.Tick(ReadyTcp(), StateAt(PandaReady()), kDt, bad_detour), std::invalid_argument);
  GoalWrapperConfig bad;
  bad.velocity_scale = 1.5;
  bad.lookahead_m = -1.0;
  bad.detour_deceleration_mps2 = 0.0;
  EXPECT_TRUE(ThrowsWithMessage<std::invalid_argument>(
      [&] { GoalWrapper w(world, bad); },
      {"velocity_scale 1.5", "lookahead_m -1", "detour_deceleration_mps2 0"}));
}

// Property: among random boxes and capsules, with a goal that moves along a random line, no
// command is ever in collision (independent reference, true geometry).
TEST_F(GoalWrapperTest, NeverCommandsACollisionOver1000MovingGoalEpisodes) {
  std::mt19937_64 rng(41);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  constexpr int kEpisodes = 1000;
  constexpr int kTicks = 40;
  int moved = 0, replans = 0;
  GoalWrapperConfig config;
  config.replanner.max_time_s = 0.01;
  config.retry_period_s = 0.1;
  for (int episode_index = 0; episode_index < kEpisodes; ++episode_index) {
    CollisionWorld world(kinematics_);
    test::ReferenceScene scene;
    // obstacles near the hand's workspace that leave the ready pose free
    const int num_obstacles = 2 + episode_index % 3;
    while (static_cast<int>(scene.boxes.size() + scene.capsules.size()) < num_obstacles) {
      const Eigen::Vector3d c(0.45 + 0.25 * u(rng), 0.35 * u(rng), 0.3 + 0.25 * u(rng));
      CollisionWorld trial(kinematics_);
      Box box;
      Capsule capsule;
      const bool as_box = u(rng) > 0.0;
      if (as_box) {
        box.T_base_box.linear() = Eigen::AngleAxisd(M_PI * u(rng), Eigen::Vector3d::UnitZ()).toRotationMatrix();
        box.T_base_box.translation() = c;
        box.size_m = Eigen::Vector3d(0.04 + 0.1 * std::abs(u(rng)), 0.04 + 0.2 * std::abs(u(rng)), 0.04 + 0.1 * std::abs(u(rng)));
        trial.AddStaticBox(box);
      } else {
        const Eigen::Vector3d d = Eigen::Vector3d(u(rng), u(rng), 0.3 * u(rng)).normalized() * 0.15;
        capsule = {c - d, c + d, 0.03 + 0.02 * std::abs(u(rng))};
        trial.SetHumanCapsules(std::span(&capsule, 1));
      }
      if (!trial.IsValid(PandaReady())) continue;
      if (as_box) {
        scene.boxes.push_back(box);
        world.AddStaticBox(box);
      } else {
        scene.capsules.push_back(capsule);
      }
    }
    world.SetHumanCapsules(scene.capsules);
    GoalWrapper wrapper(world, config);
    // the goal: from near the ready TCP along a random line, turning a little
    Eigen::Isometry3d start = ReadyTcp();
    start.translation() += Eigen::Vector3d(0.1 * u(rng), 0.1 * u(rng), -0.1 * std::abs(u(rng)));
    const Eigen::Vector3d velocity(0.4 * u(rng), 0.4 * u(rng), -0.3 * std::abs(u(rng)));
    const double yaw_rate = 1.0 * u(rng);
    Eigen::VectorXd q = PandaReady();
    for (int tick = 0; tick < kTicks; ++tick) {
      const double t = tick * kDt * 2.5;
      Eigen::Isometry3d goal = start;
      goal.translation() += velocity * t;
      goal.linear() = goal.linear() * Eigen::AngleAxisd(yaw_rate * t, Eigen::Vector3d::UnitZ()).toRotationMatrix();
      const TickResult r = wrapper.Tick(goal, StateAt(q), kDt * 2.5);
      const double clearance = test::ReferenceSceneClearance(world, r.q_target, scene, 0.005);
      ASSERT_GT(clearance, 0.0) << "episode " << episode_index << " tick " << tick;
      moved += (r.q_target - q).norm() > 1e-6;
      q = r.q_target;
    }
    replans += wrapper.num_replans();
  }
  EXPECT_GT(moved, kEpisodes * kTicks / 2);  // the episodes do move
  EXPECT_GT(replans, 50);                    // and the obstacles do get in the way
}

}  // namespace
}  // namespace vfas::planner
