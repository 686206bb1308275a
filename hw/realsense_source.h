#pragma once

/// @file
/// A RealSense camera (the D405 on the Panda's wrist) as a core::RgbdSource, through
/// librealsense2. Compiled only when CMake finds librealsense2 (VFAS_HAVE_REALSENSE); use
/// hw::MakeRealSenseSource (hw/live_backend.h), which says how to enable it otherwise. This
/// header does not include librealsense.
///
/// Depth is aligned to the colour stream (rs2::align), so one pinhole, the colour stream's,
/// describes both; it is converted with the device's depth unit. Frames are delivered as the
/// device gives them (not undistorted: the D405 reports a pinhole-like model). The timestamp is
/// the capture time on the host's steady clock (the device's global time mapped onto it, or
/// the arrival time when the device has no global time), the clock the Watchdog uses.

#include <memory>
#include <optional>
#include <vector>

#include "core/robot_ports.h"
#include "hw/live_backend.h"

namespace vfas::hw {

class RealSenseSource final : public core::RgbdSource {
 public:
  /// Starts the colour (RGB8) and depth (Z16) streams at config's size and rate. Throws
  /// std::runtime_error with librealsense's message when no camera (or not the one with
  /// config.serial) is connected or the mode is not supported.
  RealSenseSource(const RealSenseConfig& config, CameraPoseProvider camera_pose);
  ~RealSenseSource() override;
  RealSenseSource(const RealSenseSource&) = delete;
  RealSenseSource& operator=(const RealSenseSource&) = delete;

  /// The newest frameset (older queued ones are dropped), waiting at most
  /// config.frame_timeout_s; nullopt when none came. Throws std::runtime_error when the device
  /// fails.
  std::optional<core::RgbdFrame> Next() override;

  /// The colour stream's intrinsics (depth is aligned to it).
  const core::CameraIntrinsics& intrinsics() const;
  /// Depth units per metre (1 / librealsense's depth scale; the D405's default is 10000).
  double depth_units_per_m() const;
  /// The colour stream's distortion coefficients as the device reports them (5 values).
  const std::vector<double>& distortion() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace vfas::hw
