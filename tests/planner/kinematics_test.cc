// planner::Kinematics: forward kinematics against the twin's (same URDF, Bullet), the Jacobian
// against KDL's solver and finite differences, IK round trips within the limits, the
// mid-range ranking, and input validation.

#include <cmath>
#include <random>
#include <stdexcept>
#include <string>

#include <gtest/gtest.h>
#include <kdl/chain.hpp>
#include <kdl/chainjnttojacsolver.hpp>
#include <kdl/jacobian.hpp>
#include <kdl/jntarray.hpp>
#include <kdl/tree.hpp>
#include <kdl_parser/kdl_parser.hpp>
#include <urdf_model/model.h>
#include <urdf_parser/urdf_parser.h>

#include "planner/kinematics.h"
#include "tests/planner/planner_test_util.h"
#include "tests/support/expect_throw.h"
#include "twin/sim_world.h"
#include "twin/twin_scene.h"

namespace vfas::planner {
namespace {

using vfas::test::ThrowsWithMessage;

double RotationError(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b) {
  return Eigen::AngleAxisd(a.linear().transpose() * b.linear()).angle();
}

TEST(KinematicsTest, ReadsThePandaChain) {
  const Kinematics kinematics;
  ASSERT_EQ(kinematics.num_joints(), 7);
  EXPECT_EQ(kinematics.joint_names().front(), "panda_joint1");
  EXPECT_EQ(kinematics.link_names().front(), "panda_link0");
  EXPECT_EQ(kinematics.link_names().back(), "panda_hand_tcp");
  EXPECT_NEAR(kinematics.limits().upper[3], -0.0698, 1e-12);
  EXPECT_NEAR(kinematics.limits().velocity[6], 2.61, 1e-12);
  EXPECT_NEAR(kinematics.limits().acceleration[1], 7.5, 1e-12);
}

TEST(KinematicsTest, ForwardKinematicsEqualsTheTwinsWithinNanometres) {
  const Kinematics kinematics;
  twin::TableConfig no_table;
  no_table.enabled = false;
  twin::TwinScene scene({}, {}, no_table, {});
  twin::SimRobot& robot = scene.robot();
  std::mt19937_64 rng(11);
  std::vector<Eigen::Isometry3d> links;
  for (int trial = 0; trial < 100; ++trial) {
    const Eigen::VectorXd q = test::RandomConfiguration(kinematics, rng);
    robot.ResetState(q, 0.04);
    kinematics.LinkPoses(q, &links);
    for (std::size_t l = 0; l < links.size(); ++l) {
      const std::string& name = kinematics.link_names()[l];
      const Eigen::Isometry3d T_twin = robot.T_base_link(name);
      EXPECT_LT((links[l].translation() - T_twin.translation()).norm(), 1e-9) << name << " trial " << trial;
      EXPECT_LT(RotationError(links[l], T_twin), 1e-9) << name << " trial " << trial;
    }
    const Eigen::Isometry3d T_tcp = kinematics.ForwardKinematics(q);
    EXPECT_TRUE(T_tcp.isApprox(links.back(), 1e-14));
    EXPECT_TRUE(kinematics.T_base_link(q, "panda_link5").isApprox(links[5], 1e-14));
  }
}

TEST(KinematicsTest, JacobianMatchesKdlAndFiniteDifferences) {
  const Kinematics kinematics;
  const urdf::ModelInterfaceSharedPtr model = urdf::parseURDFFile(VFAS_SOURCE_DIR "/assets/panda/panda.urdf");
  ASSERT_TRUE(model);
  model->root_link_->inertial.reset();
  KDL::Tree tree;
  ASSERT_TRUE(kdl_parser::treeFromUrdfModel(*model, tree));
  KDL::Chain chain;
  ASSERT_TRUE(tree.getChain("panda_link0", "panda_hand_tcp", chain));
  KDL::ChainJntToJacSolver solver(chain);
  std::mt19937_64 rng(12);
  for (int trial = 0; trial < 50; ++trial) {
    const Eigen::VectorXd q = test::RandomConfiguration(kinematics, rng);
    const Jacobian J = kinematics.CalcJacobian(q);
    KDL::JntArray q_kdl(7);
    q_kdl.data = q;
    KDL::Jacobian J_kdl(7);
    ASSERT_GE(solver.JntToJac(q_kdl, J_kdl), 0);
    EXPECT_LT((J - J_kdl.data).cwiseAbs().maxCoeff(), 1e-12) << "trial " << trial;
    // linear part against central differences of the TCP position
    for (int j = 0; j < 7; ++j) {
      Eigen::VectorXd qp = q, qm = q;
      qp[j] += 1e-6;
      qm[j] -= 1e-6;
      const Eigen::Vector3d dp = (kinematics.ForwardKinematics(qp).translation() -
                                  kinematics.ForwardKinematics(qm).translation()) / 2e-6;
      EXPECT_LT((dp - J.col(j).head<3>()).norm(), 1e-7) << "joint " << j;
    }
  }
}

TEST(KinematicsTest, IkRoundTripsAtRandomReachablePoses) {
  const Kinematics kinematics;
  std::mt19937_64 rng(13);
  IkOptions options;
  options.seed = 5;
  int solved = 0;
  constexpr int kTrials = 200;
  for (int trial = 0; trial < kTrials; ++trial) {
    const Eigen::VectorXd q_true = test::RandomConfiguration(kinematics, rng);
    const Eigen::Isometry3d T = kinematics.ForwardKinematics(q_true);
    const std::vector<IkSolution> solutions = kinematics.SolveIk(T, {}, options);
    if (solutions.empty()) continue;
    ++solved;
    for (const IkSolution& s : solutions) {
      const Eigen::Isometry3d T_s = kinematics.ForwardKinematics(s.q);
      EXPECT_LT((T_s.translation() - T.translation()).norm(), 1e-5) << "trial " << trial;
      EXPECT_LT(RotationError(T_s, T), 1e-5) << "trial " << trial;
      EXPECT_TRUE((s.q.array() >= kinematics.limits().lower.array()).all());
      EXPECT_TRUE((s.q.array() <= kinematics.limits().upper.array()).all());
      EXPECT_DOUBLE_EQ(s.limit_score, kinematics.LimitScore(s.q));
    }
    for (std::size_t i = 1; i < solutions.size(); ++i) {
      EXPECT_GE(solutions[i - 1].limit_score, solutions[i].limit_score);
    }
  }
  // uniform joint samples include poses near the limits that few seeds reach
  EXPECT_GE(solved, kTrials * 9 / 10);
}

TEST(KinematicsTest, IkFromTheTrueSeedReturnsItAndPrefersMidRange) {
  const Kinematics kinematics;
  const Eigen::VectorXd q = test::PandaReady();
  const Eigen::Isometry3d T = kinematics.ForwardKinematics(q);
  const Eigen::VectorXd seeds[] = {q};
  const std::vector<IkSolution> solutions = kinematics.SolveIk(T, seeds);
  ASSERT_FALSE(solutions.empty());
  // the seed converges at once; the returned order ranks by distance from the limits
  bool found_seed = false;
  for (const IkSolution& s : solutions) found_seed |= (s.q - q).norm() < 1e-6;
  EXPECT_TRUE(found_seed);
  EXPECT_GE(solutions.front().limit_score, kinematics.LimitScore(q) - 1e-12);
  EXPECT_DOUBLE_EQ(kinematics.LimitScore(kinematics.mid_range()), 1.0);
  EXPECT_DOUBLE_EQ(kinematics.LimitScore(kinematics.limits().upper), 0.0);
}

TEST(KinematicsTest, LocalIkStaysOnTheBranchItStartsFrom) {
  const Kinematics kinematics;
  const Eigen::VectorXd ready = test::PandaReady();
  // 3 cm down and 10 degrees about the approach from the ready pose: a nearby solution
  const Eigen::Isometry3d T = Eigen::Translation3d(0.0, 0.0, -0.03) * kinematics.ForwardKinematics(ready) *
                              Eigen::AngleAxisd(10.0 * M_PI / 180.0, Eigen::Vector3d::UnitZ());
  Eigen::VectorXd q = ready;
  ASSERT_TRUE(kinematics.SolveIkFrom(T, IkOptions{}, &q));
  const Eigen::Matrix<double, 6, 1> e = PoseError(kinematics.ForwardKinematics(q), T);
  EXPECT_LT(e.head<3>().norm(), 1e-7);
  EXPECT_LT(e.tail<3>().norm(), 1e-6);
  EXPECT_LT((q - ready).cwiseAbs().maxCoeff(), 0.3) << (q - ready).transpose();
  // the same pose from the other elbow (joint 1 turned half a turn, the shoulder flipped): the
  // solution it finds is on that branch, radians away from the first
  Eigen::VectorXd flipped = q;
  flipped[0] += (flipped[0] > 0.0 ? -1.0 : 1.0) * 2.5;
  flipped[1] = -flipped[1];
  Eigen::VectorXd other = flipped;
  ASSERT_TRUE(kinematics.SolveIkFrom(T, IkOptions{}, &other));
  EXPECT_GT((other - q).norm(), 1.0) << other.transpose();
  EXPECT_LT(PoseError(kinematics.ForwardKinematics(other), T).head<3>().norm(), 1e-7);
  // out of reach: not converged, the last iterate within the limits; bad input throws naming it
  Eigen::VectorXd far_q = ready;
  Eigen::Isometry3d far = Eigen::Isometry3d::Identity();
  far.translation() = Eigen::Vector3d(2.0, 0.0, 0.5);
  EXPECT_FALSE(kinematics.SolveIkFrom(far, IkOptions{}, &far_q));
  for (int j = 0; j < 7; ++j) {
    EXPECT_GE(far_q[j], kinematics.limits().lower[j]);
    EXPECT_LE(far_q[j], kinematics.limits().upper[j]);
  }
  Eigen::VectorXd nan_q = ready;
  nan_q[4] = std::nan("");
  EXPECT_TRUE(ThrowsWithMessage<std::invalid_argument>([&] { kinematics.SolveIkFrom(T, IkOptions{}, &nan_q); },
                                                       {"SolveIkFrom", "q"}));
  IkOptions no_iterations;
  no_iterations.max_iterations = 0;
  EXPECT_THROW(kinematics.SolveIkFrom(T, no_iterations, &q), std::invalid_argument);
}

TEST(KinematicsTest, UnreachablePoseHasNoSolution) {
  const Kinematics kinematics;
  Eigen::Isometry3d far = Eigen::Isometry3d::Identity();
  far.translation() = Eigen::Vector3d(2.0, 0.0, 0.5);
  EXPECT_TRUE(kinematics.SolveIk(far, {}).empty());
}

TEST(KinematicsTest, RejectsBadInputNamingIt) {
  const Kinematics kinematics;
  Eigen::VectorXd q = test::PandaReady();
  q[2] = std::nan("");
  EXPECT_TRUE(ThrowsWithMessage<std::invalid_argument>(
      [&] { kinematics.ForwardKinematics(q); },
      {"q must have 7 finite"}));
  EXPECT_THROW(kinematics.CalcJacobian(Eigen::VectorXd::Zero(6)), std::invalid_argument);
  Eigen::Isometry3d bad = Eigen::Isometry3d::Identity();
  bad(0, 3) = std::nan("");
  EXPECT_TRUE(ThrowsWithMessage<std::invalid_argument>([&] { kinematics.SolveIk(bad, {}); }, {"T_base_tip"}));
  bad = Eigen::Isometry3d::Identity();
  bad.linear() *= 2.0;
  EXPECT_THROW(kinematics.SolveIk(bad, {}), std::invalid_argument);
  EXPECT_THROW(kinematics.LinkIndex("panda_link9"), std::invalid_argument);
  KinematicsConfig missing;
  missing.urdf_path = "/nonexistent/robot.urdf";
  EXPECT_THROW(Kinematics{missing}, std::runtime_error);
  KinematicsConfig no_tip;
  no_tip.tip_link = "gripper_tip";
  EXPECT_THROW(Kinematics{no_tip}, std::invalid_argument);
  KinematicsConfig short_limits;
  short_limits.acceleration_limits = {1.0, 2.0};
  EXPECT_THROW(Kinematics{short_limits}, std::invalid_argument);
}

}  // namespace
}  // namespace vfas::planner
