#pragma once

/// @file
/// A Franka Panda as core::RobotPort and core::GripperPort, through libfranka. Compiled only
/// when CMake finds libfranka (VFAS_HAVE_FRANKA); use hw::MakeFrankaPorts (hw/live_backend.h),
/// which says how to enable it otherwise. This header does not include libfranka.
///
/// The arm runs one joint-position motion generator at 1 kHz (franka::Robot::control in the
/// joint impedance mode, libfranka's rate limiter on) in a thread of its own. Each target
/// that arrives starts a segment: the generator moves linearly from where it is to the target
/// over the time measured between the last two targets, then holds; without a target for
/// target_timeout_s it holds where it is. Targets are expected to come already within the
/// limits, from a hw::SafeRobotPort: this port checks only sizes and finiteness.

#include <memory>
#include <string>

#include "core/robot_ports.h"
#include "hw/live_backend.h"

namespace vfas::hw {

class FrankaRobotPort final : public core::RobotPort {
 public:
  /// Connects to config.robot_ip, reads the state and starts the 1 kHz loop holding the current
  /// position. Throws std::runtime_error with libfranka's message when the robot cannot be
  /// reached, is in a reflex or refuses the motion.
  explicit FrankaRobotPort(const FrankaConfig& config);
  /// Ends the motion (libfranka finishes it on the last command) and joins the loop.
  ~FrankaRobotPort() override;
  FrankaRobotPort(const FrankaRobotPort&) = delete;
  FrankaRobotPort& operator=(const FrankaRobotPort&) = delete;

  int num_joints() const override { return 7; }
  /// The state of the last 1 kHz tick (q, dq, tau_J; timestamp on the host's steady clock).
  /// Throws std::runtime_error when the loop has stopped on an error.
  core::JointState ReadState() const override;
  /// A new target for the generator (see the file comment). Throws std::invalid_argument for a
  /// wrong size or non-finite values, std::runtime_error when the loop has stopped.
  void CommandJointPositions(const Eigen::VectorXd& q_target) override;
  /// Integrated to a position target: the last target plus qd_target times the time since the
  /// last command (at most target_timeout_s).
  void CommandJointVelocities(const Eigen::VectorXd& qd_target) override;

  /// Whether the 1 kHz loop runs; when it does not, error() says why.
  bool running() const;
  std::string error() const;
  /// After a reflex (the loop stopped with an error): libfranka's automaticErrorRecovery, then
  /// the loop again, holding the current position. Throws std::runtime_error when that fails.
  void Recover();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// The Franka Hand. Move and Grasp return at once; libfranka's blocking calls run in a worker
/// thread, and a new command stops the one in progress first.
class FrankaGripperPort final : public core::GripperPort {
 public:
  /// Connects to the hand at `robot_ip`. Throws std::runtime_error when it cannot be reached.
  explicit FrankaGripperPort(const std::string& robot_ip);
  ~FrankaGripperPort() override;
  FrankaGripperPort(const FrankaGripperPort&) = delete;
  FrankaGripperPort& operator=(const FrankaGripperPort&) = delete;

  /// Width clamped to [0, the hand's max width], speed to (0, 0.2] m/s (FACTS.md §3).
  void Move(double width_m, double speed_mps) override;
  /// Closes until the object stops the fingers, then holds with force_n (clamped to 70 N,
  /// the hand's continuous force).
  void Grasp(double speed_mps, double force_n) override;
  /// libfranka's readOnce(); is_grasped needs the fingers stopped more than 1 mm apart (a
  /// hand closed on nothing is not holding anything). Throws std::runtime_error when the last
  /// command failed.
  core::GripperState ReadState() const override;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace vfas::hw
