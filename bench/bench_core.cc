// Benchmarks of the VFAS tracker (core/): one full Step at the nominal size (17 candidates ×
// k = 3 noisy copies × 1000 points) with the geometric and with the shipped learned evaluator
// (wall time: the learned one runs on both cores), and each of its stages, on
// the tests' synthetic tabletop scene (a 4 × 5 × 6 cm box on a table, seen by the wrist camera
// from the pre-grasp). Stage counters are milliseconds per Step.

#include <memory>
#include <random>
#include <vector>

#include <benchmark/benchmark.h>

#include "core/geometric_evaluator.h"
#include "core/grasp_crop.h"
#include "core/grasp_sampler.h"
#include "core/grasp_scoring.h"
#include "core/learned/learned_evaluator.h"
#include "core/one_euro_filter.h"
#include "core/vfas_tracker.h"
#include "tests/core/synthetic_scene.h"

namespace vfas::core {
namespace {

using Eigen::Isometry3d;
using synthetic::TabletopScene;

/// The scene, its frame from the pre-grasp and the nominal candidates around the best grasp.
struct Fixture {
  TabletopScene scene;
  RgbdFrame frame = scene.Render(TabletopScene::CameraAtPreGrasp(scene.T_base_best), 0.0, 0.0005);
  std::vector<Isometry3d> candidates;
  std::vector<Eigen::Vector3f> cloud;

  explicit Fixture(double scale = 1.0) {
    GraspSamplerConfig config;
    config.nominal_draws = DrawsAtScale(config.nominal_draws, scale);
    config.translation_range_m *= scale;
    config.pitch_range_rad *= scale;
    config.yaw_range_rad *= scale;
    GraspSampler sampler(config, 3);
    sampler.Sample(scene.T_base_best, &candidates);
    BackProjectInBounds(frame, CropBoxesBounds(GraspCropConfig{}, candidates),
                        VfasTrackerConfig{}.max_depth_samples, &cloud);
  }
};

void StepBenchmark(benchmark::State& state, bool motion_compensation, double scale = 1.0, bool learned = false) {
  const Fixture f;
  // a second frame with the box 4 mm further (8 cm/s at 20 Hz), so that the motion field has
  // motion to measure: the steps alternate between the two
  TabletopScene moved = f.scene;
  moved.box.T_base_box.translation().y() += 0.004;
  const RgbdFrame frame_b =
      moved.Render(TabletopScene::CameraAtPreGrasp(f.scene.T_base_best), 0.0, 0.0005);
  GeometricEvaluator geometric;
  std::unique_ptr<GraspEvaluator> network;
  if (learned) network = std::make_unique<learned::LearnedEvaluator>(learned::DefaultEvaluatorWeightsPath());
  GraspEvaluator& evaluator = learned ? *network : static_cast<GraspEvaluator&>(geometric);
  VfasTrackerConfig config;
  config.motion_compensation = motion_compensation;
  config.adaptive_sampling = false;  // keep the region (and N) fixed at `scale`
  config.sampler.nominal_draws = DrawsAtScale(config.sampler.nominal_draws, scale);
  config.sampler.translation_range_m *= scale;
  config.sampler.pitch_range_rad *= scale;
  config.sampler.yaw_range_rad *= scale;
  VfasTracker tracker(config, evaluator);
  RgbdFrame frames[2] = {f.frame, frame_b};
  StepTimings sum;
  long steps = 0;
  for (auto _ : state) {
    RgbdFrame& frame = frames[steps % 2];
    frame.timestamp_s = 0.05 * static_cast<double>(steps);
    const VfasStepResult& r = tracker.Step(frame, f.scene.T_base_best);
    benchmark::DoNotOptimize(r.T_base_grasp);
    if (!r.valid()) state.SkipWithError("step not valid");
    sum.flow_ms += r.timings.flow_ms;
    sum.backproject_ms += r.timings.backproject_ms;
    sum.crop_ms += r.timings.crop_ms;
    sum.evaluate_ms += r.timings.evaluate_ms;
    sum.score_ms += r.timings.score_ms;
    ++steps;
  }
  const double n = static_cast<double>(steps);
  state.counters["flow_ms"] = sum.flow_ms / n;
  state.counters["backproject_ms"] = sum.backproject_ms / n;
  state.counters["crop_ms"] = sum.crop_ms / n;
  state.counters["evaluate_ms"] = sum.evaluate_ms / n;
  state.counters["score_ms"] = sum.score_ms / n;
}

void BM_TrackerStep_Nominal17x3x1000_Geometric(benchmark::State& state) {
  StepBenchmark(state, false);
}
BENCHMARK(BM_TrackerStep_Nominal17x3x1000_Geometric)->Unit(benchmark::kMillisecond);

void BM_TrackerStep_Nominal17x3x1000_Geometric_MotionField(benchmark::State& state) {
  StepBenchmark(state, true);
}
BENCHMARK(BM_TrackerStep_Nominal17x3x1000_Geometric_MotionField)->Unit(benchmark::kMillisecond);

void BM_TrackerStep_Largest49x3x1000_Geometric(benchmark::State& state) {
  // the region at its 3x cap: 48 draws in ±6 cm, ±15°
  StepBenchmark(state, false, 3.0);
}
BENCHMARK(BM_TrackerStep_Largest49x3x1000_Geometric)->Unit(benchmark::kMillisecond);

void BM_TrackerStep_Nominal17x3x1000_Learned_MotionField(benchmark::State& state) {
  StepBenchmark(state, true, 1.0, true);
}
BENCHMARK(BM_TrackerStep_Nominal17x3x1000_Learned_MotionField)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_TrackerStep_Largest49x3x1000_Learned_MotionField(benchmark::State& state) {
  StepBenchmark(state, true, 3.0, true);
}
BENCHMARK(BM_TrackerStep_Largest49x3x1000_Learned_MotionField)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_BackProjectInBounds_Nominal17(benchmark::State& state) {
  const Fixture f;
  const Eigen::AlignedBox3d bounds = CropBoxesBounds(GraspCropConfig{}, f.candidates);
  std::vector<Eigen::Vector3f> cloud;
  BoundedCloudStats stats;
  for (auto _ : state) {
    stats = BackProjectInBounds(f.frame, bounds, VfasTrackerConfig{}.max_depth_samples, &cloud);
    benchmark::DoNotOptimize(cloud.data());
  }
  state.counters["points"] = static_cast<double>(cloud.size());
  state.counters["stride"] = stats.stride;
}
BENCHMARK(BM_BackProjectInBounds_Nominal17)->Unit(benchmark::kMillisecond);

void BM_BackProjectToBase_FullFrame(benchmark::State& state) {
  // for comparison: every pixel of the 640 x 480 frame
  const Fixture f;
  for (auto _ : state) {
    const pcl::PointCloud<pcl::PointXYZRGB> cloud = BackProjectToBase(f.frame);
    benchmark::DoNotOptimize(cloud.data());
  }
}
BENCHMARK(BM_BackProjectToBase_FullFrame)->Unit(benchmark::kMillisecond);

void CropBenchmark(benchmark::State& state, double scale) {
  const Fixture f(scale);
  GraspCropper cropper;
  CropBatch crops;
  CropStats stats;
  for (auto _ : state) {
    stats = cropper.Crop(f.cloud, f.candidates, &crops);
    benchmark::DoNotOptimize(crops.points_grasp.data());
  }
  state.counters["candidates"] = static_cast<double>(f.candidates.size());
  state.counters["scene_points"] = stats.num_prefiltered;
  state.counters["union_points"] = stats.num_union;
}

void BM_CropCandidates_17x1000(benchmark::State& state) { CropBenchmark(state, 1.0); }
BENCHMARK(BM_CropCandidates_17x1000)->Unit(benchmark::kMillisecond);

void BM_CropCandidates_49x1000_Scale3(benchmark::State& state) { CropBenchmark(state, 3.0); }
BENCHMARK(BM_CropCandidates_49x1000_Scale3)->Unit(benchmark::kMillisecond);

/// Crops of the nominal candidates and their noisy copies.
struct CropFixture : Fixture {
  CropBatch crops;
  GraspScorer scorer{GraspScoringConfig{}, 5};
  CropFixture() {
    GraspCropper cropper;
    cropper.Crop(cloud, candidates, &crops);
  }
};

void BM_NoisyCopies_17x3x1000(benchmark::State& state) {
  CropFixture f;
  for (auto _ : state) {
    const CropBatch& copies = f.scorer.MakeNoisyCopies(f.crops);
    benchmark::DoNotOptimize(copies.points_grasp.data());
  }
}
BENCHMARK(BM_NoisyCopies_17x3x1000)->Unit(benchmark::kMillisecond);

void BM_GeometricEvaluate_51x1000(benchmark::State& state) {
  CropFixture f;
  const CropBatch& copies = f.scorer.MakeNoisyCopies(f.crops);
  GeometricEvaluator evaluator;
  std::vector<float> quality(copies.num_crops);
  for (auto _ : state) {
    evaluator.Evaluate(copies, quality);
    benchmark::DoNotOptimize(quality.data());
  }
  state.counters["crops"] = copies.num_crops;
}
BENCHMARK(BM_GeometricEvaluate_51x1000)->Unit(benchmark::kMillisecond);

void BM_ScoreCandidates_17(benchmark::State& state) {
  CropFixture f;
  const CropBatch& copies = f.scorer.MakeNoisyCopies(f.crops);
  std::vector<float> quality(copies.num_crops, 0.9f);
  std::vector<CandidateScore> scores(f.candidates.size());
  for (auto _ : state) {
    benchmark::DoNotOptimize(
        f.scorer.CalcScores(f.crops, quality, f.candidates, f.scene.T_base_best, scores));
  }
}
BENCHMARK(BM_ScoreCandidates_17)->Unit(benchmark::kMicrosecond);

void BM_PoseOneEuroFilter(benchmark::State& state) {
  PoseOneEuroFilter filter;
  std::mt19937_64 rng(1);
  std::normal_distribution<double> noise(0.0, 0.002);
  double t = 0.0;
  for (auto _ : state) {
    const Isometry3d T =
        synthetic::Pose({noise(rng), noise(rng), noise(rng)}, noise(rng), {1.0, 0.0, 0.0});
    t += 0.05;
    benchmark::DoNotOptimize(filter.Filter(T, t));
  }
}
BENCHMARK(BM_PoseOneEuroFilter)->Unit(benchmark::kMicrosecond);

}  // namespace
}  // namespace vfas::core

BENCHMARK_MAIN();
