#include "core/grasp_state_machine.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <numbers>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

#include "tests/support/expect_throw.h"

namespace vfas::core {
namespace {

using Eigen::AngleAxisd;
using Eigen::Isometry3d;
using Eigen::Translation3d;
using Eigen::Vector3d;
using vfas::test::ThrowsWithMessage;

constexpr double kNan = std::numeric_limits<double>::quiet_NaN();
constexpr double kPi = std::numbers::pi;

/// A gripper port that records the commands it gets. The state the machine sees is passed to
/// Step() directly, so this double only has to remember what it was told.
class RecordingGripper final : public GripperPort {
 public:
  struct Call {
    enum class Kind { kMove, kGrasp };
    Kind kind;
    double first;   // Move: width_m; Grasp: speed_mps
    double second;  // Move: speed_mps; Grasp: force_n
  };

  void Move(double width_m, double speed_mps) override {
    calls.push_back({Call::Kind::kMove, width_m, speed_mps});
  }
  void Grasp(double speed_mps, double force_n) override {
    calls.push_back({Call::Kind::kGrasp, speed_mps, force_n});
  }
  GripperState ReadState() const override { return GripperState{}; }

  int CountOf(Call::Kind kind) const {
    int n = 0;
    for (const Call& call : calls) n += call.kind == kind ? 1 : 0;
    return n;
  }

  std::vector<Call> calls;
};

GripperState OpenGripper() { return GripperState{.width_m = 0.08, .is_moving = false}; }
GripperState HoldingGripper() {
  return GripperState{.width_m = 0.05, .is_moving = false, .is_grasped = true};
}
GripperState EmptyGripper() { return GripperState{.width_m = 0.0, .is_moving = false}; }

GraspEstimate Estimate(const Isometry3d& T_base_grasp, double score) {
  return GraspEstimate{.valid = true, .T_base_grasp = T_base_grasp, .score = score};
}
GraspEstimate NoEstimate() { return GraspEstimate{}; }

/// A grasp somewhere in front of the robot, tilted so that frame mistakes show.
Isometry3d SomeGrasp() {
  Isometry3d T = Isometry3d::Identity();
  T.translate(Vector3d(0.55, 0.10, 0.25));
  T.rotate(AngleAxisd(0.7, Vector3d(1.0, 2.0, -0.5).normalized()));
  return T;
}

void ExpectPoseNear(const Isometry3d& actual, const Isometry3d& expected, double tol = 1e-9) {
  EXPECT_TRUE(actual.matrix().isApprox(expected.matrix(), tol))
      << "actual:\n" << actual.matrix() << "\nexpected:\n" << expected.matrix();
}

/// Drives a machine tick by tick. The robot is ideal unless told otherwise: after each tick the
/// TCP is wherever the command asked for.
class Harness {
 public:
  explicit Harness(const GraspStateMachineConfig& config = {}) : machine(config, &gripper) {}

  GraspCommand Tick(const GraspEstimate& estimate, bool follow_goal = true) {
    last = machine.Step(time_s, estimate, T_base_tcp, gripper_state);
    if (phases.empty() || phases.back() != last.phase) {
      phases.push_back(last.phase);
      entered_s = time_s;
    }
    if (follow_goal && !last.hold) T_base_tcp = last.T_base_goal;
    time_s += 0.05;
    return last;
  }

  void StartFromSeed(const Isometry3d& T_base_seed) {
    machine.StartFromSeed(time_s, T_base_seed);
    phases = {machine.phase()};
  }

  /// From kTracking: starts servoing to the pre-grasp of `T_base_grasp` and tracks it until
  /// the final approach begins (the ideal robot gets there in one tick).
  void ServoToFinalApproach(const Isometry3d& T_base_grasp) {
    ASSERT_EQ(machine.phase(), GraspPhase::kTracking);
    ASSERT_EQ(Tick(Estimate(T_base_grasp, 0.9)).phase, GraspPhase::kPreGrasp);
    for (int i = 0; i < 5; ++i) Tick(Estimate(T_base_grasp, 0.9));
    ASSERT_EQ(machine.phase(), GraspPhase::kFinalApproach);
  }

  /// From kTracking all the way to kClosing.
  void ServoToClosing(const Isometry3d& T_base_grasp) {
    ServoToFinalApproach(T_base_grasp);
    ASSERT_EQ(Tick(NoEstimate()).phase, GraspPhase::kClosing);
  }

  RecordingGripper gripper;  // before `machine`, which keeps a pointer to it
  GraspStateMachine machine;
  double time_s = 0.0;
  Isometry3d T_base_tcp = Isometry3d::Identity();
  GripperState gripper_state = OpenGripper();
  GraspCommand last;
  std::vector<GraspPhase> phases;  // each phase once per visit, in order
  double entered_s = 0.0;          // time of the tick that entered the current phase
};

// ---------------------------------------------------------------------------------------------
// Configuration

TEST(GraspStateMachineConfigTest, DefaultsAreFactsAndValid) {
  const GraspStateMachineConfig config;
  EXPECT_NO_THROW(config.Validate());
  EXPECT_DOUBLE_EQ(config.handover_seed_distance_m, 0.15);
  EXPECT_DOUBLE_EQ(config.handover_init_min_score, 0.5);
  EXPECT_DOUBLE_EQ(config.servo_start_min_score, 0.75);
  EXPECT_DOUBLE_EQ(config.pregrasp_offset_m, 0.08);
  EXPECT_DOUBLE_EQ(config.reached_tolerance_m, 0.025);
  EXPECT_NEAR(config.reached_tolerance_rad, 5.0 * kPi / 180.0, 1e-12);
  EXPECT_DOUBLE_EQ(config.reached_min_score, 0.85);
  EXPECT_EQ(config.reached_iterations, 5);
  EXPECT_DOUBLE_EQ(config.timeout_s, 60.0);
  EXPECT_DOUBLE_EQ(config.pregrasp_timeout_s, 40.0);
  EXPECT_TRUE(std::isinf(config.grasp_deadline_s));
  EXPECT_DOUBLE_EQ(GraspStateMachineConfig::Handover().grasp_deadline_s, 20.0);
  EXPECT_NO_THROW(GraspStateMachineConfig::Handover().Validate());
}

TEST(GraspStateMachineConfigTest, ValidateNamesEveryBadFieldAndValue) {
  GraspStateMachineConfig config;
  config.pregrasp_offset_m = -0.08;
  config.reached_iterations = 0;
  config.timeout_s = kNan;
  config.final_track_distance_m = -0.01;
  config.back_off_timeout_s = 0.0;
  EXPECT_TRUE(ThrowsWithMessage<std::invalid_argument>(
      [&] { config.Validate(); },
      {"pregrasp_offset_m = -0.08", "reached_iterations = 0", "timeout_s = nan", "final_track_distance_m = -0.01",
       "back_off_timeout_s = 0"}));
}

TEST(GraspStateMachineConfigTest, InfinityDisablesABudgetButNotADistance) {
  GraspStateMachineConfig config;
  config.timeout_s = std::numeric_limits<double>::infinity();
  EXPECT_NO_THROW(config.Validate());
  config.lift_height_m = std::numeric_limits<double>::infinity();
  EXPECT_THROW(config.Validate(), std::invalid_argument);
}

TEST(GraspStateMachineConfigTest, FixedPosesMustBeRigidWhenUsed) {
  GraspStateMachineConfig config;
  config.T_base_home.matrix()(0, 0) = kNan;
  EXPECT_NO_THROW(config.Validate());  // not used by BackOffMode::kAlongApproach
  config.back_off_mode = GraspStateMachineConfig::BackOffMode::kHomePose;
  EXPECT_THROW(config.Validate(), std::invalid_argument);
  config = GraspStateMachineConfig{};
  config.lift_mode = GraspStateMachineConfig::LiftMode::kRetreatPose;
  config.T_base_retreat.linear() *= 2.0;
  EXPECT_THROW(config.Validate(), std::invalid_argument);
}

TEST(GraspStateMachineTest, ConstructorRejectsBadConfigAndNullGripper) {
  RecordingGripper gripper;
  GraspStateMachineConfig bad;
  bad.grasp_force_n = 0.0;
  EXPECT_THROW(GraspStateMachine(bad, &gripper), std::invalid_argument);
  EXPECT_THROW(GraspStateMachine(GraspStateMachineConfig{}, nullptr), std::invalid_argument);
}

TEST(GraspStateMachineTest, NamesAreDistinct) {
  std::set<std::string_view> phases;
  for (GraspPhase p : {GraspPhase::kHandoverInit, GraspPhase::kTracking, GraspPhase::kPreGrasp,
                       GraspPhase::kFinalApproach, GraspPhase::kClosing, GraspPhase::kLifting,
                       GraspPhase::kBackOff, GraspPhase::kDone}) {
    phases.insert(to_string(p));
  }
  EXPECT_EQ(phases.size(), 8u);
  EXPECT_EQ(to_string(GraspOutcome::kEmptyGrasp), "empty_grasp");
  EXPECT_EQ(to_string(GraspOutcome::kPreGraspTimeout), "pre_grasp_timeout");
}

// ---------------------------------------------------------------------------------------------
// Happy paths

TEST(GraspStateMachineTest, StaticHappyPathVisitsPhasesInOrder) {
  Harness h;
  const Isometry3d G = SomeGrasp();
  h.StartFromSeed(G);
  ASSERT_EQ(h.gripper.calls.size(), 1u);  // opened at start
  EXPECT_EQ(h.gripper.calls[0].kind, RecordingGripper::Call::Kind::kMove);
  EXPECT_DOUBLE_EQ(h.gripper.calls[0].first, 0.08);
  ExpectPoseNear(h.machine.seed(), G);

  GraspCommand c = h.Tick(Estimate(G, 0.9));
  EXPECT_EQ(c.phase, GraspPhase::kPreGrasp);
  EXPECT_FALSE(c.hold);
  EXPECT_DOUBLE_EQ(c.max_speed_mps, 0.25);
  for (int i = 0; i < 5; ++i) c = h.Tick(Estimate(G, 0.9));
  EXPECT_EQ(c.phase, GraspPhase::kFinalApproach);
  ExpectPoseNear(c.T_base_goal, G);
  EXPECT_DOUBLE_EQ(c.max_speed_mps, 0.05);

  c = h.Tick(NoEstimate());
  EXPECT_EQ(c.phase, GraspPhase::kClosing);
  ASSERT_EQ(h.gripper.calls.size(), 2u);
  EXPECT_EQ(h.gripper.calls[1].kind, RecordingGripper::Call::Kind::kGrasp);
  EXPECT_DOUBLE_EQ(h.gripper.calls[1].first, 0.1);  // grasp_speed_mps: gentle on a table
  EXPECT_DOUBLE_EQ(h.gripper.calls[1].second, 40.0);  // grasp_force_n

  h.gripper_state = GripperState{.width_m = 0.07, .is_moving = true};
  EXPECT_EQ(h.Tick(NoEstimate()).phase, GraspPhase::kClosing);
  h.gripper_state = HoldingGripper();
  c = h.Tick(NoEstimate());
  EXPECT_EQ(c.phase, GraspPhase::kLifting);
  EXPECT_DOUBLE_EQ(c.max_speed_mps, 0.10);
  c = h.Tick(NoEstimate());
  EXPECT_EQ(c.phase, GraspPhase::kDone);
  EXPECT_EQ(c.outcome, GraspOutcome::kSuccess);
  EXPECT_TRUE(c.finished());
  EXPECT_TRUE(c.hold);

  const std::vector<GraspPhase> expected = {
      GraspPhase::kTracking, GraspPhase::kPreGrasp, GraspPhase::kFinalApproach,
      GraspPhase::kClosing,  GraspPhase::kLifting,  GraspPhase::kDone};
  EXPECT_EQ(h.phases, expected);
}

TEST(GraspStateMachineTest, HandoverHappyPathStartsInInit) {
  Harness h(GraspStateMachineConfig::Handover());
  h.machine.StartHandover(0.0, h.T_base_tcp);
  h.phases = {h.machine.phase()};
  const Isometry3d G = SomeGrasp();
  EXPECT_EQ(h.Tick(Estimate(G, 0.6)).phase, GraspPhase::kTracking);
  h.ServoToClosing(G);
  // a person lets go once both fingers touch: the hand closes at its full speed
  ASSERT_FALSE(h.gripper.calls.empty());
  EXPECT_EQ(h.gripper.calls.back().kind, RecordingGripper::Call::Kind::kGrasp);
  EXPECT_DOUBLE_EQ(h.gripper.calls.back().first, 0.2);
  EXPECT_DOUBLE_EQ(h.gripper.calls.back().second, 40.0);
  h.gripper_state = HoldingGripper();
  h.Tick(NoEstimate());
  EXPECT_EQ(h.Tick(NoEstimate()).outcome, GraspOutcome::kSuccess);
  const std::vector<GraspPhase> expected = {
      GraspPhase::kHandoverInit, GraspPhase::kTracking, GraspPhase::kPreGrasp,
      GraspPhase::kFinalApproach, GraspPhase::kClosing, GraspPhase::kLifting, GraspPhase::kDone};
  EXPECT_EQ(h.phases, expected);
}

TEST(GraspStateMachineTest, FinishedMachineIsStickyAndCommandsNothing) {
  Harness h;
  const Isometry3d G = SomeGrasp();
  h.StartFromSeed(G);
  h.ServoToClosing(G);
  h.gripper_state = HoldingGripper();
  h.Tick(NoEstimate());
  ASSERT_EQ(h.Tick(NoEstimate()).outcome, GraspOutcome::kSuccess);
  const size_t calls = h.gripper.calls.size();
  h.gripper_state = EmptyGripper();
  for (int i = 0; i < 3; ++i) {
    const GraspCommand c = h.Tick(Estimate(G, 0.99));
    EXPECT_EQ(c.outcome, GraspOutcome::kSuccess);
    EXPECT_TRUE(c.hold);
    ExpectPoseNear(c.T_base_goal, h.T_base_tcp);
  }
  EXPECT_EQ(h.gripper.calls.size(), calls);
}

// ---------------------------------------------------------------------------------------------
// Handover init and tracking

TEST(GraspStateMachineTest, HandoverInitIgnoresLowScoresAndKeepsSeedAhead) {
  Harness h;
  Isometry3d T_base_tcp0 = Isometry3d::Identity();
  T_base_tcp0.translate(Vector3d(0.4, -0.1, 0.5));
  T_base_tcp0.rotate(AngleAxisd(kPi / 2.0, Vector3d::UnitY()));  // approach along base +x
  h.T_base_tcp = T_base_tcp0;
  h.machine.StartHandover(0.0, T_base_tcp0);
  const Vector3d p_expected = T_base_tcp0.translation() + 0.15 * T_base_tcp0.linear().col(2);
  EXPECT_TRUE(h.machine.seed().translation().isApprox(p_expected, 1e-12));
  EXPECT_TRUE(h.machine.seed().translation().isApprox(Vector3d(0.55, -0.1, 0.5), 1e-12));
  EXPECT_TRUE(h.machine.seed().linear().isApprox(T_base_tcp0.linear(), 1e-12));
  const Isometry3d T_base_seed0 = h.machine.seed();

  const Isometry3d elsewhere = SomeGrasp();
  for (int i = 0; i < 20; ++i) {
    // low scores, dropped frames, and the arm nudged: the seed stays where it started
    h.T_base_tcp = Translation3d(0.0, 0.001 * i, 0.0) * T_base_tcp0;
    const GraspCommand c = h.Tick(i % 3 == 0 ? NoEstimate() : Estimate(elsewhere, 0.5));
    EXPECT_EQ(c.phase, GraspPhase::kHandoverInit);
    EXPECT_TRUE(c.hold);
    ExpectPoseNear(c.T_base_goal, h.T_base_tcp);
    ExpectPoseNear(c.T_base_seed, T_base_seed0);
  }

  const GraspCommand c = h.Tick(Estimate(elsewhere, 0.51));
  EXPECT_EQ(c.phase, GraspPhase::kTracking);
  ExpectPoseNear(c.T_base_seed, elsewhere);
  EXPECT_TRUE(c.hold);
}

TEST(GraspStateMachineTest, TrackingFollowsTrackedGraspsAndWaitsForServoScore) {
  Harness h;
  const Isometry3d G = SomeGrasp();
  h.StartFromSeed(Isometry3d::Identity());
  const Isometry3d G2 = Translation3d(0.01, 0.0, 0.0) * G;
  GraspCommand c = h.Tick(Estimate(G, 0.7));
  EXPECT_EQ(c.phase, GraspPhase::kTracking);
  ExpectPoseNear(c.T_base_seed, G);
  c = h.Tick(Estimate(G2, 0.3));  // not tracked: the seed stays on the last good grasp
  ExpectPoseNear(c.T_base_seed, G);
  c = h.Tick(Estimate(G2, 0.75));  // not above 0.75
  EXPECT_EQ(c.phase, GraspPhase::kTracking);
  ExpectPoseNear(c.T_base_seed, G2);
  EXPECT_EQ(h.Tick(Estimate(G2, 0.76)).phase, GraspPhase::kPreGrasp);
}

// ---------------------------------------------------------------------------------------------
// Pre-grasp and final approach

TEST(GraspStateMachineTest, PreGraspIsEightCentimetresBackAlongGraspMinusZ) {
  Harness h;
  const Isometry3d G = SomeGrasp();
  h.StartFromSeed(G);
  const GraspCommand c = h.Tick(Estimate(G, 0.8), /*follow_goal=*/false);
  ASSERT_EQ(c.phase, GraspPhase::kPreGrasp);
  const Vector3d p_expected = G.translation() - 0.08 * G.linear().col(2);
  EXPECT_TRUE(c.T_base_goal.translation().isApprox(p_expected, 1e-12));
  EXPECT_TRUE(c.T_base_goal.linear().isApprox(G.linear(), 1e-12));
  EXPECT_NEAR((c.T_base_goal.translation() - G.translation()).norm(), 0.08, 1e-12);
}

TEST(GraspStateMachineTest, FinalApproachNeedsFiveConsecutiveTicksWithinTolerance) {
  Harness h;
  const Isometry3d G = SomeGrasp();
  const Isometry3d P = G * Translation3d(0.0, 0.0, -0.08);
  h.StartFromSeed(G);
  ASSERT_EQ(h.Tick(Estimate(G, 0.9)).phase, GraspPhase::kPreGrasp);
  ExpectPoseNear(h.T_base_tcp, P);

  for (int i = 0; i < 4; ++i) EXPECT_EQ(h.Tick(Estimate(G, 0.9)).phase, GraspPhase::kPreGrasp);
  // leaving the tolerance (3 cm off) resets the count
  h.T_base_tcp = Translation3d(0.03, 0.0, 0.0) * P;
  EXPECT_EQ(h.Tick(Estimate(G, 0.9), false).phase, GraspPhase::kPreGrasp);
  h.T_base_tcp = P;
  for (int i = 0; i < 4; ++i) EXPECT_EQ(h.Tick(Estimate(G, 0.9)).phase, GraspPhase::kPreGrasp);
  // within tolerance but not confident enough (0.85 is not above 0.85) also resets
  EXPECT_EQ(h.Tick(Estimate(G, 0.85)).phase, GraspPhase::kPreGrasp);
  for (int i = 0; i < 4; ++i) EXPECT_EQ(h.Tick(Estimate(G, 0.9)).phase, GraspPhase::kPreGrasp);
  // a rotation error of 6° resets it too
  h.T_base_tcp = P * AngleAxisd(6.0 * kPi / 180.0, Vector3d::UnitX());
  EXPECT_EQ(h.Tick(Estimate(G, 0.9), false).phase, GraspPhase::kPreGrasp);
  // within 2.5 cm and 5° (2 cm, 4° off) counts
  h.T_base_tcp = Translation3d(0.0, 0.02, 0.0) * P * AngleAxisd(4.0 * kPi / 180.0,
                                                                  Vector3d::UnitY());
  for (int i = 0; i < 4; ++i) {
    EXPECT_EQ(h.Tick(Estimate(G, 0.9), false).phase, GraspPhase::kPreGrasp);
  }
  EXPECT_EQ(h.Tick(Estimate(G, 0.9), false).phase, GraspPhase::kFinalApproach);
}

// The turntable protocol: from the pre-grasp the robot follows the moving object and starts
// the final approach only once its tracked grasp has stood still for a window.
TEST(GraspStateMachineTest, FinalApproachWaitsUntilTheTrackedGraspStandsStill) {
  GraspStateMachineConfig config;
  config.still_max_speed_mps = 0.01;
  config.still_window_s = 0.5;
  Harness h(config);
  const Isometry3d G = SomeGrasp();
  h.StartFromSeed(G);
  ASSERT_EQ(h.Tick(Estimate(G, 0.9)).phase, GraspPhase::kPreGrasp);
  // the object moves at 4 cm/s for 3 s: the robot follows it, within tolerance, and waits
  Isometry3d moving = G;
  for (int i = 0; i < 60; ++i) {
    moving = Translation3d(0.04 * 0.05, 0.0, 0.0) * moving;
    ASSERT_EQ(h.Tick(Estimate(moving, 0.9)).phase, GraspPhase::kPreGrasp) << "tick " << i;
  }
  ExpectPoseNear(h.T_base_tcp, moving * Translation3d(0.0, 0.0, -0.08));
  // it stops (a 2 mm jitter stays under 1 cm/s): the tracked grasp must be still for 0.5 s (10
  // ticks), then the five ticks within tolerance start the final approach
  const double stop_s = h.time_s;
  int ticks = 0;
  while (h.machine.phase() == GraspPhase::kPreGrasp && ticks < 100) {
    const double jitter = ticks % 2 == 0 ? 0.002 : 0.0;
    h.Tick(Estimate(Translation3d(0.0, jitter, 0.0) * moving, 0.9));
    ++ticks;
  }
  EXPECT_EQ(h.machine.phase(), GraspPhase::kFinalApproach);
  EXPECT_GE(h.entered_s - stop_s, 0.5 - 1e-9);
  EXPECT_LE(h.entered_s - stop_s, 0.5 + 5 * 0.05 + 1e-9);

  // without the wait the same motion starts the final approach after five ticks
  Harness eager;
  eager.StartFromSeed(G);
  eager.Tick(Estimate(G, 0.9));
  moving = G;
  for (int i = 0; i < 5; ++i) {
    moving = Translation3d(0.04 * 0.05, 0.0, 0.0) * moving;
    eager.Tick(Estimate(moving, 0.9));
  }
  EXPECT_EQ(eager.machine.phase(), GraspPhase::kFinalApproach);

  config.still_max_speed_mps = 0.0;
  EXPECT_THROW(config.Validate(), std::invalid_argument);
  config.still_max_speed_mps = 0.01;
  config.still_window_s = kNan;
  EXPECT_THROW(config.Validate(), std::invalid_argument);
}

TEST(GraspStateMachineTest, PaperFinalApproachFreezesGoalAtLastGoodGrasp) {
  GraspStateMachineConfig config;
  config.final_track_distance_m = 0.0;  // the paper's open-loop final approach
  Harness h(config);
  const Isometry3d G = SomeGrasp();
  h.StartFromSeed(G);
  h.ServoToFinalApproach(G);
  h.T_base_tcp = G * Translation3d(0.0, 0.0, -0.08);  // still at the pre-grasp
  // the object appears to move, confidently: open loop ignores it
  const Isometry3d moved = Translation3d(0.05, -0.03, 0.02) * G;
  for (int i = 0; i < 10; ++i) {
    const GraspCommand c = h.Tick(Estimate(moved, 0.99), /*follow_goal=*/false);
    EXPECT_EQ(c.phase, GraspPhase::kFinalApproach);
    ExpectPoseNear(c.T_base_goal, G);
    ExpectPoseNear(c.T_base_seed, G);
  }
  h.T_base_tcp = G;
  const GraspCommand c = h.Tick(Estimate(moved, 0.99));
  EXPECT_EQ(c.phase, GraspPhase::kClosing);
  ExpectPoseNear(c.T_base_goal, G);
}

TEST(GraspStateMachineTest, FinalApproachTracksUntilTheGraspIsNear) {
  Harness h;  // final_track_distance_m = 0.03
  const Isometry3d G = SomeGrasp();
  h.StartFromSeed(G);
  h.ServoToFinalApproach(G);
  ExpectPoseNear(h.last.T_base_goal, G);

  // far from the goal, a tracked grasp moves it; an untracked one does not
  h.T_base_tcp = G * Translation3d(0.0, 0.0, -0.08);
  const Isometry3d moved = Translation3d(0.01, -0.005, 0.0) * G;
  GraspCommand c = h.Tick(Estimate(moved, 0.4), /*follow_goal=*/false);
  ExpectPoseNear(c.T_base_goal, G);
  c = h.Tick(Estimate(moved, 0.6), /*follow_goal=*/false);
  EXPECT_EQ(c.phase, GraspPhase::kFinalApproach);
  ExpectPoseNear(c.T_base_seed, moved);
  ExpectPoseNear(c.T_base_goal, moved);

  // within final_track_distance_m of the goal the grasp is frozen again
  const Isometry3d near_goal = moved * Translation3d(0.0, 0.0, -0.025);
  h.T_base_tcp = near_goal;
  c = h.Tick(Estimate(Translation3d(0.0, 0.02, 0.0) * G, 0.99), /*follow_goal=*/false);
  EXPECT_EQ(c.phase, GraspPhase::kFinalApproach);
  ExpectPoseNear(c.T_base_goal, moved);
  h.T_base_tcp = c.T_base_goal;
  EXPECT_EQ(h.Tick(NoEstimate()).phase, GraspPhase::kClosing);
}

TEST(GraspStateMachineTest, AnObjectThatOutrunsTheFinalApproachSendsTheHandBackToThePreGrasp) {
  GraspStateMachineConfig config;
  config.final_max_offset_m = 0.03;
  Harness h(config);
  const Isometry3d G = SomeGrasp();
  h.StartFromSeed(G);
  h.ServoToFinalApproach(G);
  h.T_base_tcp = G * Translation3d(0.0, 0.0, -0.06);  // on the approach line, 6 cm back

  // 2 cm off the line (along the closing axis): the approach follows the grasp
  const Isometry3d beside = G * Translation3d(0.0, 0.02, 0.0);
  GraspCommand c = h.Tick(Estimate(beside, 0.9), /*follow_goal=*/false);
  EXPECT_EQ(c.phase, GraspPhase::kFinalApproach);
  ExpectPoseNear(c.T_base_goal, beside);

  // 3.6 cm off (x 2, y 3 cm): a finger would hit the object; back to its pre-grasp
  const Isometry3d away = G * Translation3d(0.02, 0.03, 0.01);
  c = h.Tick(Estimate(away, 0.9), /*follow_goal=*/false);
  EXPECT_EQ(c.phase, GraspPhase::kPreGrasp);
  ExpectPoseNear(c.T_base_goal, away * Translation3d(0.0, 0.0, -0.08));
  ExpectPoseNear(c.T_base_seed, away);
  EXPECT_EQ(h.machine.num_final_aborts(), 1);

  // a fresh pre-grasp: reached for reached_iterations ticks, then a new final approach
  h.T_base_tcp = c.T_base_goal;
  for (int i = 0; i < 4; ++i) EXPECT_EQ(h.Tick(Estimate(away, 0.9)).phase, GraspPhase::kPreGrasp);
  EXPECT_EQ(h.Tick(Estimate(away, 0.9)).phase, GraspPhase::kFinalApproach);
  h.T_base_tcp = away;
  EXPECT_EQ(h.Tick(NoEstimate()).phase, GraspPhase::kClosing);
}

TEST(GraspStateMachineTest, TheFinalApproachDoesNotTurnBackByDefaultNorOnceTheGoalIsFrozen) {
  Harness h;  // final_max_offset_m = +inf
  const Isometry3d G = SomeGrasp();
  h.StartFromSeed(G);
  h.ServoToFinalApproach(G);
  h.T_base_tcp = G * Translation3d(0.0, 0.0, -0.06);
  const Isometry3d far_off = G * Translation3d(0.0, 0.10, 0.0);
  EXPECT_EQ(h.Tick(Estimate(far_off, 0.9), /*follow_goal=*/false).phase, GraspPhase::kFinalApproach);

  GraspStateMachineConfig config;
  config.final_max_offset_m = 0.03;
  Harness frozen(config);
  frozen.StartFromSeed(G);
  frozen.ServoToFinalApproach(G);
  frozen.T_base_tcp = G * Translation3d(0.0, 0.0, -0.02);  // within final_track_distance_m
  const GraspCommand c = frozen.Tick(Estimate(G * Translation3d(0.0, 0.05, 0.0), 0.9), /*follow_goal=*/false);
  EXPECT_EQ(c.phase, GraspPhase::kFinalApproach);
  ExpectPoseNear(c.T_base_goal, G);
  EXPECT_EQ(frozen.machine.num_final_aborts(), 0);

  config.final_max_offset_m = 0.0;
  EXPECT_TRUE(ThrowsWithMessage<std::invalid_argument>([&] { config.Validate(); }, {"final_max_offset_m = 0"}));
}

TEST(GraspStateMachineTest, FinalApproachSpeedAddsTheObjectsMeasuredSpeed) {
  const Isometry3d G = SomeGrasp();
  const auto moving = [](const Isometry3d& T, const Vector3d& v, bool measured) {
    GraspEstimate e = Estimate(T, 0.9);
    e.velocity_valid = measured;
    e.v_base_mps = v;
    return e;
  };
  Harness h;  // approach 0.05 m/s, servo 0.25 m/s
  h.StartFromSeed(G);
  h.ServoToFinalApproach(G);
  EXPECT_DOUBLE_EQ(h.last.max_speed_mps, 0.05) << "nothing measured yet";
  h.T_base_tcp = G * Translation3d(0.0, 0.0, -0.08);
  // an object on a turntable at 8 cm/s: the limit becomes 13 cm/s
  GraspCommand c = h.Tick(moving(G, Vector3d(0.0, 0.08, 0.0), true), /*follow_goal=*/false);
  EXPECT_NEAR(c.max_speed_mps, 0.13, 1e-12);
  // an unmeasured velocity keeps the last measured speed
  c = h.Tick(moving(G, Vector3d(5.0, 0.0, 0.0), false), /*follow_goal=*/false);
  EXPECT_NEAR(c.max_speed_mps, 0.13, 1e-12);
  // never above the servo speed
  c = h.Tick(moving(G, Vector3d(0.0, 0.0, -0.5), true), /*follow_goal=*/false);
  EXPECT_NEAR(c.max_speed_mps, 0.25, 1e-12);
  // a non-finite measured velocity is an error
  EXPECT_THROW(h.Tick(moving(G, Vector3d(kNan, 0.0, 0.0), true), false), std::invalid_argument);

  GraspStateMachineConfig fixed;
  fixed.approach_adds_object_speed = false;
  Harness f(fixed);
  f.StartFromSeed(G);
  f.ServoToFinalApproach(G);
  f.T_base_tcp = G * Translation3d(0.0, 0.0, -0.08);
  EXPECT_DOUBLE_EQ(f.Tick(moving(G, Vector3d(0.0, 0.08, 0.0), true), false).max_speed_mps, 0.05);
}

TEST(GraspStateMachineTest, FinalApproachThatNeverArrivesTimesOut) {
  Harness h;
  const Isometry3d G = SomeGrasp();
  h.StartFromSeed(G);
  h.ServoToFinalApproach(G);
  h.T_base_tcp = G * Translation3d(0.0, 0.0, -0.08);  // and stuck at the pre-grasp
  const double t_enter = h.entered_s;
  h.time_s = t_enter + 5.0;
  EXPECT_EQ(h.Tick(NoEstimate(), false).phase, GraspPhase::kFinalApproach);
  h.time_s = t_enter + 5.01;
  EXPECT_EQ(h.Tick(NoEstimate(), false).outcome, GraspOutcome::kApproachTimeout);
}

// ---------------------------------------------------------------------------------------------
// Lost track

TEST(GraspStateMachineTest, LostTrackBacksOffThenReacquires) {
  Harness h;
  const Isometry3d G = SomeGrasp();
  const Isometry3d P = G * Translation3d(0.0, 0.0, -0.08);
  h.StartFromSeed(G);
  h.time_s = 10.0;
  ASSERT_EQ(h.Tick(Estimate(G, 0.9)).phase, GraspPhase::kPreGrasp);

  // a dropout of up to 1 s holds the last good goal, even against a poor grasp elsewhere
  const Isometry3d elsewhere = Translation3d(0.2, 0.0, 0.0) * G;
  for (double t : {10.3, 10.6, 11.0}) {
    h.time_s = t;
    const GraspCommand c = h.Tick(t == 10.6 ? Estimate(elsewhere, 0.4) : NoEstimate());
    EXPECT_EQ(c.phase, GraspPhase::kPreGrasp);
    ExpectPoseNear(c.T_base_goal, P);
    ExpectPoseNear(c.T_base_seed, G);
  }
  h.time_s = 11.01;
  GraspCommand c = h.Tick(NoEstimate(), /*follow_goal=*/false);
  EXPECT_EQ(c.phase, GraspPhase::kBackOff);
  EXPECT_EQ(h.machine.num_reacquisitions(), 1);
  EXPECT_FALSE(c.hold);
  EXPECT_DOUBLE_EQ(c.max_speed_mps, 0.15);
  // 10 cm back along the TCP's −z, from where the TCP was
  ExpectPoseNear(c.T_base_goal, P * Translation3d(0.0, 0.0, -0.10));

  // not there yet: still backing off
  EXPECT_EQ(h.Tick(NoEstimate(), false).phase, GraspPhase::kBackOff);
  h.T_base_tcp = c.T_base_goal;
  EXPECT_EQ(h.Tick(NoEstimate()).phase, GraspPhase::kTracking);
  // re-acquired: servoing again
  c = h.Tick(Estimate(G, 0.9));
  EXPECT_EQ(c.phase, GraspPhase::kPreGrasp);
  ExpectPoseNear(c.T_base_goal, P);
}

TEST(GraspStateMachineTest, ABackOffThatCannotArriveReturnsToTrackingAfterItsTimeout) {
  Harness h;  // back_off_timeout_s 3 s
  const Isometry3d G = SomeGrasp();
  h.StartFromSeed(G);
  h.time_s = 10.0;
  ASSERT_EQ(h.Tick(Estimate(G, 0.9)).phase, GraspPhase::kPreGrasp);
  h.time_s = 11.05;
  ASSERT_EQ(h.Tick(NoEstimate(), /*follow_goal=*/false).phase, GraspPhase::kBackOff);
  // the arm cannot reach the back-off pose (out of reach): it stays where it is
  while (h.time_s < 11.05 + 3.0) ASSERT_EQ(h.Tick(NoEstimate(), false).phase, GraspPhase::kBackOff) << h.time_s;
  const GraspCommand c = h.Tick(NoEstimate(), false);
  EXPECT_EQ(c.phase, GraspPhase::kTracking);
  EXPECT_TRUE(c.hold);
  EXPECT_NEAR(h.entered_s, 11.05 + 3.0, 0.051);
  EXPECT_DOUBLE_EQ(h.machine.last_tracked_time_s(), h.entered_s) << "tracking starts afresh";
  EXPECT_EQ(h.Tick(Estimate(G, 0.9)).phase, GraspPhase::kPreGrasp) << "and re-acquires";
}

TEST(GraspStateMachineTest, LowScoresForTooLongAreALostTrack) {
  Harness h;
  const Isometry3d G = SomeGrasp();
  h.StartFromSeed(G);
  ASSERT_EQ(h.Tick(Estimate(G, 0.9)).phase, GraspPhase::kPreGrasp);
  for (int i = 0; i < 30 && h.machine.phase() == GraspPhase::kPreGrasp; ++i) {
    h.Tick(Estimate(G, 0.5));  // valid but not above track_min_score
  }
  EXPECT_EQ(h.machine.phase(), GraspPhase::kBackOff);
  EXPECT_GT(h.time_s, 1.0);
}

TEST(GraspStateMachineTest, BackOffCanGoToAFixedHomePose) {
  GraspStateMachineConfig config;
  config.back_off_mode = GraspStateMachineConfig::BackOffMode::kHomePose;
  config.T_base_home = Translation3d(0.3, 0.0, 0.6) * AngleAxisd(kPi, Vector3d::UnitX());
  Harness h(config);
  const Isometry3d G = SomeGrasp();
  h.StartFromSeed(G);
  ASSERT_EQ(h.Tick(Estimate(G, 0.9)).phase, GraspPhase::kPreGrasp);
  h.time_s += 1.5;
  const GraspCommand c = h.Tick(NoEstimate());
  EXPECT_EQ(c.phase, GraspPhase::kBackOff);
  ExpectPoseNear(c.T_base_goal, config.T_base_home);
  EXPECT_EQ(h.Tick(NoEstimate()).phase, GraspPhase::kTracking);
}

TEST(GraspStateMachineTest, LostTrackMoreOftenThanAllowedFails) {
  GraspStateMachineConfig config;
  config.max_reacquisitions = 1;
  Harness h(config);
  const Isometry3d G = SomeGrasp();
  h.StartFromSeed(G);
  for (int attempt = 0; attempt < 2; ++attempt) {
    ASSERT_EQ(h.Tick(Estimate(G, 0.9)).phase, GraspPhase::kPreGrasp);
    h.time_s += 1.5;
    h.Tick(NoEstimate());
    if (attempt == 0) {
      ASSERT_EQ(h.machine.phase(), GraspPhase::kBackOff);
      ASSERT_EQ(h.Tick(NoEstimate()).phase, GraspPhase::kTracking);
    }
  }
  EXPECT_EQ(h.machine.phase(), GraspPhase::kDone);
  EXPECT_EQ(h.machine.outcome(), GraspOutcome::kLostTrack);
  EXPECT_EQ(h.machine.num_reacquisitions(), 1);
}

// ---------------------------------------------------------------------------------------------
// Time budgets

TEST(GraspStateMachineTest, WholeAttemptTimesOut) {
  Harness h;
  const Isometry3d G = SomeGrasp();
  h.StartFromSeed(G);
  for (double t = 0.0; t <= 60.0; t += 0.5) {
    h.time_s = t;
    ASSERT_EQ(h.Tick(Estimate(G, 0.7)).phase, GraspPhase::kTracking) << "t = " << t;
  }
  h.time_s = 60.01;
  const GraspCommand c = h.Tick(Estimate(G, 0.7));
  EXPECT_EQ(c.outcome, GraspOutcome::kTimeout);
  EXPECT_TRUE(c.hold);
}

TEST(GraspStateMachineTest, PreGraspPhaseTimesOut) {
  Harness h;
  const Isometry3d G = SomeGrasp();
  h.StartFromSeed(G);
  h.time_s = 5.0;
  ASSERT_EQ(h.Tick(Estimate(G, 0.9), /*follow_goal=*/false).phase, GraspPhase::kPreGrasp);
  // the arm never gets there (it stays at the identity pose, far away)
  for (double t = 5.5; t <= 45.0; t += 0.5) {
    h.time_s = t;
    ASSERT_EQ(h.Tick(Estimate(G, 0.9), false).phase, GraspPhase::kPreGrasp) << "t = " << t;
  }
  h.time_s = 45.01;
  EXPECT_EQ(h.Tick(Estimate(G, 0.9), false).outcome, GraspOutcome::kPreGraspTimeout);
}

TEST(GraspStateMachineTest, HandoverDeadlineCountsFromTrackingStart) {
  Harness h(GraspStateMachineConfig::Handover());
  h.machine.StartHandover(0.0, h.T_base_tcp);
  const Isometry3d G = SomeGrasp();
  // nobody presents anything for 25 s: handover init is not under the deadline
  h.time_s = 25.0;
  ASSERT_EQ(h.Tick(NoEstimate()).phase, GraspPhase::kHandoverInit);
  ASSERT_EQ(h.Tick(Estimate(G, 0.6)).phase, GraspPhase::kTracking);
  const double t_tracking = h.entered_s;
  h.time_s = t_tracking + 20.0;
  ASSERT_EQ(h.Tick(Estimate(G, 0.6)).phase, GraspPhase::kTracking);
  h.time_s = t_tracking + 20.01;
  EXPECT_EQ(h.Tick(Estimate(G, 0.6)).outcome, GraspOutcome::kGraspDeadline);
}

// What a static attempt's re-proposal waits on (app/episode_runner): in kTracking the last
// tracked estimate, or the start.
TEST(GraspStateMachineTest, TrackingRemembersWhenItLastTrackedSomething) {
  Harness h;
  const Isometry3d G = SomeGrasp();
  h.time_s = 1.0;
  h.StartFromSeed(G);
  EXPECT_DOUBLE_EQ(h.machine.last_tracked_time_s(), 1.0);
  h.Tick(NoEstimate());
  h.Tick(Estimate(G, 0.4));  // below track_min_score
  EXPECT_DOUBLE_EQ(h.machine.last_tracked_time_s(), 1.0);
  const double t_tracked = h.time_s;
  ASSERT_EQ(h.Tick(Estimate(G, 0.6)).phase, GraspPhase::kTracking);  // tracked, below servo start
  h.Tick(NoEstimate());
  EXPECT_DOUBLE_EQ(h.machine.last_tracked_time_s(), t_tracked);
}

// ---------------------------------------------------------------------------------------------
// Closing and lifting

TEST(GraspStateMachineTest, EmptyCloseOpensBacksOffRetriesThenFails) {
  Harness h;  // max_empty_grasp_retries = 2
  const Isometry3d G = SomeGrasp();
  h.StartFromSeed(G);
  for (int attempt = 0; attempt < 3; ++attempt) {
    h.gripper_state = OpenGripper();
    h.ServoToClosing(G);
    // the real gripper has not started yet: an open, still gripper is not an empty grasp
    EXPECT_EQ(h.Tick(NoEstimate()).phase, GraspPhase::kClosing);
    h.gripper_state = EmptyGripper();
    const GraspCommand c = h.Tick(NoEstimate());
    const RecordingGripper::Call& open = h.gripper.calls.back();
    EXPECT_EQ(open.kind, RecordingGripper::Call::Kind::kMove);
    EXPECT_DOUBLE_EQ(open.first, 0.08);
    EXPECT_EQ(h.machine.num_failed_closes(), attempt + 1);
    if (attempt < 2) {
      ASSERT_EQ(c.phase, GraspPhase::kBackOff);
      ExpectPoseNear(c.T_base_goal, G * Translation3d(0.0, 0.0, -0.10));
      ASSERT_EQ(h.Tick(NoEstimate()).phase, GraspPhase::kTracking);
    } else {
      EXPECT_EQ(c.outcome, GraspOutcome::kEmptyGrasp);
    }
  }
  EXPECT_EQ(h.gripper.CountOf(RecordingGripper::Call::Kind::kGrasp), 3);
  EXPECT_EQ(h.gripper.CountOf(RecordingGripper::Call::Kind::kMove), 4);  // start + 3 empties
}

// A finger stopped on a mug's rim, the other on nothing: neither holding nor empty. After
// close_timeout_s the close counts as failed like an empty one: open, back off, re-track, and
// after the retries kCloseTimeout.
TEST(GraspStateMachineTest, ClosingThatNeverHoldsIsRetriedThenTimesOut) {
  Harness h;  // max_empty_grasp_retries = 2
  const Isometry3d G = SomeGrasp();
  h.StartFromSeed(G);
  for (int attempt = 0; attempt < 3; ++attempt) {
    h.gripper_state = OpenGripper();
    h.ServoToClosing(G);
    const double t_enter = h.entered_s;
    // stopped on something it does not call grasped: not empty (width > 5 mm), so wait
    h.gripper_state = GripperState{.width_m = 0.03, .is_moving = false, .is_grasped = false};
    h.time_s = t_enter + 2.99;
    EXPECT_EQ(h.Tick(NoEstimate()).phase, GraspPhase::kClosing);
    h.time_s = t_enter + 3.01;
    const GraspCommand c = h.Tick(NoEstimate());
    EXPECT_EQ(h.gripper.calls.back().kind, RecordingGripper::Call::Kind::kMove);  // opens
    EXPECT_EQ(h.machine.num_failed_closes(), attempt + 1);
    if (attempt < 2) {
      ASSERT_EQ(c.phase, GraspPhase::kBackOff);
      ExpectPoseNear(c.T_base_goal, G * Translation3d(0.0, 0.0, -0.10));
      h.gripper_state = OpenGripper();
      ASSERT_EQ(h.Tick(NoEstimate()).phase, GraspPhase::kTracking);
    } else {
      EXPECT_EQ(c.outcome, GraspOutcome::kCloseTimeout);
    }
  }
  EXPECT_EQ(h.gripper.CountOf(RecordingGripper::Call::Kind::kGrasp), 3);
}

TEST(GraspStateMachineTest, LiftRaisesInBaseFrameAndDetectsADrop) {
  Harness h;
  const Isometry3d G = SomeGrasp();
  h.StartFromSeed(G);
  h.ServoToClosing(G);
  h.gripper_state = HoldingGripper();
  const Isometry3d T_base_tcp_at_grasp = h.T_base_tcp;
  const GraspCommand c = h.Tick(NoEstimate(), /*follow_goal=*/false);
  ASSERT_EQ(c.phase, GraspPhase::kLifting);
  EXPECT_TRUE(c.T_base_goal.translation().isApprox(
      T_base_tcp_at_grasp.translation() + Vector3d(0.0, 0.0, 0.15), 1e-12));
  EXPECT_TRUE(c.T_base_goal.linear().isApprox(T_base_tcp_at_grasp.linear(), 1e-12));
  EXPECT_EQ(h.Tick(NoEstimate(), false).phase, GraspPhase::kLifting);
  // the grasp flag blinking for a tick (50 ms < drop_confirm_s = 0.2 s) is no drop
  h.gripper_state = OpenGripper();
  EXPECT_EQ(h.Tick(NoEstimate(), false).phase, GraspPhase::kLifting);
  h.gripper_state = HoldingGripper();
  EXPECT_EQ(h.Tick(NoEstimate(), false).phase, GraspPhase::kLifting);
  // not grasped for 0.2 s is: ticks at +0, +0.05, ..., the drop at +0.2
  h.gripper_state = OpenGripper();
  for (int i = 0; i < 4; ++i) EXPECT_EQ(h.Tick(NoEstimate(), false).phase, GraspPhase::kLifting) << i;
  EXPECT_EQ(h.Tick(NoEstimate(), false).outcome, GraspOutcome::kDropped);
}

TEST(GraspStateMachineTest, LiftCanGoToARetreatPose) {
  GraspStateMachineConfig config;
  config.lift_mode = GraspStateMachineConfig::LiftMode::kRetreatPose;
  config.T_base_retreat = Translation3d(0.2, 0.3, 0.7) * AngleAxisd(kPi, Vector3d::UnitX());
  Harness h(config);
  const Isometry3d G = SomeGrasp();
  h.StartFromSeed(G);
  h.ServoToClosing(G);
  h.gripper_state = HoldingGripper();
  const GraspCommand c = h.Tick(NoEstimate());
  ASSERT_EQ(c.phase, GraspPhase::kLifting);
  ExpectPoseNear(c.T_base_goal, config.T_base_retreat);
  EXPECT_EQ(h.Tick(NoEstimate()).outcome, GraspOutcome::kSuccess);
}

// A handover backs the object out of the person's hand the way the gripper came in.
TEST(GraspStateMachineTest, HandoverLiftBacksOutAlongTheApproach) {
  const GraspStateMachineConfig config = GraspStateMachineConfig::Handover();
  EXPECT_EQ(config.lift_mode, GraspStateMachineConfig::LiftMode::kBackOut);
  EXPECT_EQ(GraspStateMachineConfig{}.lift_mode, GraspStateMachineConfig::LiftMode::kRaise);
  Harness h(config);
  const Isometry3d G = SomeGrasp();
  h.StartFromSeed(G);
  h.ServoToClosing(G);
  h.gripper_state = HoldingGripper();
  const Isometry3d tcp = h.T_base_tcp;
  const GraspCommand c = h.Tick(NoEstimate());
  ASSERT_EQ(c.phase, GraspPhase::kLifting);
  // 15 cm back along the TCP's −z, orientation kept
  ExpectPoseNear(c.T_base_goal, tcp * Translation3d(0.0, 0.0, -0.15));
  EXPECT_NEAR((c.T_base_goal.translation() - tcp.translation()).dot(tcp.linear().col(2)), -0.15, 1e-12);
  EXPECT_EQ(h.Tick(NoEstimate()).outcome, GraspOutcome::kSuccess);
}

// ---------------------------------------------------------------------------------------------
// Misuse

TEST(GraspStateMachineTest, StepBeforeStartIsALogicError) {
  Harness h;
  EXPECT_THROW(h.Tick(NoEstimate()), std::logic_error);
}

TEST(GraspStateMachineTest, NonFiniteOrBadInputsThrow) {
  Harness h;
  const Isometry3d G = SomeGrasp();
  Isometry3d nan_pose = G;
  nan_pose.translation().x() = kNan;
  EXPECT_THROW(h.machine.StartFromSeed(0.0, nan_pose), std::invalid_argument);
  EXPECT_THROW(h.machine.StartHandover(kNan, G), std::invalid_argument);
  EXPECT_THROW(h.machine.StartHandover(0.0, nan_pose), std::invalid_argument);
  h.StartFromSeed(G);
  h.time_s = 1.0;

  const GripperState open = OpenGripper();
  EXPECT_THROW(h.machine.Step(kNan, NoEstimate(), G, open), std::invalid_argument);
  EXPECT_THROW(h.machine.Step(1.0, NoEstimate(), nan_pose, open), std::invalid_argument);
  Isometry3d scaled = G;
  scaled.linear() *= 1.1;
  EXPECT_THROW(h.machine.Step(1.0, NoEstimate(), scaled, open), std::invalid_argument);
  EXPECT_THROW(h.machine.Step(1.0, Estimate(nan_pose, 0.9), G, open), std::invalid_argument);
  EXPECT_THROW(h.machine.Step(1.0, Estimate(G, kNan), G, open), std::invalid_argument);
  GripperState nan_gripper = open;
  nan_gripper.width_m = kNan;
  EXPECT_THROW(h.machine.Step(1.0, NoEstimate(), G, nan_gripper), std::invalid_argument);
  // an invalid estimate's contents are not looked at
  GraspEstimate dropped = Estimate(nan_pose, kNan);
  dropped.valid = false;
  EXPECT_NO_THROW(h.machine.Step(1.0, dropped, G, open));
  // time may not run backwards
  EXPECT_THROW(h.machine.Step(0.5, NoEstimate(), G, open), std::invalid_argument);
  // a throwing call changes nothing
  EXPECT_EQ(h.machine.phase(), GraspPhase::kTracking);
}

TEST(GraspStateMachineTest, RestartResetsCountersAndOutcome) {
  GraspStateMachineConfig config;
  config.max_reacquisitions = 0;
  Harness h(config);
  const Isometry3d G = SomeGrasp();
  h.StartFromSeed(G);
  ASSERT_EQ(h.Tick(Estimate(G, 0.9)).phase, GraspPhase::kPreGrasp);
  h.time_s += 2.0;
  ASSERT_EQ(h.Tick(NoEstimate()).outcome, GraspOutcome::kLostTrack);
  h.StartFromSeed(G);
  EXPECT_EQ(h.machine.phase(), GraspPhase::kTracking);
  EXPECT_EQ(h.machine.outcome(), GraspOutcome::kRunning);
  EXPECT_EQ(h.Tick(Estimate(G, 0.9)).phase, GraspPhase::kPreGrasp);
}

}  // namespace
}  // namespace vfas::core
