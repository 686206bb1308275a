#include "humansim/hand_script.h"

#include <gtest/gtest.h>

#include <cmath>
#include <complex>
#include <numbers>
#include <stdexcept>
#include <string>

#include "tests/support/expect_throw.h"

namespace vfas::humansim {
namespace {

using Eigen::Isometry3d;
using Eigen::Vector3d;
using vfas::test::ThrowsWithMessage;

Isometry3d Pose(const Vector3d& p, double yaw_rad = 0.0) {
  Isometry3d T = Isometry3d::Identity();
  T.linear() = Eigen::AngleAxisd(yaw_rad, Vector3d::UnitZ()).toRotationMatrix();
  T.translation() = p;
  return T;
}

double Angle(const Isometry3d& a, const Isometry3d& b) {
  return Eigen::AngleAxisd(a.rotation().transpose() * b.rotation()).angle();
}

HandScript NoTremor(HandScript script) {
  script.tremor.rms_m = Range::Fixed(0.0);
  return script;
}

// A script from a start pose to a target pose, no tremor.
HandScript Approach(const Isometry3d& from, const Isometry3d& to, double duration_s) {
  HandScript script;
  script.start.T_world_hand = from;
  ApproachMotion m;
  m.target.T_world_hand = to;
  m.duration_s = Range::Fixed(duration_s);
  script.motions.push_back(m);
  return NoTremor(script);
}

TEST(HandScriptTest, RangeDrawsInsideAndFixedRangesGiveTheirValue) {
  std::mt19937_64 rng(7);
  for (int i = 0; i < 1000; ++i) {
    const double v = Range{0.2, 0.5}.Sample(rng);
    EXPECT_GE(v, 0.2);
    EXPECT_LE(v, 0.5);
  }
  EXPECT_EQ(Range::Fixed(1.25).Sample(rng), 1.25);
  EXPECT_TRUE(ThrowsWithMessage<std::invalid_argument>([&] { Range{0.5, 0.2}.Sample(rng); }, {"[0.5, 0.2]"}));
}

TEST(HandScriptTest, MinimumJerkScalingHasZeroVelocityAndAccelerationAtItsEnds) {
  EXPECT_EQ(MinimumJerk(0.0), 0.0);
  EXPECT_EQ(MinimumJerk(1.0), 1.0);
  EXPECT_DOUBLE_EQ(MinimumJerk(0.5), 0.5);
  EXPECT_EQ(MinimumJerk(-1.0), 0.0);
  EXPECT_EQ(MinimumJerk(2.0), 1.0);
  const double h = 1e-4;
  for (const double tau : {0.0, 1.0}) {
    const double velocity = (MinimumJerk(tau + h) - MinimumJerk(tau - h)) / (2 * h);
    const double acceleration =
        (MinimumJerk(tau + h) - 2 * MinimumJerk(tau) + MinimumJerk(tau - h)) / (h * h);
    EXPECT_NEAR(velocity, 0.0, 1e-7) << "tau " << tau;
    EXPECT_NEAR(acceleration, 0.0, 1e-3) << "tau " << tau;
  }
  EXPECT_NEAR((MinimumJerk(0.5 + h) - MinimumJerk(0.5 - h)) / (2 * h), 1.875, 1e-6);  // peak speed 15/8
}

TEST(HandScriptTest, ApproachStartsAndEndsAtRestAndFollowsAStraightMinimumJerkPath) {
  const Isometry3d from = Pose({0.9, 0.2, 0.1}), to = Pose({0.6, 0.0, 0.3}, 0.8);
  const HandTrajectory path = ExpandHandScript(Approach(from, to, 2.0), 1);
  ASSERT_EQ(path.waypoints().size(), 2u);
  EXPECT_DOUBLE_EQ(path.end_time_s(), 2.0);
  const double h = 1e-4;
  for (const double t : {0.0, 2.0}) {
    const Vector3d v =
        (path.T_world_hand(t + h).translation() - path.T_world_hand(t - h).translation()) / (2 * h);
    const double w = Angle(path.T_world_hand(t - h), path.T_world_hand(t + h)) / (2 * h);
    EXPECT_LT(v.norm(), 1e-6) << "t " << t;
    EXPECT_LT(w, 1e-6) << "t " << t;
  }
  const double distance = (to.translation() - from.translation()).norm();
  const double total_angle = Angle(from, to);
  for (double t = 0.0; t <= 2.0; t += 0.05) {
    const Isometry3d T = path.T_world_hand(t);
    const double s = MinimumJerk(t / 2.0);
    // on the line, at the min-jerk share of the way, turned by the same share
    EXPECT_LT((T.translation() - (from.translation() + s * (to.translation() - from.translation()))).norm(),
              1e-12);
    EXPECT_NEAR(Angle(from, T), s * total_angle, 1e-9) << "t " << t;
  }
  const Vector3d v_mid =
      (path.T_world_hand(1.0 + h).translation() - path.T_world_hand(1.0 - h).translation()) / (2 * h);
  EXPECT_NEAR(v_mid.norm(), 1.875 * distance / 2.0, 1e-6);
}

TEST(HandScriptTest, ThePivotMovesInAStraightLineAndRotationsTurnAboutIt) {
  HandScript script;
  script.start.T_world_hand = Pose({0.5, 0.0, 0.2});
  script.p_hand_pivot_m = Vector3d(0.0, 0.0, 0.06);
  RotateMotion turn;
  turn.axis_world = Vector3d(0.0, 1.0, 1.0);
  turn.angle_rad = Range::Fixed(0.9);
  turn.duration_s = Range::Fixed(1.5);
  script.motions.push_back(turn);
  const HandTrajectory path = ExpandHandScript(NoTremor(script), 3);
  const Vector3d pivot_world = script.start.T_world_hand * script.p_hand_pivot_m;
  for (double t = 0.0; t <= 1.5; t += 0.01) {
    EXPECT_LT((path.T_world_hand(t) * script.p_hand_pivot_m - pivot_world).norm(), 1e-12) << "t " << t;
  }
  EXPECT_NEAR(Angle(script.start.T_world_hand, path.T_world_hand(1.5)), 0.9, 1e-12);
  const Eigen::AngleAxisd turned(script.start.T_world_hand.rotation().transpose() *
                                 path.T_world_hand(1.5).rotation());
  EXPECT_NEAR(std::abs(turned.axis().dot(Vector3d(0, 1, 1).normalized())), 1.0, 1e-9);
}

TEST(HandScriptTest, PrimitivesExpandAsDocumented) {
  HandScript script;
  script.start.T_world_hand = Pose({0.8, 0.0, 0.0});
  const Isometry3d present = Pose({0.5, 0.0, 0.3}, 0.4);
  HoldMotion hold{Range::Fixed(0.5)};
  HesitateMotion hesitate;
  hesitate.target.T_world_hand = present;
  hesitate.duration_s = Range::Fixed(2.0);
  hesitate.stop_fraction = Range::Fixed(0.5);
  hesitate.pause_s = Range::Fixed(0.7);
  DriftMotion drift;
  drift.duration_s = Range::Fixed(4.0);
  drift.move_s = {0.8, 1.2};
  drift.radius_m = Range::Fixed(0.01);
  drift.angle_rad = Range::Fixed(0.05);
  RetreatMotion retreat;
  retreat.distance_m = Range::Fixed(0.2);
  retreat.lower_m = Range::Fixed(0.1);
  retreat.duration_s = Range::Fixed(1.0);
  script.motions = {hold, hesitate, drift, retreat};
  const HandTrajectory path = ExpandHandScript(NoTremor(script), 11);

  // hold: still for 0.5 s
  EXPECT_LT((path.T_world_hand(0.5).translation() - script.start.T_world_hand.translation()).norm(), 1e-12);
  // hesitate: stops half way at 1.5 s and waits 0.7 s, arrives at 3.2 s
  const Vector3d half_way = 0.5 * (script.start.T_world_hand.translation() + present.translation());
  EXPECT_LT((path.T_world_hand(1.5).translation() - half_way).norm(), 1e-9);
  EXPECT_LT((path.T_world_hand(2.2).translation() - half_way).norm(), 1e-9);
  EXPECT_GT((path.T_world_hand(2.7).translation() - half_way).norm(), 0.05);
  EXPECT_LT((path.T_world_hand(3.2).translation() - present.translation()).norm(), 1e-12);
  // drift: stays within the radius and the angle of the presentation pose for 4 s
  for (double t = 3.2; t <= 7.2; t += 0.01) {
    const Vector3d d = path.T_world_hand(t).translation() - present.translation();
    EXPECT_LE(d.cwiseAbs().maxCoeff(), 0.01 + 1e-12) << "t " << t;
    EXPECT_LE(Angle(present, path.T_world_hand(t)), std::sqrt(3.0) * 0.05 + 1e-9) << "t " << t;
  }
  EXPECT_GT((path.T_world_hand(5.0).translation() - present.translation()).norm(), 1e-4)
      << "it should wander";
  // retreat: 0.2 m back along the palm normal and 0.1 m down, 1 s
  EXPECT_NEAR(path.end_time_s(), 8.2, 1e-9);
  const Isometry3d before = path.T_world_hand(7.2), after = path.T_world_hand(8.2);
  const Vector3d expected = before.translation() - 0.2 * before.rotation().col(2) - Vector3d(0, 0, 0.1);
  EXPECT_LT((after.translation() - expected).norm(), 1e-12);
}

TEST(HandScriptTest, TremorIsBandLimitedToEightToTwelveHertzWithOneMillimetreRms) {
  HandScript script;
  script.start.T_world_hand = Pose({0.5, 0.0, 0.3});
  script.motions.push_back(HoldMotion{Range::Fixed(10.0)});
  script.tremor.rms_m = Range::Fixed(0.001);
  const HandTrajectory path = ExpandHandScript(script, 2024);
  // 4 s at 1 kHz
  constexpr int kSamples = 4000;
  constexpr double kRate = 1000.0;
  std::vector<Vector3d> x(kSamples);
  double sum_squares = 0.0;
  for (int i = 0; i < kSamples; ++i) {
    x[static_cast<std::size_t>(i)] =
        path.T_world_hand(1.0 + i / kRate).translation() - script.start.T_world_hand.translation();
    sum_squares += x[static_cast<std::size_t>(i)].squaredNorm();
  }
  const double rms = std::sqrt(sum_squares / kSamples);
  EXPECT_NEAR(rms, 0.001, 0.0001);
  EXPECT_DOUBLE_EQ(path.tremor().rms_m(), 0.001);
  // DFT of each axis from 0 to 50 Hz, 0.25 Hz bins
  for (int axis = 0; axis < 3; ++axis) {
    double peak_power = 0.0, peak_hz = 0.0, in_band = 0.0, total = 0.0;
    for (int bin = 1; bin <= 200; ++bin) {
      const double f_hz = bin * kRate / kSamples;
      std::complex<double> sum = 0.0;
      for (int i = 0; i < kSamples; ++i) {
        sum += x[static_cast<std::size_t>(i)][axis] *
               std::polar(1.0, -2.0 * std::numbers::pi * f_hz * i / kRate);
      }
      const double power = std::norm(sum);
      total += power;
      if (f_hz >= 7.75 && f_hz <= 12.25) in_band += power;
      if (power > peak_power) {
        peak_power = power;
        peak_hz = f_hz;
      }
    }
    EXPECT_GE(peak_hz, 8.0) << "axis " << axis;
    EXPECT_LE(peak_hz, 12.0) << "axis " << axis;
    EXPECT_GT(in_band / total, 0.95) << "axis " << axis;
  }
}

TEST(HandScriptTest, SameSeedSameTrajectoryOtherSeedAnotherOne) {
  HandScript script;
  script.start.T_world_hand = Pose({0.8, 0.1, 0.0});
  script.start.offset_m = {Range{-0.02, 0.02}, Range{-0.02, 0.02}, Range{0.0, 0.05}};
  ApproachMotion approach;
  approach.target.T_world_hand = Pose({0.5, 0.0, 0.3});
  approach.target.rotation_rad[2] = Range{-0.3, 0.3};
  approach.duration_s = Range{1.0, 2.0};
  DriftMotion drift;
  drift.radius_m = Range{0.005, 0.02};
  script.motions = {approach, drift};
  const HandTrajectory a = ExpandHandScript(script, 5), b = ExpandHandScript(script, 5),
                       c = ExpandHandScript(script, 6);
  ASSERT_EQ(a.waypoints().size(), b.waypoints().size());
  for (double t = 0.0; t < 6.0; t += 0.013) {
    EXPECT_EQ(a.T_world_hand(t).matrix(), b.T_world_hand(t).matrix()) << "t " << t;
  }
  EXPECT_GT((a.T_world_hand(1.0).translation() - c.T_world_hand(1.0).translation()).norm(), 1e-4);
}

TEST(HandScriptTest, BadValuesNameTheMotionAndField) {
  HandScript script;
  HesitateMotion hesitate;
  hesitate.stop_fraction = Range::Fixed(1.5);
  script.motions = {HoldMotion{}, hesitate};
  EXPECT_TRUE(ThrowsWithMessage<std::invalid_argument>(
      [&] { ExpandHandScript(script, 0); },
      {"motion 1 (hesitate): stop_fraction"}));
  script.motions = {HoldMotion{Range{2.0, 1.0}}};
  EXPECT_TRUE(ThrowsWithMessage<std::invalid_argument>(
      [&] { ExpandHandScript(script, 0); },
      {"motion 0 (hold): duration_s"}));
  RotateMotion turn;
  turn.axis_world = Vector3d::Zero();
  script.motions = {turn};
  EXPECT_THROW(ExpandHandScript(script, 0), std::invalid_argument);
  script.motions.clear();
  script.tremor.max_frequency_hz = 4.0;  // below the minimum
  EXPECT_THROW(ExpandHandScript(script, 0), std::invalid_argument);
  EXPECT_THROW(HandTrajectory({{1.0, Isometry3d::Identity()}, {1.0, Isometry3d::Identity()}},
                              Vector3d::Zero(), Tremor()),
               std::invalid_argument);
}

}  // namespace
}  // namespace vfas::humansim
