#pragma once

/// @file
/// Helpers of the hw tests: scratch folders, small synthetic frames, text files.

#include <chrono>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>

#include <Eigen/Geometry>
#include <gtest/gtest.h>
#include <opencv2/core.hpp>

#include "core/rgbd_frame.h"

namespace vfas::hw::test {

/// A fresh, empty folder under the system's temp dir, removed with the object.
class ScratchDir final {
 public:
  explicit ScratchDir(const std::string& tag) {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    const auto stamp = std::chrono::steady_clock::now().time_since_epoch().count();
    path_ = std::filesystem::temp_directory_path() /
            ("vfas_hw_" + tag + "_" + (info ? std::string(info->name()) : "x") + "_" + std::to_string(stamp));
    std::filesystem::remove_all(path_);
    std::filesystem::create_directories(path_);
  }
  ~ScratchDir() {
    std::error_code ignored;
    std::filesystem::remove_all(path_, ignored);
  }
  ScratchDir(const ScratchDir&) = delete;
  ScratchDir& operator=(const ScratchDir&) = delete;
  const std::filesystem::path& path() const { return path_; }

 private:
  std::filesystem::path path_;
};

/// Writes `text` to `path` (creating its folder).
inline void WriteText(const std::filesystem::path& path, const std::string& text) {
  std::filesystem::create_directories(path.parent_path());
  std::ofstream(path) << text;
}

/// A small frame with random colour and depths in [0.1, 0.6) m, a few pixels without depth.
inline core::RgbdFrame RandomFrame(const core::CameraIntrinsics& k, double timestamp_s, std::uint64_t seed) {
  core::RgbdFrame frame;
  frame.intrinsics = k;
  frame.timestamp_s = timestamp_s;
  frame.color = cv::Mat(k.height, k.width, CV_8UC3);
  frame.depth = cv::Mat(k.height, k.width, CV_32FC1);
  cv::RNG rng(seed);
  rng.fill(frame.color, cv::RNG::UNIFORM, 0, 256);
  rng.fill(frame.depth, cv::RNG::UNIFORM, 0.1, 0.6);
  frame.depth.at<float>(0, 0) = 0.f;
  frame.depth.at<float>(1, 1) = 0.f;
  std::mt19937_64 g(seed);
  std::normal_distribution<double> n(0.0, 1.0);
  frame.T_base_camera.linear() =
      Eigen::AngleAxisd(n(g), Eigen::Vector3d(n(g), n(g), n(g)).normalized()).toRotationMatrix();
  frame.T_base_camera.translation() = Eigen::Vector3d(n(g), n(g), n(g));
  return frame;
}

/// True when the two images have the same size, type and bytes.
inline bool SameImage(const cv::Mat& a, const cv::Mat& b) {
  if (a.size() != b.size() || a.type() != b.type()) return false;
  for (int r = 0; r < a.rows; ++r) {
    if (std::memcmp(a.ptr(r), b.ptr(r), a.cols * a.elemSize()) != 0) return false;
  }
  return true;
}

}  // namespace vfas::hw::test
