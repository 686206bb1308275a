#pragma once

/// @file
/// The video of a `vfas run` episode, one frame per output period, four panels side by side:
/// the third-person view | the wrist RGB with the tracker's candidates (dots coloured by score,
/// red 0 to green 1) and the tracked grasp drawn as a gripper outline (the seed as a thin
/// outline) | the wrist depth | a strip chart of score, region scale and object speed over the
/// episode, with the state machine's phase.

#include <optional>
#include <span>
#include <string>
#include <vector>

#include <Eigen/Geometry>
#include <opencv2/core.hpp>

#include "app/video.h"
#include "core/rgbd_frame.h"
#include "core/vfas_tracker.h"

namespace vfas::app {

/// One point of the strip chart (one tracker iteration).
struct ChartSample {
  double t_s = 0.0;
  double score = 0.0;         ///< S of the best candidate
  double region_scale = 1.0;  ///< sampling region scale
  double speed_mps = 0.0;     ///< |velocity| near the seed (motion field or predictor), m/s
};

/// The colour (RGB) of a score: red at or below 0, through yellow, green at or above 1.
cv::Scalar ScoreColor(double score);

/// Draws onto `rgb` (CV_8UC3 RGB, the frame's size) the `candidates` as dots coloured by score
/// with a tick along each one's approach, `T_base_seed` as a thin grey gripper outline and
/// `T_base_tracked` as a thick white one, all projected with the frame's intrinsics and pose;
/// points behind the camera are skipped.
void DrawGraspOverlay(const core::RgbdFrame& frame, std::span<const core::TrackerCandidate> candidates,
                      const std::optional<Eigen::Isometry3d>& T_base_seed,
                      const std::optional<Eigen::Isometry3d>& T_base_tracked, cv::Mat* rgb);

/// A `width` × `height` BGR strip chart of `samples` from 0 to max(t_end_s, 5 s): score on
/// [−0.5, 1] (with the servo-start line at 0.75), region scale on [1, 3], speed on [0, 0.2 m/s];
/// `status` is written at the top.
cv::Mat DrawStripChart(std::span<const ChartSample> samples, double t_end_s, int width, int height,
                       const std::string& status);

/// Writes the episode's MP4.
class EpisodeVideo final {
 public:
  /// `max_depth_m`: the depth panel's far end (the wrist camera's range). Throws as Mp4Writer.
  EpisodeVideo(const std::string& path, double fps, double max_depth_m, int height = 360);

  /// Adds a tracker iteration to the chart.
  void AddSample(const ChartSample& sample) { samples_.push_back(sample); }
  /// Writes one frame at world time `t_s`: `view_rgb` the third-person image, `wrist` the
  /// wrist frame to show, with `candidates` and the two outlines drawn on it (see
  /// DrawGraspOverlay), and `status` (phase, outcome) on the chart.
  void Write(double t_s, const cv::Mat& view_rgb, const core::RgbdFrame& wrist,
             std::span<const core::TrackerCandidate> candidates, const std::optional<Eigen::Isometry3d>& T_base_seed,
             const std::optional<Eigen::Isometry3d>& T_base_tracked, const std::string& status);

  int frames_written() const { return writer_.frames_written(); }
  const std::string& path() const { return writer_.path(); }

 private:
  Mp4Writer writer_;
  double max_depth_m_;
  int height_;
  std::vector<ChartSample> samples_;
  cv::Mat wrist_rgb_;  // reused overlay buffer
};

}  // namespace vfas::app
