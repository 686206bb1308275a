// Benchmarks of the learned grasp evaluator (core/learned/): batched inference at the tracker's
// nominal size (17 candidates × k = 3 noisy copies = 51 crops of 1000 points) and at its 3×
// region cap (49 × 3 = 147), each crop with the 256 gripper points, on the tests' synthetic
// tabletop scene; the grouping (farthest-point sampling and ball query) alone; and the geometric
// evaluator on the same crops. The shipped weights are used when present (else a randomly
// initialised network of the same architecture: the same arithmetic); "full" (the 6-DOF GraspNet
// layout) always runs randomly initialised, for its speed. Counters: crops, GFLOP per batch
// (the network's layers; grouping not counted) and the GFLOP/s that makes. "CPU" is the
// process's (all threads): on a loaded machine real time exceeds CPU / threads.

#include <algorithm>
#include <filesystem>
#include <memory>
#include <string>
#include <unistd.h>
#include <vector>

#include <benchmark/benchmark.h>
#include <torch/torch.h>

#include "core/geometric_evaluator.h"
#include "core/grasp_crop.h"
#include "core/grasp_sampler.h"
#include "core/grasp_scoring.h"
#include "core/learned/learned_evaluator.h"
#include "core/learned/pointnet_model.h"
#include "core/vfas_tracker.h"
#include "tests/core/synthetic_scene.h"

namespace vfas::core::learned {
namespace {

using Eigen::Isometry3d;
using synthetic::TabletopScene;

/// The noisy crops the tracker hands its evaluator: the candidates at `scale` around the
/// scene's best grasp, cropped from the pre-grasp view, k = 3 copies each, gripper points in.
struct CropFixture {
  TabletopScene scene;
  CropBatch crops;
  GraspScorer scorer{GraspScoringConfig{}, 5};
  CropBatch batch;
  const CropBatch* copies = nullptr;

  explicit CropFixture(double scale) {
    const RgbdFrame frame = scene.Render(TabletopScene::CameraAtPreGrasp(scene.T_base_best), 0.0, 0.0005);
    GraspSamplerConfig config;
    config.nominal_draws = DrawsAtScale(config.nominal_draws, scale);
    config.translation_range_m *= scale;
    config.pitch_range_rad *= scale;
    config.yaw_range_rad *= scale;
    GraspSampler sampler(config, 3);
    std::vector<Isometry3d> candidates;
    sampler.Sample(scene.T_base_best, &candidates);
    std::vector<Eigen::Vector3f> cloud;
    BackProjectInBounds(frame, CropBoxesBounds(GraspCropConfig{}, candidates),
                        VfasTrackerConfig{}.max_depth_samples, &cloud);
    GraspCropper cropper;
    cropper.Crop(cloud, candidates, &crops);
    crops.gripper_points_grasp = PandaGripperSurfacePoints(VfasTrackerConfig{}.gripper_points);
    const CropBatch& noisy = scorer.MakeNoisyCopies(crops);
    // the scorer drops empty crops (many at the 3x region on this one-box scene): refill the
    // batch to 3 copies per candidate by cycling the non-empty ones, so that the batch has the
    // size the tracker's would on a scene that fills the region
    const int wanted = 3 * static_cast<int>(candidates.size());
    batch.Resize(wanted, noisy.points_per_crop);
    batch.gripper_points_grasp = noisy.gripper_points_grasp;
    for (int c = 0; c < wanted; ++c) {
      const int src = c % noisy.num_crops;
      std::copy(noisy.crop(src).begin(), noisy.crop(src).end(), batch.mutable_crop(c).begin());
      batch.num_points[c] = noisy.num_points[src];
      batch.num_closing_points[c] = noisy.num_closing_points[src];
    }
    copies = &batch;
  }
};

/// A weights file of `arch`: the shipped one for "small" when present, else a fresh network.
std::filesystem::path ModelPath(const std::string& arch, std::string* source) {
  if (arch == "small" && std::filesystem::exists(DefaultEvaluatorWeightsPath())) {
    *source = "shipped";
    return DefaultEvaluatorWeightsPath();
  }
  *source = "random";
  const std::filesystem::path path =
      std::filesystem::temp_directory_path() / ("vfas_bench_evaluator_" + arch + "_" + std::to_string(::getpid()) + ".pt");
  if (!std::filesystem::exists(path)) {
    torch::manual_seed(1);
    EvaluatorModelInfo info;
    info.config = PointNetEvaluatorConfig::FromName(arch);
    PointNetEvaluatorNet net(info.config);
    net->eval();
    SaveEvaluatorModel(path, *net, info);
  }
  return path;
}

void LearnedBenchmark(benchmark::State& state, const std::string& arch, double scale) {
  const CropFixture f(scale);
  std::string source;
  const std::filesystem::path path = ModelPath(arch, &source);
  LearnedEvaluator evaluator(path, 2);
  if (source == "random") std::filesystem::remove(path);
  std::vector<float> quality(f.copies->num_crops);
  evaluator.Evaluate(*f.copies, quality);  // grow the buffers once
  for (auto _ : state) {
    evaluator.Evaluate(*f.copies, quality);
    benchmark::DoNotOptimize(quality.data());
  }
  const double flops = evaluator.info().config.FlopsPerCrop() * f.copies->num_crops;
  state.counters["crops"] = f.copies->num_crops;
  state.counters["GFLOP_per_batch"] = flops / 1e9;
  state.counters["GFLOP/s"] = benchmark::Counter(flops / 1e9, benchmark::Counter::kIsIterationInvariantRate);
  state.counters["threads"] = torch::get_num_threads();
  state.SetLabel(arch + " (" + source + " weights)");
}

void BM_LearnedEvaluate_Nominal51Crops(benchmark::State& state) { LearnedBenchmark(state, "small", 1.0); }
BENCHMARK(BM_LearnedEvaluate_Nominal51Crops)->Unit(benchmark::kMillisecond)->MeasureProcessCPUTime()->UseRealTime();

void BM_LearnedEvaluate_Region3x147Crops(benchmark::State& state) { LearnedBenchmark(state, "small", 3.0); }
BENCHMARK(BM_LearnedEvaluate_Region3x147Crops)->Unit(benchmark::kMillisecond)->MeasureProcessCPUTime()->UseRealTime();

void BM_LearnedEvaluateFull_Nominal51Crops(benchmark::State& state) { LearnedBenchmark(state, "full", 1.0); }
BENCHMARK(BM_LearnedEvaluateFull_Nominal51Crops)->Unit(benchmark::kMillisecond)->MeasureProcessCPUTime()->UseRealTime();

void BM_LearnedEvaluateFull_Region3x147Crops(benchmark::State& state) { LearnedBenchmark(state, "full", 3.0); }
BENCHMARK(BM_LearnedEvaluateFull_Region3x147Crops)->Unit(benchmark::kMillisecond)->MeasureProcessCPUTime()->UseRealTime();

void BM_LearnedGrouping_Nominal51Crops(benchmark::State& state) {
  // the sampling and grouping alone (part of every Evaluate above)
  const CropFixture f(1.0);
  torch::set_num_threads(2);
  const PointNetEvaluatorConfig config = PointNetEvaluatorConfig::Small();
  GroupedBatch batch;
  const CropBatch& c = *f.copies;
  const auto group = [&] {
    batch.Group(config, c.points_grasp, c.points_per_crop, std::span<const int>(c.num_points.data(), c.num_crops),
                c.gripper_points_grasp);
  };
  group();
  for (auto _ : state) {
    group();
    benchmark::DoNotOptimize(batch.sa1_input().data_ptr<float>());
  }
  state.counters["crops"] = c.num_crops;
}
BENCHMARK(BM_LearnedGrouping_Nominal51Crops)->Unit(benchmark::kMillisecond)->MeasureProcessCPUTime()->UseRealTime();

void BM_GeometricEvaluate_Nominal51Crops(benchmark::State& state) {
  const CropFixture f(1.0);
  GeometricEvaluator evaluator;
  std::vector<float> quality(f.copies->num_crops);
  for (auto _ : state) {
    evaluator.Evaluate(*f.copies, quality);
    benchmark::DoNotOptimize(quality.data());
  }
  state.counters["crops"] = f.copies->num_crops;
}
BENCHMARK(BM_GeometricEvaluate_Nominal51Crops)->Unit(benchmark::kMillisecond)->MeasureProcessCPUTime()->UseRealTime();

}  // namespace
}  // namespace vfas::core::learned

BENCHMARK_MAIN();
