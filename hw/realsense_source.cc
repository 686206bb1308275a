// Compiled only with librealsense2 (hw/CMakeLists.txt).
#include "hw/realsense_source.h"

#include <chrono>
#include <cmath>
#include <stdexcept>
#include <string>

#include <librealsense2/rs.hpp>
#include <opencv2/core.hpp>

#include "hw/tum_recording.h"

namespace vfas::hw {
namespace {

double SteadyNowS() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

double SystemNowMs() {
  return std::chrono::duration<double, std::milli>(std::chrono::system_clock::now().time_since_epoch()).count();
}

[[noreturn]] void Rethrow(const rs2::error& e) {
  throw std::runtime_error("RealSense: " + e.get_failed_function() + "(" + e.get_failed_args() + "): " + e.what());
}

}  // namespace

struct RealSenseSource::Impl {
  RealSenseConfig config;
  CameraPoseProvider camera_pose;
  rs2::pipeline pipeline;
  rs2::align align{RS2_STREAM_COLOR};
  core::CameraIntrinsics intrinsics;
  double units_per_m = 0.0;
  std::vector<double> distortion;
  double last_timestamp_s = -1.0;
};

RealSenseSource::RealSenseSource(const RealSenseConfig& config, CameraPoseProvider camera_pose)
    : impl_(std::make_unique<Impl>()) {
  config.Validate();
  if (!camera_pose) throw std::invalid_argument("RealSenseSource: the camera pose provider is empty");
  impl_->config = config;
  impl_->camera_pose = std::move(camera_pose);
  try {
    rs2::config streams;
    if (!config.serial.empty()) streams.enable_device(config.serial);
    streams.enable_stream(RS2_STREAM_COLOR, config.width, config.height, RS2_FORMAT_RGB8, config.fps);
    streams.enable_stream(RS2_STREAM_DEPTH, config.width, config.height, RS2_FORMAT_Z16, config.fps);
    const rs2::pipeline_profile profile = impl_->pipeline.start(streams);
    const float metres_per_unit = profile.get_device().first<rs2::depth_sensor>().get_depth_scale();
    if (!(metres_per_unit > 0.f)) throw std::runtime_error("RealSense: the device reports a depth scale of 0");
    impl_->units_per_m = 1.0 / static_cast<double>(metres_per_unit);
    const rs2_intrinsics k = profile.get_stream(RS2_STREAM_COLOR).as<rs2::video_stream_profile>().get_intrinsics();
    impl_->intrinsics.width = k.width;
    impl_->intrinsics.height = k.height;
    impl_->intrinsics.fx = k.fx;
    impl_->intrinsics.fy = k.fy;
    impl_->intrinsics.cx = k.ppx;
    impl_->intrinsics.cy = k.ppy;
    impl_->intrinsics.Validate();
    impl_->distortion.assign(k.coeffs, k.coeffs + 5);
  } catch (const rs2::error& e) {
    Rethrow(e);
  }
}

RealSenseSource::~RealSenseSource() {
  try {
    impl_->pipeline.stop();
  } catch (const rs2::error&) {
    // already stopped or unplugged: nothing left to release
  }
}

std::optional<core::RgbdFrame> RealSenseSource::Next() {
  Impl& s = *impl_;
  try {
    // (queue) -> the newest frameset, aligned to colour
    rs2::frameset frames;
    const auto timeout_ms = static_cast<unsigned int>(std::ceil(s.config.frame_timeout_s * 1e3));
    if (!s.pipeline.try_wait_for_frames(&frames, timeout_ms)) return std::nullopt;
    rs2::frameset newer;
    while (s.pipeline.poll_for_frames(&newer)) frames = newer;
    const double arrival_s = SteadyNowS();
    const rs2::frameset aligned = s.align.process(frames);
    const rs2::video_frame color = aligned.get_color_frame();
    const rs2::depth_frame depth = aligned.get_depth_frame();
    if (!color || !depth) return std::nullopt;
    const int w = s.intrinsics.width, h = s.intrinsics.height;
    if (color.get_width() != w || color.get_height() != h || depth.get_width() != w || depth.get_height() != h) {
      throw std::runtime_error("RealSense: frames of " + std::to_string(color.get_width()) + " x " +
                               std::to_string(color.get_height()) + ", the stream was opened at " + std::to_string(w) +
                               " x " + std::to_string(h));
    }

    core::RgbdFrame frame;
    frame.intrinsics = s.intrinsics;
    frame.color = cv::Mat(h, w, CV_8UC3, const_cast<void*>(color.get_data()),
                          static_cast<std::size_t>(color.get_stride_in_bytes()))
                      .clone();
    const cv::Mat units(h, w, CV_16UC1, const_cast<void*>(depth.get_data()),
                        static_cast<std::size_t>(depth.get_stride_in_bytes()));
    frame.depth = DepthFromUnits(units, s.units_per_m);
    // (device time) -> capture time on the host's steady clock
    double t_s = arrival_s;
    if (color.get_frame_timestamp_domain() == RS2_TIMESTAMP_DOMAIN_GLOBAL_TIME) {
      t_s = arrival_s - (SystemNowMs() - color.get_timestamp()) * 1e-3;
    }
    if (t_s <= s.last_timestamp_s) t_s = s.last_timestamp_s + 1e-6;  // the tracker needs increasing time
    s.last_timestamp_s = t_s;
    frame.timestamp_s = t_s;
    frame.T_base_camera = s.camera_pose(t_s);
    return frame;
  } catch (const rs2::error& e) {
    Rethrow(e);
  }
}

const core::CameraIntrinsics& RealSenseSource::intrinsics() const { return impl_->intrinsics; }

double RealSenseSource::depth_units_per_m() const { return impl_->units_per_m; }

const std::vector<double>& RealSenseSource::distortion() const { return impl_->distortion; }

}  // namespace vfas::hw
