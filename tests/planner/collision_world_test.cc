// planner::CollisionWorld: the closed-form segment distance, known free and colliding
// configurations against boxes (face and GJK paths) and capsules, the human capsules, the
// target between the fingers, self-collision in folded poses, clearance against an
// independent reference, straight-motion checks, and input validation.

#include <cmath>
#include <limits>
#include <random>
#include <span>
#include <stdexcept>
#include <string>

#include <gtest/gtest.h>

#include "planner/collision_world.h"
#include "tests/planner/planner_test_util.h"
#include "tests/support/expect_throw.h"

namespace vfas::planner {
namespace {

using test::AxisBox;
using test::PandaReady;
using vfas::test::ThrowsWithMessage;

Eigen::VectorXd Q(std::initializer_list<double> values) {
  Eigen::VectorXd q(static_cast<Eigen::Index>(values.size()));
  Eigen::Index i = 0;
  for (double v : values) q[i++] = v;
  return q;
}

class CollisionWorldTest : public ::testing::Test {
 protected:
  Kinematics kinematics_;
};

TEST(SegmentDistanceTest, MatchesDenseSampling) {
  std::mt19937_64 rng(21);
  std::uniform_real_distribution<double> u(-0.3, 0.3);
  auto point = [&] { return Eigen::Vector3d(u(rng), u(rng), u(rng)); };
  for (int trial = 0; trial < 500; ++trial) {
    const Eigen::Vector3d a0 = point(), b0 = point();
    Eigen::Vector3d a1 = point(), b1 = point();
    if (trial % 10 == 0) a1 = a0;                         // a point
    if (trial % 10 == 1) b1 = b0 + 0.5 * (a1 - a0);       // parallel segments
    const double d = std::sqrt(SegmentSegmentDistanceSquared(a0, a1, b0, b1));
    const double ref = test::ReferenceCapsuleCapsuleDistance({a0, a1, 0.0}, {b0, b1, 0.0}, 1e-4);
    EXPECT_LE(d, ref + 1e-9) << "trial " << trial;
    EXPECT_GT(d, ref - 1e-4) << "trial " << trial;
  }
}

TEST_F(CollisionWorldTest, ReadyPoseIsFreeAndRobotModelIsFactsCapsules) {
  const CollisionWorld world(kinematics_);
  EXPECT_TRUE(world.IsValid(PandaReady()));
  const ClearanceReport self = world.ClearanceWithPair(PandaReady());
  EXPECT_GT(self.distance_m, world.config().self_margin_m);
  EXPECT_EQ(self.other.rfind("self ", 0), 0u) << self.other;  // only the robot itself is there
  // the model: 12 FACTS capsules, the camera sphere, the target palm
  EXPECT_EQ(world.config().robot.size(), 14u);
  const std::vector<Capsule> placed = world.RobotCapsulesAt(PandaReady());
  EXPECT_DOUBLE_EQ(placed[1].radius_m, 0.06);
  EXPECT_NEAR((placed[1].p1_m - placed[1].p0_m).norm(), 0.283, 1e-12);
}

TEST_F(CollisionWorldTest, FoldedPosesCollideWithThemselves) {
  const CollisionWorld world(kinematics_);
  // elbow fully folded, hand back onto the shoulder column; shoulder pitched back with the
  // hand folded under; wrist folded into the upper arm
  for (const Eigen::VectorXd& q : {Q({0, 0, 0, -3.0, 0, 0.0, 0}), Q({0, -1.7, 0, -3.0, 0, 0.2, 0.785}),
                                   Q({0, 1.7, 0, -3.0, 0, 0.0, 0.785}), Q({0, 0.5, 0, -2.9, 0, 0.0, 0})}) {
    EXPECT_FALSE(world.IsValid(q)) << q.transpose();
    const ClearanceReport r = world.ClearanceWithPair(q);
    EXPECT_EQ(r.distance_m, 0.0) << q.transpose();
    EXPECT_EQ(r.other.rfind("self ", 0), 0u) << r.other;
  }
  // stretched poses are free
  for (const Eigen::VectorXd& q : {Q({0, 0, 0, -0.3, 0, 1.0, 0}), Q({1.0, 0.5, 0, -1.5, 0, 2.0, 0.5})}) {
    EXPECT_TRUE(world.IsValid(q)) << q.transpose();
  }
}

TEST_F(CollisionWorldTest, BoxBelowTheHandAtTheMarginBoundary) {
  // (ready pose) -> the lowest robot surface point; a table top just below it
  // (the hand is the lowest part above a 20 cm square under the TCP)
  const CollisionWorld probe(kinematics_);
  const double self_clearance = probe.Clearance(PandaReady());
  const Eigen::Vector3d p_tcp = kinematics_.ForwardKinematics(PandaReady()).translation();
  double lowest = std::numeric_limits<double>::infinity();
  const std::vector<Capsule> placed = probe.RobotCapsulesAt(PandaReady());
  for (std::size_t k = 0; k < placed.size(); ++k) {
    const RobotCapsule& c = probe.config().robot[k];
    if (c.region == RobotRegion::kTargetPalm || c.link != "panda_hand") continue;
    lowest = std::min({lowest, placed[k].p0_m.z() - placed[k].radius_m, placed[k].p1_m.z() - placed[k].radius_m});
  }
  const double margin = probe.config().margin_m;
  for (const auto& [gap, valid] : {std::pair{margin + 0.001, true}, std::pair{margin - 0.001, false},
                                   std::pair{-0.01, false}}) {
    CollisionWorld world(kinematics_);
    const double top = lowest - gap;
    world.AddStaticBox(AxisBox({p_tcp.x(), p_tcp.y(), top - 0.025}, {0.2, 0.2, 0.05}));
    EXPECT_EQ(world.IsValid(PandaReady()), valid) << "gap " << gap;
    EXPECT_NEAR(world.Clearance(PandaReady()), std::min(self_clearance, std::max(0.0, gap)), 1e-9) << "gap " << gap;
  }
}

TEST_F(CollisionWorldTest, RotatedBoxesAgreeWithTheReference) {
  // tilted boxes near the arm go through FCL's GJK; compare with dense sampling
  const double self_clearance = CollisionWorld(kinematics_).Clearance(PandaReady());
  std::mt19937_64 rng(22);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  int colliding = 0, free = 0;
  for (int trial = 0; trial < 60; ++trial) {
    Box box;
    box.T_base_box.linear() = Eigen::Quaterniond::UnitRandom().toRotationMatrix();
    box.T_base_box.translation() = Eigen::Vector3d(0.35 + 0.15 * u(rng), 0.2 * u(rng), 0.45 + 0.15 * u(rng));
    box.size_m = Eigen::Vector3d(0.05 + 0.05 * std::abs(u(rng)), 0.05 + 0.1 * std::abs(u(rng)), 0.03);
    CollisionWorld world(kinematics_);
    world.AddStaticBox(box);
    test::ReferenceScene scene;
    scene.boxes.push_back(box);
    const double ref = test::ReferenceSceneClearance(world, PandaReady(), scene, 0.0002);
    const double clearance = world.Clearance(PandaReady());
    if (ref > 1e-4) {
      EXPECT_NEAR(clearance, std::min(ref, self_clearance), 2e-4) << "trial " << trial;
    } else {
      EXPECT_LT(clearance, 2e-4) << "trial " << trial;
    }
    const double margin = world.config().margin_m;
    if (ref > margin + 1e-3) {
      EXPECT_TRUE(world.IsValid(PandaReady())) << "trial " << trial << " ref " << ref;
      ++free;
    } else if (ref < margin - 1e-3) {
      EXPECT_FALSE(world.IsValid(PandaReady())) << "trial " << trial << " ref " << ref;
      ++colliding;
    }
  }
  EXPECT_GT(colliding, 5);
  EXPECT_GT(free, 5);
}

TEST_F(CollisionWorldTest, HumanCapsulesAreReplacedEachTick) {
  CollisionWorld world(kinematics_);
  const Eigen::Isometry3d T_tcp = kinematics_.ForwardKinematics(PandaReady());
  // a forearm across the hand, 5 cm below the TCP
  const Eigen::Vector3d p = T_tcp.translation() - Eigen::Vector3d(0, 0, 0.05);
  const Capsule across{p - Eigen::Vector3d(0, 0.2, 0), p + Eigen::Vector3d(0, 0.2, 0), 0.03};
  world.SetHumanCapsules(std::span(&across, 1));
  EXPECT_FALSE(world.IsValid(PandaReady()));
  EXPECT_EQ(world.ClearanceWithPair(PandaReady()).other, "human 0");
  // 12 cm below the TCP: the finger envelope reaches 1.66 cm past the TCP, the arm's radius is
  // 3 cm, so 7.34 cm clear, beyond the human margin
  const Capsule lower{across.p0_m - Eigen::Vector3d(0, 0, 0.07), across.p1_m - Eigen::Vector3d(0, 0, 0.07), 0.03};
  world.SetHumanCapsules(std::span(&lower, 1));
  EXPECT_TRUE(world.IsValid(PandaReady()));
  const ClearanceReport report = world.ClearanceWithPair(PandaReady());
  EXPECT_NEAR(report.distance_m, 0.12 - (0.12 - 0.1034) - 0.03, 1e-9);
  EXPECT_EQ(report.other, "human 0");
  EXPECT_EQ(report.robot_link, "panda_hand");
  // a full 18-capsule hand and arm in front of the gripper, then gone
  Eigen::Isometry3d T_hand = T_tcp;
  T_hand.translation() += Eigen::Vector3d(0.0, 0.0, -0.05);
  const std::vector<Capsule> arm = test::HumanArmCapsules(T_hand, {0.9, 0.3, 0.4});
  ASSERT_GE(arm.size(), 18u);  // palm parts, 15 digit segments, forearm, upper arm
  world.SetHumanCapsules(arm);
  EXPECT_FALSE(world.IsValid(PandaReady()));
  world.SetHumanCapsules({});
  EXPECT_TRUE(world.IsValid(PandaReady()));
  EXPECT_TRUE(world.human_capsules().empty());
}

TEST_F(CollisionWorldTest, ToolClearanceToHumanPlacesTheHandAtAPoseWithoutIk) {
  CollisionWorld world(kinematics_);
  const Eigen::Isometry3d T_tool = Eigen::Translation3d(0.5, 0.1, 0.3) *
                                   Eigen::AngleAxisd(2.5, Eigen::Vector3d(0.3, 1.0, 0.2).normalized());
  EXPECT_TRUE(std::isinf(world.ToolClearanceToHuman(T_tool)));  // no human
  // a 1 cm sphere 5 cm ahead of the TCP: the finger envelope's axis is 3.4 mm behind the TCP
  // (hand z 0.10 vs 0.1034), its radius 2 cm
  const Eigen::Vector3d ahead = T_tool * Eigen::Vector3d(0.0, 0.0, 0.05);
  const Capsule sphere{ahead, ahead, 0.01};
  world.SetHumanCapsules(std::span(&sphere, 1));
  EXPECT_NEAR(world.ToolClearanceToHuman(T_tool), 0.0534 - 0.02 - 0.01, 1e-9);
  // inside the finger envelope: zero, not negative
  const Eigen::Vector3d at_tcp = T_tool.translation();
  const Capsule inside{at_tcp, at_tcp, 0.01};
  world.SetHumanCapsules(std::span(&inside, 1));
  EXPECT_EQ(world.ToolClearanceToHuman(T_tool), 0.0);

  // the same as placing the whole robot by FK and measuring its tool-fixed capsules (link7,
  // the hand's housing, finger envelope and camera) against random human capsules
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(-0.15, 0.15);
  const Eigen::VectorXd q = PandaReady();
  const Eigen::Isometry3d T_ready = kinematics_.ForwardKinematics(q);
  const std::vector<Capsule> placed = world.RobotCapsulesAt(q);
  for (int trial = 0; trial < 50; ++trial) {
    const Eigen::Vector3d c = T_ready.translation() + Eigen::Vector3d(u(rng), u(rng), u(rng));
    const Capsule human{c, c + Eigen::Vector3d(u(rng), u(rng), u(rng)), 0.01 + 0.02 * std::abs(u(rng))};
    world.SetHumanCapsules(std::span(&human, 1));
    double expected = std::numeric_limits<double>::infinity();
    for (std::size_t k = 0; k < placed.size(); ++k) {
      const RobotCapsule& part = world.config().robot[k];
      if (part.link != "panda_link7" && part.link != "panda_hand") continue;
      if (part.region == RobotRegion::kTargetPalm) continue;
      const double d = std::sqrt(SegmentSegmentDistanceSquared(placed[k].p0_m, placed[k].p1_m, human.p0_m, human.p1_m)) -
                       placed[k].radius_m - human.radius_m;
      expected = std::min(expected, std::max(0.0, d));
    }
    EXPECT_NEAR(world.ToolClearanceToHuman(T_ready), expected, 1e-9) << "trial " << trial;
  }
  Eigen::Isometry3d bad = T_tool;
  bad.translation().x() = std::nan("");
  EXPECT_THROW(world.ToolClearanceToHuman(bad), std::invalid_argument);
}

TEST_F(CollisionWorldTest, ToolClearanceToObjectsMeasuresTheNeighbours) {
  CollisionWorld world(kinematics_);
  const Eigen::VectorXd q = PandaReady();
  const Eigen::Isometry3d T_ready = kinematics_.ForwardKinematics(q);
  EXPECT_TRUE(std::isinf(world.ToolClearanceToObjects(T_ready)));  // no objects
  // a capsule object: as the human test, 5 cm ahead of the TCP
  const Eigen::Vector3d ahead = T_ready * Eigen::Vector3d(0.0, 0.0, 0.05);
  world.SetObject(3, Capsule{ahead, ahead, 0.01});
  EXPECT_NEAR(world.ToolClearanceToObjects(T_ready), 0.0534 - 0.02 - 0.01, 1e-9);
  // beyond max_distance_m: something at least that
  EXPECT_NEAR(world.ToolClearanceToObjects(T_ready, 0.05), 0.0534 - 0.02 - 0.01, 1e-9);
  EXPECT_GE(world.ToolClearanceToObjects(T_ready, 0.01), 0.01);
  world.RemoveObject(3);

  // boxes turned at random near the hand, against the tool-fixed capsules sampled densely
  // (the point-box distance in closed form): FCL's capsule-box distance where the quick test
  // cannot decide
  const std::vector<Capsule> placed = world.RobotCapsulesAt(q);
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int trial = 0; trial < 30; ++trial) {
    Box box;
    box.T_base_box = Eigen::Translation3d(T_ready.translation() + 0.12 * Eigen::Vector3d(u(rng), u(rng), u(rng))) *
                     Eigen::AngleAxisd(3.0 * u(rng), Eigen::Vector3d(u(rng), u(rng), u(rng)).normalized());
    box.size_m = Eigen::Vector3d(0.02 + 0.03 * std::abs(u(rng)), 0.02 + 0.03 * std::abs(u(rng)), 0.02 + 0.03 * std::abs(u(rng)));
    world.SetObject(5, box);
    const Eigen::Isometry3d T_box_base = box.T_base_box.inverse();
    double expected = std::numeric_limits<double>::infinity();
    for (std::size_t k = 0; k < placed.size(); ++k) {
      const RobotCapsule& part = world.config().robot[k];
      if (part.link != "panda_link7" && part.link != "panda_hand") continue;
      if (part.region == RobotRegion::kTargetPalm) continue;
      for (int i = 0; i <= 2000; ++i) {
        const Eigen::Vector3d p = T_box_base * (placed[k].p0_m + (i / 2000.0) * (placed[k].p1_m - placed[k].p0_m));
        const Eigen::Vector3d outside = (p.cwiseAbs() - 0.5 * box.size_m).cwiseMax(0.0);
        expected = std::min(expected, std::max(0.0, outside.norm() - placed[k].radius_m));
      }
    }
    EXPECT_NEAR(world.ToolClearanceToObjects(T_ready), expected, 2e-4) << "trial " << trial;
    const double capped = world.ToolClearanceToObjects(T_ready, 0.02);
    if (expected < 0.02 - 2e-4) {
      EXPECT_NEAR(capped, expected, 2e-4) << "trial " << trial;
    } else {
      EXPECT_GE(capped, std::min(expected, 0.02) - 2e-4) << "trial " << trial;
    }
  }
  Eigen::Isometry3d bad = T_ready;
  bad.translation().y() = std::nan("");
  EXPECT_THROW(world.ToolClearanceToObjects(bad), std::invalid_argument);
}

TEST_F(CollisionWorldTest, ToolClearanceToStaticMeasuresTheTableAndNotTheObjects) {
  CollisionWorld world(kinematics_);
  const Eigen::Isometry3d T_ready = kinematics_.ForwardKinematics(PandaReady());
  ASSERT_TRUE(T_ready.linear().col(2).isApprox(-Eigen::Vector3d::UnitZ(), 1e-9)) << "ready points straight down";
  EXPECT_TRUE(std::isinf(world.ToolClearanceToStatic(T_ready)));  // no static boxes
  // an object under the hand is not the static scene
  const Eigen::Vector3d below = T_ready * Eigen::Vector3d(0.0, 0.0, 0.03);
  world.SetObject(1, Capsule{below, below, 0.005});
  EXPECT_TRUE(std::isinf(world.ToolClearanceToStatic(T_ready)));
  world.RemoveObject(1);
  // a table whose top is 3 cm below the TCP: the finger envelope (its axis 3.4 mm behind the
  // TCP, radius 2 cm, level) is 3 + 0.34 - 2 = 1.34 cm above it; the object clearance ignores it
  Box table;
  table.size_m = {1.0, 1.0, 0.1};
  table.T_base_box = Eigen::Translation3d(T_ready.translation() - Eigen::Vector3d(0.0, 0.0, 0.03 + 0.05));
  world.AddStaticBox(table);
  EXPECT_NEAR(world.ToolClearanceToStatic(T_ready), 0.0134, 1e-9);
  EXPECT_TRUE(std::isinf(world.ToolClearanceToObjects(T_ready)));
  // capped: something at least max_distance_m; pushed 2 cm down into it: 0
  EXPECT_GE(world.ToolClearanceToStatic(T_ready, 0.01), 0.01);
  EXPECT_EQ(world.ToolClearanceToStatic(Eigen::Translation3d(0.0, 0.0, -0.02) * T_ready), 0.0);
  Eigen::Isometry3d bad = T_ready;
  bad.translation().z() = std::nan("");
  EXPECT_THROW(world.ToolClearanceToStatic(bad), std::invalid_argument);
}

TEST_F(CollisionWorldTest, ArmClearanceMeasuresTheLinksBeforeTheToolAgainstObjectsAndBoxesOnly) {
  CollisionWorld world(kinematics_);
  const Eigen::VectorXd q = PandaReady();
  EXPECT_TRUE(std::isinf(world.ArmClearance(q)));  // nothing to keep clear of
  // a 1 cm sphere 1.5 cm beside the wrist's capsule (link6: centre (0, 0, -0.03), radius 5 cm),
  // on the side away from link7 (link6's -x)
  const Eigen::Isometry3d T_link6 = kinematics_.T_base_link(q, "panda_link6");
  const Eigen::Vector3d beside = T_link6 * Eigen::Vector3d(-(0.05 + 0.015 + 0.01), 0.0, -0.03);
  const Capsule sphere{beside, beside, 0.01};
  world.SetObject(4, sphere);
  EXPECT_NEAR(world.ArmClearance(q), 0.015, 1e-9);
  EXPECT_NEAR(world.Clearance(q), 0.015, 1e-9);
  EXPECT_GE(world.ArmClearance(q, 0.01), 0.01);  // capped
  // the same sphere as a static box: measured too (the box's own FCL distance)
  world.RemoveObject(4);
  Box box;
  box.size_m = {0.02, 0.02, 0.02};
  box.T_base_box = Eigen::Translation3d(beside);
  world.AddStaticBox(box);
  EXPECT_NEAR(world.ArmClearance(q), 0.015, 1e-6);
  world.ClearStaticBoxes();
  // as a human capsule it is not the arm's to measure (the human penalty scores the person)
  world.SetHumanCapsules(std::span(&sphere, 1));
  EXPECT_TRUE(std::isinf(world.ArmClearance(q)));
  EXPECT_NEAR(world.Clearance(q), 0.015, 1e-9);
  world.SetHumanCapsules({});
  // an object 3 cm under the TCP touches only the tool: the tool's clearance, not the arm's
  const Eigen::Isometry3d T_tcp = kinematics_.ForwardKinematics(q);
  const Eigen::Vector3d below = T_tcp * Eigen::Vector3d(0.0, 0.0, 0.03);
  world.SetObject(5, Capsule{below, below, 0.005});
  EXPECT_LT(world.ToolClearanceToObjects(T_tcp), 0.02);
  EXPECT_GT(world.ArmClearance(q), 0.1);
  // a wrist pushed into it: 0; a bad q throws
  world.SetObject(4, Capsule{T_link6 * Eigen::Vector3d(0.0, 0.0, -0.03), T_link6 * Eigen::Vector3d(0.0, 0.0, -0.03), 0.01});
  EXPECT_EQ(world.ArmClearance(q), 0.0);
  Eigen::VectorXd bad = q;
  bad[3] = std::nan("");
  EXPECT_THROW(world.ArmClearance(bad), std::invalid_argument);
  EXPECT_THROW(world.ArmClearance(Eigen::VectorXd::Zero(3)), std::invalid_argument);
}

TEST_F(CollisionWorldTest, TargetMayEnterBetweenTheFingersOnlyWhenAllowed) {
  CollisionWorld world(kinematics_);
  const Eigen::Isometry3d T_tcp = kinematics_.ForwardKinematics(PandaReady());
  const Eigen::Isometry3d T_hand = kinematics_.T_base_link(PandaReady(), "panda_hand");
  // a can-sized object (r 3 cm) between the finger pads, its top 1 mm short of the finger base
  // (hand z 0.0584), reaching down past the finger tips
  const Eigen::Vector3d top = T_hand * Eigen::Vector3d(0, 0, 0.0584 + 0.03 + 0.001);
  const Capsule can{top, T_tcp.translation() - Eigen::Vector3d(0, 0, 0.05), 0.03};
  world.SetObject(7, can);
  EXPECT_FALSE(world.IsValid(PandaReady(), TargetContact::kBetweenFingers));  // not the target yet
  world.SetTarget(7);
  EXPECT_FALSE(world.IsValid(PandaReady(), TargetContact::kForbidden));
  EXPECT_TRUE(world.IsValid(PandaReady(), TargetContact::kBetweenFingers));
  // pushed up into the palm: the target palm (up to the finger base at z 0.0584) stops it
  const Capsule deep{T_hand * Eigen::Vector3d(0, 0, 0.05), can.p1_m, 0.03};
  world.SetObject(7, deep);
  EXPECT_FALSE(world.IsValid(PandaReady(), TargetContact::kBetweenFingers));
  // another object in the same place is never allowed
  world.SetTarget(8);
  world.SetObject(7, can);
  EXPECT_FALSE(world.IsValid(PandaReady(), TargetContact::kBetweenFingers));
  // a box target behaves the same
  Box box;
  box.T_base_box = T_tcp;
  box.size_m = {0.05, 0.05, 0.05};
  world.RemoveObject(7);
  world.SetObject(8, box);
  EXPECT_TRUE(world.IsValid(PandaReady(), TargetContact::kBetweenFingers));
  EXPECT_FALSE(world.IsValid(PandaReady(), TargetContact::kForbidden));
  world.RemoveObject(8);
  EXPECT_TRUE(world.IsValid(PandaReady(), TargetContact::kForbidden));
}

TEST_F(CollisionWorldTest, TableUnderTheBaseIsNotACollision) {
  CollisionWorld world(kinematics_);
  world.AddStaticBox(test::DefaultTable());
  EXPECT_TRUE(world.IsValid(PandaReady()));
  // the hand 1 cm above the table top (its finger envelope reaches 1.66 cm past the TCP) is not
  Eigen::Isometry3d T_low = kinematics_.ForwardKinematics(PandaReady());
  T_low.translation() = Eigen::Vector3d(0.5, 0.0, 0.01);
  const Eigen::VectorXd seeds[] = {PandaReady()};
  const std::vector<IkSolution> low = kinematics_.SolveIk(T_low, seeds);
  ASSERT_FALSE(low.empty());
  EXPECT_FALSE(world.IsValid(low.front().q));
  EXPECT_EQ(world.ClearanceWithPair(low.front().q).other, "box 0");
}

TEST_F(CollisionWorldTest, MotionThroughAnObstacleIsInvalidThoughBothEndsAreFree) {
  CollisionWorld world(kinematics_);
  const Eigen::VectorXd q0 = Q({-0.8, -0.3, 0, -2.2, 0, 1.9, 0.785});
  const Eigen::VectorXd q1 = Q({0.8, -0.3, 0, -2.2, 0, 1.9, 0.785});
  EXPECT_TRUE(world.IsMotionValid(q0, q1));
  // a thin post in front of the robot, between the two ends
  world.AddStaticBox(AxisBox({0.45, 0.0, 0.4}, {0.02, 0.02, 0.8}));
  EXPECT_TRUE(world.IsValid(q0));
  EXPECT_TRUE(world.IsValid(q1));
  EXPECT_FALSE(world.IsMotionValid(q0, q1));
  // the step bound: no surface point moves more than motion_step_m between checked states
  const int steps = world.MotionSteps(q0, q1);
  EXPECT_GE(steps, static_cast<int>(1.6 * world.sweep_radius_m()[0] / world.config().motion_step_m));
  std::vector<Capsule> before = world.RobotCapsulesAt(q0);
  const Eigen::VectorXd q_step = q0 + (q1 - q0) / (steps - 1);
  const std::vector<Capsule> after = world.RobotCapsulesAt(q_step);
  for (std::size_t k = 0; k < before.size(); ++k) {
    EXPECT_LE((after[k].p0_m - before[k].p0_m).norm(), world.config().motion_step_m);
    EXPECT_LE((after[k].p1_m - before[k].p1_m).norm(), world.config().motion_step_m);
  }
}

TEST_F(CollisionWorldTest, RejectsBadInputNamingIt) {
  CollisionWorld world(kinematics_);
  Box box = AxisBox({0.5, 0, 0}, {0.1, -0.1, 0.1});
  EXPECT_TRUE(ThrowsWithMessage<std::invalid_argument>([&] { world.AddStaticBox(box); }, {"size must be positive"}));
  box = AxisBox({0.5, 0, std::nan("")}, {0.1, 0.1, 0.1});
  EXPECT_THROW(world.SetObject(1, box), std::invalid_argument);
  const Capsule bad{{0, 0, 0}, {0, 0, 1}, 0.0};
  EXPECT_THROW(world.SetHumanCapsules(std::span(&bad, 1)), std::invalid_argument);
  EXPECT_THROW(world.IsValid(Eigen::VectorXd::Zero(3)), std::invalid_argument);
  CollisionWorldConfig config;
  config.margin_m = -0.01;
  EXPECT_THROW(CollisionWorld(kinematics_, config), std::invalid_argument);
  config = {};
  config.robot[0].link = "panda_link42";
  EXPECT_THROW(CollisionWorld(kinematics_, config), std::invalid_argument);
  config = {};
  config.allowed_self_pairs.emplace_back("panda_link1", "tool");
  EXPECT_THROW(CollisionWorld(kinematics_, config), std::invalid_argument);
}

}  // namespace
}  // namespace vfas::planner
