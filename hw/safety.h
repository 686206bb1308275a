#pragma once

/// @file
/// The safety layer between the controller and a robot: the one place every command passes
/// before it leaves.
///
///   SafetyFilter   (target, dt) -> a command within the joint position, velocity and
///                  acceleration limits and the TCP's Cartesian velocity and acceleration limits
///                  (FACTS.md §3), moving along the requested direction where it must slow down
///   Watchdog       stale frames (> 200 ms by default) or a stalled tracker -> stop
///   SafeRobotPort  a core::RobotPort around the real one: every command through the filter,
///                  braking to rest at the limits once the watchdog trips, nothing sent in dry run
///   SafeGripperPort the gripper's counterpart: no motion after a trip, nothing in dry run
///
/// The TCP pose comes from a forward-kinematics function, so hw/ needs no planner.

#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <string_view>

#include <Eigen/Geometry>

#include "core/robot_ports.h"

namespace vfas::hw {

/// Per-joint limits of an arm, SI units. All four vectors have one entry per joint.
struct JointLimitSet {
  Eigen::VectorXd q_min_rad;
  Eigen::VectorXd q_max_rad;
  Eigen::VectorXd qd_max_radps;     ///< |q̇| limit
  Eigen::VectorXd qdd_max_radps2;   ///< |q̈| limit

  /// The Panda's FCI limits (FACTS.md §3).
  static JointLimitSet Panda();
  int size() const { return static_cast<int>(q_min_rad.size()); }
  /// Throws std::invalid_argument naming the field: sizes differ or are 0, q_min >= q_max,
  /// non-positive or non-finite velocity or acceleration limits.
  void Validate() const;
};

/// Limits of the TCP's motion in the base frame (FACTS.md §3, the Panda's).
struct CartesianLimitSet {
  double linear_velocity_mps = 1.7;
  double angular_velocity_radps = 2.5;
  double linear_acceleration_mps2 = 13.0;
  double angular_acceleration_radps2 = 25.0;

  /// Throws std::invalid_argument naming the field unless every limit is finite and positive.
  void Validate() const;
};

/// Configuration of a SafetyFilter.
struct SafetyConfig {
  JointLimitSet joints = JointLimitSet::Panda();
  CartesianLimitSet cartesian;
  /// Share of every limit the filter allows, in (0, 1]: a margin below the robot's own limits,
  /// which stop the Panda with a reflex when reached (ours; 0.9 leaves 10 %).
  double limit_fraction = 0.9;

  /// Throws std::invalid_argument naming the field.
  void Validate() const;
};

/// TCP pose in the base frame for joint positions q (rad), e.g. planner::Kinematics' or the
/// twin's. Must be pure and thread-compatible.
using ForwardKinematics = std::function<Eigen::Isometry3d(const Eigen::VectorXd& q_rad)>;

/// Which limits shaped a command (bit flags of SafetyStep::limited).
enum SafetyLimit : unsigned {
  kLimitNone = 0,
  kLimitJointPosition = 1u << 0,      ///< a joint limit, or the braking distance to it
  kLimitJointVelocity = 1u << 1,
  kLimitJointAcceleration = 1u << 2,
  kLimitCartesianVelocity = 1u << 3,
  kLimitCartesianAcceleration = 1u << 4,
};

/// "joint_position|joint_velocity|..." or "none".
std::string SafetyLimitNames(unsigned limited);

/// One filtered command.
struct SafetyStep {
  Eigen::VectorXd q_rad;               ///< the position command that leaves
  Eigen::VectorXd qd_radps;            ///< its velocity over the step
  unsigned limited = kLimitNone;       ///< SafetyLimit bits that changed the request
  double tcp_speed_mps = 0.0;          ///< |v| of the TCP over the step (0 without kinematics)
  double tcp_angular_speed_radps = 0.0;
};

/// Turns position or velocity targets into commands within the limits, one step of dt at a
/// time, from the state of its last command (q, q̇, and the TCP's twist).
///
/// A position target becomes a requested velocity: the target's own velocity (from the last
/// target) plus the lag behind it, closed no faster than every joint could still stop within
/// it, so that a target followed smoothly passes unchanged and a target that jumps is reached
/// without overshoot. Then each step: the request is scaled as a whole (its direction kept) to
/// the joint velocity limits and to the speed from which each joint can still stop before its
/// position limit; then scaled to the TCP's velocity limits; then each joint's change of
/// velocity is clamped to q̈_max · dt; then the step is pulled back towards the previous
/// velocity until the TCP's acceleration limits hold (kept at the previous velocity when even
/// that breaks them); finally positions are clamped into [q_min, q_max] (never further
/// outside than they are). Joint limits always hold exactly; the Cartesian ones to the
/// accuracy of a 14-step bisection. Velocity and acceleration limits are scaled by
/// limit_fraction, position limits are used as given.
class SafetyFilter final {
 public:
  /// Empty `fk`: no Cartesian limits. Throws std::invalid_argument for an invalid config.
  explicit SafetyFilter(const SafetyConfig& config, ForwardKinematics fk = {});

  /// Starts from a measured state (qd empty: at rest). Throws std::invalid_argument for sizes
  /// that do not match the limits or non-finite values.
  void Reset(const Eigen::VectorXd& q_rad, const Eigen::VectorXd& qd_radps = {});
  bool initialized() const { return initialized_; }

  /// (position target, dt) -> command. @pre initialized(); q_target of the limits' size and
  /// finite, dt_s > 0 (std::invalid_argument otherwise, std::logic_error before Reset).
  const SafetyStep& FilterPosition(const Eigen::VectorXd& q_target_rad, double dt_s);
  /// (velocity target, dt) -> command: FilterPosition(q + qd_target · dt, dt).
  const SafetyStep& FilterVelocity(const Eigen::VectorXd& qd_target_radps, double dt_s);
  /// One step of braking towards rest at the acceleration limits.
  const SafetyStep& Brake(double dt_s);

  /// State of the last command.
  const Eigen::VectorXd& q_rad() const { return step_.q_rad; }
  const Eigen::VectorXd& qd_radps() const { return step_.qd_radps; }
  /// Every joint slower than 1e-9 rad/s.
  bool at_rest() const { return initialized_ && step_.qd_radps.cwiseAbs().maxCoeff() <= 1e-9; }
  const SafetyConfig& config() const { return config_; }
  bool has_kinematics() const { return static_cast<bool>(fk_); }

 private:
  struct Twist {
    Eigen::Vector3d v = Eigen::Vector3d::Zero();  // m/s, base frame
    Eigen::Vector3d w = Eigen::Vector3d::Zero();  // rad/s, base frame
  };
  void CheckReady(const Eigen::VectorXd& v, const char* what, double dt_s) const;
  const SafetyStep& Apply(const Eigen::VectorXd& qd_request, double dt_s);
  Twist TwistOf(const Eigen::VectorXd& qd, double dt_s, Eigen::Isometry3d* T_next) const;

  SafetyConfig config_;
  ForwardKinematics fk_;
  // the limits times limit_fraction
  JointLimitSet limits_;
  CartesianLimitSet cartesian_;
  bool initialized_ = false;
  SafetyStep step_;
  std::optional<Eigen::VectorXd> last_target_;  // of FilterPosition, for the target's velocity
  Eigen::Isometry3d T_tcp_ = Eigen::Isometry3d::Identity();  // at step_.q_rad
  Twist twist_;                                               // of the last step
};

/// Configuration of a Watchdog.
struct WatchdogConfig {
  /// A frame older than this (now − its capture time) stops the robot, s (the 200 ms).
  double max_frame_age_s = 0.2;
  /// No tracker step for this long stops the robot, s (ours: ten 50 ms loop periods).
  double max_tracker_stall_s = 0.5;

  /// Throws std::invalid_argument naming the field unless both are finite and positive.
  void Validate() const;
};

/// Why a Watchdog stopped the robot.
enum class WatchdogStatus {
  kOk,
  kStaleFrame,      ///< the newest frame is older than max_frame_age_s
  kTrackerStalled,  ///< no tracker step for max_tracker_stall_s
};

std::string_view ToString(WatchdogStatus status);

/// Watches the two heartbeats of the loop on one clock (seconds, e.g. steady time or the
/// twin's). A trip latches until Arm() is called again.
class Watchdog final {
 public:
  /// Throws std::invalid_argument for an invalid config.
  explicit Watchdog(const WatchdogConfig& config = {});

  /// Starts watching at `now_s`: the first frame and the first tracker step are due within
  /// their limits from now. Clears a trip.
  void Arm(double now_s);
  /// A frame was received; `capture_time_s` is when it was taken (its timestamp).
  void FrameReceived(double capture_time_s);
  /// The tracker finished a step at `now_s`.
  void TrackerStepped(double now_s);

  /// kOk while both heartbeats are fresh; otherwise trips (the first reason is kept) and
  /// returns it. kOk before Arm().
  WatchdogStatus Check(double now_s);
  bool armed() const { return armed_; }
  bool tripped() const { return status_ != WatchdogStatus::kOk; }
  WatchdogStatus status() const { return status_; }
  /// E.g. "stale frame: the newest is 0.31 s old (limit 0.2 s)"; empty when not tripped.
  const std::string& detail() const { return detail_; }
  const WatchdogConfig& config() const { return config_; }

 private:
  WatchdogConfig config_;
  bool armed_ = false;
  double armed_at_s_ = 0.0;
  std::optional<double> last_frame_s_;
  std::optional<double> last_step_s_;
  WatchdogStatus status_ = WatchdogStatus::kOk;
  std::string detail_;
};

/// Configuration of a SafeRobotPort.
struct SafeRobotPortConfig {
  SafetyConfig safety;
  /// Nominal time between commands, s (the controller's rate; the GoalWrapper's default
  /// 250 Hz). The filter's dt is the measured time since the last command, clamped to
  /// [0.25, 2] times this: a late command is not allowed a longer stride than two periods.
  double command_period_s = 0.004;
  /// Run everything, send nothing: commands are filtered, counted and logged, never passed on.
  bool dry_run = false;

  void Validate() const;
};

/// A core::RobotPort that filters every command through a SafetyFilter before passing it to
/// `inner`, brakes to rest once the watchdog trips (each command, or Stop(), is one braking
/// step; commands are ignored meanwhile and after), and in dry run sends nothing at all.
/// ReadState() is the inner port's.
class SafeRobotPort final : public core::RobotPort {
 public:
  /// `inner` (and `watchdog`, when given) must outlive this port. `clock_s` gives the time on
  /// the watchdog's clock (default: steady time). The filter starts from inner.ReadState() at
  /// the first command. Throws std::invalid_argument for an invalid config or limits that do
  /// not have inner.num_joints() joints.
  SafeRobotPort(core::RobotPort& inner, const SafeRobotPortConfig& config, ForwardKinematics fk = {},
                Watchdog* watchdog = nullptr, std::function<double()> clock_s = {});

  int num_joints() const override { return inner_.num_joints(); }
  core::JointState ReadState() const override { return inner_.ReadState(); }
  void CommandJointPositions(const Eigen::VectorXd& q_target) override;
  void CommandJointVelocities(const Eigen::VectorXd& qd_target) override;

  /// One braking step now (call it every control tick to stop without new commands); latches
  /// the stop like a watchdog trip. Resume() lifts it.
  void Stop(std::string_view reason);
  /// Lifts a stop: re-arms the watchdog (when given) and restarts the filter from the
  /// measured state.
  void Resume();
  /// The watchdog tripped or Stop() was called: only braking commands leave.
  bool stopping() const { return stopping_; }
  /// Stopping and the last command at rest.
  bool stopped() const { return stopping_ && filter_.at_rest(); }
  const std::string& stop_reason() const { return stop_reason_; }

  const SafetyFilter& filter() const { return filter_; }
  /// The last filtered command (empty before the first).
  const std::optional<SafetyStep>& last_step() const { return last_step_; }
  std::int64_t commands_sent() const { return sent_; }
  std::int64_t commands_suppressed() const { return suppressed_; }  ///< dry run
  std::int64_t commands_limited() const { return limited_; }        ///< shaped by some limit
  bool dry_run() const { return config_.dry_run; }

 private:
  enum class Kind { kPosition, kVelocity };
  void Command(const Eigen::VectorXd& target, Kind kind);
  double StepDt();
  void Send(const SafetyStep& step, Kind kind);

  core::RobotPort& inner_;
  SafeRobotPortConfig config_;
  Watchdog* watchdog_;
  std::function<double()> clock_s_;
  SafetyFilter filter_;
  std::optional<double> last_command_s_;
  bool stopping_ = false;
  std::string stop_reason_;
  std::optional<SafetyStep> last_step_;
  std::int64_t sent_ = 0;
  std::int64_t suppressed_ = 0;
  std::int64_t limited_ = 0;
};

/// A core::GripperPort that passes commands on unless the watchdog has tripped (an arm that
/// stops must not open or close on what it holds) or in dry run; either way they are counted.
class SafeGripperPort final : public core::GripperPort {
 public:
  /// `inner` and `watchdog` (when given) must outlive this port.
  SafeGripperPort(core::GripperPort& inner, bool dry_run, const Watchdog* watchdog = nullptr)
      : inner_(inner), dry_run_(dry_run), watchdog_(watchdog) {}

  void Move(double width_m, double speed_mps) override;
  void Grasp(double speed_mps, double force_n) override;
  core::GripperState ReadState() const override { return inner_.ReadState(); }

  std::int64_t commands_sent() const { return sent_; }
  std::int64_t commands_suppressed() const { return suppressed_; }

 private:
  bool MaySend(const char* what);

  core::GripperPort& inner_;
  bool dry_run_;
  const Watchdog* watchdog_;
  std::int64_t sent_ = 0;
  std::int64_t suppressed_ = 0;
};

}  // namespace vfas::hw
