#include "core/geometric_evaluator.h"

#include <cmath>
#include <numbers>
#include <optional>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "core/grasp_scoring.h"
#include "tests/core/synthetic_scene.h"
#include "tests/support/expect_throw.h"

namespace vfas::core {
namespace {

using Eigen::Vector3d;
using synthetic::Pose;
using synthetic::SceneBox;
using vfas::test::ThrowsWithMessage;

constexpr double kDeg = std::numbers::pi / 180.0;

/// The wrist camera at the pre-grasp, in the grasp frame.
Vector3d CameraInGrasp() {
  return (Pose({0.0, 0.0, -0.08}) * synthetic::GraspFromCamera()).translation();
}

/// A 4 x 5 x 6 cm box (x, y, z) whose top face is at grasp z = top_z, centred at (x, y),
/// turned by yaw about z then pitch about x, as a crop: the faces the camera sees (or all
/// faces), within the crop box, with optional Gaussian noise.
std::vector<float> BoxCrop(double x, double y, double top_z, bool camera_view,
                           Vector3d half = {0.02, 0.025, 0.03}, double yaw = 0.0,
                           double pitch = 0.0, double noise_m = 0.0, std::uint64_t seed = 3) {
  SceneBox box;
  box.half_extents_m = half;
  box.T_base_box = Pose({x, y, top_z + half.z()});
  box.T_base_box.linear() = (Eigen::AngleAxisd(yaw, Vector3d::UnitZ()) *
                             Eigen::AngleAxisd(pitch, Vector3d::UnitX()))
                                .toRotationMatrix();
  const std::vector<Eigen::Vector3f> surface = synthetic::SampleBoxSurface(
      box, 0.002, camera_view ? std::optional<Vector3d>(CameraInGrasp()) : std::nullopt);
  std::mt19937_64 rng(seed);
  std::normal_distribution<float> noise(0.f, static_cast<float>(noise_m > 0 ? noise_m : 1.0));
  std::vector<float> crop;
  for (const Eigen::Vector3f& p : surface) {
    if (std::abs(p.x()) > 0.05 || std::abs(p.y()) > 0.10 || p.z() <= -0.10 || p.z() >= 0.03) {
      continue;
    }
    for (int i = 0; i < 3; ++i) crop.push_back(p(i) + (noise_m > 0 ? noise(rng) : 0.f));
  }
  return crop;
}

std::string Describe(const GeometricQuality& q) {
  std::ostringstream s;
  s << "Q=" << q.quality << " occ=" << q.occupancy << " anti=" << q.antipodal
    << " centre=" << q.centring << " col=" << q.collision << " |F|=" << q.footprint_points
    << " yL=" << q.contact_left_y_m << " yR=" << q.contact_right_y_m
    << " thL=" << q.angle_left_rad / kDeg << " thR=" << q.angle_right_rad / kDeg
    << " thSeg=" << q.angle_segment_rad / kDeg << " e=" << q.centre_error_m.transpose()
    << " W=" << q.collision_weight;
  return s.str();
}

GeometricQuality Evaluate(const std::vector<float>& crop) {
  GeometricEvaluator evaluator;
  return evaluator.EvaluateCrop(crop, static_cast<int>(crop.size() / 3));
}

class GeometricEvaluatorViewTest : public ::testing::TestWithParam<bool> {};

TEST_P(GeometricEvaluatorViewTest, BoxBetweenOpenFingersScoresHigh) {
  const GeometricQuality q = Evaluate(BoxCrop(0.0, 0.0, -0.02, GetParam()));
  EXPECT_GT(q.quality, 0.7) << Describe(q);
}

TEST_P(GeometricEvaluatorViewTest, BoxThreeCentimetresSidewaysScoresLow) {
  for (const Vector3d& shift : {Vector3d(0.03, 0, 0), Vector3d(-0.03, 0, 0),
                                Vector3d(0, 0.03, 0), Vector3d(0, -0.03, 0)}) {
    const GeometricQuality q = Evaluate(BoxCrop(shift.x(), shift.y(), -0.02, GetParam()));
    EXPECT_LT(q.quality, 0.3) << "shift " << shift.transpose() << ": " << Describe(q);
  }
}

TEST_P(GeometricEvaluatorViewTest, BoxWiderThanTheOpeningScoresLow) {
  // 10 cm along the closing axis against the 8 cm opening
  const GeometricQuality q =
      Evaluate(BoxCrop(0.0, 0.0, -0.02, GetParam(), Vector3d(0.02, 0.05, 0.03)));
  EXPECT_LT(q.quality, 0.3) << Describe(q);
  EXPECT_LT(q.collision, 0.1) << Describe(q);
}

TEST_P(GeometricEvaluatorViewTest, MisalignedBoxScoresLowerThanAligned) {
  const double aligned = Evaluate(BoxCrop(0.0, 0.0, -0.02, GetParam())).quality;
  for (const double yaw : {10.0 * kDeg, -10.0 * kDeg}) {
    const GeometricQuality q = Evaluate(BoxCrop(0.0, 0.0, -0.02, GetParam(), {0.02, 0.025, 0.03},
                                                yaw, 0.0));
    EXPECT_LT(q.quality, aligned - 0.05) << "yaw " << yaw / kDeg << ": " << Describe(q);
  }
  for (const double pitch : {10.0 * kDeg, -10.0 * kDeg}) {
    const GeometricQuality q = Evaluate(BoxCrop(0.0, 0.0, -0.02, GetParam(),
                                                {0.02, 0.025, 0.03}, 0.0, pitch));
    EXPECT_LT(q.quality, aligned - 0.05) << "pitch " << pitch / kDeg << ": " << Describe(q);
  }
}

TEST_P(GeometricEvaluatorViewTest, GraspTooShallowOrTooDeepScoresLower) {
  const double best = Evaluate(BoxCrop(0.0, 0.0, -0.02, GetParam())).quality;
  // the object barely between the finger tips, and pushed into the palm
  EXPECT_LT(Evaluate(BoxCrop(0.0, 0.0, 0.0, GetParam())).quality, best - 0.3);
  EXPECT_LT(Evaluate(BoxCrop(0.0, 0.0, -0.05, GetParam())).quality, 0.3);
}

INSTANTIATE_TEST_SUITE_P(CameraAndFullViews, GeometricEvaluatorViewTest,
                         ::testing::Values(true, false),
                         [](const ::testing::TestParamInfo<bool>& param) {
                           return param.param ? "CameraView" : "FullSurface";
                         });

TEST(GeometricEvaluatorTest, NoisyBoxStillScoresHigh) {
  // the 2 mm noise the scoring injects
  for (std::uint64_t seed = 1; seed <= 5; ++seed) {
    const GeometricQuality q =
        Evaluate(BoxCrop(0.0, 0.0, -0.02, true, {0.02, 0.025, 0.03}, 0.0, 0.0, 0.002, seed));
    EXPECT_GT(q.quality, 0.7) << "seed " << seed << ": " << Describe(q);
  }
}

TEST(GeometricEvaluatorTest, CanSeenFromTheSideScoresHigh) {
  // a standing can (r = 3.4 cm) approached horizontally: its axis is the grasp x axis, the
  // contacts are on its silhouette; only the half facing the camera is seen
  const double r = 0.034, z_axis = -0.005;
  std::vector<float> crop;
  for (double x = -0.05; x <= 0.05; x += 0.002) {
    for (double phi = -std::numbers::pi / 2; phi <= std::numbers::pi / 2; phi += 0.05) {
      // phi = 0 faces the camera (-z); ±π/2 is the silhouette at y = ±r
      crop.push_back(static_cast<float>(x));
      crop.push_back(static_cast<float>(r * std::sin(phi)));
      crop.push_back(static_cast<float>(z_axis - r * std::cos(phi)));
    }
  }
  const GeometricQuality q = Evaluate(crop);
  EXPECT_GT(q.quality, 0.7) << Describe(q);
}

TEST(GeometricEvaluatorTest, EmptyCropHasNoQualityAndTheEmptyRuleGivesTheScore) {
  GeometricEvaluator evaluator;
  EXPECT_EQ(evaluator.EvaluateCrop({}, 0).quality, 0.0);

  // through the scoring: a crop with no closing-region points gets the empty rule's 0.005
  CropBatch crops;
  crops.Resize(1, 1000);
  std::fill(crops.points_grasp.begin(), crops.points_grasp.end(), 0.f);
  crops.num_points[0] = 0;
  crops.num_closing_points[0] = 0;
  GraspScorer scorer(GraspScoringConfig{}, 1);
  const CropBatch& copies = scorer.MakeNoisyCopies(crops);
  EXPECT_EQ(copies.num_crops, 0);
  std::vector<float> q(copies.num_crops);
  evaluator.Evaluate(copies, q);
  const Eigen::Isometry3d seed = Eigen::Isometry3d::Identity();
  std::vector<CandidateScore> scores(1);
  scorer.CalcScores(crops, q, std::span<const Eigen::Isometry3d>(&seed, 1), seed, scores);
  EXPECT_TRUE(scores[0].empty);
  EXPECT_DOUBLE_EQ(scores[0].quality_mean, 0.005);
  EXPECT_DOUBLE_EQ(scores[0].score, 0.005);
}

TEST(GeometricEvaluatorTest, BatchMatchesSingleCropsAndChecksItsOutput) {
  const std::vector<float> good = BoxCrop(0.0, 0.0, -0.02, true);
  const std::vector<float> bad = BoxCrop(0.03, 0.0, -0.02, true);
  const int n_good = static_cast<int>(good.size() / 3), n_bad = static_cast<int>(bad.size() / 3);
  CropBatch batch;
  batch.Resize(2, std::max(n_good, n_bad));
  std::fill(batch.points_grasp.begin(), batch.points_grasp.end(), 0.f);
  std::copy(good.begin(), good.end(), batch.mutable_crop(0).begin());
  std::copy(bad.begin(), bad.end(), batch.mutable_crop(1).begin());
  batch.num_points = {n_good, n_bad};
  batch.num_closing_points = {100, 100};
  GeometricEvaluator evaluator;
  std::vector<float> q(2);
  evaluator.Evaluate(batch, q);
  EXPECT_FLOAT_EQ(q[0], static_cast<float>(evaluator.EvaluateCrop(good, n_good).quality));
  EXPECT_FLOAT_EQ(q[1], static_cast<float>(evaluator.EvaluateCrop(bad, n_bad).quality));
  for (const float v : q) {
    EXPECT_GE(v, 0.f);
    EXPECT_LE(v, 1.f);
  }
  std::vector<float> wrong(3);
  EXPECT_THROW(evaluator.Evaluate(batch, wrong), std::invalid_argument);
  EXPECT_THROW(evaluator.EvaluateCrop(good, n_good + 1), std::invalid_argument);
}

TEST(GeometricEvaluatorTest, InvalidConfigThrowsNamingTheField) {
  GeometricEvaluatorConfig config;
  config.cap_cos_max = 0.2;
  EXPECT_TRUE(
      ThrowsWithMessage<std::invalid_argument>([&] { GeometricEvaluator evaluator(config); }, {"cap_cos_max"}));
}

}  // namespace
}  // namespace vfas::core
