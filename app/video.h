#pragma once

/// @file
/// Video and image output: depth colouring, side-by-side panels, MP4 writing (OpenCV).

#include <memory>
#include <string>
#include <vector>

#include <opencv2/core.hpp>
#include <opencv2/videoio.hpp>

namespace vfas::app {

/// Colours metric depth (CV_32FC1) for display: near = warm, far = cool, no data = black.
/// Returns CV_8UC3 in BGR order.
cv::Mat ColorizeDepth(const cv::Mat& depth_m, double max_depth_m);

/// One labelled panel of a video frame.
struct Panel {
  cv::Mat image_rgb;  ///< CV_8UC3 RGB (or BGR when `is_bgr`)
  std::string label;
  bool is_bgr = false;
};

/// Places the panels side by side, each scaled to `height` pixels, labels drawn on top, and a
/// time stamp on the first. Returns BGR for VideoWriter / imwrite.
cv::Mat ComposePanels(const std::vector<Panel>& panels, int height, double t_s);

/// An MP4 file being written. Throws std::runtime_error naming the path when the file cannot
/// be opened (no encoder, unwritable folder).
class Mp4Writer final {
 public:
  Mp4Writer(const std::string& path, double fps);
  /// Appends a BGR frame; the first frame fixes the size, later ones are resized to it.
  void Write(const cv::Mat& bgr);
  int frames_written() const { return frames_; }
  const std::string& path() const { return path_; }

 private:
  std::string path_;
  double fps_;
  cv::VideoWriter writer_;
  cv::Size size_;
  int frames_ = 0;
};

}  // namespace vfas::app
