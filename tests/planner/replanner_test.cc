// planner::Replanner: every returned path is collision-free at a fine resolution (checked with
// the independent reference of planner_test_util.h) and within the joint limits; only exact
// solutions count; runs bounded by iterations are reproducible; the failure statuses.

#include <random>
#include <stdexcept>

#include <gtest/gtest.h>

#include "planner/replanner.h"
#include "tests/planner/planner_test_util.h"
#include "tests/support/expect_throw.h"

namespace vfas::planner {
namespace {

using test::AxisBox;
using test::PandaReady;
using vfas::test::ThrowsWithMessage;

// A cluttered scene: table, a wall, a post, a hovering human forearm.
struct Scene {
  test::ReferenceScene reference;
  void AddTo(CollisionWorld* world) const {
    for (const Box& b : reference.boxes) world->AddStaticBox(b);
    world->SetHumanCapsules(reference.capsules);
  }
};

Scene ClutteredScene() {
  Scene scene;
  scene.reference.boxes = {AxisBox({0.5, 0.0, 0.175}, {0.04, 0.6, 0.35}), AxisBox({0.3, 0.45, 0.3}, {0.05, 0.05, 0.6})};
  scene.reference.capsules = {{{0.45, -0.5, 0.55}, {0.45, -0.15, 0.55}, 0.04}};
  return scene;
}

// The robot at `q` and along the path at 2 mm of swept motion: no reference penetration of the
// scene, clearance above half the margin (the planner's guarantee is margin − step / 2), and
// no self contact (the world's own self check at zero margin).
void ExpectPathFree(const CollisionWorld& world, const CollisionWorld& bare, const std::vector<Eigen::VectorXd>& path,
                    const test::ReferenceScene& scene, const char* what) {
  const Kinematics& kinematics = world.kinematics();
  const double margin = std::min(world.config().margin_m, world.config().human_margin_m);
  for (std::size_t i = 0; i + 1 < path.size(); ++i) {
    const Eigen::VectorXd& a = path[i];
    const Eigen::VectorXd& b = path[i + 1];
    ASSERT_TRUE((a.array() >= kinematics.limits().lower.array()).all()) << what;
    ASSERT_TRUE((a.array() <= kinematics.limits().upper.array()).all()) << what;
    const double sweep = world.sweep_radius_m().dot((b - a).cwiseAbs());
    const int n = std::max(1, static_cast<int>(std::ceil(sweep / 0.002)));
    for (int k = 0; k <= n; ++k) {
      const Eigen::VectorXd q = a + (b - a) * (static_cast<double>(k) / n);
      const double clearance = test::ReferenceSceneClearance(world, q, scene, 0.003);
      ASSERT_GT(clearance, 0.5 * margin - 0.003) << what << " segment " << i << " at " << k << "/" << n;
      ASSERT_TRUE(bare.IsValid(q)) << what << " self contact, segment " << i;
    }
  }
}

class ReplannerTest : public ::testing::Test {
 protected:
  void SetUp() override { SilenceOmplInfo(); }
  Kinematics kinematics_;
};

TEST_F(ReplannerTest, EveryPathIsCollisionFreeAtFineResolutionAndWithinLimits) {
  const Scene scene = ClutteredScene();
  CollisionWorld world(kinematics_);
  scene.AddTo(&world);
  CollisionWorldConfig bare_config;
  bare_config.margin_m = bare_config.human_margin_m = bare_config.self_margin_m = 0.0;
  const CollisionWorld bare(kinematics_, bare_config);  // self only
  ReplannerConfig config;
  config.max_time_s = 0.5;
  config.max_iterations = 20000;
  config.seed = 1;
  Replanner replanner(world, config);
  std::mt19937_64 rng(31);
  int solved = 0, searched = 0;
  for (int trial = 0; trial < 30; ++trial) {
    Eigen::VectorXd start, goal;
    do start = test::RandomConfiguration(kinematics_, rng); while (!world.IsValid(start));
    do goal = test::RandomConfiguration(kinematics_, rng); while (!world.IsValid(goal));
    const Eigen::VectorXd goals[] = {goal};
    const PlanResult r = replanner.PlanToConfigurations(start, goals);
    if (r.status != PlanStatus::kSolved) continue;
    ++solved;
    searched += !r.direct;
    ASSERT_GE(r.path.size(), 2u);
    EXPECT_TRUE(r.path.front().isApprox(start, 1e-12));
    EXPECT_TRUE(r.path.back().isApprox(goal, 1e-12));
    ExpectPathFree(world, bare, r.path, scene.reference, "random problem");
  }
  EXPECT_GE(solved, 27);
  EXPECT_GE(searched, 8);  // most need a search, not just the straight motion
}

TEST_F(ReplannerTest, PlansOverAWallToAPoseAndShortcuts) {
  const Scene scene = ClutteredScene();
  CollisionWorld world(kinematics_);
  scene.AddTo(&world);
  ReplannerConfig config;
  config.max_time_s = 0.5;
  config.max_iterations = 20000;
  Replanner replanner(world, config);
  // in front of the wall -> behind it, TCP pointing down 22 cm above the table
  Eigen::Isometry3d T_start = kinematics_.ForwardKinematics(PandaReady());
  T_start.translation() = Eigen::Vector3d(0.35, 0.0, 0.25);
  const Eigen::VectorXd seeds[] = {PandaReady()};
  const std::vector<IkSolution> start = kinematics_.SolveIk(T_start, seeds);
  ASSERT_FALSE(start.empty());
  Eigen::Isometry3d T_goal = T_start;
  T_goal.translation() = Eigen::Vector3d(0.65, 0.05, 0.22);
  const PlanResult r = replanner.PlanToPose(start.front().q, T_goal);
  ASSERT_EQ(r.status, PlanStatus::kSolved) << to_string(r.status);
  EXPECT_FALSE(r.direct);
  EXPECT_EQ(r.goal_backoff_m, 0.0);
  EXPECT_GE(r.num_goal_states, 1);
  EXPECT_LE(r.path.size(), 8u);  // shortcut
  const Eigen::Isometry3d T_end = kinematics_.ForwardKinematics(r.path.back());
  EXPECT_LT((T_end.translation() - T_goal.translation()).norm(), 1e-5);
  const CollisionWorld bare(kinematics_, [] {
    CollisionWorldConfig c;
    c.margin_m = c.human_margin_m = c.self_margin_m = 0.0;
    return c;
  }());
  ExpectPathFree(world, bare, r.path, scene.reference, "over the wall");
  EXPECT_GT(r.total_time_s, 0.0);
  EXPECT_LE(r.ik_time_s + r.search_time_s + r.shortcut_time_s, r.total_time_s + 1e-9);
}

TEST_F(ReplannerTest, IterationBoundedRunsAreReproducible) {
  const Scene scene = ClutteredScene();
  CollisionWorld world(kinematics_);
  scene.AddTo(&world);
  ReplannerConfig config;
  config.max_time_s = 10.0;
  config.max_iterations = 5000;
  config.shortcut_time_s = 1.0;  // reserved out of max_time_s; rounds bound it here
  config.seed = 9;
  Eigen::Isometry3d T_goal = kinematics_.ForwardKinematics(PandaReady());
  T_goal.translation() = Eigen::Vector3d(0.65, 0.05, 0.22);
  Eigen::Isometry3d T_front = T_goal;
  T_front.translation() = Eigen::Vector3d(0.35, 0.0, 0.25);
  const Eigen::VectorXd seeds[] = {PandaReady()};
  const Eigen::VectorXd front = kinematics_.SolveIk(T_front, seeds).front().q;
  std::vector<Eigen::VectorXd> first;
  for (int run = 0; run < 2; ++run) {
    Replanner replanner(world, config);
    const PlanResult r = replanner.PlanToPose(front, T_goal);
    ASSERT_EQ(r.status, PlanStatus::kSolved) << to_string(r.status);
    EXPECT_FALSE(r.direct);
    if (run == 0) {
      first = r.path;
      continue;
    }
    ASSERT_EQ(r.path.size(), first.size());
    for (std::size_t i = 0; i < first.size(); ++i) EXPECT_TRUE(r.path[i].isApprox(first[i], 0.0)) << i;
  }
}

TEST_F(ReplannerTest, ReportsInvalidStartNoIkAndNoPath) {
  CollisionWorld world(kinematics_);
  ReplannerConfig config;
  config.max_time_s = 0.05;
  Replanner replanner(world, config);
  // unreachable pose
  Eigen::Isometry3d far = Eigen::Isometry3d::Identity();
  far.translation() = Eigen::Vector3d(1.5, 0.0, 0.3);
  EXPECT_EQ(replanner.PlanToPose(PandaReady(), far).status, PlanStatus::kNoIkSolution);
  // a goal boxed in completely: IK solutions exist but none is free at any back-off
  Eigen::Isometry3d T_goal = kinematics_.ForwardKinematics(PandaReady());
  T_goal.translation() = Eigen::Vector3d(0.5, 0.0, 0.3);
  world.AddStaticBox(AxisBox({0.5, 0.0, 0.3}, {0.3, 0.3, 0.3}));
  EXPECT_EQ(replanner.PlanToPose(PandaReady(), T_goal).status, PlanStatus::kNoIkSolution);
  // a start inside an obstacle
  world.AddStaticBox(AxisBox(kinematics_.ForwardKinematics(PandaReady()).translation(), {0.1, 0.1, 0.1}));
  EXPECT_EQ(replanner.PlanToPose(PandaReady(), T_goal).status, PlanStatus::kInvalidStart);
  // a goal behind a wall with a search of one iteration: no exact solution, no path
  CollisionWorld walled(kinematics_);
  ClutteredScene().AddTo(&walled);
  ReplannerConfig one = config;
  one.max_iterations = 1;
  Replanner hurried(walled, one);
  Eigen::Isometry3d T_behind = kinematics_.ForwardKinematics(PandaReady());
  T_behind.translation() = Eigen::Vector3d(0.65, 0.05, 0.22);
  Eigen::Isometry3d T_front = T_behind;
  T_front.translation() = Eigen::Vector3d(0.35, 0.0, 0.25);
  const Eigen::VectorXd seeds[] = {PandaReady()};
  const Eigen::VectorXd front = kinematics_.SolveIk(T_front, seeds).front().q;
  const PlanResult r = hurried.PlanToPose(front, T_behind);
  EXPECT_EQ(r.status, PlanStatus::kNoPath) << to_string(r.status);
  EXPECT_TRUE(r.path.empty());
}

TEST_F(ReplannerTest, RejectsBadInput) {
  CollisionWorld world(kinematics_);
  Replanner replanner(world);
  Eigen::Isometry3d nan_goal = Eigen::Isometry3d::Identity();
  nan_goal(1, 3) = std::nan("");
  EXPECT_THROW(replanner.PlanToPose(PandaReady(), nan_goal), std::invalid_argument);
  EXPECT_THROW(replanner.PlanToPose(Eigen::VectorXd::Zero(5), Eigen::Isometry3d::Identity()), std::invalid_argument);
  ReplannerConfig bad;
  bad.max_time_s = 0.0;
  bad.goal_backoffs_m = {0.05};
  bad.ik_retry_random_seeds = -1;
  EXPECT_TRUE(ThrowsWithMessage<std::invalid_argument>(
      [&] { Replanner r(world, bad); },
      {"max_time_s", "goal_backoffs_m", "ik_retry_random_seeds"}));
}

}  // namespace
}  // namespace vfas::planner
