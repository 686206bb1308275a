#pragma once

// Synthetic labelled grasps for the learned-evaluator tests: crops of one box in the grasp
// frame, labelled a success when the box fits between the open fingers (its extent along the
// closing axis y is below 6 cm, with the fingers' 8 cm opening) and sits between them (centred
// within 1.5 cm in x and y, reaching the finger region in z); points are spread over the faces
// that look towards the camera (−z) and the sides.

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <random>
#include <string>
#include <vector>

#include "core/grasp_dataset.h"
#include "core/learned/pointnet_config.h"

namespace vfas::core::learned::synthetic {

/// One box crop: `num_points` points (fewer when the box leaves the crop box).
inline GraspSample BoxSample(int object, std::mt19937_64* rng, int num_points) {
  std::uniform_real_distribution<double> u(0.0, 1.0);
  GraspSample s;
  s.object_index = object;
  const bool want_success = u(*rng) < 0.5;
  // box half-extents and centre in the grasp frame, m
  double hy = want_success ? 0.01 + 0.018 * u(*rng) : 0.034 + 0.03 * u(*rng);
  double cx = 0.012 * (2 * u(*rng) - 1), cy = 0.012 * (2 * u(*rng) - 1);
  if (want_success && u(*rng) < 0.3) {  // a narrow box pushed off-centre: a failure
    cy = (u(*rng) < 0.5 ? -1 : 1) * (0.03 + 0.02 * u(*rng));
  }
  const double hx = 0.01 + 0.03 * u(*rng);
  const double z_lo = -0.035 + 0.03 * u(*rng);  // the face the camera sees
  const double hz = 0.03 + 0.03 * u(*rng);
  s.success = hy < 0.03 && std::abs(cy) + hy < 0.035 && std::abs(cx) < 0.015;
  s.kind = s.success ? GraspSampleKind::kAntipodal : GraspSampleKind::kOffsetLateral;
  for (int i = 0; i < num_points; ++i) {
    // the -z face (60 %) and the ±y faces (40 %)
    double x = cx + hx * (2 * u(*rng) - 1), y, z;
    if (u(*rng) < 0.6) {
      y = cy + hy * (2 * u(*rng) - 1);
      z = z_lo;
    } else {
      y = cy + (u(*rng) < 0.5 ? -hy : hy);
      z = z_lo + 2 * hz * u(*rng);
    }
    if (std::abs(x) > 0.05 || std::abs(y) > 0.1 || z <= -0.1 || z >= 0.03) continue;
    s.points_grasp.insert(s.points_grasp.end(), {static_cast<float>(x), static_cast<float>(y), static_cast<float>(z)});
    if (std::abs(x) <= 0.0225 && std::abs(y) <= 0.05 && z > -0.04 && z < 0.01) ++s.num_closing_points;
  }
  return s;
}

/// A dataset folder with one shard of `samples` box crops over `objects` objects.
inline void WriteBoxDataset(const std::filesystem::path& dir, int samples, int objects, int points_per_crop,
                            std::uint64_t seed) {
  std::filesystem::create_directories(dir);
  std::vector<std::string> names;
  for (int o = 0; o < objects; ++o) names.push_back("box_" + std::to_string(o));
  GraspShardWriter writer(dir / "shard_0000.vgd", points_per_crop, names);
  std::mt19937_64 rng(seed);
  for (int i = 0; i < samples; ++i) writer.Add(BoxSample(i % objects, &rng, points_per_crop));
  writer.Close();
}

/// A network small enough for tests to train in seconds.
inline PointNetEvaluatorConfig TinyConfig() {
  PointNetEvaluatorConfig c;
  c.name = "tiny";
  c.sa1 = {48, 0.02, 8, {16, 32}};
  c.sa2 = {12, 0.04, 8, {32, 48}};
  c.global_mlp = {64};
  c.head_mlp = {32};
  c.head_dropout = 0.0;
  c.gripper_points = 32;
  return c;
}

}  // namespace vfas::core::learned::synthetic
