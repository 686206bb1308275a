#include "humansim/human_sim.h"

#include <btBulletDynamicsCommon.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <optional>
#include <stdexcept>
#include <vector>

#include "twin/bullet_conversions.h"
#include "twin/twin_scene.h"

namespace vfas::humansim {
namespace {

using Eigen::Isometry3d;
using Eigen::Matrix3d;
using Eigen::Vector3d;

twin::TableConfig NoTable() {
  twin::TableConfig t;
  t.enabled = false;
  return t;
}

// A 5 x 3 x 12 cm box, 3 cm across the gripper's closing axis.
twin::ObjectModel Box() {
  twin::ObjectModel box;
  box.name = "box";
  box.collision = {twin::Shape::Box(Vector3d(0.025, 0.015, 0.06), Isometry3d::Identity())};
  box.visual = box.collision;
  box.mass_kg = 0.2;
  return box;
}

// The Panda in its ready pose (gripper open, pointing down) and a human holding a box from
// below on an upturned palm, the box standing between the open fingers: its centre 2.5 cm
// below the TCP (its top 5 mm below the hand) shifted `y_offset_m` along world y, so the finger
// pads cover its top 4 cm. The human's arm comes from +x, away from the robot.
class HandoverRig {
 public:
  explicit HandoverRig(double y_offset_m = 0.0, const HumanSimConfig& config = {},
                       std::vector<HandMotion> motions = {}, std::uint64_t seed = 1)
      : scene_({}, {}, NoTable(), {}) {
    const Isometry3d T_tcp = scene_.robot().T_world_link("panda_hand_tcp");
    const Matrix3d R_tcp = T_tcp.rotation();
    twin::SimObject& box = scene_.world().AddObject("box", Box(), Isometry3d::Identity());
    object_ = &box;
    // palm up (towards the gripper), fingers towards the robot's base, thumb on +y_tcp
    Matrix3d R_world_hand;
    R_world_hand << -R_tcp.col(0), R_tcp.col(1), -R_tcp.col(2);
    HumanSimConfig c = config;
    c.hand.p_world_shoulder_m = T_tcp.translation() + Vector3d(0.40, -0.15, 0.0);
    grip_ = ComputeGrip(c.hand, box.model(), R_world_hand.transpose() * R_tcp);
    const Vector3d p_world_box = T_tcp * Vector3d(0.0, 0.0, 0.025) + Vector3d(0.0, y_offset_m, 0.0);
    Isometry3d T_world_hand = Isometry3d::Identity();
    T_world_hand.linear() = R_world_hand;
    T_world_hand.translation() = p_world_box - R_world_hand * grip_.T_hand_object.translation();
    HandScript script;
    script.start.T_world_hand = T_world_hand;
    script.motions = std::move(motions);
    script.motions.push_back(HoldMotion{Range::Fixed(10.0)});
    human_ = std::make_unique<HumanSim>(scene_.world(), scene_.robot(), box, c, grip_,
                                        ExpandHandScript(script, seed));
  }

  twin::SimWorld& world() { return scene_.world(); }
  twin::SimRobot& robot() { return scene_.robot(); }
  twin::SimObject& object() { return *object_; }
  HumanSim& human() { return *human_; }

  /// Whether some human body touches some robot collider.
  bool HumanTouchesRobot() {
    for (const btCollisionObject* h : human_->hand().collision_objects()) {
      for (const btCollisionObject* r : robot().colliders()) {
        if (!world().Contacts(h, r, 0.001).empty()) return true;
      }
    }
    return false;
  }

 private:
  twin::TwinScene scene_;
  twin::SimObject* object_ = nullptr;
  Grip grip_;
  std::unique_ptr<HumanSim> human_;
};

TEST(HumanSimTest, TheHandFollowsTheScriptedPathAndBulletFeelsItsVelocity) {
  // 10 cm back from the palm and 5 cm down, then return
  RetreatMotion out;
  out.distance_m = Range::Fixed(0.10);
  out.lower_m = Range::Fixed(0.05);
  out.duration_s = Range::Fixed(0.6);
  RetreatMotion back = out;
  back.direction_hand = Vector3d::UnitZ();
  back.lower_m = Range::Fixed(-0.05);
  HandoverRig rig(0.0, {}, {out, back});
  const btRigidBody* palm = btRigidBody::upcast(rig.human().hand().palm_collider());
  double worst_m = 0.0, worst_mps = 0.0, fastest_mps = 0.0;
  Vector3d previous = rig.human().hand().T_world_hand().translation();
  for (int step = 0; step < 1200; ++step) {
    rig.world().Step();
    const double t = rig.world().time_s();
    const Isometry3d scripted = rig.human().T_world_hand_scripted(t);
    const Isometry3d actual = twin::internal::ToEigen(palm->getWorldTransform());
    worst_m = std::max(worst_m, (actual.translation() - scripted.translation()).norm());
    const Vector3d v_script = (scripted.translation() - previous) / rig.world().time_step_s();
    worst_mps = std::max(worst_mps, (twin::internal::ToEigen(palm->getLinearVelocity()) - v_script).norm());
    fastest_mps = std::max(fastest_mps, v_script.norm());
    previous = scripted.translation();
  }
  EXPECT_LT(worst_m, 0.001);
  EXPECT_LT(worst_m, 1e-9) << "a kinematic body is exactly where it is put";
  EXPECT_LT(worst_mps, 1e-6);
  EXPECT_GT(fastest_mps, 0.2) << "the hand did move";
  EXPECT_FALSE(rig.human().released());
}

TEST(HumanSimTest, ClosingBothFingersOnTheHeldObjectReleasesItAfterOneTenthOfASecond) {
  HandoverRig rig;
  rig.world().StepFor(0.2);
  rig.robot().gripper().Grasp(0.1, 40.0);
  std::optional<double> both_since_s;
  bool human_touched_robot = false;
  while (!rig.human().released() && rig.world().time_s() < 2.0) {
    rig.world().Step();
    const HandoverContactState& c = rig.human().contact_state();
    if (c.finger_in_box[0] && c.finger_in_box[1]) {
      if (!both_since_s) both_since_s = rig.world().time_s();
    } else if (!rig.human().released()) {
      both_since_s.reset();
    }
    human_touched_robot = human_touched_robot || rig.HumanTouchesRobot();
  }
  ASSERT_TRUE(rig.human().released());
  ASSERT_TRUE(both_since_s.has_value());
  // the first step with both fingers counts its whole step
  EXPECT_NEAR(*rig.human().release_time_s() - (*both_since_s - rig.world().time_step_s()), 0.1, 1.5e-3);
  EXPECT_FALSE(rig.human().gripping());
  EXPECT_FALSE(human_touched_robot);

  // the hand opens and withdraws; the box stays in the gripper
  const Isometry3d T_tcp_box =
      rig.robot().T_world_link("panda_hand_tcp").inverse() * rig.object().T_world_object();
  const Vector3d p_release = rig.human().hand().T_world_hand().translation();
  double worst_m = 0.0;
  for (int step = 0; step < 1500; ++step) {
    rig.world().Step();
    const Isometry3d now =
        rig.robot().T_world_link("panda_hand_tcp").inverse() * rig.object().T_world_object();
    worst_m = std::max(worst_m, (now.translation() - T_tcp_box.translation()).norm());
    human_touched_robot = human_touched_robot || rig.HumanTouchesRobot();
  }
  EXPECT_LT(worst_m, 0.003) << "the withdrawing hand must not drag the box";
  EXPECT_GT((rig.human().hand().T_world_hand().translation() - p_release).norm(), 0.2);
  EXPECT_FALSE(human_touched_robot);
  for (const btCollisionObject* h : rig.human().hand().collision_objects()) {
    EXPECT_TRUE(rig.world().Contacts(h, rig.object().body(), 0.005).empty())
        << "the hand is clear of the box";
  }
}

TEST(HumanSimTest, AWithdrawingHandThatPassesThroughTheObjectCannotShoveIt) {
  // after the release the hand withdraws sideways (its +y, 25 cm in 1 s) with its fingers
  // still around the box: colliding with it (the default) the kinematic hand shoves the box
  // out of the 40 N grasp; passing through it (withdraw.collides_with_object false,
  // HandoverSim's release) the box stays in the gripper
  for (const bool collides : {false, true}) {
    SCOPED_TRACE(collides ? "collides" : "passes through");
    HumanSimConfig config;
    config.withdraw.direction_hand = Vector3d::UnitY();
    config.withdraw.lower_m = 0.0;
    config.withdraw.collides_with_object = collides;
    HandoverRig rig(0.0, config);
    rig.world().StepFor(0.2);
    rig.robot().gripper().Grasp(0.1, 40.0);
    while (!rig.human().released() && rig.world().time_s() < 2.0) rig.world().Step();
    ASSERT_TRUE(rig.human().released());
    const auto T_tcp_box = [&rig] {
      return rig.robot().T_world_link("panda_hand_tcp").inverse() * rig.object().T_world_object();
    };
    const Vector3d p_released = T_tcp_box().translation();
    double moved_m = 0.0;
    int fewest_ignoring = std::numeric_limits<int>::max();
    for (int step = 0; step < 1500; ++step) {
      rig.world().Step();
      moved_m = std::max(moved_m, (T_tcp_box().translation() - p_released).norm());
      fewest_ignoring = std::min(fewest_ignoring, rig.human().hand().num_bodies_ignoring_released());
      ASSERT_FALSE(rig.HumanTouchesRobot());
    }
    if (collides) {
      EXPECT_EQ(fewest_ignoring, 0);
      EXPECT_GT(moved_m, 0.05);
      EXPECT_FALSE(rig.robot().gripper().ReadState().is_grasped);
    } else {
      EXPECT_EQ(fewest_ignoring, static_cast<int>(rig.human().hand().collision_objects().size()));
      EXPECT_LT(moved_m, 0.002);
      EXPECT_TRUE(rig.robot().gripper().ReadState().is_grasped);
    }
  }
}

TEST(HumanSimTest, OneFingerTouchingARigidlyHeldBoxDoesNotRelease) {
  // the box 2.4 cm off the gripper's centre line, held rigidly: only one finger reaches it
  // (the Franka Hand's fingers are coupled)
  HumanSimConfig config;
  config.hand.grip_stiffness_npm = std::numeric_limits<double>::infinity();
  HandoverRig rig(0.024, config);
  rig.world().StepFor(0.2);
  rig.robot().gripper().Grasp(0.1, 40.0);
  double one_finger_s = 0.0;
  for (int step = 0; step < 1200; ++step) {
    rig.world().Step();
    const HandoverContactState& c = rig.human().contact_state();
    EXPECT_FALSE(c.finger_in_box[0] && c.finger_in_box[1]);
    EXPECT_FALSE(c.other_robot_contact);
    if (c.finger_in_box[0] != c.finger_in_box[1]) one_finger_s += rig.world().time_step_s();
  }
  EXPECT_GT(one_finger_s, 0.8) << "one finger pressed on the box";
  EXPECT_FALSE(rig.human().released());
  EXPECT_TRUE(rig.human().gripping());
}

TEST(HumanSimTest, ACompliantGripYieldsToTheFirstFingerUntilBothHoldTheBox) {
  // the same box 2.4 cm off-centre in the default, compliant grip: the first finger pushes it
  // over onto the second (40 N against 1000 N/m), both hold it, the person lets go
  HandoverRig rig(0.024);
  rig.world().StepFor(0.2);
  rig.robot().gripper().Grasp(0.1, 40.0);
  while (!rig.human().released() && rig.world().time_s() < 2.0) rig.world().Step();
  ASSERT_TRUE(rig.human().released());
  rig.world().StepFor(1.0);
  EXPECT_TRUE(rig.robot().gripper().ReadState().is_grasped);
  EXPECT_FALSE(rig.HumanTouchesRobot());
}

TEST(HumanSimTest, OtherRobotContactReleasesOnlyWhenConfiguredTo) {
  // the hand lifts the box 12 mm: its top presses on the robot's hand between the open fingers
  RetreatMotion lift;
  lift.direction_hand = Vector3d::UnitZ();
  lift.distance_m = Range::Fixed(0.012);
  lift.duration_s = Range::Fixed(0.3);
  for (const bool enabled : {true, false}) {
    HumanSimConfig config;
    config.release.other_robot_contact_releases = enabled;
    HandoverRig rig(0.0, config, {HoldMotion{Range::Fixed(0.1)}, lift});
    std::optional<double> touching_since_s;
    while (!rig.human().released() && rig.world().time_s() < 1.0) {
      rig.world().Step();
      if (rig.human().contact_state().other_robot_contact && !touching_since_s)
        touching_since_s = rig.world().time_s();
    }
    ASSERT_TRUE(touching_since_s.has_value()) << "enabled " << enabled;
    EXPECT_EQ(rig.human().released(), enabled);
    if (enabled) {
      EXPECT_NEAR(*rig.human().release_time_s() - (*touching_since_s - rig.world().time_step_s()), 0.1,
                  1.5e-3);
    }
    EXPECT_FALSE(rig.human().contact_state().finger_in_box[0] ||
                 rig.human().contact_state().finger_in_box[1]);
  }
}

TEST(HumanSimTest, TheSameSeedGivesABitIdenticalEpisode) {
  auto run = [](std::uint64_t seed) {
    HandoverRig rig(0.0, {}, {}, seed);
    std::vector<double> record;
    for (int step = 0; step < 1300; ++step) {
      if (step == 200) rig.robot().gripper().Grasp(0.1, 40.0);
      rig.world().Step();
      if (step % 10 != 0) continue;
      const Isometry3d hand =
          twin::internal::ToEigen(rig.human().hand().palm_collider()->getWorldTransform());
      const Isometry3d box = rig.object().T_world_object();
      record.insert(record.end(), hand.data(), hand.data() + 16);
      record.insert(record.end(), box.data(), box.data() + 16);
    }
    record.push_back(rig.human().release_time_s().value_or(-1.0));
    return record;
  };
  const std::vector<double> a = run(9), b = run(9), c = run(10);
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) ASSERT_EQ(a[i], b[i]) << "entry " << i;
  EXPECT_GT(a.back(), 0.0) << "released";
  EXPECT_NE(a, c) << "another seed, another tremor";
}

TEST(HumanSimTest, RejectsBadSettings) {
  HumanSimConfig config;
  config.release.hold_s = -0.1;
  EXPECT_THROW(HandoverRig(0.0, config), std::invalid_argument);
  config = {};
  config.release.finger_box_min_m.x() = 0.05;  // above the maximum
  EXPECT_THROW(HandoverRig(0.0, config), std::invalid_argument);
  config = {};
  config.withdraw.duration_s = 0.0;
  EXPECT_THROW(HandoverRig(0.0, config), std::invalid_argument);
}

}  // namespace
}  // namespace vfas::humansim
