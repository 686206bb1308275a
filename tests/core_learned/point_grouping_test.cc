#include "core/learned/point_grouping.h"

#include <cmath>
#include <limits>
#include <random>
#include <vector>

#include <gtest/gtest.h>

namespace vfas::core::learned {
namespace {

PointCloudSoA RandomCloud(int n, std::mt19937* rng) {
  std::uniform_real_distribution<float> u(-0.05f, 0.05f);
  PointCloudSoA cloud;
  cloud.Resize(n);
  for (int i = 0; i < n; ++i) {
    cloud.x[i] = u(*rng);
    cloud.y[i] = u(*rng);
    cloud.z[i] = u(*rng);
  }
  return cloud;
}

float Dist2(const PointCloudSoA& c, int i, float x, float y, float z) {
  return (c.x[i] - x) * (c.x[i] - x) + (c.y[i] - y) * (c.y[i] - y) + (c.z[i] - z) * (c.z[i] - z);
}

// the textbook O(n m) farthest-point sampling, in scalar code
std::vector<int> ReferenceFps(const PointCloudSoA& c, int m) {
  const int n = c.size();
  std::vector<float> d(n, std::numeric_limits<float>::max());
  std::vector<int> out = {0};
  while (static_cast<int>(out.size()) < std::min(m, n)) {
    const int last = out.back();
    int best = 0;
    for (int i = 0; i < n; ++i) {
      d[i] = std::min(d[i], Dist2(c, i, c.x[last], c.y[last], c.z[last]));
      if (d[i] > d[best]) best = i;
    }
    out.push_back(best);
  }
  for (int j = n; j < m; ++j) out.push_back(out[j - n]);
  return out;
}

TEST(FarthestPointSampleTest, MatchesTheScalarReferenceForSizesOffTheLaneWidth) {
  std::mt19937 rng(3);
  for (int n : {1, 5, 8, 13, 100, 1256}) {
    const PointCloudSoA cloud = RandomCloud(n, &rng);
    for (int m : {1, 7, 32, 128}) {
      std::vector<int> out(m);
      std::vector<float> scratch(PaddedCount(n));
      FarthestPointSample(cloud, out, scratch);
      EXPECT_EQ(out, ReferenceFps(cloud, m)) << "n " << n << " m " << m;
    }
  }
}

TEST(BallQueryTest, TakesTheFirstPointsInsideTheRadiusAndRepeatsTheFirst) {
  std::mt19937 rng(4);
  const PointCloudSoA cloud = RandomCloud(301, &rng);
  PointCloudSoA centres;
  centres.Resize(20);
  for (int j = 0; j < 20; ++j) {
    centres.x[j] = cloud.x[j * 7];
    centres.y[j] = cloud.y[j * 7];
    centres.z[j] = cloud.z[j * 7];
  }
  // one centre far from every point: its nearest point, repeated
  centres.x[19] = 1.0f;
  const float r = 0.02f;
  const int k = 6;
  std::vector<int> out(20 * k);
  BallQuery(cloud, centres, r, k, out);
  for (int j = 0; j < 19; ++j) {
    std::vector<int> expected;
    for (int i = 0; i < cloud.size() && static_cast<int>(expected.size()) < k; ++i) {
      if (Dist2(cloud, i, centres.x[j], centres.y[j], centres.z[j]) < r * r) expected.push_back(i);
    }
    ASSERT_FALSE(expected.empty());
    while (static_cast<int>(expected.size()) < k) expected.push_back(expected[0]);
    EXPECT_EQ(std::vector<int>(out.begin() + j * k, out.begin() + (j + 1) * k), expected) << "centre " << j;
  }
  int nearest = 0;
  for (int i = 0; i < cloud.size(); ++i) {
    if (Dist2(cloud, i, 1.0f, centres.y[19], centres.z[19]) < Dist2(cloud, nearest, 1.0f, centres.y[19], centres.z[19])) {
      nearest = i;
    }
  }
  for (int c = 0; c < k; ++c) EXPECT_EQ(out[19 * k + c], nearest);
}

TEST(GroupCropTest, WritesNormalisedOffsetsFeaturesAndLevelIndices) {
  PointNetEvaluatorConfig config;
  config.sa1 = {16, 0.02, 4, {8}};
  config.sa2 = {4, 0.04, 3, {8}};
  config.global_mlp = {8};
  std::mt19937 rng(5);
  std::uniform_real_distribution<float> u(-0.03f, 0.03f);
  std::vector<float> scene(3 * 50), gripper(3 * 10);
  for (float& v : scene) v = u(rng);
  for (float& v : gripper) v = u(rng) + 0.2f;  // far from the scene: their own neighbourhoods
  const int c1 = 8, c2 = 8;
  std::vector<float> sa1(16 * 4 * 4), sa2(4 * 3 * (3 + c1), -7.0f), global(4 * (3 + c2), -7.0f);
  std::vector<std::int64_t> index(4 * 3);
  CropGroupingScratch scratch;
  CropGroupingOutput out{sa1.data(), sa2.data(), index.data(), 100, global.data(), 3 + c2};
  GroupCrop(config, scene, 50, gripper, 10, &scratch, out);
  int gripper_rows = 0;
  for (int row = 0; row < 16 * 4; ++row) {
    const float* v = &sa1[row * 4];
    EXPECT_LT(v[0] * v[0] + v[1] * v[1] + v[2] * v[2], 1.0f);  // inside the unit ball
    EXPECT_TRUE(v[3] == 0.0f || v[3] == 1.0f);
    gripper_rows += v[3] == 1.0f;
  }
  EXPECT_GT(gripper_rows, 0);  // FPS reaches the far gripper cluster
  for (std::int64_t i : index) {
    EXPECT_GE(i, 100);
    EXPECT_LT(i, 116);
  }
  for (int row = 0; row < 12; ++row) {
    EXPECT_EQ(sa2[row * (3 + c1) + 3], -7.0f);  // feature columns are left to the network
  }
  for (int s = 0; s < 4; ++s) {
    EXPECT_LE(std::abs(global[s * (3 + c2)]), 0.21f / kGlobalCoordinateScaleM + 1e-5f);
    EXPECT_EQ(global[s * (3 + c2) + 3], -7.0f);
  }
}

TEST(GroupCropTest, AnEmptyCropIsOnePointAtTheOrigin) {
  PointNetEvaluatorConfig config;
  std::vector<float> sa1(static_cast<std::size_t>(config.sa1.centres) * config.sa1.neighbours * 4, 9.0f);
  std::vector<float> sa2(static_cast<std::size_t>(config.sa2.centres) * config.sa2.neighbours *
                         (3 + config.sa1.mlp.back()));
  std::vector<std::int64_t> index(static_cast<std::size_t>(config.sa2.centres) * config.sa2.neighbours);
  std::vector<float> global(static_cast<std::size_t>(config.sa2.centres) * (3 + config.sa2.mlp.back()), 9.0f);
  CropGroupingScratch scratch;
  GroupCrop(config, {}, 0, {}, 0, &scratch,
            {sa1.data(), sa2.data(), index.data(), 0, global.data(), 3 + config.sa2.mlp.back()});
  for (float v : sa1) EXPECT_EQ(v, 0.0f);
  EXPECT_EQ(global[0], 0.0f);
}

TEST(GroupCropTest, RejectsCountsBeyondTheBuffers) {
  const PointNetEvaluatorConfig config;
  CropGroupingScratch scratch;
  std::vector<float> scene(3 * 4);
  EXPECT_THROW(GroupCrop(config, scene, 5, {}, 0, &scratch, {}), std::invalid_argument);
}

}  // namespace
}  // namespace vfas::core::learned
