#include "core/learned/point_grouping.h"

#include <algorithm>
#include <cstring>
#include <limits>
#include <sstream>
#include <stdexcept>

namespace vfas::core::learned {
namespace {

// GCC vector extensions: kGroupingLanes floats (one AVX register, two SSE ones).
using Vf = float __attribute__((vector_size(4 * kGroupingLanes)));
using Vi = int __attribute__((vector_size(4 * kGroupingLanes)));

// padding rows sit this far away (their squared distances stay finite in float)
constexpr float kFarAway = 1e15f;

// (by reference: vector arguments by value would depend on the -m flags of the ABI)
inline void Load(const float* p, Vf& v) { std::memcpy(&v, p, sizeof(v)); }
inline void Store(float* p, const Vf& v) { std::memcpy(p, &v, sizeof(v)); }

void Check(bool ok, const char* what) {
  if (!ok) throw std::invalid_argument(what);
}

}  // namespace

void PointCloudSoA::Resize(int n) {
  const int padded = PaddedCount(n);
  if (static_cast<int>(x.size()) < padded) {
    x.resize(padded);
    y.resize(padded);
    z.resize(padded);
    feature.resize(padded);
  }
  for (int i = n; i < padded; ++i) {
    x[i] = y[i] = z[i] = kFarAway;
    feature[i] = 0.0f;
  }
  size_ = n;
}

__attribute__((target_clones("avx2", "default")))
void FarthestPointSample(const PointCloudSoA& cloud, std::span<int> out, std::span<float> min_d2) {
  const int n = cloud.size();
  const int m = static_cast<int>(out.size());
  const int padded = PaddedCount(n);
  Check(n >= 1, "FarthestPointSample: empty cloud");
  Check(static_cast<int>(min_d2.size()) >= padded, "FarthestPointSample: min_d2 too small");
  if (m == 0) return;
  float* md = min_d2.data();
  for (int i = 0; i < n; ++i) md[i] = std::numeric_limits<float>::max();
  for (int i = n; i < padded; ++i) md[i] = -1.0f;  // never the farthest
  const float* x = cloud.x.data();
  const float* y = cloud.y.data();
  const float* z = cloud.z.data();
  Vi lane_index;
  for (int l = 0; l < kGroupingLanes; ++l) lane_index[l] = l;
  int last = 0;
  out[0] = 0;
  int taken = 1;
  for (; taken < m && taken < n; ++taken) {
    const Vf px = Vf{} + x[last], py = Vf{} + y[last], pz = Vf{} + z[last];
    Vf best = Vf{} - 2.0f;
    Vi best_index{};
    Vi index = lane_index;
    for (int i = 0; i < padded; i += kGroupingLanes) {
      Vf vx, vy, vz, old;
      Load(x + i, vx);
      Load(y + i, vy);
      Load(z + i, vz);
      Load(md + i, old);
      const Vf dx = vx - px, dy = vy - py, dz = vz - pz;
      const Vf d = dx * dx + dy * dy + dz * dz;
      const Vf nearest = d < old ? d : old;
      Store(md + i, nearest);
      const Vi farther = nearest > best;
      best = farther ? nearest : best;
      best_index = farther ? index : best_index;
      index += kGroupingLanes;
    }
    // across lanes: the largest distance, the lowest index among equals
    float b = best[0];
    int bi = best_index[0];
    for (int l = 1; l < kGroupingLanes; ++l) {
      if (best[l] > b || (best[l] == b && best_index[l] < bi)) {
        b = best[l];
        bi = best_index[l];
      }
    }
    out[taken] = bi;
    last = bi;
  }
  for (; taken < m; ++taken) out[taken] = out[taken - n];
}

__attribute__((target_clones("avx2", "default")))
void BallQuery(const PointCloudSoA& cloud, const PointCloudSoA& centres, float radius_m, int k,
               std::span<int> out) {
  const int n = cloud.size();
  const int m = centres.size();
  Check(n >= 1, "BallQuery: empty cloud");
  Check(k >= 1, "BallQuery: k must be >= 1");
  Check(out.size() == static_cast<std::size_t>(m) * k, "BallQuery: out must hold centres × k");
  const int padded = PaddedCount(n);
  const float* x = cloud.x.data();
  const float* y = cloud.y.data();
  const float* z = cloud.z.data();
  const Vf r2 = Vf{} + radius_m * radius_m;
  for (int j = 0; j < m; ++j) {
    int* row = out.data() + static_cast<std::size_t>(j) * k;
    const float cx = centres.x[j], cy = centres.y[j], cz = centres.z[j];
    const Vf px = Vf{} + cx, py = Vf{} + cy, pz = Vf{} + cz;
    int found = 0;
    for (int i = 0; i < padded && found < k; i += kGroupingLanes) {
      Vf vx, vy, vz;
      Load(x + i, vx);
      Load(y + i, vy);
      Load(z + i, vz);
      const Vf dx = vx - px, dy = vy - py, dz = vz - pz;
      const Vi inside = (dx * dx + dy * dy + dz * dz) < r2;
      unsigned mask = 0;
      for (int l = 0; l < kGroupingLanes; ++l) mask |= static_cast<unsigned>(inside[l] & 1) << l;
      for (; mask != 0 && found < k; mask &= mask - 1) row[found++] = i + __builtin_ctz(mask);
    }
    if (found == 0) {  // no point in the ball: the nearest one
      float best = std::numeric_limits<float>::max();
      for (int i = 0; i < n; ++i) {
        const float dx = x[i] - cx, dy = y[i] - cy, dz = z[i] - cz;
        const float d = dx * dx + dy * dy + dz * dz;
        if (d < best) {
          best = d;
          row[0] = i;
        }
      }
      found = 1;
    }
    for (int c = found; c < k; ++c) row[c] = row[0];
  }
}

void GroupCrop(const PointNetEvaluatorConfig& config, std::span<const float> scene_xyz, int num_scene,
               std::span<const float> gripper_xyz, int num_gripper, CropGroupingScratch* scratch,
               const CropGroupingOutput& out) {
  if (num_scene < 0 || num_gripper < 0 ||
      scene_xyz.size() < static_cast<std::size_t>(num_scene) * 3 ||
      gripper_xyz.size() < static_cast<std::size_t>(num_gripper) * 3) {
    std::ostringstream s;
    s << "GroupCrop: " << num_scene << " scene and " << num_gripper << " gripper points need "
      << 3 * static_cast<long>(num_scene) << " and " << 3 * static_cast<long>(num_gripper)
      << " floats, got " << scene_xyz.size() << " and " << gripper_xyz.size();
    throw std::invalid_argument(s.str());
  }
  const SetAbstractionConfig& sa1 = config.sa1;
  const SetAbstractionConfig& sa2 = config.sa2;
  CropGroupingScratch& w = *scratch;

  // (scene, gripper) -> one structure-of-arrays cloud with the 0/1 feature
  const int n = std::max(1, num_scene + num_gripper);
  w.points.Resize(n);
  for (int i = 0; i < num_scene; ++i) {
    w.points.x[i] = scene_xyz[3 * i];
    w.points.y[i] = scene_xyz[3 * i + 1];
    w.points.z[i] = scene_xyz[3 * i + 2];
    w.points.feature[i] = 0.0f;
  }
  for (int i = 0; i < num_gripper; ++i) {
    w.points.x[num_scene + i] = gripper_xyz[3 * i];
    w.points.y[num_scene + i] = gripper_xyz[3 * i + 1];
    w.points.z[num_scene + i] = gripper_xyz[3 * i + 2];
    w.points.feature[num_scene + i] = 1.0f;
  }
  if (num_scene + num_gripper == 0) w.points.x[0] = w.points.y[0] = w.points.z[0] = 0.0f;

  // level 1: centres, neighbourhoods, ((p - c) / r1, feature)
  w.min_d2.resize(std::max(PaddedCount(n), PaddedCount(sa1.centres)));
  w.fps1.resize(sa1.centres);
  FarthestPointSample(w.points, w.fps1, w.min_d2);
  w.centres1.Resize(sa1.centres);
  for (int s = 0; s < sa1.centres; ++s) {
    w.centres1.x[s] = w.points.x[w.fps1[s]];
    w.centres1.y[s] = w.points.y[w.fps1[s]];
    w.centres1.z[s] = w.points.z[w.fps1[s]];
  }
  w.ball1.resize(static_cast<std::size_t>(sa1.centres) * sa1.neighbours);
  BallQuery(w.points, w.centres1, static_cast<float>(sa1.radius_m), sa1.neighbours, w.ball1);
  const float inv_r1 = static_cast<float>(1.0 / sa1.radius_m);
  for (int s = 0; s < sa1.centres; ++s) {
    const float cx = w.centres1.x[s], cy = w.centres1.y[s], cz = w.centres1.z[s];
    for (int k = 0; k < sa1.neighbours; ++k) {
      const int p = w.ball1[static_cast<std::size_t>(s) * sa1.neighbours + k];
      float* row = out.sa1_input + (static_cast<std::size_t>(s) * sa1.neighbours + k) * 4;
      row[0] = (w.points.x[p] - cx) * inv_r1;
      row[1] = (w.points.y[p] - cy) * inv_r1;
      row[2] = (w.points.z[p] - cz) * inv_r1;
      row[3] = w.points.feature[p];
    }
  }

  // level 2: centres among level 1's, neighbourhoods among level 1's, (c1 - c2) / r2
  w.fps2.resize(sa2.centres);
  FarthestPointSample(w.centres1, w.fps2, w.min_d2);
  w.centres2.Resize(sa2.centres);
  for (int s = 0; s < sa2.centres; ++s) {
    w.centres2.x[s] = w.centres1.x[w.fps2[s]];
    w.centres2.y[s] = w.centres1.y[w.fps2[s]];
    w.centres2.z[s] = w.centres1.z[w.fps2[s]];
  }
  w.ball2.resize(static_cast<std::size_t>(sa2.centres) * sa2.neighbours);
  BallQuery(w.centres1, w.centres2, static_cast<float>(sa2.radius_m), sa2.neighbours, w.ball2);
  const float inv_r2 = static_cast<float>(1.0 / sa2.radius_m);
  const std::size_t sa2_stride = 3 + static_cast<std::size_t>(sa1.mlp.back());
  for (int s = 0; s < sa2.centres; ++s) {
    const float cx = w.centres2.x[s], cy = w.centres2.y[s], cz = w.centres2.z[s];
    for (int k = 0; k < sa2.neighbours; ++k) {
      const std::size_t r = static_cast<std::size_t>(s) * sa2.neighbours + k;
      const int c = w.ball2[r];
      float* row = out.sa2_input + r * sa2_stride;
      row[0] = (w.centres1.x[c] - cx) * inv_r2;
      row[1] = (w.centres1.y[c] - cy) * inv_r2;
      row[2] = (w.centres1.z[c] - cz) * inv_r2;
      out.sa2_index[r] = out.index_offset + c;
    }
  }

  // global: absolute level-2 centres
  const float inv_g = static_cast<float>(1.0 / kGlobalCoordinateScaleM);
  for (int s = 0; s < sa2.centres; ++s) {
    float* row = out.global_input + static_cast<std::size_t>(s) * out.global_row_stride;
    row[0] = w.centres2.x[s] * inv_g;
    row[1] = w.centres2.y[s] * inv_g;
    row[2] = w.centres2.z[s] * inv_g;
  }
}

}  // namespace vfas::core::learned
