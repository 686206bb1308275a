// Physics labelling of grasps (twin/grasp_labeler.h): the three cases (a centred box
// grasp succeeds, one 4 cm off the object fails, one inside the object is rejected), the shake
// acting, determinism across threads, and the hand-only URDF agreeing with panda.urdf.

#include "twin/grasp_labeler.h"

#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include <gtest/gtest.h>
#include <urdf_model/model.h>
#include <urdf_parser/urdf_parser.h>

#include "tests/support/expect_throw.h"

namespace vfas::twin {
namespace {

using Eigen::Isometry3d;
using Eigen::Vector3d;
using vfas::test::ThrowsWithMessage;

// A 4 × 6 × 8 cm box, 0.2 kg, its frame at its centre.
ObjectModel TestBox() {
  ObjectModel box;
  box.name = "test_box";
  const Shape part = Shape::Box(Vector3d(0.02, 0.03, 0.04), Isometry3d::Identity());
  box.visual = {part};
  box.collision = {part};
  box.mass_kg = 0.2;
  box.friction = 0.8;
  return box;
}

// Approach from above (grasp z = −Z of the box), closing across the 4 cm side (grasp y = X),
// the TCP on the box's vertical axis at height `tcp_z_m` (finger tips 5 mm further down).
Isometry3d TopGrasp(double tcp_z_m, double side_offset_m = 0.0) {
  Isometry3d T = Isometry3d::Identity();
  T.linear().col(1) = Vector3d::UnitX();
  T.linear().col(2) = -Vector3d::UnitZ();
  T.linear().col(0) = T.linear().col(1).cross(T.linear().col(2));
  T.translation() = Vector3d(0.0, side_offset_m, tcp_z_m);
  return T;
}

TEST(GraspLabelerTest, CentredBoxGraspSucceeds) {
  const GraspLabeler labeler(TestBox());
  // finger tips 2.5 cm below the top face, palm 2 cm above it
  const GraspLabel label = labeler.Label(TopGrasp(0.02));
  EXPECT_EQ(label.outcome, GraspOutcome::kSuccess) << to_string(label.outcome);
  EXPECT_TRUE(label.success());
  EXPECT_NEAR(label.closed_width_m, 0.04, 2e-3);
  // the close started near the box, not from the full 80 mm
  EXPECT_LT(label.preclosed_width_m, 0.06);
  EXPECT_GE(label.preclosed_width_m, 0.04);
  EXPECT_EQ(label.shake_phase_lost, -1);
  // close + six shake phases + settle were simulated
  EXPECT_GT(label.simulated_s, 6 * labeler.config().shake_period_s);
}

TEST(GraspLabelerTest, GraspFourCentimetresOffTheObjectFails) {
  const GraspLabeler labeler(TestBox());
  // the TCP 4 cm beyond the box's ±Y face (half size 3 cm): the fingers close on nothing
  const GraspLabel label = labeler.Label(TopGrasp(0.02, 0.03 + 0.04));
  EXPECT_FALSE(label.success());
  EXPECT_EQ(label.outcome, GraspOutcome::kMissed) << to_string(label.outcome);
  EXPECT_LT(label.closed_width_m, 0.003);
}

TEST(GraspLabelerTest, GraspInsideTheObjectIsRejected) {
  const GraspLabeler labeler(TestBox());
  // the TCP 2 cm below the box's centre: the palm (4.5 cm behind the TCP) is 1.5 cm inside it
  const Isometry3d inside = TopGrasp(-0.02);
  const GraspLabel label = labeler.Label(inside);
  EXPECT_EQ(label.outcome, GraspOutcome::kCollision) << to_string(label.outcome);
  EXPECT_EQ(label.simulated_s, 0.0);  // nothing simulated
  HandCollisionChecker checker(labeler);
  EXPECT_TRUE(checker.InCollision(inside));
  EXPECT_NEAR(checker.Penetration(inside), 0.015, 2e-3);
  // the checker keeps no state: the clear grasp is clear after the colliding one
  EXPECT_FALSE(checker.InCollision(TopGrasp(0.02)));
  EXPECT_EQ(checker.Penetration(TopGrasp(0.02)), 0.0);
  // a TCP at the centre is a deep but clear grasp: the 8 cm box fits between the fingers
  EXPECT_FALSE(checker.InCollision(TopGrasp(0.0)));
}

TEST(GraspLabelerTest, ShakeBeyondWhatFrictionHoldsMakesTheObjectSlip) {
  GraspLabelerConfig config;
  config.shake_linear_mps2 = 1000.0;  // 100 g: 200 N on the box against ~80 N of friction
  const GraspLabeler labeler(TestBox(), config);
  const GraspLabel label = labeler.Label(TopGrasp(0.02));
  EXPECT_EQ(label.outcome, GraspOutcome::kSlipped) << to_string(label.outcome);
  EXPECT_GE(label.shake_phase_lost, 0);
}

// A handover's grasp of the mustard (the episode handover_mustard, participant p4, seed 1 at a
// fixed 20 ms: the person let go, the lifted bottle fell out 0.5 s later). The TCP in the
// bottle's frame, closing across its 67 mm side, approaching 42° from above; `along_mm` moves
// it along the approach from where that episode's tracker aimed (z 154 mm; the body's straight
// sides end at 150 mm, the shoulder tapers to the cap at 168 mm).
Isometry3d MustardShoulderGrasp(double along_mm) {
  const Vector3d y = Vector3d(-0.19, -0.98, 0.07).normalized();
  const Vector3d x = y.cross(Vector3d(0.72, -0.19, -0.67)).normalized();
  Isometry3d T = Isometry3d::Identity();
  T.linear().col(0) = x;
  T.linear().col(1) = y;
  T.linear().col(2) = x.cross(y);
  T.translation() = Vector3d(0.0, 0.0, 0.154) + 1e-3 * along_mm * T.linear().col(2);
  return T;
}

TEST(GraspLabelerTest, UnderItsWeightABottlePinchedOnItsShoulderSlipsOutAndOneHeldByItsBodyDoesNot) {
  GraspLabelerConfig weighed;  // as `vfas dataset --label-gravity 9.81 --label-hang 0.3 --label-max-slip 0.01`
  weighed.gravity_mps2 = 9.81;
  weighed.hang_s = 0.3;
  weighed.max_slip_m = 0.01;
  const GraspLabeler labeler(MakeCatalogObject("mustard"), weighed);
  // where that episode's fingers closed, 8 mm short of the aim: the pads on the taper
  const GraspLabel shoulder = labeler.Label(MustardShoulderGrasp(-8.0));
  EXPECT_EQ(shoulder.outcome, GraspOutcome::kSlipped) << to_string(shoulder.outcome);
  // 4 mm deeper than the aim, the pads mostly on the straight sides
  const GraspLabel body = labeler.Label(MustardShoulderGrasp(4.0));
  EXPECT_EQ(body.outcome, GraspOutcome::kSuccess) << to_string(body.outcome);
  // weightless and judged by finger contact alone (the defaults), the shoulder grasp passes
  EXPECT_EQ(GraspLabeler(MakeCatalogObject("mustard")).Label(MustardShoulderGrasp(-8.0)).outcome,
            GraspOutcome::kSuccess);
}

TEST(GraspLabelerTest, LabelsAreIdenticalRepeatedAndOnAnyNumberOfThreads) {
  const GraspLabeler labeler(TestBox());
  std::vector<Isometry3d> grasps;
  for (int i = 0; i < 6; ++i) {
    Isometry3d T = TopGrasp(0.015 + 0.003 * i, 0.004 * (i - 3));
    T.rotate(Eigen::AngleAxisd(0.05 * i, Vector3d::UnitX()));
    grasps.push_back(T);
  }
  const std::vector<GraspLabel> one = labeler.LabelAll(grasps, 1);
  const std::vector<GraspLabel> two = labeler.LabelAll(grasps, 2);
  ASSERT_EQ(one.size(), grasps.size());
  ASSERT_EQ(two.size(), grasps.size());
  for (std::size_t i = 0; i < grasps.size(); ++i) {
    const GraspLabel again = labeler.Label(grasps[i]);
    for (const GraspLabel* other : {&two[i], &again}) {
      EXPECT_EQ(one[i].outcome, other->outcome) << "grasp " << i;
      EXPECT_EQ(one[i].closed_width_m, other->closed_width_m) << "grasp " << i;
      EXPECT_EQ(one[i].simulated_s, other->simulated_s) << "grasp " << i;
    }
  }
}

TEST(GraspLabelerTest, BadConfigurationNamesTheField) {
  GraspLabelerConfig config;
  config.grasp_force_n = 100.0;
  EXPECT_TRUE(ThrowsWithMessage<std::invalid_argument>(
      [&] { const GraspLabeler labeler(TestBox(), config); },
      {"grasp_force_n"}));
  for (const auto& [field, set] : std::vector<std::pair<std::string, void (*)(GraspLabelerConfig&)>>{
           {"gravity_mps2", [](GraspLabelerConfig& c) { c.gravity_mps2 = -1.0; }},
           {"hang_s", [](GraspLabelerConfig& c) { c.hang_s = NAN; }},
           {"max_slip_m", [](GraspLabelerConfig& c) { c.max_slip_m = 0.0; }}}) {
    GraspLabelerConfig bad;
    set(bad);
    EXPECT_TRUE(ThrowsWithMessage<std::invalid_argument>([&] { const GraspLabeler labeler(TestBox(), bad); },
                                                         {field}));
  }
  ObjectModel empty = TestBox();
  empty.collision.clear();
  EXPECT_THROW(GraspLabeler{empty}, std::invalid_argument);
  EXPECT_THROW(GraspLabeler(TestBox()).Label(Isometry3d(Eigen::Translation3d(NAN, 0, 0))), std::invalid_argument);
}

// The hand-only URDF must be the hand of panda.urdf, element for element.
TEST(GraspLabelerTest, HandUrdfMatchesThePandaUrdfsHand) {
  const urdf::ModelInterfaceSharedPtr hand = urdf::parseURDFFile(DefaultHandUrdfPath());
  const urdf::ModelInterfaceSharedPtr panda =
      urdf::parseURDFFile(std::string(VFAS_SOURCE_DIR) + "/assets/panda/panda.urdf");
  ASSERT_TRUE(hand && panda);
  EXPECT_EQ(hand->getRoot()->name, "panda_hand");
  const auto same_pose = [](const urdf::Pose& a, const urdf::Pose& b) {
    double ar, ap, ay, br, bp, by;
    a.rotation.getRPY(ar, ap, ay);
    b.rotation.getRPY(br, bp, by);
    return a.position.x == b.position.x && a.position.y == b.position.y && a.position.z == b.position.z &&
           ar == br && ap == bp && ay == by;
  };
  const auto same_geometry = [](const urdf::Geometry& a, const urdf::Geometry& b) {
    if (a.type != b.type) return false;
    switch (a.type) {
      case urdf::Geometry::BOX: {
        const auto &x = static_cast<const urdf::Box&>(a).dim, &y = static_cast<const urdf::Box&>(b).dim;
        return x.x == y.x && x.y == y.y && x.z == y.z;
      }
      case urdf::Geometry::CYLINDER:
        return static_cast<const urdf::Cylinder&>(a).radius == static_cast<const urdf::Cylinder&>(b).radius &&
               static_cast<const urdf::Cylinder&>(a).length == static_cast<const urdf::Cylinder&>(b).length;
      case urdf::Geometry::SPHERE:
        return static_cast<const urdf::Sphere&>(a).radius == static_cast<const urdf::Sphere&>(b).radius;
      default:
        return false;  // the hand has no meshes
    }
  };
  std::vector<urdf::LinkSharedPtr> links;
  hand->getLinks(links);
  EXPECT_EQ(links.size(), 6u);  // hand, 2 fingers, TCP, camera body, camera optical frame
  for (const urdf::LinkSharedPtr& link : links) {
    SCOPED_TRACE(link->name);
    const urdf::LinkConstSharedPtr theirs = panda->getLink(link->name);
    ASSERT_TRUE(theirs);
    ASSERT_EQ(link->collision_array.size(), theirs->collision_array.size());
    for (std::size_t i = 0; i < link->collision_array.size(); ++i) {
      EXPECT_TRUE(same_pose(link->collision_array[i]->origin, theirs->collision_array[i]->origin));
      EXPECT_TRUE(same_geometry(*link->collision_array[i]->geometry, *theirs->collision_array[i]->geometry));
    }
    ASSERT_EQ(link->visual_array.size(), theirs->visual_array.size());
    for (std::size_t i = 0; i < link->visual_array.size(); ++i) {
      EXPECT_TRUE(same_pose(link->visual_array[i]->origin, theirs->visual_array[i]->origin));
      EXPECT_TRUE(same_geometry(*link->visual_array[i]->geometry, *theirs->visual_array[i]->geometry));
    }
    ASSERT_EQ(static_cast<bool>(link->inertial), static_cast<bool>(theirs->inertial));
    if (link->inertial) {
      EXPECT_EQ(link->inertial->mass, theirs->inertial->mass);
      EXPECT_TRUE(same_pose(link->inertial->origin, theirs->inertial->origin));
      EXPECT_EQ(link->inertial->ixx, theirs->inertial->ixx);
      EXPECT_EQ(link->inertial->iyy, theirs->inertial->iyy);
      EXPECT_EQ(link->inertial->izz, theirs->inertial->izz);
    }
    if (link->parent_joint) {
      const urdf::Joint& a = *link->parent_joint;
      const urdf::JointConstSharedPtr b = panda->getJoint(a.name);
      ASSERT_TRUE(b);
      EXPECT_EQ(a.type, b->type);
      EXPECT_EQ(a.parent_link_name, b->parent_link_name);
      EXPECT_TRUE(same_pose(a.parent_to_joint_origin_transform, b->parent_to_joint_origin_transform));
      EXPECT_EQ(a.axis.x, b->axis.x);
      EXPECT_EQ(a.axis.y, b->axis.y);
      EXPECT_EQ(a.axis.z, b->axis.z);
      ASSERT_EQ(static_cast<bool>(a.limits), static_cast<bool>(b->limits));
      if (a.limits) {
        EXPECT_EQ(a.limits->lower, b->limits->lower);
        EXPECT_EQ(a.limits->upper, b->limits->upper);
        EXPECT_EQ(a.limits->effort, b->limits->effort);
        EXPECT_EQ(a.limits->velocity, b->limits->velocity);
      }
      EXPECT_EQ(static_cast<bool>(a.mimic), static_cast<bool>(b->mimic));
    }
  }
}

}  // namespace
}  // namespace vfas::twin
