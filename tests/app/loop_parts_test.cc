// app/loop_parts: the tracker's candidate penalties (HumanClearancePenalty, and the same
// against the objects and the static scene), on a planner collision world with a human capsule,
// objects and boxes placed at known distances from the gripper, the arm's on its branch
// (ArmClearancePenalty), and a loop's sum of them (LoopCandidatePenalty); the
// predictor's feed-forward of the final approach's goal (ApproachFeedForward).

#include <span>

#include <Eigen/Geometry>
#include <gtest/gtest.h>

#include "app/loop_parts.h"
#include "app/plan_runner.h"
#include "app/scenario.h"
#include "planner/collision_world.h"
#include "planner/kinematics.h"
#include "tests/planner/planner_test_util.h"

namespace vfas::app {
namespace {

constexpr double kPreGraspOffsetM = 0.08;

// A grasp approaching along world +x (its z), fingers closing along world y.
Eigen::Isometry3d Grasp() {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() << 0, 0, 1,  //
      0, 1, 0,            //
      -1, 0, 0;
  T.translation() = Eigen::Vector3d(0.5, 0.0, 0.3);
  return T;
}

class HumanClearancePenaltyTest : public ::testing::Test {
 protected:
  // a 1 cm sphere at `p` (base frame) is the whole human
  void PutHumanAt(const Eigen::Vector3d& p) {
    const planner::Capsule sphere{p, p, 0.01};
    world_.SetHumanCapsules(std::span(&sphere, 1));
  }
  planner::Kinematics kinematics_;
  planner::CollisionWorld world_{kinematics_};
};

TEST_F(HumanClearancePenaltyTest, ScalesWithTheShortfallAtTheGraspAndThePreGrasp) {
  const ClearancePenaltySpec spec = TrackerSpec{}.human_penalty;  // weight 1, 1 cm at the grasp, 4 cm at the pre-grasp
  const auto penalty = HumanClearancePenalty(world_, spec, kPreGraspOffsetM);
  const Eigen::Isometry3d T = Grasp();
  EXPECT_EQ(penalty(T), 0.0) << "no human";

  // far to the side: nothing
  PutHumanAt(T.translation() + Eigen::Vector3d(0.0, 0.0, 0.5));
  EXPECT_EQ(penalty(T), 0.0);
  // at the grasp, between the fingers: the whole weight
  PutHumanAt(T.translation());
  EXPECT_DOUBLE_EQ(penalty(T), 1.0);
  // 5 cm beyond the TCP along the approach: the finger envelope (its axis 3.4 mm behind the
  // TCP, radius 2 cm) is 2.34 cm clear at the grasp, and farther at the pre-grasp
  PutHumanAt(T * Eigen::Vector3d(0.0, 0.0, 0.05));
  EXPECT_EQ(penalty(T), 0.0);
  // 3.5 cm beyond: the envelope is 0.0384 - 0.03 = 8.4 mm clear at the grasp, where 1 cm is
  // needed (halfway back and at the pre-grasp it is clear by far)
  PutHumanAt(T * Eigen::Vector3d(0.0, 0.0, 0.035));
  EXPECT_NEAR(penalty(T), 1.0 - 0.0084 / 0.01, 1e-9);
}

TEST_F(HumanClearancePenaltyTest, ThePreGraspNeedsTheWiderClearance) {
  ClearancePenaltySpec spec = TrackerSpec{}.human_penalty;
  spec.weight = 2.0;
  const auto penalty = HumanClearancePenalty(world_, spec, kPreGraspOffsetM);
  const Eigen::Isometry3d T = Grasp();
  const Eigen::Isometry3d T_pre = T * Eigen::Translation3d(0.0, 0.0, -kPreGraspOffsetM);
  // beside the pre-grasp's finger envelope along the closing axis (y; the envelope reaches
  // 5 + 2 cm): 3 cm clear of it, and more than 1 cm clear of the gripper at the grasp and
  // halfway there
  PutHumanAt(T_pre * Eigen::Vector3d(0.0, 0.07 + 0.03 + 0.01, -0.0034));
  const double clearance = world_.ToolClearanceToHuman(T_pre);
  ASSERT_NEAR(clearance, 0.03, 1e-9);
  ASSERT_GT(world_.ToolClearanceToHuman(T), 0.01);
  ASSERT_GT(world_.ToolClearanceToHuman(T * Eigen::Translation3d(0.0, 0.0, -0.5 * kPreGraspOffsetM)), 0.01);
  EXPECT_NEAR(penalty(T), 2.0 * (1.0 - clearance / 0.04), 1e-9);
  // weight 0: off
  spec.weight = 0.0;
  EXPECT_EQ(HumanClearancePenalty(world_, spec, kPreGraspOffsetM)(T), 0.0);
}

TEST_F(HumanClearancePenaltyTest, TheObjectPenaltyScoresTheNeighboursAndAddsToTheHumans) {
  const ClearancePenaltySpec spec = TrackerSpec{}.object_penalty;  // weight 1, 1 cm / 2 cm
  const auto objects = ObjectClearancePenalty(world_, spec, kPreGraspOffsetM);
  const Eigen::Isometry3d T = Grasp();
  EXPECT_EQ(objects(T), 0.0) << "no objects";
  // a neighbour 3.5 cm beyond the TCP along the approach: 8.4 mm clear at the grasp, 1 cm needed
  const Eigen::Vector3d p = T * Eigen::Vector3d(0.0, 0.0, 0.035);
  world_.SetObject(2, planner::Capsule{p, p, 0.01});
  EXPECT_NEAR(objects(T), 1.0 - 0.0084 / 0.01, 1e-9);
  // the human's penalty does not see it; the sum adds the two
  const auto human = HumanClearancePenalty(world_, TrackerSpec{}.human_penalty, kPreGraspOffsetM);
  EXPECT_EQ(human(T), 0.0);
  PutHumanAt(T.translation());  // between the fingers: the human penalty's whole weight
  EXPECT_NEAR(SumOfPenalties(human, objects)(T), 1.0 + (1.0 - 0.0084 / 0.01), 1e-9);
  // weight 0: off
  ClearancePenaltySpec off = spec;
  off.weight = 0.0;
  EXPECT_EQ(ObjectClearancePenalty(world_, off, kPreGraspOffsetM)(T), 0.0);
}

TEST_F(HumanClearancePenaltyTest, TheScenePenaltyScoresTheStaticBoxesOnly) {
  const ClearancePenaltySpec spec = TrackerSpec{}.scene_penalty;  // weight 1, 1 cm / 2 cm
  ASSERT_DOUBLE_EQ(spec.weight, 1.0);
  const auto scene = SceneClearancePenalty(world_, spec, kPreGraspOffsetM);
  const Eigen::Isometry3d T = Grasp();  // approaching along +x
  EXPECT_EQ(scene(T), 0.0) << "no static boxes";
  // a wall 2.5 cm beyond the TCP along the approach: the finger envelope (axis 3.4 mm behind
  // the TCP, radius 2 cm) is 8.4 mm clear at the grasp, 1 cm needed; the pre-grasp is 8 cm back
  planner::Box wall;
  wall.size_m = {0.1, 1.0, 1.0};
  wall.T_base_box = Eigen::Translation3d(T.translation() + Eigen::Vector3d(0.025 + 0.05, 0.0, 0.0));
  world_.AddStaticBox(wall);
  EXPECT_NEAR(scene(T), 1.0 - 0.0084 / 0.01, 1e-9);
  // the object penalty does not see the wall; a neighbour object is not the scene
  EXPECT_EQ(ObjectClearancePenalty(world_, TrackerSpec{}.object_penalty, kPreGraspOffsetM)(T), 0.0);
  const Eigen::Vector3d p = T * Eigen::Vector3d(0.0, 0.3, 0.0);
  world_.SetObject(2, planner::Capsule{p, p, 0.01});
  EXPECT_NEAR(scene(T), 1.0 - 0.0084 / 0.01, 1e-9);
  // into the wall: the whole weight; weight 0: off
  EXPECT_DOUBLE_EQ(scene(Eigen::Translation3d(0.02, 0.0, 0.0) * T), 1.0);
  ClearancePenaltySpec off = spec;
  off.weight = 0.0;
  EXPECT_EQ(SceneClearancePenalty(world_, off, kPreGraspOffsetM)(T), 0.0);
}

TEST_F(HumanClearancePenaltyTest, TheArmPenaltyScoresTheWristOnTheArmsBranchAndNotTheTool) {
  const ClearancePenaltySpec spec = TrackerSpec{}.arm_penalty;  // weight 1, 1 cm / 2 cm
  ASSERT_DOUBLE_EQ(spec.weight, 1.0);
  ArmReference reference;
  const auto arm = ArmClearancePenalty(world_, spec, kPreGraspOffsetM, reference);
  const Eigen::VectorXd ready = test::PandaReady();
  const Eigen::Isometry3d T = kinematics_.ForwardKinematics(ready);  // straight down
  const Eigen::Isometry3d T_link6 = kinematics_.T_base_link(ready, "panda_link6");
  // a 1 cm sphere inside the wrist's capsule (link6, radius 5 cm) at the ready pose
  const Eigen::Vector3d wrist = T_link6 * Eigen::Vector3d(0.0, 0.0, -0.03);
  world_.SetObject(1, planner::Capsule{wrist, wrist, 0.01});
  EXPECT_EQ(arm(T), 0.0) << "no reference joints yet";
  reference.q = ready;
  EXPECT_DOUBLE_EQ(arm(T), 1.0) << "the wrist on it at the grasp";
  // 5 mm beside the wrist (link6's -x, away from link7): at least half the weight at the grasp
  const Eigen::Vector3d beside = T_link6 * Eigen::Vector3d(-(0.05 + 0.005 + 0.01), 0.0, -0.03);
  world_.SetObject(1, planner::Capsule{beside, beside, 0.01});
  EXPECT_GE(arm(T), 0.5 - 1e-9);
  EXPECT_LT(arm(T), 1.0);
  // 30 cm away: nothing; nor does a sphere at the fingers count (the tool is the object
  // penalty's), nor the person's capsules (the human penalty's)
  const Eigen::Vector3d away = wrist + Eigen::Vector3d(0.0, 0.3, 0.0);
  world_.SetObject(1, planner::Capsule{away, away, 0.01});
  EXPECT_EQ(arm(T), 0.0);
  world_.SetObject(2, planner::Capsule{T.translation(), T.translation(), 0.01});
  EXPECT_GT(ObjectClearancePenalty(world_, TrackerSpec{}.object_penalty, kPreGraspOffsetM)(T), 0.9);
  EXPECT_EQ(arm(T), 0.0);
  world_.RemoveObject(2);
  PutHumanAt(wrist);
  EXPECT_EQ(arm(T), 0.0);
  // a pose the local IK does not reach is the planner's to find a way to: no penalty, even with
  // the wrist's sphere back in place; weight 0: off
  world_.SetHumanCapsules({});
  world_.SetObject(1, planner::Capsule{wrist, wrist, 0.01});
  Eigen::Isometry3d far = T;
  far.translation() = Eigen::Vector3d(2.0, 0.0, 0.5);
  EXPECT_EQ(arm(far), 0.0);
  EXPECT_DOUBLE_EQ(arm(T), 1.0);
  ClearancePenaltySpec off = spec;
  off.weight = 0.0;
  EXPECT_EQ(ArmClearancePenalty(world_, off, kPreGraspOffsetM, reference)(T), 0.0);
}

TEST(LoopCandidatePenaltyTest, SumsTheObjectsAndTheSceneOfTheNearWorldAndThePersonOfTheFar) {
  const Scenario scenario =
      LoadScenarioFromString("objects:\n  - {name: can, model: can}\ntracker: {evaluator: geometric}\n", "p.yaml");
  const planner::Kinematics kinematics(MakeKinematicsConfig(scenario));
  LoopWrappers wrappers(kinematics, scenario, LatencyModel::Parse("fixed:40ms"));
  const ArmReference arm;  // not set yet: the arm's penalty is 0 (ArmClearancePenaltyTest)
  const auto without_human =
      LoopCandidatePenalty(wrappers, scenario.tracker, kPreGraspOffsetM, false, wrappers.world(true), arm);
  const auto with_human =
      LoopCandidatePenalty(wrappers, scenario.tracker, kPreGraspOffsetM, true, wrappers.world(true), arm);
  const Eigen::Isometry3d T = Grasp();  // approaching along +x
  EXPECT_EQ(without_human(T), 0.0);
  EXPECT_EQ(with_human(T), 0.0);
  // a wall 8.4 mm ahead of the finger envelope, in the near world: the scene's shortfall 0.16
  planner::Box wall;
  wall.size_m = {0.1, 1.0, 1.0};
  wall.T_base_box = Eigen::Translation3d(T.translation() + Eigen::Vector3d(0.025 + 0.05, 0.0, 0.0));
  wrappers.world(true).AddStaticBox(wall);
  EXPECT_NEAR(without_human(T), 0.16, 1e-9);
  // a person between the fingers, in the far world: only the penalty with a person sees it
  const planner::Capsule hand{T.translation(), T.translation(), 0.01};
  wrappers.world(false).SetHumanCapsules(std::span(&hand, 1));
  EXPECT_NEAR(without_human(T), 0.16, 1e-9);
  EXPECT_NEAR(with_human(T), 1.0 + 0.16, 1e-9);
  // a neighbour object 8.4 mm ahead too (the near world leaves the target out): both shortfalls
  const Eigen::Vector3d p = T * Eigen::Vector3d(0.0, 0.0, 0.035);
  wrappers.world(true).SetObject(3, planner::Capsule{p, p, 0.01});
  EXPECT_NEAR(without_human(T), 0.16 + 0.16, 1e-9);
}

TEST(ApproachFeedForwardTest, TheGoalMovesWithTheEstimateAndStopsWithIt) {
  ApproachFeedForward feed_forward;
  feed_forward.Start(2.0);
  const Eigen::Vector3d v(0.1, -0.05, 0.0);
  // 100 Hz ticks at a constant velocity: v (t - t0 + lead)
  Eigen::Vector3d shift;
  for (int tick = 1; tick <= 50; ++tick) shift = feed_forward.Advance(2.0 + 0.01 * tick, v, 0.05);
  EXPECT_TRUE(shift.isApprox(v * (0.5 + 0.05), 1e-12)) << shift.transpose();
  // the object stops (or the estimate goes stale): the goal stays where the object stopped
  for (int tick = 51; tick <= 300; ++tick) shift = feed_forward.Advance(2.0 + 0.01 * tick, Eigen::Vector3d::Zero(), 0.05);
  EXPECT_TRUE(shift.isApprox(v * 0.5, 1e-12)) << shift.transpose();
  // a tick at an earlier time adds nothing; a new approach starts from zero
  EXPECT_TRUE(feed_forward.Advance(1.0, v, 0.0).isApprox(v * 0.5, 1e-12));
  feed_forward.Start(10.0);
  EXPECT_TRUE(feed_forward.Advance(10.0, v, 0.0).isZero());
}

}  // namespace
}  // namespace vfas::app
