#pragma once

/// @file
/// The Cartesian goal wrapper: each control tick it takes the tool's goal pose (from the grasp
/// state machine) and the measured joint state, and returns joint position targets that never
/// put the robot in collision.
///
/// While the straight Cartesian motion towards the goal is collision-free with margin (checked
/// by a short kinematic rollout ahead of the robot), it servos: damped-least-squares resolved
/// rates with a null-space pull towards mid-range, within the joint velocity and acceleration
/// limits (FACTS.md §3), the tool's speed capped, and slowed near obstacles as MoveIt Servo
/// does. When the rollout is blocked (an obstacle, a joint limit, a singularity), it brakes
/// and plans around with the Replanner from where it will stop, then follows the plan
/// (trapezoidal speed on each straight joint-space segment, stopping at the corners, so every
/// commanded configuration lies on the checked path; the tool speed capped, not slowed by the
/// clearance, since the path was checked with margin; away from the goal the cap may rise to
/// TickOptions::detour_speed_mps). When the goal moves by more than a tolerance, the plan's
/// end is moved to an IK solution of the new goal if a straight motion to it is free;
/// otherwise the plan is dropped (brake, then servo or replan). When the command itself lies
/// within a margin (an obstacle moved into it: every motion from there would fail the checks),
/// the wrapper escapes: the servo step towards the goal if it widens the clearance, else the
/// servo step along whichever base axis or the tool's −z widens it most, else, when touching,
/// the step that takes the touching tool capsule away from what it touches
/// (ClearanceReport::away_base). Every command is checked (CollisionWorld::IsMotionValid from
/// the last command) before it is returned; one that fails brakes, or, if braking itself
/// fails, holds the last command: it stops rather than collides.
///
/// The wrapper integrates its own commands (position-controlled robots track them closely);
/// a measured state farther than resync_tolerance_rad from the last command restarts it from
/// the measurement. Everything is in the robot's base frame.

#include <cstdint>
#include <limits>
#include <optional>
#include <string_view>
#include <vector>

#include <Eigen/Geometry>

#include "core/robot_ports.h"
#include "planner/collision_world.h"
#include "planner/kinematics.h"
#include "planner/replanner.h"

namespace vfas::planner {

/// What the wrapper did in a tick.
enum class WrapperStatus {
  kServo,             ///< a Cartesian servo step (or at rest on the goal)
  kPlanning,          ///< braking to the start of a new plan
  kFollowingPlan,     ///< moving along a plan
  kStoppedForSafety,  ///< braking or holding: the next step would collide, or no path was found
  kUnreachable,       ///< braking or holding: no collision-free IK solution of the goal
  kHolding,           ///< braking or holding because the tick asked to hold
  /// Something came within the margin of the robot at rest or in motion (an object carried
  /// into the waiting hand, a person's hand): a step that widens the clearance, whatever the
  /// goal, until the robot is outside every margin again.
  kEscaping,
};

/// "servo", "planning", "following_plan", "stopped_for_safety", "unreachable", "holding",
/// "escaping".
std::string_view to_string(WrapperStatus status);

/// Parameters of the wrapper. Speeds in m/s and rad/s, gains in 1/s.
struct GoalWrapperConfig {
  double max_speed_mps = 0.25;             ///< tool speed cap (a tick may ask for less), > 0
  double max_angular_speed_radps = 1.0;    ///< tool angular speed cap, > 0
  double position_gain_per_s = 3.0;        ///< servo: tool velocity = gain × position error, > 0
  double rotation_gain_per_s = 3.0;        ///< and angular velocity = gain × rotation error, > 0
  double damping = 0.02;                   ///< damped least squares λ, > 0
  double null_space_gain_per_s = 0.5;      ///< pull towards mid-range in the Jacobian's null space, >= 0
  double velocity_scale = 1.0;             ///< of the joint velocity limits, (0, 1]
  double acceleration_scale = 1.0;         ///< of the joint acceleration limits, (0, 1]
  double joint_limit_buffer_rad = 0.01;    ///< servo targets stay this far inside the limits, >= 0
  /// Speed scales linearly from 1 at this clearance beyond margin_m down to min_speed_scale at
  /// margin_m (MoveIt Servo slows from 2 cm near the scene), m, > 0.
  double slowdown_distance_m = 0.05;
  double min_speed_scale = 0.1;            ///< (0, 1]
  double lookahead_m = 0.15;               ///< rollout length along the straight motion, m, > 0
  double lookahead_rad = 0.6;              ///< and in rotation, rad, > 0
  double lookahead_step_m = 0.015;         ///< rollout resolution, m, > 0
  double lookahead_step_rad = 0.1;         ///< rollout resolution in rotation, rad, > 0
  /// The rollout is blocked when it ends farther than this from the straight line (a joint
  /// limit or a singularity holds it back), m, > 0.
  double stall_tolerance_m = 0.005;
  /// A detour (TickOptions::detour_speed_mps) keeps the tick's speed limit within this of the
  /// goal, m, >= 0, and its speed limit farther out is sqrt(v² + 2·a·(d − this)) for the tick's
  /// limit v, this deceleration a, m/s², > 0, and the tool's distance d from the goal.
  double detour_slow_distance_m = 0.05;
  double detour_deceleration_mps2 = 0.5;
  /// A plan is dropped when the goal moves farther than this from the goal it was made for.
  double replan_position_tolerance_m = 0.03;
  double replan_rotation_tolerance_rad = 0.2;
  double retry_period_s = 0.2;             ///< after a failed replan, wait this long, s, > 0
  /// See the file comment; larger than a position-controlled arm's tracking lag, rad, > 0.
  double resync_tolerance_rad = 0.3;
  ReplannerConfig replanner;

  /// Throws std::invalid_argument naming every field out of range, with its value.
  void Validate() const;
};

/// Per-tick requests.
struct TickOptions {
  /// Tool speed limit, m/s (GraspCommand::max_speed_mps); +inf: the configured cap.
  double max_speed_mps = std::numeric_limits<double>::infinity();
  /// While following a plan (a detour), the limit away from the goal, m/s: the tool keeps
  /// max_speed_mps within GoalWrapperConfig::detour_slow_distance_m of the goal and may go
  /// faster farther out, up to this (within the configured cap), slowing towards the goal at
  /// detour_deceleration_mps2; 0 (or less than max_speed_mps): max_speed_mps all the way.
  double detour_speed_mps = 0.0;
  bool hold = false;  ///< brake to a stop and stay (GraspCommand::hold)
  TargetContact contact = TargetContact::kForbidden;
};

/// What a tick returns.
struct TickResult {
  Eigen::VectorXd q_target;   ///< joint position targets, rad
  Eigen::VectorXd qd_target;  ///< the velocity they imply, rad/s
  WrapperStatus status = WrapperStatus::kServo;
  /// Set when a replan ran in this tick.
  std::optional<PlanResult> plan;
  /// Clearance of the previous command (no margins), capped at margin + slowdown_distance, m.
  double clearance_m = 0.0;
};

/// The goal wrapper. Holds references to the kinematics and the world (which the caller keeps
/// up to date: human capsules, objects) and owns a Replanner.
class GoalWrapper final {
 public:
  /// `world` (and its kinematics) must outlive the wrapper. Throws std::invalid_argument on a
  /// bad configuration.
  GoalWrapper(const CollisionWorld& world, const GoalWrapperConfig& config = {});

  /// One control tick of `dt_s` seconds towards T_base_goal (the tool's goal pose).
  /// Throws std::invalid_argument on a non-rigid goal, a measured q of the wrong size or not
  /// finite, a non-positive or non-finite dt, or a negative or NaN speed limit.
  TickResult Tick(const Eigen::Isometry3d& T_base_goal, const core::JointState& measured, double dt_s,
                  const TickOptions& options = {});

  /// Forgets the plan and the last command; the next tick starts from its measurement.
  void Reset();

  const GoalWrapperConfig& config() const { return config_; }
  int num_replans() const { return num_replans_; }
  /// The plan being followed (empty when none).
  const std::vector<Eigen::VectorXd>& plan() const { return plan_; }

 private:
  // (state, dt) -> the next braking step along the current velocity; false if it is not free
  bool BrakeStep(double dt_s, TargetContact contact, Eigen::VectorXd* q, Eigen::VectorXd* qd) const;
  // brakes the command in place; holds it if braking is not free. Returns false on a hold.
  bool Brake(double dt_s, TargetContact contact);
  // where braking from the command would stop, or nullopt when the braking path is not free
  std::optional<Eigen::VectorXd> PredictStop(double dt_s, TargetContact contact) const;
  // the straight motion towards the goal is free (no collision, no stall) for the lookahead
  bool RolloutFree(const Eigen::Isometry3d& T_base_goal, TargetContact contact) const;
  // (goal) -> the servo's next command into q_next / qd_next, within the joint limits, unchecked
  void ServoCommand(const Eigen::Isometry3d& T_base_goal, double dt_s, double speed_cap_mps, double speed_scale,
                    Eigen::VectorXd* q_next, Eigen::VectorXd* qd_next) const;
  // a step out of a margin the command lies in: true with the step that widens the clearance
  // (towards the goal if that does, else along the best of the escape directions)
  // (`clearance_m`: the command's, capped at margin + slowdown_distance as the tick measures it)
  bool EscapeStep(const Eigen::Isometry3d& T_base_goal, double dt_s, double speed_cap_mps, double clearance_m,
                  TargetContact contact, Eigen::VectorXd* q_next, Eigen::VectorXd* qd_next) const;
  // a servo step into q_next / qd_next; false when it is not free
  bool ServoStep(const Eigen::Isometry3d& T_base_goal, double dt_s, double speed_cap_mps, double speed_scale,
                 TargetContact contact, Eigen::VectorXd* q_next, Eigen::VectorXd* qd_next) const;
  // one tick along the plan; returns the status
  // (`speed_cap_mps` near the plan's goal, up to `detour_cap_mps` away from it)
  WrapperStatus FollowPlan(double dt_s, double speed_cap_mps, double detour_cap_mps, TargetContact contact);
  void ClearPlan();
  // follows a goal that moved beyond the tolerance by changing the plan's end; false when that
  // is not free (the plan must be redone)
  bool RetargetPlan(const Eigen::Isometry3d& T_base_goal, TargetContact contact);
  // the servo's joint bounds: the limits less the buffer, widened to include the command (a
  // command inside the buffer is never pushed out in one step)
  Eigen::VectorXd ServoLower() const;
  Eigen::VectorXd ServoUpper() const;
  // joint-limit-aware DLS step for a tool twist at q (with the null-space pull)
  Eigen::VectorXd ResolveRates(const Eigen::VectorXd& q, const Jacobian& J,
                               const Eigen::Matrix<double, 6, 1>& twist) const;

  const CollisionWorld& world_;
  const Kinematics& kinematics_;
  GoalWrapperConfig config_;
  Replanner replanner_;
  Eigen::VectorXd v_max_;  // joint velocity limits × scale
  Eigen::VectorXd a_max_;  // joint acceleration limits × scale

  bool started_ = false;
  Eigen::VectorXd q_cmd_;
  Eigen::VectorXd qd_cmd_;
  double time_s_ = 0.0;
  int num_replans_ = 0;

  std::vector<Eigen::VectorXd> plan_;
  Eigen::Isometry3d T_base_plan_goal_ = Eigen::Isometry3d::Identity();
  bool plan_started_ = false;  // braking before the plan is over
  std::size_t segment_ = 0;    // plan_[segment_] -> plan_[segment_ + 1]
  double s_rad_ = 0.0;         // distance along the segment
  double sdot_radps_ = 0.0;    // speed along it
  double retry_at_s_ = 0.0;
  WrapperStatus failure_status_ = WrapperStatus::kStoppedForSafety;
};

}  // namespace vfas::planner
