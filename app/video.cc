#include "app/video.h"

#include <cstdio>
#include <filesystem>
#include <stdexcept>

#include <opencv2/imgproc.hpp>

namespace vfas::app {

cv::Mat ColorizeDepth(const cv::Mat& depth_m, double max_depth_m) {
  CV_Assert(depth_m.type() == CV_32FC1 && max_depth_m > 0);
  cv::Mat scaled;
  depth_m.convertTo(scaled, CV_8UC1, 255.0 / max_depth_m);
  cv::Mat colored;
  cv::applyColorMap(255 - scaled, colored, cv::COLORMAP_TURBO);
  colored.setTo(cv::Scalar(0, 0, 0), depth_m <= 0.f);
  return colored;
}

cv::Mat ComposePanels(const std::vector<Panel>& panels, int height, double t_s) {
  std::vector<cv::Mat> scaled;
  for (const Panel& p : panels) {
    cv::Mat bgr;
    if (p.is_bgr) {
      bgr = p.image_rgb;
    } else {
      cv::cvtColor(p.image_rgb, bgr, cv::COLOR_RGB2BGR);
    }
    const int width = static_cast<int>(std::lround(bgr.cols * static_cast<double>(height) / bgr.rows));
    cv::Mat resized;
    cv::resize(bgr, resized, cv::Size(width, height), 0, 0, cv::INTER_AREA);
    cv::putText(resized, p.label, {10, 24}, cv::FONT_HERSHEY_SIMPLEX, 0.6, {255, 255, 255}, 1, cv::LINE_AA);
    scaled.push_back(resized);
  }
  cv::Mat out;
  cv::hconcat(scaled, out);
  char stamp[32];
  std::snprintf(stamp, sizeof(stamp), "t = %6.2f s", t_s);
  cv::putText(out, stamp, {10, height - 12}, cv::FONT_HERSHEY_SIMPLEX, 0.6, {255, 255, 255}, 1, cv::LINE_AA);
  return out;
}

Mp4Writer::Mp4Writer(const std::string& path, double fps) : path_(path), fps_(fps) {
  const auto dir = std::filesystem::absolute(path).parent_path();
  if (!std::filesystem::is_directory(dir)) {
    throw std::runtime_error("cannot write video '" + path + "': folder '" + dir.string() + "' does not exist");
  }
  if (!(fps > 0)) throw std::invalid_argument("Mp4Writer: fps must be positive");
}

void Mp4Writer::Write(const cv::Mat& bgr) {
  if (!writer_.isOpened()) {
    // even sizes keep H.264 encoders happy
    size_ = cv::Size(bgr.cols & ~1, bgr.rows & ~1);
    for (const char* codec : {"avc1", "mp4v"}) {
      if (writer_.open(path_, cv::CAP_FFMPEG, cv::VideoWriter::fourcc(codec[0], codec[1], codec[2], codec[3]),
                       fps_, size_)) {
        break;
      }
    }
    if (!writer_.isOpened()) throw std::runtime_error("cannot open video '" + path_ + "' for writing (no MP4 encoder)");
  }
  if (bgr.size() == size_) {
    writer_.write(bgr);
  } else {
    cv::Mat resized;
    cv::resize(bgr, resized, size_);
    writer_.write(resized);
  }
  ++frames_;
}

}  // namespace vfas::app
