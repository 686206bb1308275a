// Figures of the motion field: optical flow plus 3-D lifting and averaging between two 640 x 480
// wrist frames, for each flow method, around a seed 30 cm away (the usual case: the flow runs on
// a crop around the seed) and with a ball covering the whole image (the worst case).
// The goal: <= 10 ms per estimate on the project's 2-core machines.

#include <benchmark/benchmark.h>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "core/motion_field.h"

namespace {

using vfas::core::CameraIntrinsics;
using vfas::core::MotionEstimate;
using vfas::core::MotionField;
using vfas::core::MotionFieldConfig;
using vfas::core::RgbdFrame;

constexpr double kDepthM = 0.30;  // the textured wall's distance, metres

// Two frames of a fronto-parallel textured wall 30 cm away whose image moves by (8, 5) pixels
// between them (0.19 m/s sideways at 30 fps).
struct FramePair {
  RgbdFrame previous;
  RgbdFrame current;
};

FramePair MakeFramePair() {
  CameraIntrinsics k;
  k.width = 640;
  k.height = 480;
  k.fx = k.fy = 385.0;
  k.cx = 319.5;
  k.cy = 239.5;
  cv::RNG rng(42);
  cv::Mat noise(k.height, k.width, CV_8UC3);
  rng.fill(noise, cv::RNG::UNIFORM, 0, 256);
  cv::Mat texture;
  cv::GaussianBlur(noise, texture, cv::Size(0, 0), 1.5);
  cv::normalize(texture, texture, 0, 255, cv::NORM_MINMAX);
  const cv::Mat shift = (cv::Mat_<double>(2, 3) << 1, 0, 8.0, 0, 1, 5.0);
  FramePair pair;
  pair.previous.intrinsics = pair.current.intrinsics = k;
  pair.previous.color = texture;
  cv::warpAffine(texture, pair.current.color, shift, texture.size(), cv::INTER_LINEAR,
                 cv::BORDER_REFLECT);
  pair.previous.depth = cv::Mat(k.height, k.width, CV_32FC1, cv::Scalar(kDepthM));
  pair.current.depth = pair.previous.depth.clone();
  pair.previous.timestamp_s = 0.0;
  pair.current.timestamp_s = 1.0 / 30.0;
  return pair;
}

// Runs Estimate in a loop; `radius_m` sets the neighbourhood (0.04 m: a crop around the seed;
// 0.5 m: the whole image).
void RunMotionField(benchmark::State& state, MotionFieldConfig config, double radius_m) {
  const FramePair frames = MakeFramePair();
  config.radius_m = radius_m;
  MotionField field(config);
  const Eigen::Vector3d p_base_center(0.0, 0.0, kDepthM);  // the seed at the image centre
  MotionEstimate estimate;
  for (auto _ : state) {
    estimate = field.Estimate(frames.previous, frames.current, p_base_center);
    benchmark::DoNotOptimize(estimate);
  }
  if (!estimate.valid) state.SkipWithError("the estimate is not valid");
  state.counters["points"] = estimate.num_points;
  state.counters["vx_mps"] = estimate.v_base_mps.x();
  state.counters["vy_mps"] = estimate.v_base_mps.y();
}

MotionFieldConfig Dis(MotionFieldConfig::DisPreset preset) {
  MotionFieldConfig config;
  config.method = MotionFieldConfig::Method::kDis;
  config.dis_preset = preset;
  return config;
}

MotionFieldConfig Farneback() {
  MotionFieldConfig config;
  config.method = MotionFieldConfig::Method::kFarneback;
  return config;
}

void BM_MotionField_DIS_640x480(benchmark::State& state) {
  RunMotionField(state, Dis(MotionFieldConfig::DisPreset::kFast), 0.04);
}
BENCHMARK(BM_MotionField_DIS_640x480)->Unit(benchmark::kMillisecond);

void BM_MotionField_DISUltrafast_640x480(benchmark::State& state) {
  RunMotionField(state, Dis(MotionFieldConfig::DisPreset::kUltrafast), 0.04);
}
BENCHMARK(BM_MotionField_DISUltrafast_640x480)->Unit(benchmark::kMillisecond);

void BM_MotionField_DISMedium_640x480(benchmark::State& state) {
  RunMotionField(state, Dis(MotionFieldConfig::DisPreset::kMedium), 0.04);
}
BENCHMARK(BM_MotionField_DISMedium_640x480)->Unit(benchmark::kMillisecond);

void BM_MotionField_Farneback_640x480(benchmark::State& state) {
  RunMotionField(state, Farneback(), 0.04);
}
BENCHMARK(BM_MotionField_Farneback_640x480)->Unit(benchmark::kMillisecond);

void BM_MotionField_DIS_640x480_WholeImage(benchmark::State& state) {
  RunMotionField(state, Dis(MotionFieldConfig::DisPreset::kFast), 0.5);
}
BENCHMARK(BM_MotionField_DIS_640x480_WholeImage)->Unit(benchmark::kMillisecond);

void BM_MotionField_DISMedium_640x480_WholeImage(benchmark::State& state) {
  RunMotionField(state, Dis(MotionFieldConfig::DisPreset::kMedium), 0.5);
}
BENCHMARK(BM_MotionField_DISMedium_640x480_WholeImage)->Unit(benchmark::kMillisecond);

void BM_MotionField_Farneback_640x480_WholeImage(benchmark::State& state) {
  RunMotionField(state, Farneback(), 0.5);
}
BENCHMARK(BM_MotionField_Farneback_640x480_WholeImage)->Unit(benchmark::kMillisecond);

}  // namespace
