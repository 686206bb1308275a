#pragma once

/// @file
/// The live backend: a RealSense D405 wrist camera (librealsense2) and a Franka Panda
/// (libfranka) behind core/'s ports. Each device is compiled only when CMake found its library
/// (VFAS_HAVE_REALSENSE, VFAS_HAVE_FRANKA); these factories are always there and, for a device
/// that was not built in, throw a std::runtime_error that says how to enable it
/// (docs/hardware.md). The devices stay thin: every decision is core/'s and planner/'s, every
/// limit hw/safety.h's.

#include <functional>
#include <memory>
#include <string>

#include <Eigen/Geometry>

#include "core/robot_ports.h"

namespace vfas::hw {

/// The wrist camera's pose in the robot base frame at a frame's capture time (s, on the host's
/// steady clock, as RgbdFrame::timestamp_s of live frames), e.g. the measured arm's forward
/// kinematics times the hand-eye calibration. Called once per frame.
using CameraPoseProvider = std::function<Eigen::Isometry3d(double capture_time_s)>;

/// A RealSense camera (the paper's D405: depth and colour from one module, 7–50 cm).
struct RealSenseConfig {
  std::string serial;          ///< empty: the first camera found
  int width = 640;             ///< colour and depth stream size, pixels
  int height = 480;
  int fps = 30;                ///< frames per second (the D405 offers 5, 15, 30, 60, 90)
  /// Next() waits at most this long for a new frameset, s; then it returns nullopt.
  double frame_timeout_s = 0.1;

  /// Throws std::invalid_argument naming the field.
  void Validate() const;
};

/// A Franka Panda through the FCI.
struct FrankaConfig {
  std::string robot_ip;             ///< FCI address of the controller (required)
  bool gripper = true;              ///< also connect the Franka Hand
  /// libfranka's realtime policy: true requires a PREEMPT_RT kernel (the FCI's advice); false
  /// runs on a normal kernel, where missed packets can stop the robot.
  bool realtime = true;
  /// Without a new target for this long, the 1 kHz loop holds the last one, s.
  double target_timeout_s = 0.1;
  /// libfranka's first-order low-pass on the commanded positions, Hz (its default, 100 Hz);
  /// its rate limiter is always on.
  double cutoff_frequency_hz = 100.0;

  /// Throws std::invalid_argument naming the field.
  void Validate() const;
};

/// Whether the library was found at build time.
bool RealSenseBuiltIn();
bool FrankaBuiltIn();

/// The error text for a device that was not built in: what is missing, how to install it and
/// how to reconfigure (names docs/hardware.md).
std::string RealSenseMissingMessage();
std::string FrankaMissingMessage();

/// Throws std::runtime_error (the messages above, both when both are missing) unless the
/// camera and robot named by a scenario's `live` section are built in; std::invalid_argument
/// for names other than "realsense" and "franka".
void RequireLiveBackend(const std::string& camera, const std::string& robot);

/// Opens the RealSense camera (hw/realsense_source.h). Throws std::runtime_error when
/// librealsense2 was not built in or the camera cannot be opened, std::invalid_argument for an
/// invalid config or an empty pose provider.
std::unique_ptr<core::RgbdSource> MakeRealSenseSource(const RealSenseConfig& config, CameraPoseProvider camera_pose);

/// The arm and (when config.gripper) the hand of a Panda.
struct FrankaPorts {
  std::unique_ptr<core::RobotPort> robot;
  std::unique_ptr<core::GripperPort> gripper;  ///< null without config.gripper
};

/// Connects to the Panda (hw/franka_robot_port.h) and starts its 1 kHz loop holding the
/// current position. Throws std::runtime_error when libfranka was not built in or the robot
/// cannot be reached, std::invalid_argument for an invalid config. Wrap the robot in a
/// hw::SafeRobotPort before commanding it.
FrankaPorts MakeFrankaPorts(const FrankaConfig& config);

}  // namespace vfas::hw
