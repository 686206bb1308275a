#pragma once

/// @file
/// The twin as a mirror of a real (or recorded) robot: a SimRobot whose arm and fingers follow
/// measured joint states kinematically, with no physics of their own, so that everything that
/// reads the twin's robot (the planner's collision world, the overlays, the videos, the wrist
/// camera's pose from the URDF) sees the robot where the measurement says it is.
///
/// Each Follow() teleports the arm and fingers (SimRobot::ResetState); after every physics step
/// of the world the last measured state is applied again, so stepping the world (for anything
/// else in it) never lets the arm sag or swing. Velocities in the twin read zero; the measured
/// ones are kept in measured().

#include <optional>

#include "core/robot_ports.h"
#include "twin/sim_robot.h"
#include "twin/sim_world.h"

namespace vfas::twin {

/// How closely a measurement must respect the twin's joint limits.
struct MirrorConfig {
  /// Measured positions up to this far outside the URDF's limits are clamped onto them (encoder
  /// noise at a limit); further out is an error, rad or m.
  double limit_tolerance = 0.01;

  /// Throws std::invalid_argument unless finite and >= 0.
  void Validate() const;
};

/// Makes `robot` follow measured joint states.
class MirrorRobot final : public PhysicsListener {
 public:
  /// Registers with `world` (the robot's). Both must outlive the mirror. Throws
  /// std::invalid_argument for an invalid config.
  MirrorRobot(SimWorld& world, SimRobot& robot, const MirrorConfig& config = {});
  ~MirrorRobot() override;
  MirrorRobot(const MirrorRobot&) = delete;
  MirrorRobot& operator=(const MirrorRobot&) = delete;

  /// Puts the arm at measured.q and the fingers at `gripper_width_m` (unchanged when not
  /// given). Throws std::invalid_argument naming the joint for a wrong size, a non-finite
  /// value, or a position beyond the limits by more than the tolerance.
  void Follow(const core::JointState& measured, std::optional<double> gripper_width_m = std::nullopt);
  /// Follow(robot.ReadState(), gripper ? gripper->ReadState().width_m : unchanged).
  void Follow(const core::RobotPort& robot, const core::GripperPort* gripper = nullptr);

  /// The last measurement followed (empty q before the first).
  const core::JointState& measured() const { return measured_; }
  /// The finger width the twin holds, m.
  double gripper_width_m() const { return gripper_width_m_; }
  /// Positions clamped onto a limit by the last Follow().
  int clamped_joints() const { return clamped_; }

  // PhysicsListener: nothing before a step; after it, the measured state again.
  void BeforeStep(double t_s, double dt_s) override;
  void AfterStep(double t_s) override;

 private:
  SimWorld& world_;
  SimRobot& robot_;
  MirrorConfig config_;
  core::JointState measured_;
  Eigen::VectorXd q_applied_;
  double gripper_width_m_ = 0.0;
  int clamped_ = 0;
};

}  // namespace vfas::twin
