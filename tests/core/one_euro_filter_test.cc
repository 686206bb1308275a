#include "core/one_euro_filter.h"

#include <cmath>
#include <limits>
#include <numbers>
#include <random>
#include <stdexcept>
#include <vector>

#include <gtest/gtest.h>

#include "core/grasp_scoring.h"

namespace vfas::core {
namespace {

using Eigen::Isometry3d;
using Eigen::Quaterniond;
using Eigen::Vector3d;

constexpr double kDt = 0.05;  // the 20 Hz loop
constexpr double kDeg = std::numbers::pi / 180.0;

double StdDev(const std::vector<double>& v) {
  double mean = 0.0;
  for (const double x : v) mean += x / v.size();
  double var = 0.0;
  for (const double x : v) var += (x - mean) * (x - mean) / v.size();
  return std::sqrt(var);
}

TEST(OneEuroFilterTest, ConstantSignalPassesUnchanged) {
  OneEuroFilter filter(OneEuroConfig{1.0, 5.0, 1.0});
  for (int i = 0; i < 50; ++i) EXPECT_DOUBLE_EQ(filter.Filter(0.37, i * kDt), 0.37);
}

TEST(OneEuroFilterTest, FirstSampleAndResetPassUnchanged) {
  OneEuroFilter filter;
  EXPECT_DOUBLE_EQ(filter.Filter(2.0, 0.0), 2.0);
  EXPECT_NE(filter.Filter(3.0, kDt), 3.0);
  filter.Reset();
  EXPECT_FALSE(filter.initialized());
  EXPECT_DOUBLE_EQ(filter.Filter(-1.0, 0.0), -1.0) << "after Reset time may start again";
}

TEST(OneEuroFilterTest, ReducesNoise) {
  OneEuroFilter filter(PoseOneEuroConfig{}.position);
  std::mt19937_64 rng(5);
  std::normal_distribution<double> noise(0.0, 0.002);  // 2 mm of jitter
  std::vector<double> raw, filtered;
  for (int i = 0; i < 400; ++i) {
    raw.push_back(0.5 + noise(rng));
    const double y = filter.Filter(raw.back(), i * kDt);
    if (i >= 40) filtered.push_back(y);
  }
  EXPECT_LT(StdDev(filtered), 0.5 * StdDev(raw));
}

TEST(OneEuroFilterTest, FollowsAStepWithLittleLagWhenBetaIsHigh) {
  // samples needed to get within 10 % of a 5 cm step
  const auto settle = [](double beta) {
    OneEuroFilter filter(OneEuroConfig{1.0, beta, 1.0});
    filter.Filter(0.0, 0.0);
    for (int i = 1; i < 200; ++i) {
      if (std::abs(filter.Filter(0.05, i * kDt) - 0.05) < 0.005) return i;
    }
    return 200;
  };
  const int slow = settle(0.0), fast = settle(200.0);
  EXPECT_LE(fast, 4);
  EXPECT_GT(slow, 2 * fast);
}

TEST(OneEuroFilterTest, RejectsBadSamplesAndTimestamps) {
  OneEuroFilter filter;
  filter.Filter(1.0, 1.0);
  EXPECT_THROW(filter.Filter(1.0, 1.0), std::invalid_argument);
  EXPECT_THROW(filter.Filter(1.0, 0.5), std::invalid_argument);
  EXPECT_THROW(filter.Filter(std::numeric_limits<double>::quiet_NaN(), 2.0),
               std::invalid_argument);
  EXPECT_THROW(OneEuroFilter(OneEuroConfig{0.0, 0.0, 1.0}), std::invalid_argument);
}

Isometry3d Pose(const Vector3d& p, double angle, const Vector3d& axis) {
  Isometry3d T = Isometry3d::Identity();
  T.linear() = Eigen::AngleAxisd(angle, axis.normalized()).toRotationMatrix();
  T.translation() = p;
  return T;
}

TEST(PoseOneEuroFilterTest, ConstantPosePassesUnchanged) {
  PoseOneEuroFilter filter;
  const Isometry3d T = Pose({0.4, -0.1, 0.3}, 1.2, {1.0, 2.0, 3.0});
  for (int i = 0; i < 30; ++i) {
    const Isometry3d out = filter.Filter(T, i * kDt);
    EXPECT_TRUE(out.isApprox(T, 1e-12)) << "sample " << i;
  }
}

TEST(PoseOneEuroFilterTest, ReducesPositionAndRotationJitter) {
  PoseOneEuroFilter filter;
  std::mt19937_64 rng(9);
  std::normal_distribution<double> mm(0.0, 0.002), deg(0.0, 2.0 * kDeg);
  const Isometry3d T0 = Pose({0.5, 0.0, 0.2}, 0.3, {0.0, 0.0, 1.0});
  std::vector<double> raw_x, out_x, raw_angle, out_angle;
  for (int i = 0; i < 400; ++i) {
    const Isometry3d T = Pose(T0.translation() + Vector3d(mm(rng), mm(rng), mm(rng)), 0.0,
                              Vector3d::UnitX());
    Isometry3d noisy = T;
    noisy.linear() = T0.linear() * Eigen::AngleAxisd(deg(rng), Vector3d::UnitX()).toRotationMatrix();
    const Isometry3d out = filter.Filter(noisy, i * kDt);
    if (i < 40) continue;
    raw_x.push_back(noisy.translation().x());
    out_x.push_back(out.translation().x());
    raw_angle.push_back(RotationDistance(noisy.linear(), T0.linear()));
    out_angle.push_back(RotationDistance(out.linear(), T0.linear()));
  }
  EXPECT_LT(StdDev(out_x), 0.5 * StdDev(raw_x));
  double raw_mean = 0.0, out_mean = 0.0;
  for (std::size_t i = 0; i < raw_angle.size(); ++i) {
    raw_mean += raw_angle[i] / raw_angle.size();
    out_mean += out_angle[i] / out_angle.size();
  }
  EXPECT_LT(out_mean, 0.5 * raw_mean);
}

TEST(PoseOneEuroFilterTest, FollowsARotationStepAlongTheGeodesic) {
  PoseOneEuroConfig config;
  config.rotation.beta = 50.0;
  PoseOneEuroFilter filter(config);
  const Isometry3d from = Pose(Vector3d::Zero(), 0.0, Vector3d::UnitZ());
  const Isometry3d to = Pose(Vector3d::Zero(), 30.0 * kDeg, Vector3d(1.0, 1.0, 0.0));
  filter.Filter(from, 0.0);
  int settled = -1;
  for (int i = 1; i < 40; ++i) {
    const Isometry3d out = filter.Filter(to, i * kDt);
    // on the way: a rotation about the same axis, between the two
    const Eigen::AngleAxisd aa(out.linear());
    if (aa.angle() > 1e-9) {
      EXPECT_NEAR(std::abs(aa.axis().dot(Vector3d(1.0, 1.0, 0.0).normalized())), 1.0, 1e-9);
    }
    EXPECT_LE(aa.angle(), 30.0 * kDeg + 1e-9);
    if (settled < 0 && RotationDistance(out.linear(), to.linear()) < 3.0 * kDeg) settled = i;
  }
  ASSERT_GT(settled, 0);
  EXPECT_LE(settled, 4);
}

TEST(PoseOneEuroFilterTest, QuaternionDoubleCoverCausesNoJump) {
  // near 180°, the sample's quaternion sign flips between neighbouring rotations
  PoseOneEuroFilter filter;
  const Vector3d axis = Vector3d(0.0, 1.0, 0.0);
  filter.Filter(Pose(Vector3d::Zero(), std::numbers::pi - 0.01, axis), 0.0);
  const Isometry3d out = filter.Filter(Pose(Vector3d::Zero(), std::numbers::pi + 0.01, axis), kDt);
  // the filtered rotation stays within the 0.02 rad between the samples, not 2π away
  EXPECT_LT(RotationDistance(out.linear(), Pose(Vector3d::Zero(), std::numbers::pi, axis).linear()),
            0.011);
}

TEST(PoseOneEuroFilterTest, ShiftedStateFollowsAPredictedMoveWithoutLag) {
  // a target moving 4 mm per step whose motion is known: shifting the state by it each step
  // leaves nothing to smooth, so the output is the target itself
  PoseOneEuroFilter shifted, plain;
  const Vector3d step_m(0.0, 0.004, 0.0);
  Isometry3d T = Pose({0.5, 0.0, 0.2}, 0.4, Vector3d::UnitZ());
  double plain_lag = 0.0;
  for (int i = 0; i < 20; ++i) {
    if (i > 0) {
      T.translation() += step_m;
      shifted.ShiftPosition(step_m);
    }
    EXPECT_TRUE(shifted.Filter(T, i * kDt).isApprox(T, 1e-12)) << "sample " << i;
    plain_lag = (plain.Filter(T, i * kDt).translation() - T.translation()).norm();
  }
  EXPECT_GT(plain_lag, 0.002) << "without the shift the filter lags";
  PoseOneEuroFilter fresh;
  fresh.ShiftPosition(step_m);  // before any sample: nothing to move
  EXPECT_TRUE(fresh.Filter(T, 0.0).isApprox(T, 1e-12));
  EXPECT_THROW(fresh.ShiftPosition(Vector3d(std::numeric_limits<double>::quiet_NaN(), 0.0, 0.0)),
               std::invalid_argument);
}

TEST(PoseOneEuroFilterTest, ResetAndMisuse) {
  PoseOneEuroFilter filter;
  const Isometry3d a = Pose({0.1, 0.0, 0.0}, 0.1, Vector3d::UnitZ());
  const Isometry3d b = Pose({0.3, 0.0, 0.0}, 0.9, Vector3d::UnitZ());
  filter.Filter(a, 0.0);
  EXPECT_FALSE(filter.Filter(b, kDt).isApprox(b, 1e-6));
  filter.Reset();
  EXPECT_FALSE(filter.initialized());
  EXPECT_TRUE(filter.Filter(b, 0.0).isApprox(b, 1e-12));
  EXPECT_THROW(filter.Filter(b, 0.0), std::invalid_argument);
  Isometry3d bad = b;
  bad.translation().y() = std::numeric_limits<double>::infinity();
  EXPECT_THROW(filter.Filter(bad, 1.0), std::invalid_argument);
}

}  // namespace
}  // namespace vfas::core
