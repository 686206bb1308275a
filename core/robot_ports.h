#pragma once

/// @file
/// The ports core/ talks through. The twin (twin/) and real hardware (hw/) implement the same
/// ones; app/ picks one by configuration.

#include <optional>

#include <Eigen/Core>

#include "core/rgbd_frame.h"

namespace vfas::core {

/// A source of wrist RGB-D frames.
class RgbdSource {
 public:
  virtual ~RgbdSource() = default;
  /// The next frame, or std::nullopt when none is available (a dropped frame, or the end of a
  /// recording). Callers treat nullopt as "no new observation this tick", never as an error.
  virtual std::optional<RgbdFrame> Next() = 0;
};

/// Measured joint state of an arm.
struct JointState {
  Eigen::VectorXd q;    ///< joint positions, rad
  Eigen::VectorXd qd;   ///< joint velocities, rad/s
  Eigen::VectorXd tau;  ///< measured joint torques, N·m
  double timestamp_s = 0.0;
};

/// Joint-level command and state interface of an arm.
class RobotPort {
 public:
  virtual ~RobotPort() = default;
  virtual int num_joints() const = 0;
  virtual JointState ReadState() const = 0;
  /// Position targets, rad. Implementations enforce the joint position, velocity and effort
  /// limits; a target out of range is clamped, a non-finite one throws std::invalid_argument.
  virtual void CommandJointPositions(const Eigen::VectorXd& q_target) = 0;
  /// Velocity targets, rad/s, clamped to the velocity limits; non-finite throws.
  virtual void CommandJointVelocities(const Eigen::VectorXd& qd_target) = 0;
};

/// State of a parallel-jaw gripper.
struct GripperState {
  double width_m = 0.0;     ///< distance between the fingers
  bool is_moving = false;
  bool is_grasped = false;  ///< closed on something: both fingers touch something that stopped them (and still touch it, moving or not)
};

/// A parallel-jaw gripper in the style of the Franka Hand.
class GripperPort {
 public:
  virtual ~GripperPort() = default;
  /// Moves to `width_m` at `speed_mps` (both clamped to the hardware range).
  virtual void Move(double width_m, double speed_mps) = 0;
  /// Closes at `speed_mps` until the fingers are stopped by an object, then squeezes with
  /// `force_n` newtons (clamped to the hardware maximum).
  virtual void Grasp(double speed_mps, double force_n) = 0;
  virtual GripperState ReadState() const = 0;
};

}  // namespace vfas::core
