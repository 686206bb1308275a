#include "humansim/human_hand.h"

#include <btBulletDynamicsCommon.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>
#include <utility>

#include "humansim/hand_script.h"
#include "tests/support/expect_throw.h"
#include "twin/bullet_conversions.h"
#include "twin/object_model.h"
#include "twin/sim_world.h"

namespace vfas::humansim {
namespace {

using Eigen::Isometry3d;
using Eigen::Matrix3d;
using Eigen::Vector3d;
using vfas::test::ThrowsWithMessage;

constexpr int kPalmParts = 4;
constexpr int kDigitParts = kNumFingers * kSegmentsPerFinger;

Isometry3d Pose(const Matrix3d& R, const Vector3d& p) {
  Isometry3d T = Isometry3d::Identity();
  T.linear() = R;
  T.translation() = p;
  return T;
}

Matrix3d Columns(const Vector3d& x, const Vector3d& y, const Vector3d& z) {
  Matrix3d R;
  R << x, y, z;
  return R;
}

// Palm behind the object, facing -x (towards a robot at smaller x), fingers up.
const Matrix3d kPalmFacingMinusX = Columns(Vector3d::UnitZ(), Vector3d::UnitY(), -Vector3d::UnitX());
// Object standing along the fingers (its z along hand x), its x along the palm normal.
const Matrix3d kStandingOnFingers = Columns(Vector3d::UnitZ(), -Vector3d::UnitY(), Vector3d::UnitX());

double SegmentBoxDistance(const Vector3d& a, const Vector3d& b, const Eigen::AlignedBox3d& box) {
  double d = 1e9;
  for (int i = 0; i <= 400; ++i) {
    const Vector3d p = a + (i / 400.0) * (b - a);
    d = std::min(d, (box.min() - p).cwiseMax(p - box.max()).cwiseMax(0.0).norm());
  }
  return d;
}

HumanHandConfig Hand(Handedness handedness) {
  HumanHandConfig c;
  c.handedness = handedness;
  c.p_world_shoulder_m = Vector3d(1.0, -0.2, 0.45);
  return c;
}

TEST(HumanHandTest, TheRightHandIsAdultSizedWithAnOpposedThumb) {
  const std::vector<WorldCapsule> caps =
      HandCapsulesInHandFrame(Hand(Handedness::kRight), FingerPosture::Relaxed());
  ASSERT_EQ(caps.size(), static_cast<std::size_t>(kPalmParts + kDigitParts));
  Eigen::AlignedBox3d palm;
  for (int i = 0; i < kPalmParts; ++i) {
    for (const Vector3d& p : {caps[i].p0_m, caps[i].p1_m}) {
      palm.extend(p - Vector3d::Constant(caps[i].radius_m));
      palm.extend(p + Vector3d::Constant(caps[i].radius_m));
    }
  }
  EXPECT_NEAR(palm.sizes().x(), 0.09, 1e-9);
  EXPECT_NEAR(palm.sizes().y(), 0.08, 1e-9);
  EXPECT_NEAR(palm.sizes().z(), 0.025, 1e-9);
  double tip_x = -1.0;
  for (int i = kPalmParts; i < kPalmParts + kDigitParts; ++i) {
    EXPECT_GE(caps[i].radius_m, 0.008);
    EXPECT_LE(caps[i].radius_m, 0.011);
    tip_x = std::max(tip_x, caps[i].p1_m.x() + caps[i].radius_m);
  }
  EXPECT_NEAR(tip_x - palm.min().x(), 0.185, 0.01) << "heel of the palm to the middle finger's tip";
  // thumb: on -y, leaving the palm plane towards the palmar side
  for (int j = 0; j < kSegmentsPerFinger; ++j) EXPECT_LT(caps[kPalmParts + j].p1_m.y(), -0.03);
  EXPECT_GT(caps[kPalmParts + 2].p1_m.z(), 0.02);
  // fingers: pointing along +x
  for (int f = kIndex; f <= kLittle; ++f) EXPECT_GT(caps[kPalmParts + 3 * f].p1_m.x(), 0.06);
}

TEST(HumanHandTest, LeftHandMirrorsTheRightHand) {
  const twin::ObjectModel box = twin::MakeCatalogObject("small_box");
  const Grip right_grip = ComputeGrip(Hand(Handedness::kRight), box, kStandingOnFingers);
  const Grip left_grip = ComputeGrip(Hand(Handedness::kLeft), box, kStandingOnFingers);
  for (std::size_t f = 0; f < kNumFingers; ++f) {
    for (std::size_t j = 0; j < kSegmentsPerFinger; ++j) {
      EXPECT_DOUBLE_EQ(right_grip.posture.flexion_rad[f][j], left_grip.posture.flexion_rad[f][j]);
    }
  }
  const Vector3d mirror(1.0, -1.0, 1.0);
  for (const FingerPosture& posture : {FingerPosture::Relaxed(), right_grip.posture}) {
    const auto right = HandCapsulesInHandFrame(Hand(Handedness::kRight), posture);
    const auto left = HandCapsulesInHandFrame(Hand(Handedness::kLeft), posture);
    ASSERT_EQ(right.size(), left.size());
    for (std::size_t i = 0; i < right.size(); ++i) {
      // the palm's capsules run across it from -y to +y, so their mirror images swap places
      const WorldCapsule& image = right[i < kPalmParts ? kPalmParts - 1 - i : i];
      EXPECT_LT((left[i].p0_m - image.p0_m.cwiseProduct(mirror)).norm(), 1e-12) << "capsule " << i;
      EXPECT_LT((left[i].p1_m - image.p1_m.cwiseProduct(mirror)).norm(), 1e-12) << "capsule " << i;
      EXPECT_EQ(left[i].radius_m, image.radius_m);
    }
  }
  // in the world too: the left thumb is on +y of the hand frame
  twin::SimWorld world({});
  const Isometry3d T_world_hand = Pose(kPalmFacingMinusX, Vector3d(0.6, 0.0, 0.3));
  HumanHand left(world, Hand(Handedness::kLeft), T_world_hand);
  const auto caps = left.CapsulesInWorld();
  const Vector3d thumb_tip_hand = T_world_hand.inverse() * caps[kPalmParts + 2].p1_m;
  EXPECT_GT(thumb_tip_hand.y(), 0.03);
}

TEST(HumanHandTest, BodiesAreKinematicHumanBodiesTheCamerasSee) {
  twin::SimWorld world({});
  const std::size_t visuals_before = world.visuals().size();
  HumanHand hand(world, Hand(Handedness::kRight), Pose(kPalmFacingMinusX, Vector3d(0.6, 0.0, 0.3)));
  ASSERT_EQ(hand.collision_objects().size(), static_cast<std::size_t>(1 + kDigitParts + 2));
  EXPECT_EQ(hand.collision_objects().front(), hand.palm_collider());
  for (const btCollisionObject* body : hand.collision_objects()) {
    EXPECT_TRUE(body->isKinematicObject());
    EXPECT_EQ(body->getActivationState(), DISABLE_DEACTIVATION);
    EXPECT_EQ(body->getBroadphaseHandle()->m_collisionFilterGroup, twin::kGroupHuman);
    EXPECT_TRUE(body->getBroadphaseHandle()->m_collisionFilterMask & twin::kGroupRobot);
    EXPECT_TRUE(body->getBroadphaseHandle()->m_collisionFilterMask & twin::kGroupObject);
  }
  ASSERT_EQ(world.visuals().size() - visuals_before, static_cast<std::size_t>(kPalmParts + kDigitParts + 2));
  for (std::size_t i = visuals_before; i < world.visuals().size(); ++i) {
    const twin::VisualInstance& v = world.visuals()[i];
    EXPECT_NE(std::find(hand.collision_objects().begin(), hand.collision_objects().end(), v.body),
              hand.collision_objects().end());
    EXPECT_EQ(v.shape.kind, twin::ShapeKind::kCapsule);
    EXPECT_FLOAT_EQ(v.shape.color.r, HumanHandConfig{}.skin_color.r);
  }
}

TEST(HumanHandTest, CapsulesInWorldAreWhereTheBodiesAre) {
  twin::SimWorld world({});
  const Isometry3d T0 = Pose(kPalmFacingMinusX, Vector3d(0.6, 0.0, 0.3));
  HumanHand hand(world, Hand(Handedness::kRight), T0);
  Isometry3d T1 = T0;
  T1.translation() += Vector3d(-0.001, 0.0005, 0.001);
  T1.linear() = Eigen::AngleAxisd(0.01, Vector3d::UnitZ()).toRotationMatrix() * T0.linear();
  hand.SetPose(T1, FingerPosture::Interpolate(FingerPosture::Relaxed(), FingerPosture{}, 0.5));
  world.Step();
  const std::vector<WorldCapsule> caps = hand.CapsulesInWorld();
  ASSERT_EQ(caps.size(), static_cast<std::size_t>(kPalmParts + kDigitParts + 2));
  EXPECT_TRUE(twin::internal::ToEigen(hand.palm_collider()->getWorldTransform()).isApprox(T1, 1e-12));
  // each digit and arm body is a capsule along its z between the listed end points
  for (std::size_t b = 1; b < hand.collision_objects().size(); ++b) {
    const WorldCapsule& c = caps[kPalmParts - 1 + b];
    const Isometry3d T = twin::internal::ToEigen(hand.collision_objects()[b]->getWorldTransform());
    const auto* shape = static_cast<const btCapsuleShapeZ*>(hand.collision_objects()[b]->getCollisionShape());
    const double half = shape->getHalfHeight();
    EXPECT_LT((T * Vector3d(0, 0, -half) - c.p0_m).norm(), 1e-12) << "body " << b;
    EXPECT_LT((T * Vector3d(0, 0, half) - c.p1_m).norm(), 1e-12) << "body " << b;
    EXPECT_DOUBLE_EQ(shape->getRadius(), c.radius_m);
  }
  // Bullet derived the move's velocity
  const auto* palm = btRigidBody::upcast(hand.palm_collider());
  EXPECT_LT(
      (twin::internal::ToEigen(palm->getLinearVelocity()) - (T1.translation() - T0.translation()) / 0.001)
          .norm(),
      1e-9);
}

TEST(HumanHandTest, TheArmReachesTheWristWithTheElbowDown) {
  twin::SimWorld world({});
  const HumanHandConfig config = Hand(Handedness::kRight);
  HumanHand hand(world, config, Pose(kPalmFacingMinusX, Vector3d(0.65, -0.1, 0.35)));
  const Vector3d S = hand.p_world_shoulder(), E = hand.p_world_elbow(), W = hand.p_world_wrist();
  EXPECT_NEAR((E - S).norm(), config.upper_arm_length_m, 1e-9);
  EXPECT_NEAR((W - E).norm(), config.forearm_length_m, 1e-9);
  EXPECT_EQ(hand.arm_overreach_m(), 0.0);
  const Vector3d on_line = S + (E - S).dot((W - S).normalized()) * (W - S).normalized();
  EXPECT_LT(E.z(), on_line.z() - 0.05) << "the elbow points down";
  const std::vector<WorldCapsule> caps = hand.CapsulesInWorld();
  EXPECT_LT((caps[caps.size() - 2].p1_m - W).norm(), 1e-9) << "the forearm ends at the wrist";
  EXPECT_LT((caps.back().p0_m - S).norm(), 1e-12);
  // out of reach: stretched towards the wrist, the shortfall reported
  hand.SetPose(Pose(kPalmFacingMinusX, Vector3d(0.0, -0.1, 0.35)));
  EXPECT_NEAR(hand.arm_overreach_m(), (hand.p_world_wrist() - S).norm() - 0.57, 1e-9);
  EXPECT_GT(hand.arm_overreach_m(), 0.3);
  EXPECT_NEAR((hand.p_world_elbow() - S).norm(), config.upper_arm_length_m, 1e-9);
}

TEST(HumanHandTest, GripsKeepClearOfTheObjectAndLeaveItsFreeHalfOpen) {
  const HumanHandConfig hand = Hand(Handedness::kRight);
  const double clearance = 0.0015;
  for (const std::string& name : twin::CatalogObjectNames()) {
    for (const Matrix3d& R : {Matrix3d(Matrix3d::Identity()), kStandingOnFingers}) {
      const twin::ObjectModel object = twin::MakeCatalogObject(name);
      const Grip grip = ComputeGrip(hand, object, R, clearance);
      EXPECT_TRUE(grip.T_hand_object.rotation().isApprox(R, 1e-12));
      const Eigen::AlignedBox3d bounds = CollisionBounds(object, grip.T_hand_object);
      EXPECT_NEAR(bounds.min().z(), 0.0125 + clearance, 1e-9) << name << ": resting on the palm";
      EXPECT_NEAR(bounds.center().y(), 0.0, 1e-9) << name;
      const auto caps = HandCapsulesInHandFrame(hand, grip.posture);
      for (std::size_t i = 0; i < caps.size(); ++i) {
        const double gap = SegmentBoxDistance(caps[i].p0_m, caps[i].p1_m, bounds) - caps[i].radius_m;
        EXPECT_GT(gap, clearance - 2e-4) << name << " capsule " << i;
        if (i >= kPalmParts) {
          EXPECT_LE(caps[i].p1_m.z(), bounds.center().z() + 1e-9)
              << name << " capsule " << i << " passes the middle";
        }
      }
    }
  }
  // a box shorter than the hand, 7.4 cm deep: the fingers wrap over its top; a tall bottle: they
  // lie along it
  const Matrix3d deep_along_normal = Columns(Vector3d::UnitY(), Vector3d::UnitZ(), Vector3d::UnitX());
  const Grip box = ComputeGrip(hand, twin::MakeCatalogObject("small_box"), deep_along_normal);
  EXPECT_GT(box.posture.flexion_rad[kMiddle][0] + box.posture.flexion_rad[kMiddle][1], 0.5);
  const Grip bottle = ComputeGrip(hand, twin::MakeCatalogObject("bottle"), kStandingOnFingers);
  EXPECT_LT(bottle.posture.flexion_rad[kMiddle][0], 0.1);
}

TEST(HumanHandTest, AHeldObjectMovesWithTheHandAndDoesNotFall) {
  twin::SimWorld world({});
  twin::SimObject& mustard =
      world.AddObject("mustard", twin::MakeCatalogObject("mustard"), Isometry3d::Identity());
  const HumanHandConfig config = Hand(Handedness::kRight);
  const Grip grip = ComputeGrip(config, mustard.model(), kStandingOnFingers);
  HandScript script;
  script.start.T_world_hand = Pose(kPalmFacingMinusX, Vector3d(0.9, -0.1, 0.1));
  script.p_hand_pivot_m = CollisionBounds(mustard.model(), grip.T_hand_object).center();
  ApproachMotion approach;
  approach.target.T_world_hand = Pose(kPalmFacingMinusX, Vector3d(0.6, 0.0, 0.35));
  approach.duration_s = Range::Fixed(1.0);
  RotateMotion turn;
  turn.axis_world = Vector3d(0.3, 0.2, 1.0);
  turn.angle_rad = Range::Fixed(0.6);
  turn.duration_s = Range::Fixed(0.8);
  DriftMotion drift;
  drift.duration_s = Range::Fixed(1.0);
  drift.radius_m = Range::Fixed(0.02);
  script.motions = {approach, turn, drift, HoldMotion{Range::Fixed(0.5)}};
  const HandTrajectory path = ExpandHandScript(script, 17);

  HumanHand hand(world, config, path.T_world_hand(0.0));
  hand.Grasp(mustard, grip);
  ASSERT_TRUE(hand.is_holding());
  double worst_m = 0.0, worst_rad = 0.0;
  while (world.time_s() < path.end_time_s()) {
    hand.SetPose(path.T_world_hand(world.time_s() + world.time_step_s()));
    world.Step();
    const Isometry3d expected = hand.T_world_hand() * grip.T_hand_object;
    const Isometry3d actual = mustard.T_world_object();
    worst_m = std::max(worst_m, (actual.translation() - expected.translation()).norm());
    worst_rad =
        std::max(worst_rad, Eigen::AngleAxisd(expected.rotation().transpose() * actual.rotation()).angle());
  }
  // the grip's spring (1000 N/m) lags the hand's accelerations by m a / k: millimetres; its
  // rotation is rigid
  EXPECT_LT(worst_m, 0.004);
  EXPECT_LT(worst_rad, 0.01);
  EXPECT_THROW(hand.Grasp(mustard, grip), std::logic_error);
}

TEST(HumanHandTest, ALetGoObjectRestsOnThePalmAgainAndFallsWhenItLeaves) {
  twin::SimWorld world({});
  twin::SimObject& bowl = world.AddObject("bowl", twin::MakeCatalogObject("bowl"), Isometry3d::Identity());
  const HumanHandConfig config = Hand(Handedness::kRight);
  const Grip grip = ComputeGrip(config, bowl.model(), Matrix3d::Identity());
  const Isometry3d T_up = Pose(Matrix3d::Identity(), Vector3d(0.6, 0.0, 0.3));  // palm up
  HumanHand hand(world, config, T_up);
  hand.Grasp(bowl, grip);
  world.StepFor(0.2);
  hand.Release();
  EXPECT_FALSE(hand.is_holding());
  world.StepFor(0.5);
  // the bowl dropped the clearance onto the hand and stays there: the hand collides with it again
  const double z_rest = bowl.T_world_object().translation().z();
  EXPECT_NEAR(z_rest, (T_up * grip.T_hand_object).translation().z(), 0.004);
  EXPECT_LT(bowl.v_world_object().norm(), 0.01);
  // the hand drops away faster than gravity: the bowl falls free
  for (int i = 0; i < 200; ++i) {
    Isometry3d T = hand.T_world_hand();
    T.translation().z() -= 0.002;  // 2 m/s
    hand.SetPose(T);
    world.Step();
  }
  EXPECT_LT(bowl.T_world_object().translation().z(), z_rest - 0.15);
}

TEST(HumanHandTest, ABodyThatOverlapsTheLetGoObjectIgnoresItUntilTheyComeApart) {
  twin::PhysicsConfig physics;
  physics.gravity_mps2 = Vector3d::Zero();
  twin::SimWorld world(physics);
  twin::SimObject& box = world.AddObject("box", twin::MakeCatalogObject("small_box"), Isometry3d::Identity());
  const HumanHandConfig config = Hand(Handedness::kRight);
  Grip grip = ComputeGrip(config, box.model(), kStandingOnFingers);
  // the grip 1 cm into the palm (along the palm normal, hand z): the palm overlaps the box
  grip.T_hand_object.translation().z() -= 0.01;
  const Isometry3d T_hand = Pose(kPalmFacingMinusX, Vector3d(0.6, 0.0, 0.3));
  HumanHand hand(world, config, T_hand);
  hand.Grasp(box, grip);
  world.StepFor(0.1);
  ASSERT_GT(world.Penetration(hand.palm_collider(), box.body()), 0.005);

  hand.Release();
  EXPECT_GT(hand.num_bodies_ignoring_released(), 0);
  EXPECT_LT(hand.num_bodies_ignoring_released(), static_cast<int>(hand.collision_objects().size()));
  for (int i = 0; i < 100; ++i) {
    hand.SetPose(T_hand);
    world.Step();
  }
  // not thrown out of the palm: Bullet pushes overlapping bodies apart at metres per second
  EXPECT_LT(box.v_world_object().norm(), 0.01);

  // the hand backs away along its palm normal (hand -z) at 0.5 m/s: once apart they collide again
  Isometry3d T = T_hand;
  for (int i = 0; i < 100; ++i) {
    T.translation() -= 0.0005 * T.linear().col(2);
    hand.SetPose(T);
    world.Step();
  }
  EXPECT_EQ(hand.num_bodies_ignoring_released(), 0);
  const Vector3d p_before = box.T_world_object().translation();
  for (int i = 0; i < 100; ++i) {  // and comes back 5 cm: it pushes the box now
    T.translation() += 0.0005 * T.linear().col(2);
    hand.SetPose(T);
    world.Step();
  }
  EXPECT_GT((box.T_world_object().translation() - p_before).norm(), 0.005);
}

// Pushes the held object with `force_n` (world frame) for `push_s`, then lets it go for
// `settle_s`; returns its largest displacement from the grip during the push and its offset at
// the end.
std::pair<double, double> PushHeldObject(const HumanHandConfig& config, const Vector3d& force_n, double push_s,
                                         double settle_s) {
  twin::SimWorld world({});
  twin::SimObject& box = world.AddObject("box", twin::MakeCatalogObject("small_box"), Isometry3d::Identity());
  const Grip grip = ComputeGrip(config, box.model(), kStandingOnFingers);
  HumanHand hand(world, config, Pose(kPalmFacingMinusX, Vector3d(0.6, 0.0, 0.35)));
  hand.Grasp(box, grip);
  const Isometry3d T_world_grip = hand.T_world_hand() * grip.T_hand_object;
  double worst_m = 0.0;
  while (world.time_s() < push_s + settle_s) {
    if (world.time_s() < push_s) box.body()->applyCentralForce(btVector3(force_n.x(), force_n.y(), force_n.z()));
    world.Step();
    const double offset = (box.T_world_object().translation() - T_world_grip.translation()).norm();
    if (world.time_s() <= push_s) worst_m = std::max(worst_m, offset);
  }
  return {worst_m, (box.T_world_object().translation() - T_world_grip.translation()).norm()};
}

TEST(HumanHandTest, ACompliantGripYieldsToTheFingersAndSpringsBack) {
  HumanHandConfig config = Hand(Handedness::kRight);
  ASSERT_DOUBLE_EQ(config.grip_stiffness_npm, 1000.0);
  // held still under its own weight: it does not sag (the person carries the weight)
  const auto [still_m, rest_m] = PushHeldObject(config, Vector3d::Zero(), 0.5, 0.0);
  EXPECT_LT(still_m, 0.001);
  // a finger pressing sideways with 15 N: 15 N / 1000 N/m = 1.5 cm of give, then back
  const auto [pushed_m, back_m] = PushHeldObject(config, Vector3d(0.0, 15.0, 0.0), 1.0, 1.0);
  EXPECT_NEAR(pushed_m, 0.015, 0.003);
  EXPECT_LT(back_m, 0.002);
  // a rigid grip does not give
  config.grip_stiffness_npm = std::numeric_limits<double>::infinity();
  const auto [rigid_m, rigid_back_m] = PushHeldObject(config, Vector3d(0.0, 15.0, 0.0), 1.0, 0.2);
  EXPECT_LT(rigid_m, 0.002);
  EXPECT_LT(rigid_back_m, 0.002);
}

TEST(HumanHandTest, RejectsBadConfigurations) {
  twin::SimWorld world({});
  HumanHandConfig config = Hand(Handedness::kRight);
  config.hand_scale = 3.0;
  EXPECT_TRUE(ThrowsWithMessage<std::invalid_argument>(
      [&] { HumanHand hand(world, config, Isometry3d::Identity()); },
      {"hand_scale"}));
  config = Hand(Handedness::kRight);
  config.grip_stiffness_npm = 0.0;
  EXPECT_TRUE(ThrowsWithMessage<std::invalid_argument>(
      [&] { HumanHand hand(world, config, Isometry3d::Identity()); },
      {"grip_stiffness_npm must be > 0"}));
  config = Hand(Handedness::kRight);
  config.grip_damping_nspm = -1.0;
  EXPECT_THROW(HumanHand(world, config, Isometry3d::Identity()), std::invalid_argument);
  config = Hand(Handedness::kRight);
  config.forearm_length_m = 0.0;
  EXPECT_THROW(HumanHand(world, config, Isometry3d::Identity()), std::invalid_argument);
  Isometry3d bad = Isometry3d::Identity();
  bad.translation().x() = std::nan("");
  EXPECT_THROW(HumanHand(world, Hand(Handedness::kRight), bad), std::invalid_argument);
  EXPECT_THROW(
      ComputeGrip(Hand(Handedness::kRight), twin::MakeCatalogObject("can"), 2.0 * Matrix3d::Identity()),
      std::invalid_argument);
}

}  // namespace
}  // namespace vfas::humansim
