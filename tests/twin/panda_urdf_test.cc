// Checks assets/panda/panda.urdf against the published Panda facts (docs/FACTS.md §3 and §1):
// joint table and limits, identified masses and centres of mass, physical inertias, the capsule
// collision model, the wrist camera's view of the fingers, and KDL forward kinematics against
// the hand-coded reference of panda_reference.h.

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <memory>
#include <numbers>
#include <random>
#include <set>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <console_bridge/console.h>
#include <gtest/gtest.h>
#include <kdl/chain.hpp>
#include <kdl/chainfksolverpos_recursive.hpp>
#include <kdl/frames.hpp>
#include <kdl/jntarray.hpp>
#include <kdl/tree.hpp>
#include <kdl_parser/kdl_parser.hpp>
#include <urdf_model/model.h>
#include <urdf_parser/urdf_parser.h>

#include "tests/twin/panda_reference.h"

#ifndef VFAS_SOURCE_DIR
#define VFAS_SOURCE_DIR "."  // the test CMake defines it; "." means: run from the repository root
#endif

namespace vfas::test {
namespace {

constexpr char kPandaUrdfPath[] = VFAS_SOURCE_DIR "/assets/panda/panda.urdf";
constexpr double kExact = 1e-12;  // for numbers written in the file and parsed back
constexpr double kDeg = std::numbers::pi / 180.0;

// Collects what urdfdom logs (through console_bridge) at warning level or above while alive.
class ConsoleBridgeRecorder final : public console_bridge::OutputHandler {
 public:
  ConsoleBridgeRecorder() { console_bridge::useOutputHandler(this); }
  ~ConsoleBridgeRecorder() override { console_bridge::restorePreviousOutputHandler(); }
  ConsoleBridgeRecorder(const ConsoleBridgeRecorder&) = delete;
  ConsoleBridgeRecorder& operator=(const ConsoleBridgeRecorder&) = delete;

  void log(const std::string& text, console_bridge::LogLevel level, const char* filename,
           int line) override {
    if (level >= console_bridge::CONSOLE_BRIDGE_LOG_WARN) {
      messages_.push_back(std::string(filename) + ":" + std::to_string(line) + ": " + text);
    }
  }
  const std::vector<std::string>& messages() const { return messages_; }

 private:
  std::vector<std::string> messages_;
};

Eigen::Vector3d ToEigen(const urdf::Vector3& v) { return {v.x, v.y, v.z}; }

Eigen::Isometry3d ToEigen(const urdf::Pose& pose) {
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.linear() =
      Eigen::Quaterniond(pose.rotation.w, pose.rotation.x, pose.rotation.y, pose.rotation.z)
          .toRotationMatrix();
  t.translation() = ToEigen(pose.position);
  return t;
}

Eigen::Isometry3d ToEigen(const KDL::Frame& frame) {
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) t.linear()(r, c) = frame.M(r, c);
    t.translation()[r] = frame.p[r];
  }
  return t;
}

// Angle (rad) of the rotation that takes a to b.
double AngleBetween(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b) {
  return Eigen::AngleAxisd(a.transpose() * b).angle();
}

Eigen::Vector3d ToVector(const std::array<double, 3>& a) { return {a[0], a[1], a[2]}; }

class PandaUrdfTest : public ::testing::Test {
 protected:
  void SetUp() override {
    {
      ConsoleBridgeRecorder recorder;
      model_ = urdf::parseURDFFile(kPandaUrdfPath);
      log_ = recorder.messages();
    }
    ASSERT_NE(model_, nullptr) << "could not parse " << kPandaUrdfPath;
    for (const std::string& message : log_) ADD_FAILURE() << "urdfdom logged: " << message;
  }

  const urdf::ModelInterface& model() const { return *model_; }

  const urdf::Link& GetLink(const std::string& name) const {
    const urdf::LinkConstSharedPtr link = model_->getLink(name);
    if (!link) throw std::runtime_error("no link named " + name);
    return *link;
  }

  const urdf::Joint& GetJoint(const std::string& name) const {
    const urdf::JointConstSharedPtr joint = model_->getJoint(name);
    if (!joint) throw std::runtime_error("no joint named " + name);
    return *joint;
  }

  urdf::ModelInterfaceSharedPtr model_;
  std::vector<std::string> log_;
};

TEST_F(PandaUrdfTest, HasTheExpectedLinksRootedAtTheBase) {
  EXPECT_EQ(model().getName(), "panda");
  EXPECT_EQ(model().getRoot()->name, "panda_link0");
  std::set<std::string> names;
  for (const auto& [name, link] : model().links_) names.insert(name);
  const std::set<std::string> expected = {
      "panda_link0",    "panda_link1", "panda_link2",         "panda_link3",
      "panda_link4",    "panda_link5", "panda_link6",         "panda_link7",
      "panda_link8",    "panda_hand",  "panda_leftfinger",    "panda_rightfinger",
      "panda_hand_tcp", "camera_link", "camera_optical_frame"};
  EXPECT_EQ(names, expected);
}

// Joint names, types, parents, origins, axes and limits against FACTS.md §3 (FCI table).
TEST_F(PandaUrdfTest, ArmJointsMatchPublishedChainAndFciLimits) {
  for (int i = 0; i < kPandaDof; ++i) {
    const std::string name = "panda_joint" + std::to_string(i + 1);
    SCOPED_TRACE(name);
    const urdf::Joint& joint = GetJoint(name);
    EXPECT_EQ(joint.type, urdf::Joint::REVOLUTE);
    EXPECT_EQ(joint.parent_link_name, "panda_link" + std::to_string(i));
    EXPECT_EQ(joint.child_link_name, "panda_link" + std::to_string(i + 1));
    EXPECT_EQ(ToEigen(joint.axis), Eigen::Vector3d::UnitZ());

    const Eigen::Isometry3d T_expected = internal::OriginTransform(kPandaArmJointOrigins[i]);
    const Eigen::Isometry3d T_actual = ToEigen(joint.parent_to_joint_origin_transform);
    EXPECT_EQ(T_actual.translation(), T_expected.translation());
    EXPECT_LT(AngleBetween(T_actual.linear(), T_expected.linear()), kExact);

    ASSERT_NE(joint.limits, nullptr);
    EXPECT_EQ(joint.limits->lower, kPandaQMin[i]);
    EXPECT_EQ(joint.limits->upper, kPandaQMax[i]);
    EXPECT_EQ(joint.limits->velocity, kPandaQdMax[i]);
    EXPECT_EQ(joint.limits->effort, kPandaEffortMax[i]);
  }
}

TEST_F(PandaUrdfTest, FixedFramesMatchPublishedOffsets) {
  struct Fixed {
    const char* name;
    const char* parent;
    const char* child;
    PandaJointOrigin origin;
  };
  const std::array<Fixed, 3> fixed = {{
      {"panda_joint8", "panda_link7", "panda_link8", kPandaFlangeInLink7},
      {"panda_hand_joint", "panda_link8", "panda_hand", kPandaHandInFlange},
      {"panda_hand_tcp_joint", "panda_hand", "panda_hand_tcp", kPandaTcpInHand},
  }};
  for (const Fixed& f : fixed) {
    SCOPED_TRACE(f.name);
    const urdf::Joint& joint = GetJoint(f.name);
    EXPECT_EQ(joint.type, urdf::Joint::FIXED);
    EXPECT_EQ(joint.parent_link_name, f.parent);
    EXPECT_EQ(joint.child_link_name, f.child);
    const Eigen::Isometry3d T_expected = internal::OriginTransform(f.origin);
    const Eigen::Isometry3d T_actual = ToEigen(joint.parent_to_joint_origin_transform);
    EXPECT_EQ(T_actual.translation(), T_expected.translation());
    EXPECT_LT(AngleBetween(T_actual.linear(), T_expected.linear()), kExact);
  }
  for (const char* name : {"camera_joint", "camera_optical_joint"}) {
    EXPECT_EQ(GetJoint(name).type, urdf::Joint::FIXED) << name;
  }
  EXPECT_EQ(GetJoint("camera_joint").parent_link_name, "panda_hand");
  EXPECT_EQ(GetJoint("camera_joint").child_link_name, "camera_link");
  EXPECT_EQ(GetJoint("camera_optical_joint").parent_link_name, "camera_link");
  EXPECT_EQ(GetJoint("camera_optical_joint").child_link_name, "camera_optical_frame");
}

TEST_F(PandaUrdfTest, FingersSlideApartAlongHandYWithGripperLimits) {
  const std::array<std::pair<const char*, const char*>, 2> fingers = {
      {{"panda_finger_joint1", "panda_leftfinger"}, {"panda_finger_joint2", "panda_rightfinger"}}};
  for (std::size_t i = 0; i < fingers.size(); ++i) {
    SCOPED_TRACE(fingers[i].first);
    const urdf::Joint& joint = GetJoint(fingers[i].first);
    EXPECT_EQ(joint.type, urdf::Joint::PRISMATIC);
    EXPECT_EQ(joint.parent_link_name, "panda_hand");
    EXPECT_EQ(joint.child_link_name, fingers[i].second);
    EXPECT_EQ(ToEigen(joint.axis), (i == 0 ? 1.0 : -1.0) * Eigen::Vector3d::UnitY());
    const Eigen::Isometry3d T_hand_joint = ToEigen(joint.parent_to_joint_origin_transform);
    EXPECT_EQ(T_hand_joint.translation(), ToVector(kPandaFingerInHand.xyz_m));
    EXPECT_TRUE(T_hand_joint.linear().isIdentity(kExact));
    ASSERT_NE(joint.limits, nullptr);
    EXPECT_EQ(joint.limits->lower, kPandaFingerMin_m);
    EXPECT_EQ(joint.limits->upper, kPandaFingerMax_m);
    EXPECT_EQ(joint.limits->velocity, kPandaFingerVelocityMax_mps);
    EXPECT_EQ(joint.limits->effort, kPandaFingerEffortMax_N);
  }
  const urdf::Joint& joint2 = GetJoint("panda_finger_joint2");
  ASSERT_NE(joint2.mimic, nullptr);
  EXPECT_EQ(joint2.mimic->joint_name, "panda_finger_joint1");
  EXPECT_EQ(joint2.mimic->multiplier, 1.0);
  EXPECT_EQ(joint2.mimic->offset, 0.0);
  EXPECT_EQ(GetJoint("panda_finger_joint1").mimic, nullptr);
}

TEST_F(PandaUrdfTest, MovableJointsHaveSmallDampingAndFriction) {
  for (const auto& [name, joint] : model().joints_) {
    if (joint->type == urdf::Joint::FIXED) continue;
    SCOPED_TRACE(name);
    ASSERT_NE(joint->dynamics, nullptr);
    EXPECT_GT(joint->dynamics->damping, 0.0);
    EXPECT_LE(joint->dynamics->damping, 1.0);
    EXPECT_GE(joint->dynamics->friction, 0.0);
    EXPECT_LE(joint->dynamics->friction, 1.0);
  }
}

// Gaz et al. 2019 identified masses (kg) and centres of mass (m, link frame), FACTS.md §3.
TEST_F(PandaUrdfTest, MassesAndCentresOfMassMatchGaz2019) {
  struct Identified {
    const char* link;
    double mass_kg;
    Eigen::Vector3d com_m;
  };
  const std::array<Identified, 9> identified = {{
      {"panda_link0", 0.6298, {-0.0410, -0.0001, 0.0500}},
      {"panda_link1", 4.9707, {0.0039, 0.0021, -0.0476}},
      {"panda_link2", 0.6469, {-0.0031, -0.0287, 0.0035}},
      {"panda_link3", 3.2286, {0.0275, 0.0393, -0.0665}},
      {"panda_link4", 3.5879, {-0.0532, 0.1044, 0.0275}},
      {"panda_link5", 1.2259, {-0.0120, 0.0411, -0.0384}},
      {"panda_link6", 1.6666, {0.0601, -0.0141, -0.0105}},
      {"panda_link7", 0.7355, {0.0105, -0.0043, 0.0616}},
      {"panda_hand", 0.73, {-0.01, 0.0, 0.03}},
  }};
  for (const Identified& id : identified) {
    SCOPED_TRACE(id.link);
    const urdf::Link& link = GetLink(id.link);
    ASSERT_NE(link.inertial, nullptr);
    EXPECT_EQ(link.inertial->mass, id.mass_kg);
    EXPECT_EQ(ToEigen(link.inertial->origin.position), id.com_m);
  }
  for (const char* finger : {"panda_leftfinger", "panda_rightfinger"}) {
    ASSERT_NE(GetLink(finger).inertial, nullptr) << finger;
    EXPECT_EQ(GetLink(finger).inertial->mass, 0.015) << finger;
  }
  ASSERT_NE(GetLink("camera_link").inertial, nullptr);
  EXPECT_NEAR(GetLink("camera_link").inertial->mass, 0.03, 0.01);
  for (const char* frame : {"panda_link8", "panda_hand_tcp", "camera_optical_frame"}) {
    EXPECT_EQ(GetLink(frame).inertial, nullptr) << frame << " is a massless frame";
  }
}

TEST_F(PandaUrdfTest, EveryInertiaIsPositiveDefiniteAndSatisfiesTriangleInequality) {
  int checked = 0;
  for (const auto& [name, link] : model().links_) {
    if (!link->inertial) continue;
    SCOPED_TRACE(name);
    const urdf::Inertial& in = *link->inertial;
    EXPECT_GT(in.mass, 0.0);
    Eigen::Matrix3d inertia;
    // clang-format off
    inertia << in.ixx, in.ixy, in.ixz,
               in.ixy, in.iyy, in.iyz,
               in.ixz, in.iyz, in.izz;
    // clang-format on
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> solver(inertia);
    ASSERT_EQ(solver.info(), Eigen::Success);
    const Eigen::Vector3d principal = solver.eigenvalues();  // ascending
    EXPECT_GT(principal[0], 0.0);
    EXPECT_GE(principal[0] + principal[1], principal[2] * (1.0 - 1e-12));
    ++checked;
  }
  EXPECT_EQ(checked, 12);  // links 0-7, hand, two fingers, camera
}

// One capsule of FACTS.md §3: radius, segment length, centre in the link frame, axis.
struct Capsule {
  double radius_m;
  double length_m;
  Eigen::Vector3d centre_m;
  Eigen::Vector3d axis;
};

void ExpectCapsule(const urdf::Link& link, int n, const Capsule& capsule) {
  SCOPED_TRACE(link.name + " capsule " + std::to_string(n));
  const std::string prefix = "capsule_" + std::to_string(n);
  const auto find = [&](const std::string& name) -> const urdf::Collision* {
    for (const auto& collision : link.collision_array) {
      if (collision->name == name) return collision.get();
    }
    ADD_FAILURE() << "no collision named " << name;
    return nullptr;
  };

  const urdf::Collision* cyl = find(prefix + "_cyl");
  if (cyl != nullptr) {
    const auto geometry = std::dynamic_pointer_cast<urdf::Cylinder>(cyl->geometry);
    ASSERT_NE(geometry, nullptr) << prefix << "_cyl is not a cylinder";
    EXPECT_NEAR(geometry->radius, capsule.radius_m, kExact);
    EXPECT_NEAR(geometry->length, capsule.length_m, kExact);
    const Eigen::Isometry3d T_link_cyl = ToEigen(cyl->origin);
    EXPECT_LT((T_link_cyl.translation() - capsule.centre_m).norm(), kExact)
        << "centre at " << T_link_cyl.translation().transpose();
    // a cylinder runs along its own z; either sign is the same cylinder
    EXPECT_NEAR(std::abs(T_link_cyl.linear().col(2).dot(capsule.axis)), 1.0, kExact);
  }
  for (int end = 0; end < 2; ++end) {
    const urdf::Collision* sphere = find(prefix + "_end" + std::to_string(end));
    if (sphere == nullptr) continue;
    const auto geometry = std::dynamic_pointer_cast<urdf::Sphere>(sphere->geometry);
    ASSERT_NE(geometry, nullptr) << prefix << "_end" << end << " is not a sphere";
    EXPECT_NEAR(geometry->radius, capsule.radius_m, kExact);
    const Eigen::Vector3d expected =
        capsule.centre_m + (end == 0 ? -0.5 : 0.5) * capsule.length_m * capsule.axis;
    EXPECT_LT((ToEigen(sphere->origin.position) - expected).norm(), kExact)
        << "end" << end << " at " << ToEigen(sphere->origin.position).transpose();
  }
}

TEST_F(PandaUrdfTest, CollisionCapsulesMatchFactsAsCylinderPlusTwoEndSpheres) {
  const Eigen::Vector3d x = Eigen::Vector3d::UnitX();
  const Eigen::Vector3d y = Eigen::Vector3d::UnitY();
  const Eigen::Vector3d z = Eigen::Vector3d::UnitZ();
  struct LinkCapsules {
    const char* link;
    std::vector<Capsule> capsules;
  };
  const std::vector<LinkCapsules> expected = {
      {"panda_link0", {{0.06, 0.03, {-0.075, 0, 0.06}, x}}},
      {"panda_link1", {{0.06, 0.283, {0, 0, -0.1915}, z}}},
      {"panda_link2", {{0.06, 0.12, {0, 0, 0}, z}}},
      {"panda_link3", {{0.06, 0.15, {0, 0, -0.145}, z}}},
      {"panda_link4", {{0.06, 0.12, {0, 0, 0}, z}}},
      {"panda_link5", {{0.06, 0.10, {0, 0, -0.26}, z}, {0.025, 0.14, {0, 0.08, -0.13}, z}}},
      {"panda_link6", {{0.05, 0.08, {0, 0, -0.03}, z}}},
      {"panda_link7", {{0.04, 0.14, {0, 0, 0.01}, z}, {0.03, 0.01, {0.06, 0, 0.082}, x}}},
  };
  for (const LinkCapsules& lc : expected) {
    const urdf::Link& link = GetLink(lc.link);
    EXPECT_EQ(link.collision_array.size(), 3 * lc.capsules.size())
        << lc.link << " has collisions beyond its capsules";
    for (std::size_t n = 0; n < lc.capsules.size(); ++n) {
      ExpectCapsule(link, static_cast<int>(n), lc.capsules[n]);
    }
  }
}

// Regression: FACTS.md's hand capsules fill the space between the fingers (one wraps the
// finger region, the other reaches 2.2 cm past the finger base), which pushed every grasped
// object out of the gripper. The hand's collision geometry must stay above the finger base.
TEST_F(PandaUrdfTest, HandCollisionLeavesTheSpaceBetweenTheFingersFree) {
  const urdf::Link& hand = GetLink("panda_hand");
  ASSERT_FALSE(hand.collision_array.empty());
  for (const auto& collision : hand.collision_array) {
    SCOPED_TRACE(collision->name);
    const Eigen::Vector3d centre = ToEigen(collision->origin.position);
    double half_height = 0.0;
    if (const auto box = std::dynamic_pointer_cast<urdf::Box>(collision->geometry)) {
      half_height = 0.5 * box->dim.z;
    } else if (const auto cylinder = std::dynamic_pointer_cast<urdf::Cylinder>(collision->geometry)) {
      half_height = 0.5 * cylinder->length;  // the hand's cylinders stand along z
    } else {
      FAIL() << "unexpected geometry";
    }
    EXPECT_LE(centre.z() + half_height, kPandaFingerInHand.xyz_m[2] + 1e-9);
  }
}

// A Panda finger: ~2 cm wide along hand x, ~1 cm thick along the closing axis, ~5 cm long,
// its pad the inner face, so the pads meet at q = 0 and stand 80 mm apart at q = 0.04 m.
TEST_F(PandaUrdfTest, FingerBoxesHavePadsOnTheirInnerFaces) {
  for (const char* name : {"panda_leftfinger", "panda_rightfinger"}) {
    SCOPED_TRACE(name);
    const urdf::Link& link = GetLink(name);
    ASSERT_EQ(link.collision_array.size(), 1u);
    const urdf::Collision& collision = *link.collision_array[0];
    const auto box = std::dynamic_pointer_cast<urdf::Box>(collision.geometry);
    ASSERT_NE(box, nullptr);
    EXPECT_NEAR(box->dim.x, 0.02, 0.005);
    EXPECT_NEAR(box->dim.y, 0.01, 0.003);
    EXPECT_NEAR(box->dim.z, 0.05, 0.01);
    const Eigen::Isometry3d T_finger_box = ToEigen(collision.origin);
    EXPECT_TRUE(T_finger_box.linear().isIdentity(kExact));
    // the finger's slide direction in its own frame (its frame is parallel to the hand's)
    const Eigen::Vector3d outward = ToEigen(link.parent_joint->axis);
    const double inner_face = T_finger_box.translation().dot(outward) - 0.5 * box->dim.y;
    EXPECT_NEAR(inner_face, 0.0, kExact);
    EXPECT_NEAR(T_finger_box.translation().z() - 0.5 * box->dim.z, 0.0, kExact)
        << "the finger should start at its joint";
  }
}

// The finger tip point of a finger, in the hand frame, at opening q (m).
Eigen::Vector3d FingerTipInHand(const urdf::Link& finger, double q_m) {
  const urdf::Joint& joint = *finger.parent_joint;
  const auto box = std::dynamic_pointer_cast<urdf::Box>(finger.collision_array.at(0)->geometry);
  const Eigen::Vector3d box_centre = ToEigen(finger.collision_array.at(0)->origin.position);
  return ToEigen(joint.parent_to_joint_origin_transform.position) + q_m * ToEigen(joint.axis) +
         box_centre + Eigen::Vector3d(0, 0, 0.5 * box->dim.z);
}

// The wrist D405 (FACTS.md §1: about 87° x 58° field of view, ideal range 7-50 cm) must look
// along the hand with image "down" toward the fingers, the TCP in view or just below its edge.
TEST_F(PandaUrdfTest, WristCameraLooksAlongTheHandAtTheFingers) {
  const Eigen::Isometry3d T_hand_optical =
      ToEigen(GetJoint("camera_joint").parent_to_joint_origin_transform) *
      ToEigen(GetJoint("camera_optical_joint").parent_to_joint_origin_transform);
  const double axis_angle = std::acos(
      std::clamp(T_hand_optical.linear().col(2).dot(Eigen::Vector3d::UnitZ()), -1.0, 1.0));
  EXPECT_LT(axis_angle, 30.0 * kDeg);

  constexpr double kHalfHorizontalFov = 0.5 * 87.0 * kDeg;
  constexpr double kHalfVerticalFov = 0.5 * 58.0 * kDeg;
  constexpr double kJustBelowBottomEdge = 5.0 * kDeg;
  const auto expect_in_view = [&](const Eigen::Vector3d& p_hand, const std::string& what) {
    const Eigen::Vector3d p_optical = T_hand_optical.inverse() * p_hand;
    SCOPED_TRACE(what + " at " + ::testing::PrintToString(p_optical.transpose()) +
                 " in the optical frame");
    EXPECT_GT(p_optical.z(), 0.0) << "behind the camera";
    EXPECT_LE(std::abs(std::atan2(p_optical.x(), p_optical.z())), kHalfHorizontalFov);
    const double below_axis = std::atan2(p_optical.y(), p_optical.z());  // image y points down
    EXPECT_GT(below_axis, 0.0) << "should be in the lower half of the image";
    EXPECT_LE(below_axis, kHalfVerticalFov + kJustBelowBottomEdge);
    return p_optical;
  };

  const Eigen::Vector3d p_hand_tcp =
      ToEigen(GetJoint("panda_hand_tcp_joint").parent_to_joint_origin_transform.position);
  const Eigen::Vector3d p_optical_tcp = expect_in_view(p_hand_tcp, "TCP");
  EXPECT_GE(p_optical_tcp.norm(), 0.07) << "TCP closer than the D405's ideal range";
  EXPECT_LE(p_optical_tcp.norm(), 0.50);
  for (const char* finger : {"panda_leftfinger", "panda_rightfinger"}) {
    for (const double q_m : {kPandaFingerMin_m, kPandaFingerMax_m}) {
      expect_in_view(FingerTipInHand(GetLink(finger), q_m),
                     std::string(finger) + " tip, q = " + std::to_string(q_m));
    }
  }
}

TEST_F(PandaUrdfTest, VisualsArePrimitivesWithColouredMaterials) {
  for (const auto& [name, link] : model().links_) {
    for (const auto& visual : link->visual_array) {
      SCOPED_TRACE(name + "/" + visual->name);
      ASSERT_NE(visual->geometry, nullptr);
      EXPECT_NE(visual->geometry->type, urdf::Geometry::MESH);
      ASSERT_NE(visual->material, nullptr);
      EXPECT_GT(visual->material->color.a, 0.0f);
    }
  }
  for (const char* name : {"panda_link0", "panda_link1", "panda_link2", "panda_link3",
                           "panda_link4", "panda_link5", "panda_link6", "panda_link7", "panda_hand",
                           "panda_leftfinger", "panda_rightfinger", "camera_link"}) {
    EXPECT_FALSE(GetLink(name).visual_array.empty()) << name << " has no visual";
  }
}

// Franka's published Denavit-Hartenberg table (Craig's convention: a_{i-1}, d_i, alpha_{i-1}),
// a second parameterisation of the same chain, pins the hand-coded reference itself.
TEST(PandaReferenceTest, AgreesWithFrankaDhTableAndKnownPoses) {
  struct Dh {
    double a_m, d_m, alpha_rad;
  };
  constexpr double kHalfPi = std::numbers::pi / 2;
  const std::array<Dh, 8> dh = {{{0, 0.333, 0},
                                 {0, 0, -kHalfPi},
                                 {0, 0.316, kHalfPi},
                                 {0.0825, 0, kHalfPi},
                                 {-0.0825, 0.384, -kHalfPi},
                                 {0, 0, kHalfPi},
                                 {0.088, 0, kHalfPi},
                                 {0, 0.107, 0}}};
  std::mt19937 gen(7);
  for (int trial = 0; trial < 20; ++trial) {
    Eigen::Matrix<double, kPandaDof, 1> q;
    for (int i = 0; i < kPandaDof; ++i) {
      q[i] = std::uniform_real_distribution<double>(kPandaQMin[i], kPandaQMax[i])(gen);
    }
    const PandaReferencePoses poses = CalcPandaReferencePoses(q);
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    for (int i = 0; i < 8; ++i) {
      const double theta = i < kPandaDof ? q[i] : 0.0;
      T = T * Eigen::AngleAxisd(dh[i].alpha_rad, Eigen::Vector3d::UnitX()) *
          Eigen::Translation3d(dh[i].a_m, 0, 0) *
          Eigen::AngleAxisd(theta, Eigen::Vector3d::UnitZ()) *
          Eigen::Translation3d(0, 0, dh[i].d_m);
      const Eigen::Isometry3d& T_ref = i < kPandaDof ? poses.T_base_link[i] : poses.T_base_flange;
      EXPECT_LT((T.translation() - T_ref.translation()).norm(), 1e-12) << "frame " << i + 1;
      EXPECT_LT(AngleBetween(T.linear(), T_ref.linear()), 1e-12) << "frame " << i + 1;
    }
  }

  // at q = 0 the arm stands straight up, the flange 0.926 m high and 0.088 m forward, facing down
  const PandaReferencePoses zero = CalcPandaReferencePoses(Eigen::Matrix<double, 7, 1>::Zero());
  EXPECT_LT((zero.T_base_flange.translation() - Eigen::Vector3d(0.088, 0, 0.926)).norm(), 1e-15);
  const Eigen::Matrix3d R_down = Eigen::Vector3d(1, -1, -1).asDiagonal();
  EXPECT_TRUE(zero.T_base_flange.linear().isApprox(R_down, 1e-15));
  EXPECT_LT((zero.T_base_tcp.translation() - Eigen::Vector3d(0.088, 0, 0.926 - 0.1034)).norm(),
            1e-15);

  // Franka's "ready" pose puts the hand's TCP at about (0.307, 0, 0.487) m, pointing down
  Eigen::Matrix<double, kPandaDof, 1> q_ready;
  q_ready << 0, -std::numbers::pi / 4, 0, -3 * std::numbers::pi / 4, 0, kHalfPi,
      std::numbers::pi / 4;
  const PandaReferencePoses ready = CalcPandaReferencePoses(q_ready);
  EXPECT_LT((ready.T_base_tcp.translation() - Eigen::Vector3d(0.307, 0, 0.487)).norm(), 1e-3);
  EXPECT_TRUE(ready.T_base_tcp.linear().isApprox(R_down, 1e-12));
}

// kdl_parser's tree, chain panda_link0 -> panda_hand_tcp, against the hand-coded reference at
// 50 random configurations within the joint limits.
TEST_F(PandaUrdfTest, KdlForwardKinematicsMatchesReference) {
  // KDL has no place for the root link's inertia and kdl_parser warns about it; the base is
  // fixed, so dropping it before the conversion changes nothing.
  model_->root_link_->inertial.reset();
  KDL::Tree tree;
  ASSERT_TRUE(kdl_parser::treeFromUrdfModel(model(), tree));
  KDL::Chain chain;
  ASSERT_TRUE(tree.getChain("panda_link0", "panda_hand_tcp", chain));
  ASSERT_EQ(chain.getNrOfJoints(), static_cast<unsigned>(kPandaDof));
  const std::array<std::string, 10> segment_names = {
      "panda_link1", "panda_link2", "panda_link3", "panda_link4", "panda_link5",
      "panda_link6", "panda_link7", "panda_link8", "panda_hand",  "panda_hand_tcp"};
  ASSERT_EQ(chain.getNrOfSegments(), segment_names.size());
  for (std::size_t s = 0; s < segment_names.size(); ++s) {
    EXPECT_EQ(chain.getSegment(static_cast<unsigned>(s)).getName(), segment_names[s]);
  }

  KDL::ChainFkSolverPos_recursive fk(chain);
  KDL::JntArray q_kdl(kPandaDof);
  std::mt19937 gen(20190705);
  constexpr double kTolerance = 1e-9;  // m and rad
  for (int trial = 0; trial < 50; ++trial) {
    Eigen::Matrix<double, kPandaDof, 1> q;
    for (int i = 0; i < kPandaDof; ++i) {
      q[i] = std::uniform_real_distribution<double>(kPandaQMin[i], kPandaQMax[i])(gen);
      q_kdl(i) = q[i];
    }
    const PandaReferencePoses poses = CalcPandaReferencePoses(q);
    for (std::size_t s = 0; s < segment_names.size(); ++s) {
      SCOPED_TRACE("trial " + std::to_string(trial) + ", " + segment_names[s]);
      KDL::Frame frame;
      ASSERT_GE(fk.JntToCart(q_kdl, frame, static_cast<int>(s) + 1), 0);
      const Eigen::Isometry3d T_kdl = ToEigen(frame);
      const Eigen::Isometry3d& T_ref = s < 7    ? poses.T_base_link[s]
                                       : s == 7 ? poses.T_base_flange
                                       : s == 8 ? poses.T_base_hand
                                                : poses.T_base_tcp;
      EXPECT_LT((T_kdl.translation() - T_ref.translation()).norm(), kTolerance);
      EXPECT_LT(AngleBetween(T_kdl.linear(), T_ref.linear()), kTolerance);
    }
  }
}

}  // namespace
}  // namespace vfas::test
