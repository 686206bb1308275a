#include "hw/live_backend.h"

#include <cmath>
#include <stdexcept>

#ifdef VFAS_HAVE_REALSENSE
#include "hw/realsense_source.h"
#endif
#ifdef VFAS_HAVE_FRANKA
#include "hw/franka_robot_port.h"
#endif

#ifndef VFAS_SOURCE_DIR
#error "VFAS_SOURCE_DIR (the project's source directory, a string literal) must be defined"
#endif

namespace vfas::hw {

void RealSenseConfig::Validate() const {
  if (width <= 0 || height <= 0) {
    throw std::invalid_argument("RealSenseConfig: width and height must be positive, got " + std::to_string(width) +
                                " x " + std::to_string(height));
  }
  if (fps <= 0 || fps > 300) throw std::invalid_argument("RealSenseConfig: fps must be in [1, 300], got " + std::to_string(fps));
  if (!(std::isfinite(frame_timeout_s) && frame_timeout_s > 0.0 && frame_timeout_s <= 10.0)) {
    throw std::invalid_argument("RealSenseConfig: frame_timeout_s must be in (0, 10] s, got " +
                                std::to_string(frame_timeout_s));
  }
}

void FrankaConfig::Validate() const {
  if (robot_ip.empty()) throw std::invalid_argument("FrankaConfig: robot_ip is required (the FCI address)");
  if (!(std::isfinite(target_timeout_s) && target_timeout_s > 0.0 && target_timeout_s <= 10.0)) {
    throw std::invalid_argument("FrankaConfig: target_timeout_s must be in (0, 10] s, got " +
                                std::to_string(target_timeout_s));
  }
  if (!(std::isfinite(cutoff_frequency_hz) && cutoff_frequency_hz > 0.0 && cutoff_frequency_hz <= 1000.0)) {
    throw std::invalid_argument("FrankaConfig: cutoff_frequency_hz must be in (0, 1000] Hz, got " +
                                std::to_string(cutoff_frequency_hz));
  }
}

bool RealSenseBuiltIn() {
#ifdef VFAS_HAVE_REALSENSE
  return true;
#else
  return false;
#endif
}

bool FrankaBuiltIn() {
#ifdef VFAS_HAVE_FRANKA
  return true;
#else
  return false;
#endif
}

std::string RealSenseMissingMessage() {
  return "backend 'live' needs librealsense2 for camera 'realsense', and this vfas was built without it: "
         "install librealsense2 (Intel's apt repository https://librealsense.intel.com/Debian/apt-repo on Ubuntu, or "
         "build github.com/IntelRealSense/librealsense from source on Debian; see " VFAS_SOURCE_DIR
         "/docs/hardware.md, 'Installing librealsense2'), then reconfigure with "
         "`cmake -S " VFAS_SOURCE_DIR " -B build -DCMAKE_PREFIX_PATH=/usr/local` (the prefix it was installed to) and "
         "rebuild; CMake prints 'vfas_hw: librealsense2 ... found' when it is enabled";
}

std::string FrankaMissingMessage() {
  return "backend 'live' needs libfranka for robot 'franka', and this vfas was built without it: "
         "install libfranka matching your robot's system version (build github.com/frankaemika/libfranka from source; "
         "see " VFAS_SOURCE_DIR "/docs/hardware.md, 'Installing libfranka'), then reconfigure with "
         "`cmake -S " VFAS_SOURCE_DIR " -B build -DCMAKE_PREFIX_PATH=/usr/local` (the prefix it was installed to) and "
         "rebuild; CMake prints 'vfas_hw: libfranka ... found' when it is enabled";
}

void RequireLiveBackend(const std::string& camera, const std::string& robot) {
  if (camera != "realsense") {
    throw std::invalid_argument("unknown live camera '" + camera + "' (known: realsense)");
  }
  if (robot != "franka") throw std::invalid_argument("unknown live robot '" + robot + "' (known: franka)");
  std::string missing;
  if (!RealSenseBuiltIn()) missing = RealSenseMissingMessage();
  if (!FrankaBuiltIn()) missing += (missing.empty() ? "" : "; and ") + FrankaMissingMessage();
  if (!missing.empty()) throw std::runtime_error(missing);
}

std::unique_ptr<core::RgbdSource> MakeRealSenseSource(const RealSenseConfig& config, CameraPoseProvider camera_pose) {
  config.Validate();
  if (!camera_pose) throw std::invalid_argument("MakeRealSenseSource: the camera pose provider is empty");
#ifdef VFAS_HAVE_REALSENSE
  return std::make_unique<RealSenseSource>(config, std::move(camera_pose));
#else
  throw std::runtime_error(RealSenseMissingMessage());
#endif
}

FrankaPorts MakeFrankaPorts(const FrankaConfig& config) {
  config.Validate();
#ifdef VFAS_HAVE_FRANKA
  FrankaPorts ports;
  ports.robot = std::make_unique<FrankaRobotPort>(config);
  if (config.gripper) ports.gripper = std::make_unique<FrankaGripperPort>(config.robot_ip);
  return ports;
#else
  throw std::runtime_error(FrankaMissingMessage());
#endif
}

}  // namespace vfas::hw
