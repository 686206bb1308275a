#include "core/vfas_tracker.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <numbers>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "core/geometric_evaluator.h"
#include "core/grasp_scoring.h"
#include "tests/core/synthetic_scene.h"
#include "tests/support/expect_throw.h"

namespace vfas::core {
namespace {

using Eigen::Isometry3d;
using Eigen::Vector3d;
using synthetic::Pose;
using synthetic::TabletopScene;
using vfas::test::ThrowsWithMessage;

constexpr double kDeg = std::numbers::pi / 180.0;
constexpr double kPeriodS = 0.05;

/// Tracker configuration of these tests: the motion field off (a static scene, and MotionField
/// has tests of its own).
VfasTrackerConfig StaticConfig() {
  VfasTrackerConfig config;
  config.motion_compensation = false;
  return config;
}

/// A seed 2 cm and 5° off the best grasp, in a direction and about an axis drawn from `draw`
/// (rotation axes mix pitch and yaw: a roll error about the closing axis is never sampled, by
/// design, so it could not be corrected).
Isometry3d OffsetSeed(const Isometry3d& T_base_best, std::uint64_t draw) {
  std::mt19937_64 rng(draw);
  std::normal_distribution<double> n(0.0, 1.0);
  const Vector3d direction(n(rng), n(rng), n(rng));
  const Vector3d axis(n(rng), 0.0, n(rng));
  return T_base_best * Pose(direction.normalized() * 0.02, 5.0 * kDeg, axis);
}

double PositionError(const Isometry3d& a, const Isometry3d& b) {
  return (a.translation() - b.translation()).norm();
}
double AngleError(const Isometry3d& a, const Isometry3d& b) {
  return RotationDistance(a.linear(), b.linear());
}

RgbdFrame WithTimestamp(const RgbdFrame& frame, double timestamp_s) {
  RgbdFrame f = frame;  // shares the images; the tracker only reads them
  f.timestamp_s = timestamp_s;
  return f;
}

double Median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

double PositionJitter(const std::vector<Vector3d>& positions) {
  Vector3d mean = Vector3d::Zero();
  for (const Vector3d& p : positions) mean += p / static_cast<double>(positions.size());
  double var = 0.0;
  for (const Vector3d& p : positions) var += (p - mean).squaredNorm() / static_cast<double>(positions.size());
  return std::sqrt(var);
}

// The paper's random search alone (16 draws in ±2 cm, ±5°) closes in to the centimetre fast and
// then slowly: each step closer needs a draw in a shrinking 5-D neighbourhood of the optimum.
// With a quarter of the draws in a concentric quarter-size region (GraspSamplerConfig::
// fine_draw_fraction; 0 is the paper's sampler) and the geometric evaluator's defaults, measured
// over these 24 offsets: after 20 iterations 20/24 within 5 mm and 3° (median 2.5 mm, 1.8°;
// worst 4.9 mm, 5.7°); the paper's sampler: 8/24 (median 5.0 mm; worst 15 mm). Then the
// estimate stays: the median jitter over the next 20 iterations is about 1 mm.
TEST(VfasTrackerTest, ConvergesFromSeedsTwoCentimetresAndFiveDegreesOff) {
  const TabletopScene scene;
  const RgbdFrame frame = scene.Render(TabletopScene::CameraAtPreGrasp(scene.T_base_best), 0.0);
  GeometricEvaluator evaluator;
  int converged = 0;
  std::vector<double> jitter;
  for (std::uint64_t draw = 0; draw < 24; ++draw) {
    VfasTrackerConfig config = StaticConfig();
    config.seed = 100 + draw;
    VfasTracker tracker(config, evaluator);
    Isometry3d seed = OffsetSeed(scene.T_base_best, draw);
    ASSERT_NEAR(PositionError(seed, scene.T_base_best), 0.02, 1e-9);
    ASSERT_NEAR(AngleError(seed, scene.T_base_best), 5.0 * kDeg, 1e-9);
    std::vector<Vector3d> after;
    for (int step = 0; step < 40; ++step) {
      const VfasStepResult& r = tracker.Step(WithTimestamp(frame, step * kPeriodS), seed);
      ASSERT_TRUE(r.valid()) << ToString(r.status);
      seed = r.T_base_grasp;
      if (step == 19) {
        const double p = PositionError(seed, scene.T_base_best);
        const double a = AngleError(seed, scene.T_base_best);
        converged += p < 0.005 && a < 3.0 * kDeg;
        EXPECT_LT(p, 0.008) << "offset " << draw;
        EXPECT_LT(a, 7.0 * kDeg) << "offset " << draw;
      }
      if (step >= 20) after.push_back(seed.translation());
    }
    jitter.push_back(PositionJitter(after));
    EXPECT_LT(jitter.back(), 0.004) << "offset " << draw;
  }
  EXPECT_GE(converged, 18) << "of 24 offsets within 5 mm and 3 degrees after 20 iterations";
  EXPECT_LT(Median(jitter), 0.002);
}

// Started at the best grasp the estimate stays near it. Measured over 8 tracker seeds: jitter
// (RMS about the mean position over 40 iterations) at most 2.2 mm, largest excursion 5.4 mm
// and 1.8°.
TEST(VfasTrackerTest, StaysAtTheBestGraspWithLittleJitter) {
  const TabletopScene scene;
  const RgbdFrame frame = scene.Render(TabletopScene::CameraAtPreGrasp(scene.T_base_best), 0.0);
  GeometricEvaluator evaluator;
  std::vector<double> jitter;
  for (std::uint64_t seed_value = 1; seed_value <= 8; ++seed_value) {
    VfasTrackerConfig config = StaticConfig();
    config.seed = seed_value;
    VfasTracker tracker(config, evaluator);
    Isometry3d seed = scene.T_base_best;
    std::vector<Vector3d> positions;
    for (int step = 0; step < 40; ++step) {
      const VfasStepResult& r = tracker.Step(WithTimestamp(frame, step * kPeriodS), seed);
      ASSERT_TRUE(r.valid()) << ToString(r.status);
      seed = r.T_base_grasp;
      positions.push_back(seed.translation());
      EXPECT_LT(PositionError(seed, scene.T_base_best), 0.007) << "step " << step;
      EXPECT_LT(AngleError(seed, scene.T_base_best), 3.0 * kDeg) << "step " << step;
    }
    jitter.push_back(PositionJitter(positions));
    EXPECT_LT(jitter.back(), 0.003) << "tracker seed " << seed_value;
  }
  EXPECT_LT(Median(jitter), 0.002);
}

TEST(VfasTrackerTest, ConvergesWithTheCameraFollowingTheGoal) {
  // the wrist camera sits at the pre-grasp of the current goal, as while servoing
  const TabletopScene scene;
  GeometricEvaluator evaluator;
  VfasTracker tracker(StaticConfig(), evaluator);
  Isometry3d seed = OffsetSeed(scene.T_base_best, 0);
  for (int step = 0; step < 30; ++step) {
    const RgbdFrame frame = scene.Render(TabletopScene::CameraAtPreGrasp(seed), step * kPeriodS,
                                         0.0005);
    const VfasStepResult& r = tracker.Step(frame, seed);
    ASSERT_TRUE(r.valid()) << ToString(r.status);
    seed = r.T_base_grasp;
  }
  EXPECT_LT(PositionError(seed, scene.T_base_best), 0.008);
  EXPECT_LT(AngleError(seed, scene.T_base_best), 5.0 * kDeg);
}

TEST(VfasTrackerTest, MotionCompensationKeepsUpWithAMovingBox) {
  // the box slides at 8 cm/s (4 mm per 50 ms step) under a still camera; with the motion field
  // the seed and the filter follow it, without it the goal falls behind
  const TabletopScene scene;
  const Isometry3d T_base_camera = TabletopScene::CameraAtPreGrasp(scene.T_base_best);
  const Vector3d v_mps(0.0, 0.08, 0.0);
  const auto run = [&](bool motion_compensation) {
    GeometricEvaluator evaluator;
    VfasTrackerConfig config;
    config.motion_compensation = motion_compensation;
    VfasTracker tracker(config, evaluator);
    Isometry3d seed = scene.T_base_best;
    double worst_m = 0.0;
    for (int step = 0; step < 12; ++step) {
      const double t = step * kPeriodS;
      TabletopScene moved = scene;
      moved.box.T_base_box.translation() += v_mps * t;
      const VfasStepResult& r = tracker.Step(moved.Render(T_base_camera, t, 0.0005), seed);
      EXPECT_TRUE(r.valid()) << ToString(r.status);
      if (motion_compensation && step > 0) {
        EXPECT_TRUE(r.motion.valid) << "step " << step;
        EXPECT_LT((r.seed_shift_m - v_mps * kPeriodS).norm(), 0.001) << "step " << step;
      }
      seed = r.T_base_grasp;
      Isometry3d best = scene.T_base_best;
      best.translation() += v_mps * t;
      worst_m = std::max(worst_m, PositionError(seed, best));
    }
    return worst_m;
  };
  const double with_motion = run(true), without = run(false);
  EXPECT_LT(with_motion, 0.003);
  EXPECT_GT(without, 2.0 * with_motion);
  EXPECT_GT(without, 0.006);
}

TEST(VfasTrackerTest, ResultDescribesTheStep) {
  const TabletopScene scene;
  const RgbdFrame frame = scene.Render(TabletopScene::CameraAtPreGrasp(scene.T_base_best), 1.5);
  GeometricEvaluator evaluator;
  VfasTracker tracker(StaticConfig(), evaluator);
  const VfasStepResult& r = tracker.Step(frame, scene.T_base_best);
  ASSERT_TRUE(r.valid());
  EXPECT_EQ(r.num_draws, 16);
  EXPECT_DOUBLE_EQ(r.region_scale, 1.0);
  ASSERT_EQ(r.candidates.size(), 17u);
  EXPECT_TRUE(r.candidates[0].T_base_grasp.isApprox(scene.T_base_best));
  EXPECT_DOUBLE_EQ(r.candidates[0].score.translation_m, 0.0);
  ASSERT_GE(r.best_index, 0);
  ASSERT_LT(r.best_index, 17);
  const CandidateScore& best = r.candidates[r.best_index].score;
  for (const TrackerCandidate& c : r.candidates) EXPECT_LE(c.score.score, best.score);
  EXPECT_DOUBLE_EQ(r.score, best.score);
  EXPECT_DOUBLE_EQ(r.quality_mean, best.quality_mean);
  EXPECT_TRUE(r.T_base_grasp_raw.isApprox(r.candidates[r.best_index].T_base_grasp));
  // the first filtered sample passes unchanged
  EXPECT_TRUE(r.T_base_grasp.isApprox(r.T_base_grasp_raw, 1e-9));
  EXPECT_GT(r.num_scene_points, 1000);
  EXPECT_GT(r.num_crop_points, 0);
  EXPECT_LE(r.num_crop_points, r.num_scene_points);
  EXPECT_GE(r.depth_stride, 1);
  EXPECT_GT(r.score, 0.7) << "the best grasp itself is among the candidates";
  EXPECT_FALSE(r.motion.valid);
  EXPECT_GE(r.timings.crop_ms, 0.0);
  EXPECT_GE(r.timings.total_ms, r.timings.crop_ms + r.timings.evaluate_ms);

  const GraspEstimate e = r.estimate();
  EXPECT_TRUE(e.valid);
  EXPECT_TRUE(e.T_base_grasp.isApprox(r.T_base_grasp));
  EXPECT_DOUBLE_EQ(e.score, r.score);
  EXPECT_DOUBLE_EQ(e.timestamp_s, 1.5);
}

TEST(VfasTrackerTest, CandidatePenaltyIsSubtractedBeforeTheBestIsChosen) {
  const TabletopScene scene;
  const RgbdFrame frame = scene.Render(TabletopScene::CameraAtPreGrasp(scene.T_base_best), 0.0);
  const Isometry3d seed = OffsetSeed(scene.T_base_best, 7);
  GeometricEvaluator evaluator_a, evaluator_b;
  VfasTracker plain(StaticConfig(), evaluator_a), penalised(StaticConfig(), evaluator_b);
  const VfasStepResult a = plain.Step(frame, seed);  // a copy: the next Step reuses the result
  ASSERT_TRUE(a.valid());
  const Vector3d unpenalised_best = a.T_base_grasp_raw.translation();
  // the winner without a penalty (say, through the hand holding the object) costs 2
  penalised.SetCandidatePenalty([&](const Isometry3d& T) {
    return (T.translation() - unpenalised_best).norm() < 1e-9 ? 2.0 : 0.0;
  });
  const VfasStepResult& b = penalised.Step(frame, seed);
  ASSERT_TRUE(b.valid());
  ASSERT_EQ(b.candidates.size(), a.candidates.size());
  EXPECT_NE(b.best_index, a.best_index);
  for (std::size_t n = 0; n < a.candidates.size(); ++n) {
    const double expected_penalty = static_cast<int>(n) == a.best_index ? 2.0 : 0.0;
    EXPECT_DOUBLE_EQ(b.candidates[n].score.penalty, expected_penalty) << "candidate " << n;
    EXPECT_DOUBLE_EQ(b.candidates[n].score.score, a.candidates[n].score.score - expected_penalty);
    EXPECT_LE(b.candidates[n].score.score, b.score);
  }
  // the runner-up wins
  double runner_up = -std::numeric_limits<double>::infinity();
  for (std::size_t n = 0; n < a.candidates.size(); ++n) {
    if (static_cast<int>(n) != a.best_index) runner_up = std::max(runner_up, a.candidates[n].score.score);
  }
  EXPECT_DOUBLE_EQ(b.score, runner_up);

  // a penalty that is not a finite non-negative number is an error naming the candidate
  VfasTracker broken(StaticConfig(), evaluator_a);
  broken.SetCandidatePenalty([](const Isometry3d&) { return std::nan(""); });
  EXPECT_TRUE(ThrowsWithMessage<std::runtime_error>(
      [&] { broken.Step(frame, seed); },
      {"candidate penalty must be finite and >= 0, got nan for candidate 0"}));
  broken.SetCandidatePenalty([](const Isometry3d&) { return -0.5; });
  EXPECT_THROW(broken.Step(WithTimestamp(frame, 0.05), seed), std::runtime_error);
}

TEST(VfasTrackerTest, SameSeedSameResults) {
  const TabletopScene scene;
  const RgbdFrame frame = scene.Render(TabletopScene::CameraAtPreGrasp(scene.T_base_best), 0.0);
  GeometricEvaluator evaluator_a, evaluator_b;
  VfasTracker a(StaticConfig(), evaluator_a), b(StaticConfig(), evaluator_b);
  Isometry3d seed_a = OffsetSeed(scene.T_base_best, 3), seed_b = seed_a;
  for (int step = 0; step < 5; ++step) {
    seed_a = a.Step(WithTimestamp(frame, step * kPeriodS), seed_a).T_base_grasp;
    seed_b = b.Step(WithTimestamp(frame, step * kPeriodS), seed_b).T_base_grasp;
    EXPECT_TRUE(seed_a.isApprox(seed_b, 0.0)) << "step " << step;
  }
}

TEST(VfasTrackerTest, RegionGrowsWithoutAGoodGraspUnlessAdaptiveSamplingIsOff) {
  // a seed just above empty table (2 cm beyond the finger tips): nothing to grasp
  const TabletopScene scene;
  const Isometry3d seed = Pose({0.0, 0.2, -0.02}) * scene.T_base_best;
  const RgbdFrame frame = scene.Render(TabletopScene::CameraAtPreGrasp(seed), 0.0);
  GeometricEvaluator evaluator;
  VfasTracker adaptive(StaticConfig(), evaluator);
  VfasTrackerConfig fixed_config = StaticConfig();
  fixed_config.adaptive_sampling = false;
  VfasTracker fixed(fixed_config, evaluator);
  const std::vector<int> expected_draws = {16, 21, 27, 35, 46, 48, 48};
  for (std::size_t step = 0; step < expected_draws.size(); ++step) {
    const VfasStepResult& r = adaptive.Step(WithTimestamp(frame, step * kPeriodS), seed);
    ASSERT_TRUE(r.valid()) << ToString(r.status);
    EXPECT_LT(r.score, 0.7);
    EXPECT_EQ(r.num_draws, expected_draws[step]);
    EXPECT_EQ(r.candidates.size(), static_cast<std::size_t>(expected_draws[step]) + 1);
    const VfasStepResult& f = fixed.Step(WithTimestamp(frame, step * kPeriodS), seed);
    EXPECT_EQ(f.num_draws, 16);
  }
  EXPECT_DOUBLE_EQ(adaptive.region_scale(), 3.0);
  // a good grasp brings the region back to nominal
  const RgbdFrame good = scene.Render(TabletopScene::CameraAtPreGrasp(scene.T_base_best), 1.0);
  const VfasStepResult& r = adaptive.Step(good, scene.T_base_best);
  EXPECT_GE(r.score, 0.7);
  EXPECT_DOUBLE_EQ(adaptive.region_scale(), 1.0);
}

TEST(VfasTrackerTest, EmptyDepthIsInvalidNotAnError) {
  const TabletopScene scene;
  GeometricEvaluator evaluator;
  VfasTracker tracker(StaticConfig(), evaluator);
  RgbdFrame empty;  // no images at all
  empty.timestamp_s = 0.0;
  const VfasStepResult& r = tracker.Step(empty, scene.T_base_best);
  EXPECT_FALSE(r.valid());
  EXPECT_EQ(r.status, TrackerStatus::kEmptyDepth);
  EXPECT_FALSE(r.estimate().valid);
  EXPECT_TRUE(r.T_base_grasp.isApprox(scene.T_base_best));

  RgbdFrame zeros = scene.Render(TabletopScene::CameraAtPreGrasp(scene.T_base_best), 0.05);
  zeros.depth.setTo(0.f);
  EXPECT_EQ(tracker.Step(zeros, scene.T_base_best).status, TrackerStatus::kEmptyDepth);
  EXPECT_DOUBLE_EQ(tracker.region_scale(), 1.0) << "no observation: the region is kept";
}

TEST(VfasTrackerTest, NoPointsNearTheSeedIsInvalid) {
  const TabletopScene scene;
  const RgbdFrame frame = scene.Render(TabletopScene::CameraAtPreGrasp(scene.T_base_best), 0.0);
  GeometricEvaluator evaluator;
  VfasTracker tracker(StaticConfig(), evaluator);
  // far above the table, behind the camera
  const Isometry3d seed = Pose({0.0, 0.0, 0.6}) * scene.T_base_best;
  const VfasStepResult& r = tracker.Step(frame, seed);
  EXPECT_EQ(r.status, TrackerStatus::kNoPoints) << ToString(r.status);
  EXPECT_FALSE(r.estimate().valid);
  EXPECT_TRUE(r.T_base_grasp.isApprox(seed));
  EXPECT_DOUBLE_EQ(tracker.region_scale(), 1.3) << "no grasp found: the region grows";
}

TEST(VfasTrackerTest, MisuseThrows) {
  const TabletopScene scene;
  const RgbdFrame frame = scene.Render(TabletopScene::CameraAtPreGrasp(scene.T_base_best), 1.0);
  GeometricEvaluator evaluator;
  VfasTracker tracker(StaticConfig(), evaluator);
  Isometry3d nan_seed = scene.T_base_best;
  nan_seed.translation().x() = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(tracker.Step(frame, nan_seed), std::invalid_argument);
  Isometry3d sheared = scene.T_base_best;
  sheared.linear()(0, 1) = 0.3;
  EXPECT_THROW(tracker.Step(frame, sheared), std::invalid_argument);
  RgbdFrame wrong_type = frame;
  wrong_type.depth = cv::Mat(frame.depth.size(), CV_16UC1, cv::Scalar(0));
  EXPECT_THROW(tracker.Step(wrong_type, scene.T_base_best), std::invalid_argument);

  ASSERT_TRUE(tracker.Step(frame, scene.T_base_best).valid());
  EXPECT_THROW(tracker.Step(frame, scene.T_base_best), std::invalid_argument)
      << "the same timestamp again";
  tracker.Reset();
  EXPECT_TRUE(tracker.Step(frame, scene.T_base_best).valid()) << "after Reset";

  VfasTrackerConfig bad = StaticConfig();
  bad.loop_period_s = 0.0;
  EXPECT_THROW(VfasTracker(bad, evaluator), std::invalid_argument);
}

TEST(VfasTrackerTest, BackProjectionReadsOnlyTheWindowAndKeepsThePointsInTheBounds) {
  // the camera 25 cm behind the pre-grasp, so that the crop boxes are a part of the image (at
  // the pre-grasp itself they reach back to the camera and the window is the whole image)
  const TabletopScene scene;
  const RgbdFrame frame = scene.Render(
      TabletopScene::CameraAtPreGrasp(scene.T_base_best * Pose({0.0, 0.0, -0.25})), 0.0);
  const std::vector<Isometry3d> candidates = {scene.T_base_best};
  const Eigen::AlignedBox3d bounds = CropBoxesBounds(GraspCropConfig{}, candidates);
  std::vector<Eigen::Vector3f> points;
  const BoundedCloudStats stats = BackProjectInBounds(frame, bounds, 1 << 30, &points);
  EXPECT_EQ(stats.stride, 1);
  EXPECT_LT(stats.window_pixels, 640 * 480);
  // every full-image point inside the bounds is found, and nothing else
  const pcl::PointCloud<pcl::PointXYZRGB> all = BackProjectToBase(frame);
  std::size_t inside = 0;
  for (const auto& p : all) {
    inside += bounds.contains(p.getVector3fMap().cast<double>()) ? 1 : 0;
  }
  EXPECT_EQ(points.size(), inside);
  for (const Eigen::Vector3f& p : points) {
    EXPECT_TRUE(bounds.contains(p.cast<double>()));
  }
  // a budget makes the stride grow, about as 1 / sqrt(budget)
  std::vector<Eigen::Vector3f> sparse;
  const BoundedCloudStats strided = BackProjectInBounds(frame, bounds, 5000, &sparse);
  EXPECT_GE(strided.stride, 2);
  EXPECT_LE(static_cast<long>(stats.window_pixels) / (strided.stride * strided.stride), 5000 * 2);
  EXPECT_LT(sparse.size(), points.size());
}

}  // namespace
}  // namespace vfas::core
