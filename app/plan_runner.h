#pragma once

/// @file
/// `vfas plan`: runs a replanning scenario on the twin. The scenario's scripted tool goal
/// (`goal:`) is fed, tick by tick at planner.control_rate_hz, to planner::GoalWrapper, whose
/// joint targets drive the SimRobot (interpolated to the physics rate); the planner's collision
/// world follows the twin: the table and `obstacles:` as static boxes, the objects as boxes
/// around their collision parts, the scripted human hand and arm (`human_arm:`) as capsules.
/// Reports whether the goal was reached, the smallest clearance, the replans and their times,
/// and any robot contact the twin's physics saw.

#include <optional>
#include <string>

#include <Eigen/Geometry>
#include <nlohmann/json.hpp>

#include "app/scenario.h"
#include "planner/collision_world.h"
#include "planner/goal_wrapper.h"

namespace vfas::app {

/// What `vfas plan` writes besides running.
struct PlanOptions {
  std::string video_path;            ///< MP4 of the third-person view; empty: none
  std::string json_path;             ///< summary; empty: none
  std::optional<double> duration_s;  ///< overrides the scenario's
};

/// The tool goal of a script at world time t_s: position interpolated linearly and rotation by
/// slerp between the waypoints around t_s, and the target_contact flag of the waypoint last
/// passed (false before the first).
struct ScriptedGoal {
  Eigen::Isometry3d T_world_goal = Eigen::Isometry3d::Identity();
  bool target_contact = false;
};
ScriptedGoal GoalAt(const GoalScript& script, double t_s);

/// The scripted hand pose at world time t_s (interpolated as GoalAt).
Eigen::Isometry3d HandAt(const HumanArmScript& script, double t_s);

/// The planner settings of a scenario (`planner:`, the robot's acceleration limits).
planner::KinematicsConfig MakeKinematicsConfig(const Scenario& scenario);
planner::CollisionWorldConfig MakeCollisionWorldConfig(const Scenario& scenario);
planner::GoalWrapperConfig MakeGoalWrapperConfig(const Scenario& scenario);

/// Adds the scenario's table (when enabled) and obstacles to `world` as static boxes, in the
/// robot's base frame (the robot at scenario.robot.T_world_base).
void AddStaticScene(const Scenario& scenario, planner::CollisionWorld* world);

/// Runs the scenario and returns its summary (also written to options.json_path when set):
/// scenario, simulated and wall time, goal_reached (the TCP within goal.tolerance of the final
/// goal at the end), time_reached_s, min_clearance_m (planner model, no margins, of the
/// measured state at each tick), the replans (count, each one's time, status and whether it
/// searched), the ticks per wrapper status, and collisions (robot contacts in the twin other
/// than the base on the table and the fingers on an object while target contact is allowed).
/// Throws std::invalid_argument when the scenario has no goal, or has a
/// `human:` participant (vfas plan scripts the human with `human_arm:`); std::runtime_error
/// for I/O failures.
nlohmann::json RunPlan(const Scenario& scenario, const PlanOptions& options);

}  // namespace vfas::app
