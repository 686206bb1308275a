#include "app/episode_video.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include <opencv2/imgproc.hpp>

#include "core/grasp_crop.h"

namespace vfas::app {
namespace {

// (grasp frame point, m) -> pixel, or nothing when it is behind the camera
std::optional<cv::Point> Project(const core::RgbdFrame& frame, const Eigen::Isometry3d& T_camera_base,
                                 const Eigen::Vector3d& p_base) {
  const Eigen::Vector3d p = T_camera_base * p_base;
  if (p.z() < 0.01) return std::nullopt;
  const core::CameraIntrinsics& k = frame.intrinsics;
  const double u = k.cx + k.fx * p.x() / p.z(), v = k.cy + k.fy * p.y() / p.z();
  if (std::abs(u) > 1e5 || std::abs(v) > 1e5) return std::nullopt;
  return cv::Point(static_cast<int>(std::lround(u)), static_cast<int>(std::lround(v)));
}

void Segment(const core::RgbdFrame& frame, const Eigen::Isometry3d& T_camera_base, const Eigen::Vector3d& a,
             const Eigen::Vector3d& b, const cv::Scalar& color, int thickness, cv::Mat* rgb) {
  const auto pa = Project(frame, T_camera_base, a), pb = Project(frame, T_camera_base, b);
  if (pa && pb) cv::line(*rgb, *pa, *pb, color, thickness, cv::LINE_AA);
}

// The Franka hand's outline in the grasp frame: the two fingers, the palm's front and a stem.
void DrawGripper(const core::RgbdFrame& frame, const Eigen::Isometry3d& T_camera_base, const Eigen::Isometry3d& T_base_grasp,
                 const cv::Scalar& color, int thickness, cv::Mat* rgb) {
  const core::PandaHandGeometry h;
  const double a = h.opening_half_width_m, tip = h.finger_z_max_m, base = h.finger_z_min_m;
  const auto P = [&](double y, double z) { return Eigen::Vector3d(T_base_grasp * Eigen::Vector3d(0.0, y, z)); };
  Segment(frame, T_camera_base, P(a, tip), P(a, base), color, thickness, rgb);
  Segment(frame, T_camera_base, P(-a, tip), P(-a, base), color, thickness, rgb);
  Segment(frame, T_camera_base, P(a, base), P(-a, base), color, thickness, rgb);
  Segment(frame, T_camera_base, P(0.0, base), P(0.0, base - 0.05), color, thickness, rgb);
}

}  // namespace

cv::Scalar ScoreColor(double score) {
  const double s = std::clamp(score, 0.0, 1.0);
  // red (255, 0, 0) -> yellow (255, 255, 0) -> green (0, 200, 0)
  if (s < 0.5) return {255.0, 510.0 * s, 0.0};
  return {255.0 * (1.0 - s) * 2.0, 255.0 - 110.0 * (s - 0.5), 0.0};
}

void DrawGraspOverlay(const core::RgbdFrame& frame, std::span<const core::TrackerCandidate> candidates,
                      const std::optional<Eigen::Isometry3d>& T_base_seed,
                      const std::optional<Eigen::Isometry3d>& T_base_tracked, cv::Mat* rgb) {
  const Eigen::Isometry3d T_camera_base = frame.T_base_camera.inverse();
  for (const core::TrackerCandidate& c : candidates) {
    const Eigen::Vector3d p = c.T_base_grasp.translation();
    const cv::Scalar color = ScoreColor(c.score.score);
    Segment(frame, T_camera_base, p, c.T_base_grasp * Eigen::Vector3d(0.0, 0.0, -0.015), color, 1, rgb);
    if (const auto pixel = Project(frame, T_camera_base, p)) cv::circle(*rgb, *pixel, 3, color, cv::FILLED, cv::LINE_AA);
  }
  if (T_base_seed) DrawGripper(frame, T_camera_base, *T_base_seed, {170, 170, 170}, 1, rgb);
  if (T_base_tracked) DrawGripper(frame, T_camera_base, *T_base_tracked, {255, 255, 255}, 2, rgb);
}

cv::Mat DrawStripChart(std::span<const ChartSample> samples, double t_end_s, int width, int height,
                       const std::string& status) {
  cv::Mat chart(height, width, CV_8UC3, cv::Scalar(30, 26, 24));
  const int left = 8, right = width - 8, top = 56, bottom = height - 28;
  const double t_max = std::max(t_end_s, 5.0);
  const auto x_of = [&](double t) { return left + static_cast<int>(std::lround((right - left) * std::clamp(t / t_max, 0.0, 1.0))); };
  const auto y_of = [&](double v, double lo, double hi) {
    return bottom - static_cast<int>(std::lround((bottom - top) * std::clamp((v - lo) / (hi - lo), 0.0, 1.0)));
  };
  cv::rectangle(chart, {left, top}, {right, bottom}, {80, 80, 80}, 1);
  // the servo-start score and the score's zero
  cv::line(chart, {left, y_of(0.75, -0.5, 1.0)}, {right, y_of(0.75, -0.5, 1.0)}, {70, 110, 70}, 1);
  cv::line(chart, {left, y_of(0.0, -0.5, 1.0)}, {right, y_of(0.0, -0.5, 1.0)}, {70, 70, 70}, 1);
  struct Series {
    const char* name;
    double (*value)(const ChartSample&);
    double lo, hi;
    cv::Scalar bgr;
  };
  const Series series[] = {
      {"score", [](const ChartSample& s) { return s.score; }, -0.5, 1.0, {90, 220, 90}},
      {"region x", [](const ChartSample& s) { return s.region_scale; }, 1.0, 3.0, {40, 160, 255}},
      {"speed m/s", [](const ChartSample& s) { return s.speed_mps; }, 0.0, 0.2, {230, 210, 60}},
  };
  int legend_x = left;
  for (const Series& s : series) {
    for (std::size_t i = 1; i < samples.size(); ++i) {
      cv::line(chart, {x_of(samples[i - 1].t_s), y_of(s.value(samples[i - 1]), s.lo, s.hi)},
               {x_of(samples[i].t_s), y_of(s.value(samples[i]), s.lo, s.hi)}, s.bgr, 1, cv::LINE_AA);
    }
    char label[48];
    if (samples.empty()) {
      std::snprintf(label, sizeof(label), "%s", s.name);
    } else {
      std::snprintf(label, sizeof(label), "%s %.2f", s.name, s.value(samples.back()));
    }
    cv::putText(chart, label, {legend_x, top - 8}, cv::FONT_HERSHEY_SIMPLEX, 0.42, s.bgr, 1, cv::LINE_AA);
    legend_x += (right - left) / 3;
  }
  cv::putText(chart, status, {left, 40}, cv::FONT_HERSHEY_SIMPLEX, 0.5, {255, 255, 255}, 1, cv::LINE_AA);
  char axis[32];
  std::snprintf(axis, sizeof(axis), "0 .. %.0f s", t_max);
  cv::putText(chart, axis, {right - 90, height - 8}, cv::FONT_HERSHEY_SIMPLEX, 0.42, {160, 160, 160}, 1, cv::LINE_AA);
  if (t_end_s <= t_max) cv::line(chart, {x_of(t_end_s), top}, {x_of(t_end_s), bottom}, {90, 90, 90}, 1);
  return chart;
}

EpisodeVideo::EpisodeVideo(const std::string& path, double fps, double max_depth_m, int height)
    : writer_(path, fps), max_depth_m_(max_depth_m), height_(height) {}

void EpisodeVideo::Write(double t_s, const cv::Mat& view_rgb, const core::RgbdFrame& wrist,
                         std::span<const core::TrackerCandidate> candidates,
                         const std::optional<Eigen::Isometry3d>& T_base_seed,
                         const std::optional<Eigen::Isometry3d>& T_base_tracked, const std::string& status) {
  wrist.color.copyTo(wrist_rgb_);
  DrawGraspOverlay(wrist, candidates, T_base_seed, T_base_tracked, &wrist_rgb_);
  const int chart_width = static_cast<int>(std::lround(height_ * 4.0 / 3.0));
  writer_.Write(ComposePanels({{view_rgb, "third person"},
                               {wrist_rgb_, "wrist RGB + grasps"},
                               {ColorizeDepth(wrist.depth, max_depth_m_), "wrist depth", true},
                               {DrawStripChart(samples_, t_s, chart_width, height_, status), "", true}},
                              height_, t_s));
}

}  // namespace vfas::app
