#include "humansim/judge.h"

#include <algorithm>
#include <cmath>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include <BulletDynamics/Featherstone/btMultiBodyDynamicsWorld.h>
#include <btBulletDynamicsCommon.h>
#include <gtest/gtest.h>

#include "tests/support/expect_throw.h"
#include "tests/twin/panda_test_util.h"

#include "twin/bullet_conversions.h"
#include "twin/sim_robot.h"
#include "twin/sim_world.h"
#include "twin/twin_scene.h"

namespace vfas::humansim {
namespace {

using twin::SimObject;
using twin::SimRobot;
using twin::SimWorld;
using twin::TwinScene;
using twin::internal::ToBullet;
using Vector7d = Eigen::Matrix<double, 7, 1>;

using test::NoTable;
using test::PitchIk;
using test::ThrowsWithMessage;
const Vector7d kReady = test::kPandaReady;



// Moves the arm from its current joints to `q_goal` along a smooth (cubic) joint path.
void MoveJoints(SimWorld& world, SimRobot& robot, const Vector7d& q_goal, double duration_s) {
  const Vector7d q_start = robot.q();
  const int steps = static_cast<int>(std::lround(duration_s / world.time_step_s()));
  for (int step = 1; step <= steps; ++step) {
    const double s = static_cast<double>(step) / steps;
    robot.CommandJointPositions(q_start + (3 * s * s - 2 * s * s * s) * (q_goal - q_start));
    world.Step();
  }
}

// A kinematic capsule standing in for a human body part (the judge tests' own "human").
class KinematicCapsule final {
 public:
  KinematicCapsule(SimWorld& world, double radius_m, double length_m,
                   const Eigen::Isometry3d& T_world_capsule)
      : world_(world), shape_(radius_m, length_m), motion_state_(ToBullet(T_world_capsule)) {
    btRigidBody::btRigidBodyConstructionInfo info(0.0, &motion_state_, &shape_);
    body_ = std::make_unique<btRigidBody>(info);
    body_->setCollisionFlags(body_->getCollisionFlags() | btCollisionObject::CF_KINEMATIC_OBJECT);
    body_->setActivationState(DISABLE_DEACTIVATION);
    world_.bullet().addRigidBody(body_.get(), twin::kGroupHuman, twin::kGroupRobot | twin::kGroupObject);
  }
  ~KinematicCapsule() { world_.bullet().removeRigidBody(body_.get()); }

  // Teleports it at rest (no velocity is derived from the jump).
  void Teleport(const Eigen::Isometry3d& T_world_capsule) {
    const btTransform T = ToBullet(T_world_capsule);
    motion_state_.setWorldTransform(T);
    body_->setWorldTransform(T);
    body_->setInterpolationWorldTransform(T);
  }
  const btCollisionObject* body() const { return body_.get(); }

 private:
  SimWorld& world_;
  btCapsuleShapeZ shape_;
  btDefaultMotionState motion_state_;
  std::unique_ptr<btRigidBody> body_;
};

// The ready-pose robot above a 4 x 5 x 6 cm box on a pedestal, as in sim_robot_test's grasp:
// the box's 5 cm across the fingers, its centre 1 cm above the TCP, shifted by
// `p_box_offset_tcp` (in the TCP frame; x along the fingers' width, y the closing axis).
class GraspRig {
 public:
  explicit GraspRig(const Eigen::Vector3d& p_box_offset_tcp = Eigen::Vector3d::Zero(),
                    const Eigen::Vector3d& box_half_m = Eigen::Vector3d(0.02, 0.025, 0.03))
      : kinematics_({}, {}, NoTable(), {}), half_(box_half_m) {
    kinematics_.robot().ResetState(kReady, 0.08);
    T_tcp_ = kinematics_.robot().T_world_link("panda_hand_tcp");
    const Eigen::Vector3d p_world_box =
        T_tcp_.translation() + Eigen::Vector3d(0, 0, 0.01) + T_tcp_.linear() * p_box_offset_tcp;
    twin::TableConfig pedestal;
    pedestal.size_m = {0.12, 0.12, 0.05};
    pedestal.top_center_m = T_tcp_.translation() + Eigen::Vector3d(0, 0, 0.01 - half_.z());
    twin::ObjectModel box;
    box.name = "box";
    box.collision = {twin::Shape::Box(half_, Eigen::Isometry3d::Identity())};
    box.visual = box.collision;
    box.mass_kg = 0.3;
    box.friction = 0.8;
    Eigen::Isometry3d T_world_box = Eigen::Isometry3d::Identity();
    const Eigen::Vector3d y_closing = T_tcp_.linear().col(1);
    T_world_box.linear().col(2) = Eigen::Vector3d::UnitZ();
    T_world_box.linear().col(1) = Eigen::Vector3d(y_closing.x(), y_closing.y(), 0).normalized();
    T_world_box.linear().col(0) = T_world_box.linear().col(1).cross(Eigen::Vector3d::UnitZ());
    T_world_box.translation() = p_world_box;
    scene_ = std::make_unique<TwinScene>(twin::PhysicsConfig{}, twin::RobotConfig{}, pedestal,
                                         std::vector<twin::ObjectConfig>{});
    box_ = &world().AddObject("box", box, T_world_box);
    world().StepFor(0.3);  // settle on the pedestal
  }

  SimWorld& world() { return scene_->world(); }
  SimRobot& robot() { return scene_->robot(); }
  SimObject& box() { return *box_; }
  const btCollisionObject* pedestal() { return world().table(); }
  const Eigen::Isometry3d& T_world_tcp_ready() const { return T_tcp_; }
  const Eigen::Vector3d& box_half_m() const { return half_; }

  void Grasp() {
    robot().gripper().Grasp(0.1, 40.0);
    world().StepFor(0.8);
  }
  // Raises the TCP by `dz_m` in `duration_s`, hand orientation kept.
  void Lift(double dz_m, double duration_s) {
    const Vector7d q_start = robot().q();
    const Eigen::Vector3d p_goal =
        robot().T_base_link("panda_hand_tcp").translation() + Eigen::Vector3d(0, 0, dz_m);
    MoveJoints(world(), robot(), PitchIk(kinematics_.robot(), q_start, p_goal), duration_s);
  }

 private:
  TwinScene kinematics_;  // a kinematic copy of the arm for the test's IK
  Eigen::Vector3d half_;
  Eigen::Isometry3d T_tcp_;
  std::unique_ptr<TwinScene> scene_;
  SimObject* box_ = nullptr;
};

// +1 when finger 0 lies on the TCP's +y side in the ready pose, else -1.
double FingerZeroSideOnTcpY() {
  TwinScene scene({}, {}, NoTable(), {});
  const Eigen::Isometry3d T_tcp = scene.robot().T_world_link("panda_hand_tcp");
  const Eigen::Vector3d p_finger =
      twin::internal::ToEigen(scene.robot().finger_collider(0)->getWorldTransform().getOrigin());
  return T_tcp.linear().col(1).dot(p_finger - T_tcp.translation()) >= 0.0 ? 1.0 : -1.0;
}

// Steps until the judge decides or `duration_s` passes.
void RunUntilDone(SimWorld& world, const EpisodeJudge& judge, double duration_s) {
  const double end = world.time_s() + duration_s;
  while (!judge.done() && world.time_s() < end - 1e-9) world.Step();
}

TEST(EpisodeJudgeTest, GraspAndLiftIsASuccessAfterTheHold) {
  GraspRig rig;
  EpisodeJudge judge(rig.world(), rig.robot(), rig.box(), {rig.pedestal()}, {}, JudgeConfig{});
  rig.Grasp();
  // grasped but still on the pedestal: not yet
  EXPECT_EQ(judge.outcome(), EpisodeOutcome::kRunning);
  EXPECT_TRUE(judge.last_observation().two_finger_hold);
  EXPECT_TRUE(judge.last_observation().on_support);
  ASSERT_TRUE(judge.result().time_to_grasp_s.has_value());
  EXPECT_GT(*judge.result().time_to_grasp_s, 0.3);
  EXPECT_LT(*judge.result().time_to_grasp_s, 0.8);

  const double z_rest = rig.box().T_world_object().translation().z();
  const double lift_start_s = rig.world().time_s();
  rig.Lift(0.15, 1.5);
  RunUntilDone(rig.world(), judge, 1.0);
  ASSERT_EQ(judge.outcome(), EpisodeOutcome::kSuccess) << judge.result().failure_detail;
  const JudgeResult& r = judge.result();
  EXPECT_EQ(r.outcome_name, "success");
  EXPECT_TRUE(r.object_was_held);
  EXPECT_TRUE(r.failure_detail.empty());
  ASSERT_TRUE(r.time_to_success_s.has_value());
  // the hold began once the box left the pedestal (during the lift) and lasted 0.5 s
  EXPECT_GT(*r.time_to_success_s, lift_start_s + 0.5);
  EXPECT_LT(*r.time_to_success_s, lift_start_s + 1.5 + 0.5);
  EXPECT_DOUBLE_EQ(r.total_time_s, *r.time_to_success_s);
  EXPECT_GT(rig.box().T_world_object().translation().z(), z_rest + 0.01);
  // the verdict is final
  rig.robot().gripper().Move(0.08, 0.1);
  rig.world().StepFor(0.5);
  EXPECT_EQ(judge.outcome(), EpisodeOutcome::kSuccess);
}

TEST(EpisodeJudgeTest, OpeningTheGripperAfterTheLiftIsADrop) {
  GraspRig rig;
  JudgeConfig config;
  config.hold_s = 100.0;  // never long enough: the drop decides
  EpisodeJudge judge(rig.world(), rig.robot(), rig.box(), {rig.pedestal()}, {}, config);
  rig.Grasp();
  rig.Lift(0.1, 1.0);
  rig.world().StepFor(0.2);
  ASSERT_EQ(judge.outcome(), EpisodeOutcome::kRunning);
  EXPECT_TRUE(judge.last_observation().held);
  rig.robot().gripper().Move(0.08, 0.1);
  RunUntilDone(rig.world(), judge, 1.0);
  ASSERT_EQ(judge.outcome(), EpisodeOutcome::kDropped);
  EXPECT_EQ(judge.result().outcome_name, "dropped");
  EXPECT_EQ(judge.result().failure_other_body, "support 0");
  EXPECT_TRUE(judge.result().failure_robot_link.empty());
  EXPECT_FALSE(judge.result().time_to_success_s.has_value());
}

TEST(EpisodeJudgeTest, PuttingDownAnObjectHeldShorterThanTheConfirmTimeIsNoDrop) {
  // the same lift and release as above, but the hold never lasts held_confirm_s: the object
  // has not counted as held (as a mug the closing fingers tip for a step), so back on the
  // pedestal it is not a drop
  GraspRig rig;
  JudgeConfig config;
  config.hold_s = 100.0;
  config.held_confirm_s = 100.0;
  EpisodeJudge judge(rig.world(), rig.robot(), rig.box(), {rig.pedestal()}, {}, config);
  rig.Grasp();
  rig.Lift(0.1, 1.0);
  rig.world().StepFor(0.2);
  EXPECT_TRUE(judge.last_observation().held);
  EXPECT_FALSE(judge.result().object_was_held);
  rig.robot().gripper().Move(0.08, 0.1);
  RunUntilDone(rig.world(), judge, 1.0);
  EXPECT_EQ(judge.outcome(), EpisodeOutcome::kRunning) << judge.result().failure_detail;
  EXPECT_FALSE(judge.result().object_was_held);
  EXPECT_TRUE(judge.last_observation().on_support);
}

TEST(EpisodeJudgeTest, ObjectFallingPastTheSupportsIsADrop) {
  GraspRig rig;
  JudgeConfig config;
  config.hold_s = 100.0;
  EpisodeJudge judge(rig.world(), rig.robot(), rig.box(), {rig.pedestal()}, {}, config);
  rig.Grasp();
  rig.Lift(0.1, 1.0);
  // swing the box away from the pedestal, then let go
  Vector7d q = rig.robot().q();
  q[0] += 0.8;
  MoveJoints(rig.world(), rig.robot(), q, 1.0);
  ASSERT_EQ(judge.outcome(), EpisodeOutcome::kRunning) << judge.result().failure_detail;
  rig.robot().gripper().Move(0.08, 0.1);
  RunUntilDone(rig.world(), judge, 1.5);
  ASSERT_EQ(judge.outcome(), EpisodeOutcome::kDropped) << judge.result().failure_detail;
  EXPECT_EQ(judge.result().failure_other_body, "floor");
}

// Regression for HandoverSim's issue #20 (a failed grasp counted as success): a box pinned by
// one finger against a slippery wall and lifted with it is off the pedestal and touched by a
// finger's inner face, but not held between both fingers.
TEST(EpisodeJudgeTest, OneFingerPinchIsNotASuccess) {
  // a 4 x 2 x 6 cm box on finger 0's side of the TCP, and a frictionless wall between it and
  // the axis that stops finger 1; the wall ends just below the palm
  const double side = FingerZeroSideOnTcpY();
  const Eigen::Vector3d half(0.02, 0.01, 0.03);
  GraspRig rig(Eigen::Vector3d(0, side * 0.0205, 0), half);
  const twin::Shape wall_shape =
      twin::Shape::Box(Eigen::Vector3d(0.03, 0.0045, 0.0295), Eigen::Isometry3d::Identity());
  btCollisionObject wall;
  wall.setCollisionShape(rig.world().MakeCollisionShape({wall_shape}, Eigen::Isometry3d::Identity()));
  const Eigen::Isometry3d& T_tcp = rig.T_world_tcp_ready();
  Eigen::Isometry3d T_world_wall = T_tcp;
  // across [-0.004, 0.005] towards finger 0; from 1 mm above the pedestal to 4 cm above the TCP
  T_world_wall.translation() += side * 0.0005 * T_tcp.linear().col(1) + Eigen::Vector3d(0, 0, 0.0105);
  wall.setWorldTransform(ToBullet(T_world_wall));
  wall.setFriction(0.0);
  rig.world().bullet().addCollisionObject(&wall, twin::kGroupStatic, twin::kGroupRobot | twin::kGroupObject);

  JudgeConfig config;
  config.timeout_s = 3.5;
  EpisodeJudge judge(rig.world(), rig.robot(), rig.box(), {rig.pedestal()}, {}, config);
  rig.Grasp();
  const double z_rest = rig.box().T_world_object().translation().z();
  rig.Lift(0.025, 0.5);
  rig.world().StepFor(0.3);
  // lifted by the one finger, clear of the pedestal
  EXPECT_GT(rig.box().T_world_object().translation().z(), z_rest + 0.015);
  const JudgeObservation& o = judge.last_observation();
  EXPECT_TRUE(o.finger_holds[0]);
  EXPECT_FALSE(o.finger_holds[1]);
  EXPECT_FALSE(o.on_support);
  EXPECT_FALSE(o.held);
  RunUntilDone(rig.world(), judge, 3.0);
  EXPECT_EQ(judge.outcome(), EpisodeOutcome::kTimeout) << judge.result().failure_detail;
  EXPECT_FALSE(judge.result().object_was_held);
  EXPECT_FALSE(judge.result().time_to_grasp_s.has_value());
  rig.world().bullet().removeCollisionObject(&wall);
}

// A box 0.2 mm wider than the open gripper, resting on the pedestal, is squeezed by both
// fingers' inner faces: not a success (HandoverSim's both-fingers-touch test would pass it).
TEST(EpisodeJudgeTest, ObjectRestingInsideTheOpenGripperIsNotASuccess) {
  GraspRig rig(Eigen::Vector3d::Zero(), Eigen::Vector3d(0.02, 0.0401, 0.03));
  JudgeConfig config;
  config.timeout_s = 1.5;
  EpisodeJudge judge(rig.world(), rig.robot(), rig.box(), {rig.pedestal()}, {}, config);
  RunUntilDone(rig.world(), judge, 2.0);
  EXPECT_EQ(judge.outcome(), EpisodeOutcome::kTimeout) << judge.result().failure_detail;
  EXPECT_TRUE(judge.last_observation().on_support);
  EXPECT_FALSE(judge.result().object_was_held);
  EXPECT_FALSE(judge.result().time_to_success_s.has_value());
}

// The gripper closes on nothing next to the box (its finger sides brush the box's face) and
// lifts: the box stays on the pedestal; no grasp, no success.
TEST(EpisodeJudgeTest, GripperClosedOnNothingBesideTheObjectIsNotASuccess) {
  GraspRig rig(Eigen::Vector3d(0.0305, 0, 0));
  JudgeConfig config;
  config.timeout_s = 2.5;
  EpisodeJudge judge(rig.world(), rig.robot(), rig.box(), {rig.pedestal()}, {}, config);
  const double z_rest = rig.box().T_world_object().translation().z();
  rig.Grasp();
  EXPECT_LT(rig.robot().gripper().ReadState().width_m, 1e-3);
  rig.Lift(0.1, 1.0);
  RunUntilDone(rig.world(), judge, 1.5);
  EXPECT_EQ(judge.outcome(), EpisodeOutcome::kTimeout) << judge.result().failure_detail;
  EXPECT_FALSE(judge.result().time_to_grasp_s.has_value());
  EXPECT_FALSE(judge.result().object_was_held);
  EXPECT_NEAR(rig.box().T_world_object().translation().z(), z_rest, 0.005);
}

// Distance from `p` to the segment from `a` to `b`, m.
double SegmentDistance(const Eigen::Vector3d& p, const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  const double s = std::clamp((p - a).dot(b - a) / (b - a).squaredNorm(), 0.0, 1.0);
  return (p - (a + s * (b - a))).norm();
}

// The robot at its ready pose, its hand 19 cm over a table (top at z = 0.3 m, from x = 0.25 m
// on), with a can on the table out of reach.
class TableScene {
 public:
  static constexpr double kTableTopZ = 0.3;
  TableScene() {
    twin::TableConfig table;
    table.size_m = {0.8, 1.2, 0.05};
    table.top_center_m = {0.65, 0.0, kTableTopZ};
    std::vector<twin::ObjectConfig> objects(1);
    objects[0].name = "can";
    objects[0].model = "can";
    objects[0].T_world_object.translation() = Eigen::Vector3d(0.7, 0.35, kTableTopZ);
    scene_ = std::make_unique<TwinScene>(twin::PhysicsConfig{}, twin::RobotConfig{}, table, objects);
  }
  SimWorld& world() { return scene_->world(); }
  SimRobot& robot() { return scene_->robot(); }
  SimObject& can() { return *world().FindObject("can"); }

 private:
  std::unique_ptr<TwinScene> scene_;
};

TEST(EpisodeJudgeTest, RobotTouchingTheHumanIsAContactFailure) {
  TableScene scene;
  // a forearm-sized capsule, upright, in the hand's path when joint 1 turns by +0.9 rad
  const Eigen::Vector3d p_tcp = scene.robot().T_world_link("panda_hand_tcp").translation();
  const double radius = std::hypot(p_tcp.x(), p_tcp.y());
  Eigen::Isometry3d T_world_arm = Eigen::Isometry3d::Identity();
  T_world_arm.translation() =
      Eigen::Vector3d(radius * std::cos(0.6), radius * std::sin(0.6), p_tcp.z() + 0.05);
  const double r_arm = 0.04, length_arm = 0.2;
  KinematicCapsule arm(scene.world(), r_arm, length_arm, T_world_arm);
  EpisodeJudge judge(scene.world(), scene.robot(), scene.can(), {scene.world().table()}, {arm.body()},
                     JudgeConfig{});
  scene.world().StepFor(0.2);
  ASSERT_EQ(judge.outcome(), EpisodeOutcome::kRunning) << judge.result().failure_detail;
  Vector7d q = scene.robot().q();
  q[0] += 0.9;
  scene.robot().CommandJointPositions(q);
  RunUntilDone(scene.world(), judge, 1.5);
  ASSERT_EQ(judge.outcome(), EpisodeOutcome::kRobotHumanContact) << judge.result().failure_detail;
  const JudgeResult& r = judge.result();
  EXPECT_EQ(r.outcome_name, "human_contact");
  EXPECT_EQ(r.failure_other_body, "human 0");
  EXPECT_FALSE(r.failure_robot_link.empty());
  EXPECT_GE(r.failure_force_n, 0.0);
  EXPECT_EQ(r.max_human_contact_force_n, r.failure_force_n);
  EXPECT_NE(r.failure_detail.find(r.failure_robot_link), std::string::npos);
  // the point lies on the capsule's surface
  const Eigen::Vector3d half_axis(0, 0, 0.5 * length_arm);
  EXPECT_NEAR(SegmentDistance(r.failure_point_world_m, T_world_arm.translation() - half_axis,
                              T_world_arm.translation() + half_axis),
              r_arm, 0.005)
      << r.failure_point_world_m.transpose();
}

// The box held in the fingers but pressed against the human's hand is not yet the robot's;
// neither is it while the human script says they still grip it.
TEST(EpisodeJudgeTest, ObjectTouchingOrGrippedByTheHumanIsNotASuccess) {
  GraspRig rig;
  rig.Grasp();
  rig.Lift(0.1, 1.0);
  rig.world().StepFor(0.2);
  // an upright capsule against the box's +x face (away from the fingers), 0.3 mm into it
  const Eigen::Isometry3d T_world_box = rig.box().T_world_object();
  const double r_capsule = 0.02;
  Eigen::Isometry3d T_world_hand = Eigen::Isometry3d::Identity();
  T_world_hand.translation() =
      T_world_box.translation() + (rig.box_half_m().x() + r_capsule - 0.0003) * T_world_box.linear().col(0);
  KinematicCapsule hand(rig.world(), r_capsule, 0.02, T_world_hand);
  rig.world().Step();
  EpisodeJudge judge(rig.world(), rig.robot(), rig.box(), {rig.pedestal()}, {hand.body()}, JudgeConfig{});

  rig.world().StepFor(1.0);
  ASSERT_EQ(judge.outcome(), EpisodeOutcome::kRunning) << judge.result().failure_detail;
  EXPECT_TRUE(judge.last_observation().two_finger_hold);
  EXPECT_FALSE(judge.last_observation().on_support);
  EXPECT_TRUE(judge.last_observation().touching_human);
  EXPECT_FALSE(judge.last_observation().held);

  // the hand backs off but the script says it still grips
  Eigen::Isometry3d T_away = T_world_hand;
  T_away.translation() = Eigen::Vector3d(2.0, 2.0, 2.0);
  hand.Teleport(T_away);
  judge.SetHumanGripping(true);
  rig.world().StepFor(1.0);
  ASSERT_EQ(judge.outcome(), EpisodeOutcome::kRunning) << judge.result().failure_detail;
  EXPECT_FALSE(judge.last_observation().touching_human);
  EXPECT_FALSE(judge.last_observation().held);

  // released: now it is the robot's
  judge.SetHumanGripping(false);
  const double released_s = rig.world().time_s();
  RunUntilDone(rig.world(), judge, 1.0);
  ASSERT_EQ(judge.outcome(), EpisodeOutcome::kSuccess) << judge.result().failure_detail;
  EXPECT_NEAR(judge.result().end_time_s, released_s + 0.5, 0.01);
}

TEST(EpisodeJudgeTest, NoSuccessWithinTheTimeoutIsATimeout) {
  GraspRig rig;
  JudgeConfig config;
  config.timeout_s = 1.0;
  config.start_time_s = 0.5;
  EpisodeJudge judge(rig.world(), rig.robot(), rig.box(), {rig.pedestal()}, {}, config);
  RunUntilDone(rig.world(), judge, 2.0);
  ASSERT_EQ(judge.outcome(), EpisodeOutcome::kTimeout);
  EXPECT_NEAR(judge.result().end_time_s, 1.5, 1e-9);
  EXPECT_NEAR(judge.result().total_time_s, 1.0, 1e-9);
  EXPECT_EQ(judge.result().outcome_name, "timeout");

  // the tracking start set later moves the deadline
  GraspRig rig2;
  config.start_time_s = 0.0;
  EpisodeJudge judge2(rig2.world(), rig2.robot(), rig2.box(), {rig2.pedestal()}, {}, config);
  judge2.SetStartTime(rig2.world().time_s() + 0.4);
  const double deadline = rig2.world().time_s() + 1.4;
  RunUntilDone(rig2.world(), judge2, 2.0);
  ASSERT_EQ(judge2.outcome(), EpisodeOutcome::kTimeout);
  EXPECT_NEAR(judge2.result().end_time_s, deadline, 1e-9);
}

TEST(EpisodeJudgeTest, DrivingTheHandIntoTheTableIsASceneCollision) {
  TwinScene kinematics({}, {}, NoTable(), {});
  TableScene scene;
  SimWorld& world = scene.world();
  SimRobot& robot = scene.robot();
  EpisodeJudge judge(world, robot, scene.can(), {world.table()}, {}, JudgeConfig{});
  world.StepFor(0.2);
  ASSERT_EQ(judge.outcome(), EpisodeOutcome::kRunning) << judge.result().failure_detail;
  const Eigen::Vector3d p_tcp = robot.T_base_link("panda_hand_tcp").translation();
  const Vector7d q_low = PitchIk(kinematics.robot(), robot.q(),
                                 Eigen::Vector3d(p_tcp.x(), p_tcp.y(), TableScene::kTableTopZ - 0.05));
  const int steps = 1500;
  const Vector7d q_start = robot.q();
  for (int step = 1; step <= steps && !judge.done(); ++step) {
    const double s = static_cast<double>(step) / steps;
    robot.CommandJointPositions(q_start + (3 * s * s - 2 * s * s * s) * (q_low - q_start));
    world.Step();
  }
  ASSERT_EQ(judge.outcome(), EpisodeOutcome::kRobotSceneCollision) << judge.result().failure_detail;
  const JudgeResult& r = judge.result();
  EXPECT_EQ(r.outcome_name, "scene_collision");
  EXPECT_EQ(r.failure_other_body, "support 0");
  EXPECT_GT(r.failure_force_n, JudgeConfig{}.finger_support_force_n);
  EXPECT_NEAR(r.failure_point_world_m.z(), TableScene::kTableTopZ, 0.005);
}

TEST(EpisodeJudgeTest, AnArmLinkOnASupportIsASceneCollision) {
  TableScene scene;
  // a block (a shelf post, listed as a support) beside the elbow, in its path when joint 1 turns
  const Eigen::Vector3d p_elbow = scene.robot().T_world_link("panda_link4").translation();
  const double radius = std::hypot(p_elbow.x(), p_elbow.y());
  const double angle = std::atan2(p_elbow.y(), p_elbow.x()) - 1.5;
  const twin::Shape post_shape =
      twin::Shape::Box(Eigen::Vector3d(0.03, 0.03, 0.1), Eigen::Isometry3d::Identity());
  btCollisionObject post;
  post.setCollisionShape(scene.world().MakeCollisionShape({post_shape}, Eigen::Isometry3d::Identity()));
  post.setWorldTransform(
      btTransform(btMatrix3x3::getIdentity(),
                  btVector3(radius * std::cos(angle), radius * std::sin(angle), p_elbow.z())));
  scene.world().bullet().addCollisionObject(&post, twin::kGroupStatic,
                                            twin::kGroupRobot | twin::kGroupObject);
  EpisodeJudge judge(scene.world(), scene.robot(), scene.can(), {scene.world().table(), &post}, {},
                     JudgeConfig{});
  scene.world().StepFor(0.1);
  ASSERT_EQ(judge.outcome(), EpisodeOutcome::kRunning) << judge.result().failure_detail;
  Vector7d q = scene.robot().q();
  q[0] -= 2.0;
  scene.robot().CommandJointPositions(q);
  RunUntilDone(scene.world(), judge, 2.0);
  ASSERT_EQ(judge.outcome(), EpisodeOutcome::kRobotSceneCollision) << judge.result().failure_detail;
  EXPECT_EQ(judge.result().failure_other_body, "support 1");
  EXPECT_NE(judge.result().failure_robot_link,
            scene.robot().LinkOfCollider(scene.robot().finger_collider(0)));
  EXPECT_NE(judge.result().failure_robot_link,
            scene.robot().LinkOfCollider(scene.robot().finger_collider(1)));
  EXPECT_GT(judge.result().failure_force_n, JudgeConfig{}.link_support_force_n);
  scene.world().bullet().removeCollisionObject(&post);
}

TEST(EpisodeJudgeTest, RejectsBadArgumentsNamingThem) {
  GraspRig rig;
  auto expect_error = [&](std::vector<const btCollisionObject*> supports,
                          std::vector<const btCollisionObject*> human, JudgeConfig config,
                          const std::string& words) {
    EXPECT_TRUE(ThrowsWithMessage<std::invalid_argument>(
        [&] {
          EpisodeJudge judge(rig.world(), rig.robot(), rig.box(), std::move(supports), std::move(human), config);
        },
        {words}))
        << "for " << words;
  };
  expect_error({nullptr}, {}, {}, "support 0 is null");
  expect_error({rig.pedestal()}, {rig.robot().finger_collider(0)}, {}, "robot collider");
  expect_error({rig.pedestal()}, {rig.pedestal()}, {}, "listed twice");
  expect_error({rig.box().body()}, {}, {}, "judged object");
  JudgeConfig c;
  c.timeout_s = 0.0;
  expect_error({}, {}, c, "timeout_s");
  c = {};
  c.hand_link = "no_such_link";
  expect_error({}, {}, c, "no_such_link");
  c = {};
  c.finger_normal_tolerance_deg = 90.0;
  expect_error({}, {}, c, "finger_normal_tolerance_deg");
}

}  // namespace
}  // namespace vfas::humansim
