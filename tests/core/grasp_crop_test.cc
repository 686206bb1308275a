#include "core/grasp_crop.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <stdexcept>
#include <vector>

#include <gtest/gtest.h>

namespace vfas::core {
namespace {

using Eigen::Isometry3d;
using Eigen::Vector3d;
using Eigen::Vector3f;

Isometry3d Candidate(const Vector3d& p, double angle, const Vector3d& axis) {
  Isometry3d T = Isometry3d::Identity();
  T.linear() = Eigen::AngleAxisd(angle, axis.normalized()).toRotationMatrix();
  T.translation() = p;
  return T;
}

/// `p_grasp` of candidate T as a base-frame point.
Vector3f ToBase(const Isometry3d& T, const Vector3d& p_grasp) {
  return (T * p_grasp).cast<float>();
}

Vector3f CropPoint(const CropBatch& batch, int c, int i) {
  const std::span<const float> crop = batch.crop(c);
  return Vector3f(crop[3 * i], crop[3 * i + 1], crop[3 * i + 2]);
}

TEST(GraspCropTest, KeepsExactlyThePointsInsideTheBoxInTheGraspFrame) {
  const Isometry3d T = Candidate({0.5, -0.1, 0.2}, 0.9, {0.3, -1.0, 0.4});
  // just inside and just outside each face of the box (x ±5, y ±10, -10 < z < 3 cm)
  const std::vector<Vector3d> inside = {
      {0.0499, 0.0, 0.0},  {-0.0499, 0.0, 0.0}, {0.0, 0.0999, 0.0}, {0.0, -0.0999, 0.0},
      {0.0, 0.0, 0.0299},  {0.0, 0.0, -0.0999}, {0.01, -0.03, 0.02}};
  const std::vector<Vector3d> outside = {
      {0.0501, 0.0, 0.0}, {-0.0501, 0.0, 0.0}, {0.0, 0.1001, 0.0}, {0.0, -0.1001, 0.0},
      {0.0, 0.0, 0.0301}, {0.0, 0.0, -0.1001}, {0.2, 0.2, 0.2}};
  std::vector<Vector3f> scene;
  for (const Vector3d& p : inside) scene.push_back(ToBase(T, p));
  for (const Vector3d& p : outside) scene.push_back(ToBase(T, p));
  scene.push_back(Vector3f::Constant(std::numeric_limits<float>::quiet_NaN()));

  GraspCropper cropper;
  CropBatch batch;
  const std::vector<Isometry3d> candidates = {T};
  const CropStats stats = cropper.Crop(scene, candidates, &batch);
  ASSERT_EQ(batch.num_crops, 1);
  ASSERT_EQ(batch.points_per_crop, 1000);
  EXPECT_EQ(batch.points_grasp.size(), 3000u);
  ASSERT_EQ(batch.num_points[0], static_cast<int>(inside.size()));
  EXPECT_EQ(stats.num_union, static_cast<int>(inside.size()));
  // a small crop keeps its points in input order: each lands at its grasp-frame coordinates
  for (std::size_t i = 0; i < inside.size(); ++i) {
    EXPECT_TRUE(CropPoint(batch, 0, static_cast<int>(i)).isApprox(inside[i].cast<float>(), 1e-5f))
        << "point " << i << ": " << CropPoint(batch, 0, static_cast<int>(i)).transpose();
  }
  for (int i = static_cast<int>(inside.size()); i < 1000; ++i) {
    EXPECT_EQ(CropPoint(batch, 0, i), Vector3f::Zero()) << "padding row " << i;
  }
}

TEST(GraspCropTest, CountsTheClosingRegion) {
  const Isometry3d T = Candidate({0.1, 0.2, 0.3}, 0.4, {1.0, 0.0, 0.0});
  // closing region: x ±2.25 cm, y ±5 cm, -4 < z < 1 cm
  const std::vector<Vector3d> points = {
      {0.0, 0.0, 0.0}, {0.022, 0.049, 0.009}, {-0.022, -0.049, -0.039},  // inside
      {0.023, 0.0, 0.0}, {0.0, 0.051, 0.0}, {0.0, 0.0, 0.011}, {0.0, 0.0, -0.041}};
  std::vector<Vector3f> scene;
  for (const Vector3d& p : points) scene.push_back(ToBase(T, p));
  GraspCropper cropper;
  CropBatch batch;
  const std::vector<Isometry3d> candidates = {T};
  cropper.Crop(scene, candidates, &batch);
  EXPECT_EQ(batch.num_points[0], 7);
  EXPECT_EQ(batch.num_closing_points[0], 3);
}

/// A dense plane at z = -2 cm (grasp frame of the identity candidate): 10000 seeded uniform
/// points over the box's x-y extent.
std::vector<Vector3f> DensePlane() {
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<float> x(-0.0499f, 0.0499f), y(-0.0999f, 0.0999f);
  std::vector<Vector3f> scene;
  for (int i = 0; i < 10000; ++i) scene.emplace_back(x(rng), y(rng), -0.02f);
  return scene;
}

double MinPairwiseDistance(const CropBatch& batch, int c) {
  double best = std::numeric_limits<double>::infinity();
  for (int i = 0; i < batch.num_points[c]; ++i) {
    for (int j = i + 1; j < batch.num_points[c]; ++j) {
      best = std::min(best, static_cast<double>((CropPoint(batch, c, i) - CropPoint(batch, c, j)).norm()));
    }
  }
  return best;
}

TEST(GraspCropTest, DownsamplesLargeCropsToTheFixedCountEvenly) {
  const std::vector<Vector3f> scene = DensePlane();
  GraspCropConfig config;
  config.max_union_points = 20000;  // no thinning: farthest-point sampling alone
  GraspCropper cropper(config);
  CropBatch batch;
  const std::vector<Isometry3d> candidates = {Isometry3d::Identity(),
                                              Candidate({0.01, 0.0, 0.0}, 0.05, {0, 0, 1})};
  cropper.Crop(scene, candidates, &batch);
  for (int c = 0; c < 2; ++c) {
    ASSERT_EQ(batch.num_points[c], 1000);
    // farthest-point spacing: 10 x 20 cm / 1000 points -> ~4.5 mm between neighbours
    EXPECT_GT(MinPairwiseDistance(batch, c), 0.003) << "crop " << c;
    for (int i = 0; i < 1000; ++i) {
      const Vector3f p = CropPoint(batch, c, i);
      EXPECT_LE(std::abs(p.x()), 0.05f + 1e-6f);
      EXPECT_LE(std::abs(p.y()), 0.10f + 1e-6f);
    }
  }
  // a random subset of the same size is much less even
  std::mt19937_64 rng(3);
  std::vector<Vector3f> shuffled = scene;
  std::shuffle(shuffled.begin(), shuffled.end(), rng);
  double random_min = std::numeric_limits<double>::infinity();
  for (int i = 0; i < 1000; ++i) {
    for (int j = i + 1; j < 1000; ++j) {
      random_min = std::min(random_min, static_cast<double>((shuffled[i] - shuffled[j]).norm()));
    }
  }
  EXPECT_LT(random_min, 0.001);
}

TEST(GraspCropTest, DeterministicAndReusesItsBuffers) {
  const std::vector<Vector3f> scene = DensePlane();
  GraspCropper cropper;
  CropBatch a, b;
  const std::vector<Isometry3d> candidates = {Isometry3d::Identity(),
                                              Candidate({0.0, 0.02, 0.0}, 0.1, {1, 0, 0})};
  cropper.Crop(scene, candidates, &a);
  const float* buffer = a.points_grasp.data();
  cropper.Crop(scene, candidates, &a);
  EXPECT_EQ(a.points_grasp.data(), buffer) << "the batch is reused in place";
  GraspCropper other;
  other.Crop(scene, candidates, &b);
  EXPECT_EQ(a.points_grasp, b.points_grasp);
  EXPECT_EQ(a.num_points, b.num_points);
}

TEST(GraspCropTest, BoundsTheWorkOnHugeScenes) {
  std::vector<Vector3f> scene;
  for (double x = -0.049; x <= 0.049; x += 0.001) {
    for (double y = -0.099; y <= 0.099; y += 0.001) {
      scene.emplace_back(static_cast<float>(x), static_cast<float>(y), 0.0f);
    }
  }
  GraspCropper cropper;
  CropBatch batch;
  const std::vector<Isometry3d> candidates = {Isometry3d::Identity()};
  const CropStats stats = cropper.Crop(scene, candidates, &batch);
  EXPECT_EQ(stats.num_union, static_cast<int>(scene.size()));
  EXPECT_EQ(stats.num_used, 4000);
  EXPECT_EQ(batch.num_points[0], 1000);
}

TEST(GraspCropTest, ManyCandidatesEachGetTheirOwnPoints) {
  // 70 candidates (two membership words), each 1 m apart with one point at its origin
  std::vector<Isometry3d> candidates;
  std::vector<Vector3f> scene;
  for (int n = 0; n < 70; ++n) {
    candidates.push_back(Candidate({n * 1.0, 0.0, 0.0}, 0.0, {0, 0, 1}));
    scene.push_back(ToBase(candidates.back(), {0.001 * (n % 7), 0.0, 0.0}));
  }
  GraspCropper cropper;
  CropBatch batch;
  cropper.Crop(scene, candidates, &batch);
  ASSERT_EQ(batch.num_crops, 70);
  for (int n = 0; n < 70; ++n) {
    ASSERT_EQ(batch.num_points[n], 1) << "candidate " << n;
    EXPECT_NEAR(CropPoint(batch, n, 0).x(), 0.001 * (n % 7), 1e-5) << "candidate " << n;
  }
}

TEST(GraspCropTest, BoundsContainEveryRotatedBox) {
  const std::vector<Isometry3d> candidates = {Candidate({0.3, 0.0, 0.1}, 0.8, {1, 1, 0}),
                                              Candidate({0.35, 0.05, 0.1}, -0.4, {0, 1, 1})};
  const GraspCropConfig config;
  const Eigen::AlignedBox3d bounds = CropBoxesBounds(config, candidates);
  for (const Isometry3d& T : candidates) {
    for (const double x : {-0.05, 0.05}) {
      for (const double y : {-0.1, 0.1}) {
        for (const double z : {-0.1, 0.03}) {
          EXPECT_TRUE(bounds.contains(T * Vector3d(x, y, z)));
        }
      }
    }
  }
  EXPECT_THROW(CropBoxesBounds(config, {}), std::invalid_argument);
}

TEST(GraspCropTest, GripperPointsLieOnTheHandsSurfaces) {
  const PandaHandGeometry hand;
  const std::vector<float> points = PandaGripperSurfacePoints(256, hand);
  ASSERT_EQ(points.size(), 256u * 3);
  EXPECT_EQ(PandaGripperSurfacePoints(256, hand), points) << "deterministic";
  int left = 0, right = 0, palm = 0;
  const auto on_box_surface = [](const Vector3d& p, const Vector3d& lo, const Vector3d& hi) {
    const bool within = (p.array() >= lo.array() - 1e-6).all() && (p.array() <= hi.array() + 1e-6).all();
    const double face = std::min((p - lo).cwiseAbs().minCoeff(), (hi - p).cwiseAbs().minCoeff());
    return within && face < 1e-6;
  };
  for (std::size_t i = 0; i < 256; ++i) {
    const Vector3d p(points[3 * i], points[3 * i + 1], points[3 * i + 2]);
    if (on_box_surface(p, {-0.01, 0.04, -0.045}, {0.01, 0.05, 0.005})) {
      ++left;
    } else if (on_box_surface(p, {-0.01, -0.05, -0.045}, {0.01, -0.04, 0.005})) {
      ++right;
    } else if (on_box_surface(p, {-0.0325, -0.065, -0.065}, {0.0325, 0.065, -0.045})) {
      ++palm;
    } else {
      ADD_FAILURE() << "point " << i << " on no surface: " << p.transpose();
    }
  }
  EXPECT_EQ(left, right);
  EXPECT_GT(left, 20);
  EXPECT_GT(palm, left);
  // a narrower opening moves the fingers' inner faces
  PandaHandGeometry closed = hand;
  closed.opening_half_width_m = 0.02;
  const std::vector<float> narrow = PandaGripperSurfacePoints(64, closed);
  float min_abs_y = 1.f;
  for (std::size_t i = 0; i < 64; ++i) {
    if (narrow[3 * i + 2] > -0.045f + 1e-4f) min_abs_y = std::min(min_abs_y, std::abs(narrow[3 * i + 1]));
  }
  EXPECT_NEAR(min_abs_y, 0.02f, 1e-6f);
  EXPECT_TRUE(PandaGripperSurfacePoints(0).empty());
  EXPECT_THROW(PandaGripperSurfacePoints(-1), std::invalid_argument);
}

TEST(GraspCropTest, HandCollisionDepthCoversTheFingerColumnsAndThePalm) {
  const PandaHandGeometry hand;  // fingers at |y| in [0.04, 0.05], |x| <= 0.01, tips z = 0.005
  // between the fingers, in front of the palm: free
  EXPECT_EQ(HandCollisionDepth(hand, 0.0, 0.0, 0.0), 0.0);
  EXPECT_EQ(HandCollisionDepth(hand, 0.0, 0.039, -0.02), 0.0);
  // beyond the tips and beside the fingers: free
  EXPECT_EQ(HandCollisionDepth(hand, 0.0, 0.045, 0.006), 0.0);
  EXPECT_EQ(HandCollisionDepth(hand, 0.011, 0.045, -0.02), 0.0);
  // inside a finger: the distance to its nearest side (here 2 mm to the inner face)
  EXPECT_NEAR(HandCollisionDepth(hand, 0.0, -0.042, -0.02), 0.002, 1e-12);
  EXPECT_NEAR(HandCollisionDepth(hand, 0.0, 0.045, 0.004), 0.001, 1e-12);  // 1 mm from the tip
  // the column a finger sweeps, behind its base, lies in the palm too: the deeper depth counts
  // (finger 5 mm, palm 2 cm to its side at |y| = 0.065)
  EXPECT_NEAR(HandCollisionDepth(hand, 0.0, 0.045, -0.08), 0.02, 1e-12);
  // the palm, between the fingers: 5 mm behind its front face
  EXPECT_NEAR(HandCollisionDepth(hand, 0.0, 0.0, -0.05), 0.005, 1e-12);
}

TEST(GraspCropTest, InvalidConfigAndMisuseThrow) {
  GraspCropConfig config;
  config.box_z_max_m = -0.2;
  EXPECT_THROW(GraspCropper{config}, std::invalid_argument);
  GraspCropper cropper;
  CropBatch batch;
  const std::vector<Vector3f> scene;
  EXPECT_THROW(cropper.Crop(scene, {}, &batch), std::invalid_argument);
  const std::vector<Isometry3d> candidates = {Isometry3d::Identity()};
  EXPECT_THROW(cropper.Crop(scene, candidates, nullptr), std::invalid_argument);
  cropper.Crop(scene, candidates, &batch);
  EXPECT_EQ(batch.num_points[0], 0);
}

}  // namespace
}  // namespace vfas::core
