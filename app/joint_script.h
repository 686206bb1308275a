#pragma once

/// @file
/// Plays a scripted joint trajectory on a robot: minimum-jerk interpolation between waypoints,
/// sent as position targets at every physics step, with gripper commands at waypoint times.

#include <cstddef>

#include <Eigen/Core>

#include "app/scenario.h"
#include "core/robot_ports.h"
#include "twin/sim_world.h"

namespace vfas::app {

/// The interpolated joint positions of `trajectory` at `t_s`: held at the first waypoint
/// before it and at the last after it. Throws std::invalid_argument on an empty trajectory.
Eigen::VectorXd SampleTrajectory(const JointTrajectory& trajectory, double t_s);

/// Sends a JointTrajectory to a robot and gripper as `world` steps. Registers itself with the
/// world and unregisters when destroyed (as the turntable, human and judge do).
class JointScriptPlayer final : public twin::PhysicsListener {
 public:
  /// Throws std::invalid_argument when a waypoint's size differs from the robot's joint count.
  JointScriptPlayer(twin::SimWorld& world, JointTrajectory trajectory, core::RobotPort& robot,
                    core::GripperPort& gripper);
  ~JointScriptPlayer() override;
  JointScriptPlayer(const JointScriptPlayer&) = delete;
  JointScriptPlayer& operator=(const JointScriptPlayer&) = delete;

  void BeforeStep(double t_s, double dt_s) override;

 private:
  twin::SimWorld& world_;
  JointTrajectory trajectory_;
  core::RobotPort& robot_;
  core::GripperPort& gripper_;
  std::size_t next_gripper_waypoint_ = 0;
};

}  // namespace vfas::app
