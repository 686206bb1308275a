#include "core/grasp_predictor.h"

#include <cmath>
#include <limits>
#include <random>
#include <stdexcept>
#include <string>

#include <gtest/gtest.h>

#include "tests/support/expect_throw.h"

namespace vfas::core {
namespace {

using Eigen::Isometry3d;
using Eigen::Vector3d;
using Kind = GraspPredictorConfig::Kind;
using vfas::test::ThrowsWithMessage;

constexpr double kDt = 0.06;  // about the tracker's period on the 2-core machine

Isometry3d At(const Vector3d& p) {
  Isometry3d T = Isometry3d::Identity();
  T.translation() = p;
  return T;
}

GraspPredictor Make(Kind kind) {
  GraspPredictorConfig config;
  config.kind = kind;
  return GraspPredictor(config);
}

// the mean and largest error of the velocity estimate over a track at 15 cm/s along x whose
// positions jitter by N(0, sigma) per axis (the sampling's spread), after a settling second
struct VelocityErrors {
  double mean_mps = 0.0;
  double max_mps = 0.0;
};
VelocityErrors TrackWithJitter(GraspPredictor* predictor, double sigma_m, double flow_sigma_mps) {
  const Vector3d v_true(0.15, 0.0, 0.0);
  std::mt19937_64 rng(7);
  std::normal_distribution<double> unit(0.0, 1.0);
  const auto jitter = [&](std::mt19937_64& r) { return sigma_m * unit(r); };
  const auto flow = [&](std::mt19937_64& r) { return flow_sigma_mps * unit(r); };
  VelocityErrors errors;
  int counted = 0;
  for (int k = 0; k < 100; ++k) {
    const double t = k * kDt;
    const Vector3d p = v_true * t + Vector3d(jitter(rng), jitter(rng), jitter(rng));
    predictor->Update(At(p), t, Vector3d(v_true + Vector3d(flow(rng), flow(rng), flow(rng))));
    if (t < 1.0) continue;
    const double e = (predictor->Velocity(t) - v_true).norm();
    errors.mean_mps += e;
    errors.max_mps = std::max(errors.max_mps, e);
    ++counted;
  }
  errors.mean_mps /= counted;
  return errors;
}

TEST(GraspPredictorTest, NoneNeverPredicts) {
  GraspPredictor predictor = Make(Kind::kNone);
  for (int k = 0; k < 10; ++k) predictor.Update(At(Vector3d(0.1 * k, 0, 0)), k * kDt, Vector3d(1, 0, 0));
  EXPECT_EQ(predictor.Velocity(0.6), Vector3d::Zero());
  EXPECT_EQ(predictor.Displacement(0.7), Vector3d::Zero());
}

TEST(GraspPredictorTest, ConstantVelocityDifferencesTheLastTwoEstimates) {
  GraspPredictor predictor = Make(Kind::kConstantVelocity);
  predictor.Update(At(Vector3d(0.5, 0.0, 0.3)), 1.0);
  EXPECT_EQ(predictor.Velocity(1.0), Vector3d::Zero()) << "one estimate gives no velocity";
  predictor.Update(At(Vector3d(0.506, 0.0, 0.3)), 1.06);
  EXPECT_LT((predictor.Velocity(1.06) - Vector3d(0.1, 0, 0)).norm(), 1e-9);
  EXPECT_LT((predictor.Displacement(1.16) - Vector3d(0.01, 0, 0)).norm(), 1e-9);
  EXPECT_EQ(predictor.Velocity(1.06 + 0.51), Vector3d::Zero()) << "stale beyond max_age_s";
  predictor.Reset();
  EXPECT_EQ(predictor.Velocity(1.06), Vector3d::Zero());
}

TEST(GraspPredictorTest, TheSpeedIsCapped) {
  GraspPredictorConfig config;
  config.kind = Kind::kConstantVelocity;
  config.max_speed_mps = 0.5;
  GraspPredictor predictor(config);
  predictor.Update(At(Vector3d::Zero()), 0.0);
  predictor.Update(At(Vector3d(0.3, 0.4, 0.0)), 0.1);  // 5 m/s
  EXPECT_NEAR(predictor.Velocity(0.1).norm(), 0.5, 1e-12);
  EXPECT_NEAR(predictor.Velocity(0.1).x() / predictor.Velocity(0.1).y(), 0.75, 1e-12) << "direction kept";
}

TEST(GraspPredictorTest, KalmanFiltersTheJitterThatConstantVelocityPassesOn) {
  GraspPredictor cv = Make(Kind::kConstantVelocity);
  GraspPredictor kalman = Make(Kind::kKalman);
  const VelocityErrors cv_errors = TrackWithJitter(&cv, 0.005, 0.0);
  const VelocityErrors kalman_errors = TrackWithJitter(&kalman, 0.005, 0.0);
  EXPECT_GT(cv_errors.mean_mps, 0.08) << "5 mm of jitter over 60 ms differences to ~0.1 m/s";
  EXPECT_LT(kalman_errors.mean_mps, 0.5 * cv_errors.mean_mps);
}

TEST(GraspPredictorTest, MotionFieldFollowsTheMeasuredVelocityNotTheJitter) {
  // flow noise of 2 cm/s per axis through the 0.1 s filter at 60 ms: ~1.1 cm/s per axis left
  GraspPredictor jittered = Make(Kind::kMotionField), steady = Make(Kind::kMotionField);
  const VelocityErrors with_jitter = TrackWithJitter(&jittered, 0.01, 0.02);
  const VelocityErrors without = TrackWithJitter(&steady, 0.0, 0.02);
  EXPECT_LT(with_jitter.mean_mps, 0.025);
  EXPECT_DOUBLE_EQ(with_jitter.mean_mps, without.mean_mps) << "the tracked positions' jitter does not reach it";
  GraspPredictor cv = Make(Kind::kConstantVelocity);
  EXPECT_GT(TrackWithJitter(&cv, 0.01, 0.0).mean_mps, 5.0 * with_jitter.mean_mps);
}

TEST(GraspPredictorTest, MotionFieldSettlesOnAStepAndDecaysWithoutMeasurements) {
  GraspPredictor predictor = Make(Kind::kMotionField);  // time constant 0.1 s
  predictor.Update(At(Vector3d::Zero()), 0.0);
  EXPECT_EQ(predictor.Velocity(0.0), Vector3d::Zero()) << "nothing measured yet";
  predictor.Update(At(Vector3d::Zero()), kDt, Vector3d(0.2, 0, 0));
  EXPECT_NEAR(predictor.Velocity(kDt).x(), 0.2, 1e-12) << "the first measurement is taken whole";
  for (int k = 2; k <= 6; ++k) predictor.Update(At(Vector3d::Zero()), k * kDt, Vector3d::Zero());
  // the object stopped: after 0.3 s (three time constants) 5 % of the speed is left
  EXPECT_NEAR(predictor.Velocity(6 * kDt).x(), 0.2 * std::exp(-3.0), 1e-9);
  predictor.Update(At(Vector3d::Zero()), 7 * kDt, Vector3d(0.1, 0, 0));
  const double before_gap = predictor.Velocity(7 * kDt).x();
  predictor.Update(At(Vector3d::Zero()), 7 * kDt + 0.2);  // the motion field found too few points
  EXPECT_NEAR(predictor.Velocity(7 * kDt + 0.2).x(), before_gap * std::exp(-2.0), 1e-12);
  predictor.Reset();
  predictor.Update(At(Vector3d::Zero()), 1.0);
  EXPECT_EQ(predictor.Velocity(1.0), Vector3d::Zero()) << "a reset forgets the measured velocity";
}

TEST(GraspPredictorTest, BadInputIsAnError) {
  GraspPredictor predictor = Make(Kind::kMotionField);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(predictor.Update(At(Vector3d(nan, 0, 0)), 0.0), std::invalid_argument);
  EXPECT_THROW(predictor.Update(At(Vector3d::Zero()), nan), std::invalid_argument);
  EXPECT_THROW(predictor.Update(At(Vector3d::Zero()), 0.0, Vector3d(0, nan, 0)), std::invalid_argument);
  predictor.Update(At(Vector3d::Zero()), 1.0);
  EXPECT_TRUE(ThrowsWithMessage<std::invalid_argument>(
      [&] { predictor.Update(At(Vector3d::Zero()), 1.0); },
      {"timestamps must increase"}));
  GraspPredictorConfig config;
  config.velocity_smoothing_s = 0.0;
  EXPECT_TRUE(ThrowsWithMessage<std::invalid_argument>(
      [&] { GraspPredictor bad(config); },
      {"velocity_smoothing_s"}));
}

}  // namespace
}  // namespace vfas::core
