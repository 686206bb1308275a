#include "core/grasp_scoring.h"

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

constexpr double kPi = std::numbers::pi;

Matrix3d Rot(double angle, const Vector3d& axis) {
  return Eigen::AngleAxisd(angle, axis.normalized()).toRotationMatrix();
}

TEST(GraspScoringTest, RotationDistanceIsTheRelativeAngle) {
  const Matrix3d R_s = Rot(0.8, {1.0, -2.0, 0.5});
  for (const double theta : {0.0, 1e-3, 0.1, kPi / 2, 2.5, kPi}) {
    const Matrix3d R_n = R_s * Rot(theta, {0.3, 0.4, -1.0});
    EXPECT_NEAR(RotationDistance(R_s, R_n), theta, 1e-7) << "theta " << theta;
    EXPECT_NEAR(RotationDistance(R_n, R_s), theta, 1e-7) << "symmetric, theta " << theta;
  }
  // the trace formula resolves angles down to ~1e-8 rad (acos near 1)
  EXPECT_NEAR(RotationDistance(R_s, R_s), 0.0, 1e-7);
}

TEST(GraspScoringTest, RotationDistanceIsSafeOnSlightlyNonOrthonormalInput) {
  // rounding can push the trace past 3 or below -1: the clamp keeps acos defined
  const Matrix3d I = Matrix3d::Identity();
  EXPECT_EQ(RotationDistance(I, I * (1.0 + 1e-12)), 0.0);
  const Matrix3d flip = Rot(kPi, Vector3d::UnitZ());
  const double d = RotationDistance(I, flip * (1.0 + 1e-12));
  EXPECT_FALSE(std::isnan(d));
  EXPECT_NEAR(d, kPi, 1e-5);
}

TEST(GraspScoringTest, ScoreFormulaOnHandMadeValues) {
  const GraspScoringConfig config;  // k1 = 2, k2 = 0.1, k3 = 0.6
  EXPECT_DOUBLE_EQ(CalcGraspScore(config, 0.9, 0.1, 0.01, 0.05),
                   0.9 - 2.0 * 0.01 - 0.1 * 0.05 - 0.6 * 0.1);
  EXPECT_DOUBLE_EQ(CalcGraspScore(config, 0.9, 0.0, 0.0, 0.0), 0.9);
  GraspScoringConfig other;
  other.k_translation_per_m = 1.0;
  other.k_rotation_per_rad = 0.0;
  other.k_spread = 0.0;
  EXPECT_DOUBLE_EQ(CalcGraspScore(other, 0.5, 0.4, 0.2, 3.0), 0.3);
}

/// A batch of `n` crops of 10 points each; crop c has `closing[c]` closing-region points.
CropBatch SmallBatch(const std::vector<int>& closing) {
  CropBatch crops;
  crops.Resize(static_cast<int>(closing.size()), 10);
  for (std::size_t c = 0; c < closing.size(); ++c) {
    for (int i = 0; i < 30; ++i) crops.points_grasp[c * 30 + i] = 0.001f * static_cast<float>(i);
    crops.num_points[c] = 10;
    crops.num_closing_points[c] = closing[c];
  }
  return crops;
}

TEST(GraspScoringTest, ScoresFromCopyQualitiesWithTheEmptyRule) {
  GraspScorer scorer(GraspScoringConfig{}, 1);
  // candidate 1 is empty (< 20 closing points): its copies are not made
  const CropBatch crops = SmallBatch({25, 19, 100});
  const CropBatch& copies = scorer.MakeNoisyCopies(crops);
  ASSERT_EQ(copies.num_crops, 6);

  const Isometry3d seed = Isometry3d::Identity();
  Isometry3d c1 = Isometry3d::Identity(), c2 = Isometry3d::Identity();
  c1.translation() = Vector3d(0.01, 0.0, 0.0);
  c2.translation() = Vector3d(0.0, 0.003, 0.004);  // 5 mm
  c2.linear() = Rot(0.2, Vector3d::UnitX());
  const std::vector<Isometry3d> candidates = {seed, c1, c2};
  const std::vector<float> q = {0.5f, 0.6f, 0.7f,   // candidate 0
                                0.9f, 0.8f, 1.0f};  // candidate 2
  std::vector<CandidateScore> scores(3);
  const int best = scorer.CalcScores(crops, q, candidates, seed, scores);

  EXPECT_FALSE(scores[0].empty);
  EXPECT_NEAR(scores[0].quality_mean, 0.6, 1e-6);
  EXPECT_NEAR(scores[0].quality_spread, 0.2, 1e-6);
  EXPECT_DOUBLE_EQ(scores[0].translation_m, 0.0);
  EXPECT_DOUBLE_EQ(scores[0].rotation_rad, 0.0);
  EXPECT_NEAR(scores[0].score, 0.6 - 0.6 * 0.2, 1e-6);

  EXPECT_TRUE(scores[1].empty);
  EXPECT_DOUBLE_EQ(scores[1].quality_mean, 0.005);
  EXPECT_DOUBLE_EQ(scores[1].quality_spread, 0.0);
  EXPECT_NEAR(scores[1].score, 0.005 - 2.0 * 0.01, 1e-12);

  EXPECT_NEAR(scores[2].quality_mean, 0.9, 1e-6);
  EXPECT_NEAR(scores[2].quality_spread, 0.2, 1e-6);
  EXPECT_NEAR(scores[2].translation_m, 0.005, 1e-12);
  EXPECT_NEAR(scores[2].rotation_rad, 0.2, 1e-12);
  EXPECT_NEAR(scores[2].score, 0.9 - 2.0 * 0.005 - 0.1 * 0.2 - 0.6 * 0.2, 1e-6);
  EXPECT_EQ(best, 2);

  std::vector<float> wrong(5);
  EXPECT_THROW(scorer.CalcScores(crops, wrong, candidates, seed, scores), std::invalid_argument);
}

TEST(GraspScoringTest, NoisyCopiesAreGaussianOnRealPointsOnly) {
  GraspScoringConfig config;
  config.noise_copies = 3;
  GraspScorer scorer(config, 7);
  CropBatch crops;
  crops.Resize(2, 1000);
  std::fill(crops.points_grasp.begin(), crops.points_grasp.end(), 0.f);
  for (int i = 0; i < 3 * 800; ++i) crops.points_grasp[i] = 0.01f;  // crop 0: 800 real points
  crops.num_points = {800, 1000};
  crops.num_closing_points = {500, 500};
  crops.gripper_points_grasp = {1.f, 2.f, 3.f};
  const CropBatch& copies = scorer.MakeNoisyCopies(crops);
  ASSERT_EQ(copies.num_crops, 6);
  EXPECT_EQ(copies.gripper_points_grasp, crops.gripper_points_grasp);
  double sum = 0.0, sum_sq = 0.0;
  int n = 0;
  for (int j = 0; j < 3; ++j) {
    const std::span<const float> copy = copies.crop(j);
    EXPECT_EQ(copies.num_points[j], 800);
    EXPECT_EQ(copies.num_closing_points[j], 500);
    for (int f = 0; f < 3 * 800; ++f) {
      const double e = copy[f] - 0.01;
      sum += e;
      sum_sq += e * e;
      ++n;
    }
    for (int f = 3 * 800; f < 3000; ++f) EXPECT_EQ(copy[f], 0.f) << "padding stays zero";
  }
  const double mean = sum / n, std_dev = std::sqrt(sum_sq / n - mean * mean);
  EXPECT_NEAR(mean, 0.0, 0.0001);
  EXPECT_NEAR(std_dev, 0.002, 0.00005);
  // copies differ from one another
  EXPECT_NE(copies.crop(0)[0], copies.crop(1)[0]);
  // same seed, same noise
  GraspScorer again(config, 7);
  EXPECT_EQ(again.MakeNoisyCopies(crops).points_grasp, copies.points_grasp);
}

TEST(GraspScoringTest, NoiseTableHasNormalTails) {
  GraspScorer scorer(GraspScoringConfig{}, 3);
  CropBatch crops;
  crops.Resize(1, 20000);
  std::fill(crops.points_grasp.begin(), crops.points_grasp.end(), 0.f);
  crops.num_points = {20000};
  crops.num_closing_points = {100};
  const CropBatch& copies = scorer.MakeNoisyCopies(crops);
  int beyond_1 = 0, beyond_2 = 0, total = 0;
  for (int j = 0; j < copies.num_crops; ++j) {
    for (const float v : copies.crop(j)) {
      beyond_1 += std::abs(v) > 0.002f ? 1 : 0;
      beyond_2 += std::abs(v) > 0.004f ? 1 : 0;
      ++total;
    }
  }
  // a normal has 31.7 % beyond 1 sigma and 4.55 % beyond 2 sigma
  EXPECT_NEAR(static_cast<double>(beyond_1) / total, 0.317, 0.005);
  EXPECT_NEAR(static_cast<double>(beyond_2) / total, 0.0455, 0.002);
}

TEST(GraspScoringTest, InvalidConfigThrowsNamingTheField) {
  GraspScoringConfig config;
  config.noise_copies = 0;
  EXPECT_TRUE(ThrowsWithMessage<std::invalid_argument>([&] { GraspScorer scorer(config, 1); }, {"noise_copies"}));
}

}  // namespace
}  // namespace vfas::core
