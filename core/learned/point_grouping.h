#pragma once

/// @file
/// The sampling and grouping of the evaluator's PointNet++ levels, on raw buffers (torch-free,
/// so that training and inference share them and tests reach them directly): farthest-point
/// sampling, ball query, and GroupCrop(), which turns one crop into the inputs of the network's
/// layers (core/learned/pointnet_config.h says what each level sees).
///
/// Clouds are structure-of-arrays buffers padded to a multiple of kGroupingLanes; the kernels
/// run kGroupingLanes points at a time (AVX2 when the CPU has it).

#include <cstdint>
#include <span>
#include <vector>

#include "core/learned/pointnet_config.h"

namespace vfas::core::learned {

/// SIMD width of the kernels; clouds are padded to a multiple of it.
inline constexpr int kGroupingLanes = 8;

/// `n` rounded up to a multiple of kGroupingLanes.
constexpr int PaddedCount(int n) { return (n + kGroupingLanes - 1) / kGroupingLanes * kGroupingLanes; }

/// A cloud in structure-of-arrays form: coordinates in m, `feature` 0 scene / 1 gripper.
/// Rows past size() up to the padded capacity are padding (far away, never selected).
struct PointCloudSoA {
  std::vector<float> x, y, z, feature;
  int size() const { return size_; }
  /// Sets the size to n and writes padding rows up to PaddedCount(n); keeps rows < n (when the
  /// capacity suffices, no allocation).
  void Resize(int n);

 private:
  int size_ = 0;
};

/// (cloud) -> m indices: farthest-point sampling starting at point 0. Each next index is the
/// point farthest from all taken before (ties: the lowest index). When m > n the n distinct
/// points are followed by repeats of them in order.
/// @pre 1 <= cloud.size(); out.size() == m; min_d2.size() >= PaddedCount(cloud.size())
void FarthestPointSample(const PointCloudSoA& cloud, std::span<int> out, std::span<float> min_d2);

/// (cloud, centres) -> neighbours: for each centre j the first k points of `cloud` (in index
/// order) within `radius_m` (strictly), written to out[j · k …]; when fewer than k are found the
/// first found is repeated; a centre with none gets its nearest point, repeated.
/// @pre out.size() == centres.size() · k; k >= 1; cloud.size() >= 1
void BallQuery(const PointCloudSoA& cloud, const PointCloudSoA& centres, float radius_m, int k,
               std::span<int> out);

/// Scratch of GroupCrop for one crop at a time (one per thread); sized on first use.
struct CropGroupingScratch {
  PointCloudSoA points;        // the crop's scene points then the gripper points
  PointCloudSoA centres1;      // level-1 centres
  PointCloudSoA centres2;      // level-2 centres
  std::vector<float> min_d2;   // farthest-point sampling distances
  std::vector<int> fps1, fps2; // sampled indices
  std::vector<int> ball1, ball2;
};

/// Where GroupCrop writes one crop's layer inputs (row-major, float32). Sizes with the config's
/// S1, K1, S2, K2 and C1 = sa1.mlp.back():
/// - sa1_input: [S1 · K1 × 4]: ((p − c) / r1, feature) of every grouped point.
/// - sa2_input: [S2 · K2 × (3 + C1)]: only columns 0–2 are written, ((c1 − c2) / r2); the
///   level-1 features of the grouped centre go in the other columns (the network's job).
/// - sa2_index: [S2 · K2]: which level-1 centre (index_offset + 0 … S1 − 1) each row groups.
/// - global_input: [S2 × (3 + C2)]: only columns 0–2 are written, c2 / kGlobalCoordinateScaleM.
struct CropGroupingOutput {
  float* sa1_input = nullptr;
  float* sa2_input = nullptr;
  std::int64_t* sa2_index = nullptr;
  std::int64_t index_offset = 0;
  float* global_input = nullptr;
  int global_row_stride = 0;  ///< floats per global_input row (3 + C2)
};

/// (scene crop, gripper points) -> the crop's layer inputs. `scene_xyz` holds num_scene x y z
/// triples and `gripper_xyz` num_gripper triples, both in the grasp frame, m. A crop without any
/// point (num_scene + num_gripper == 0) is grouped as one point at the origin with feature 0.
void GroupCrop(const PointNetEvaluatorConfig& config, std::span<const float> scene_xyz, int num_scene,
               std::span<const float> gripper_xyz, int num_gripper, CropGroupingScratch* scratch,
               const CropGroupingOutput& out);

}  // namespace vfas::core::learned
