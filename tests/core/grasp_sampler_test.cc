#include "core/grasp_sampler.h"

#include <cmath>
#include <numbers>
#include <stdexcept>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "tests/support/expect_throw.h"

namespace vfas::core {
namespace {

using Eigen::Isometry3d;
using Eigen::Matrix3d;
using Eigen::Vector3d;
using vfas::test::ThrowsWithMessage;

constexpr double kDeg = std::numbers::pi / 180.0;

/// A seed away from the identity, so that "in the seed frame" is tested.
Isometry3d TestSeed() {
  Isometry3d T = Isometry3d::Identity();
  T.linear() = Eigen::AngleAxisd(0.7, Vector3d(1.0, 2.0, -0.5).normalized()).toRotationMatrix();
  T.translation() = Vector3d(0.4, -0.2, 0.3);
  return T;
}

TEST(GraspSamplerTest, PerturbationIsYawThenPitchWithoutRoll) {
  const double pitch = 3.0 * kDeg, yaw = -4.0 * kDeg;
  const Isometry3d T = PerturbationTransform(Vector3d(0.01, -0.02, 0.005), pitch, yaw);
  const Matrix3d expected = (Eigen::AngleAxisd(yaw, Vector3d::UnitZ()) *
                             Eigen::AngleAxisd(pitch, Vector3d::UnitX()))
                                .toRotationMatrix();
  EXPECT_TRUE(T.linear().isApprox(expected, 1e-15));
  EXPECT_TRUE(T.translation().isApprox(Vector3d(0.01, -0.02, 0.005)));
  const Matrix3d& R = T.linear();
  EXPECT_NEAR(R(2, 0), 0.0, 1e-15) << "no rotation about the closing axis y";
  EXPECT_NEAR(std::atan2(R(2, 1), R(2, 2)), pitch, 1e-15);
  EXPECT_NEAR(std::atan2(R(1, 0), R(0, 0)), yaw, 1e-15);
}

TEST(GraspSamplerTest, RollIsAboutTheClosingAxisBetweenYawAndPitch) {
  const double pitch = 2.0 * kDeg, yaw = 3.0 * kDeg, roll = -4.0 * kDeg;
  const Matrix3d expected = (Eigen::AngleAxisd(yaw, Vector3d::UnitZ()) *
                             Eigen::AngleAxisd(roll, Vector3d::UnitY()) *
                             Eigen::AngleAxisd(pitch, Vector3d::UnitX()))
                                .toRotationMatrix();
  EXPECT_TRUE(PerturbationTransform(Vector3d::Zero(), pitch, yaw, roll)
                  .linear()
                  .isApprox(expected, 1e-15));
  // sampled rolls stay within their range
  GraspSamplerConfig config;
  config.roll_range_rad = 2.0 * kDeg;
  GraspSampler sampler(config, 5);
  std::vector<Isometry3d> candidates;
  sampler.Sample(Isometry3d::Identity(), &candidates);
  double max_roll = 0.0;
  for (std::size_t n = 1; n < candidates.size(); ++n) {
    // R = Rz Ry Rx: R(2,0) = -sin(roll)
    max_roll = std::max(max_roll, std::abs(std::asin(-candidates[n].linear()(2, 0))));
  }
  EXPECT_LE(max_roll, 2.0 * kDeg + 1e-12);
  EXPECT_GT(max_roll, 0.5 * kDeg);
}

TEST(GraspSamplerTest, SeedFirstThenDrawsWithinTheRegion) {
  GraspSampler sampler(GraspSamplerConfig{}, 42);
  const Isometry3d seed = TestSeed();
  std::vector<Isometry3d> candidates;
  Vector3d max_abs = Vector3d::Zero();
  double max_pitch = 0.0, max_yaw = 0.0;
  for (int round = 0; round < 50; ++round) {
    sampler.Sample(seed, &candidates);
    ASSERT_EQ(candidates.size(), 17u);
    EXPECT_TRUE(candidates[0].isApprox(seed, 0.0)) << "candidate 0 is the seed itself";
    for (std::size_t n = 1; n < candidates.size(); ++n) {
      // right-multiplied: the perturbation is expressed in the seed's grasp frame
      const Isometry3d T = seed.inverse() * candidates[n];
      const Matrix3d& R = T.linear();
      for (int i = 0; i < 3; ++i) {
        EXPECT_LE(std::abs(T.translation()(i)), 0.02 + 1e-12);
        max_abs(i) = std::max(max_abs(i), std::abs(T.translation()(i)));
      }
      EXPECT_NEAR(R(2, 0), 0.0, 1e-12);
      const double pitch = std::atan2(R(2, 1), R(2, 2)), yaw = std::atan2(R(1, 0), R(0, 0));
      EXPECT_LE(std::abs(pitch), 5.0 * kDeg + 1e-12);
      EXPECT_LE(std::abs(yaw), 5.0 * kDeg + 1e-12);
      max_pitch = std::max(max_pitch, std::abs(pitch));
      max_yaw = std::max(max_yaw, std::abs(yaw));
    }
  }
  // uniform draws reach near the ends of their ranges
  for (int i = 0; i < 3; ++i) EXPECT_GT(max_abs(i), 0.019);
  EXPECT_GT(max_pitch, 4.8 * kDeg);
  EXPECT_GT(max_yaw, 4.8 * kDeg);
}

TEST(GraspSamplerTest, FineDrawsComeFirstFromTheConcentricSmallerRegion) {
  GraspSamplerConfig config;  // fine_draw_fraction 0.25, fine_region_scale 0.25: 4 of 16
  GraspSampler sampler(config, 9);
  std::vector<Isometry3d> candidates;
  double max_fine = 0.0, max_coarse = 0.0;
  for (int round = 0; round < 50; ++round) {
    sampler.Sample(Isometry3d::Identity(), &candidates);
    ASSERT_EQ(candidates.size(), 17u);
    for (std::size_t n = 1; n < candidates.size(); ++n) {
      const Matrix3d& R = candidates[n].linear();
      const double t = candidates[n].translation().cwiseAbs().maxCoeff();
      const double yaw = std::abs(std::atan2(R(1, 0), R(0, 0)));
      if (n <= 4) {
        EXPECT_LE(t, 0.005 + 1e-12) << "draw " << n;
        EXPECT_LE(yaw, 1.25 * kDeg + 1e-12) << "draw " << n;
        max_fine = std::max(max_fine, t);
      } else {
        max_coarse = std::max(max_coarse, t);
      }
    }
  }
  EXPECT_GT(max_fine, 0.0048);
  EXPECT_GT(max_coarse, 0.019);

  config.fine_draw_fraction = 0.0;  // the paper's sampler: every draw from the whole region
  GraspSampler paper(config, 9);
  double min_max = 1.0;
  for (int round = 0; round < 50; ++round) {
    paper.Sample(Isometry3d::Identity(), &candidates);
    double largest = 0.0;
    for (std::size_t n = 1; n <= 4; ++n) largest = std::max(largest, candidates[n].translation().cwiseAbs().maxCoeff());
    min_max = std::min(min_max, largest);
  }
  EXPECT_GT(min_max, 0.005) << "with fraction 0 the first draws are not confined";
}

TEST(GraspSamplerTest, ScaleGrowsByLambdaUpToThreeAndResetsOnAGoodGrasp) {
  GraspSampler sampler(GraspSamplerConfig{}, 1);
  const std::vector<double> scales = {1.0, 1.3, 1.69, 2.197, 2.8561, 3.0, 3.0};
  const std::vector<int> draws = {16, 21, 27, 35, 46, 48, 48};
  for (std::size_t i = 0; i < scales.size(); ++i) {
    EXPECT_NEAR(sampler.scale(), scales[i], 1e-12) << "iteration " << i;
    EXPECT_EQ(sampler.num_draws(), draws[i]) << "iteration " << i;
    sampler.UpdateScale(0.69);  // just below the release's 0.7
  }
  sampler.UpdateScale(0.7);
  EXPECT_DOUBLE_EQ(sampler.scale(), 1.0);
  sampler.UpdateScale(0.1);
  EXPECT_DOUBLE_EQ(sampler.scale(), 1.3);
  sampler.ResetScale();
  EXPECT_DOUBLE_EQ(sampler.scale(), 1.0);
  EXPECT_EQ(sampler.max_candidates(), 49);
}

TEST(GraspSamplerTest, ScaledRegionScalesTranslationRotationAndCount) {
  GraspSampler sampler(GraspSamplerConfig{}, 7);
  for (int i = 0; i < 4; ++i) sampler.UpdateScale(0.0);  // scale 2.8561
  const double s = sampler.scale();
  std::vector<Isometry3d> candidates;
  double max_t = 0.0, max_pitch = 0.0;
  for (int round = 0; round < 20; ++round) {
    sampler.Sample(Isometry3d::Identity(), &candidates);
    ASSERT_EQ(candidates.size(), 47u);
    for (std::size_t n = 1; n < candidates.size(); ++n) {
      const Matrix3d& R = candidates[n].linear();
      EXPECT_LE(candidates[n].translation().cwiseAbs().maxCoeff(), 0.02 * s + 1e-12);
      EXPECT_LE(std::abs(std::atan2(R(2, 1), R(2, 2))), 5.0 * kDeg * s + 1e-12);
      max_t = std::max(max_t, candidates[n].translation().cwiseAbs().maxCoeff());
      max_pitch = std::max(max_pitch, std::abs(std::atan2(R(2, 1), R(2, 2))));
    }
  }
  EXPECT_GT(max_t, 0.02 * s * 0.95);
  EXPECT_GT(max_pitch, 5.0 * kDeg * s * 0.95);
}

TEST(GraspSamplerTest, DrawsAtScaleRoundsHalfAwayFromZero) {
  EXPECT_EQ(DrawsAtScale(16, 1.0), 16);
  EXPECT_EQ(DrawsAtScale(16, 1.3), 21);     // 20.8
  EXPECT_EQ(DrawsAtScale(16, 1.69), 27);    // 27.04
  EXPECT_EQ(DrawsAtScale(16, 1.28125), 21); // 20.5 exactly
  EXPECT_EQ(DrawsAtScale(16, 3.0), 48);
}

TEST(GraspSamplerTest, SameSeedSameCandidatesOtherSeedOthers) {
  GraspSampler a(GraspSamplerConfig{}, 123), b(GraspSamplerConfig{}, 123), c(GraspSamplerConfig{}, 124);
  std::vector<Isometry3d> ca, cb, cc;
  for (int round = 0; round < 3; ++round) {
    a.Sample(TestSeed(), &ca);
    b.Sample(TestSeed(), &cb);
    c.Sample(TestSeed(), &cc);
    ASSERT_EQ(ca.size(), cb.size());
    for (std::size_t n = 0; n < ca.size(); ++n) EXPECT_TRUE(ca[n].isApprox(cb[n], 0.0));
    EXPECT_FALSE(ca[1].isApprox(cc[1], 1e-6));
  }
}

TEST(GraspSamplerTest, InvalidConfigThrowsNamingTheField) {
  GraspSamplerConfig config;
  config.growth_factor = 0.9;
  EXPECT_TRUE(ThrowsWithMessage<std::invalid_argument>(
      [&] { GraspSampler sampler(config, 1); },
      {"growth_factor", "0.9"}));
  config = GraspSamplerConfig{};
  config.fine_draw_fraction = 1.5;
  EXPECT_THROW(GraspSampler(config, 1), std::invalid_argument);
  config = GraspSamplerConfig{};
  config.fine_region_scale = 0.0;
  EXPECT_THROW(GraspSampler(config, 1), std::invalid_argument);
  GraspSampler sampler(GraspSamplerConfig{}, 1);
  EXPECT_THROW(sampler.Sample(Isometry3d::Identity(), nullptr), std::invalid_argument);
}

}  // namespace
}  // namespace vfas::core
