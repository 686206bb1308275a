#include "hw/safety.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <sstream>
#include <stdexcept>

#include <spdlog/spdlog.h>

namespace vfas::hw {
namespace {

std::string Num(double x) {
  std::ostringstream s;
  s << x;
  return s.str();
}

void RequirePositive(double value, const char* field) {
  if (!(std::isfinite(value) && value > 0.0)) {
    throw std::invalid_argument(std::string(field) + " must be finite and positive, got " + Num(value));
  }
}

// Largest speed v >= 0 from which a joint decelerating at `a` in steps of `dt` stops within
// `distance`: v·dt + v²/(2a) <= distance (a bound on the discrete stopping distance).
double StoppingSpeed(double distance, double a, double dt) {
  if (distance <= 0.0) return 0.0;
  return a * (-dt + std::sqrt(dt * dt + 2.0 * distance / a));
}

// Largest s in [0, 1] with ok(s), given !ok(1) and that ok holds below some threshold (14
// halvings: 6e-5 of the step). ok(0) false gives 0.
template <typename Ok>
double Bisect(Ok ok) {
  if (!ok(0.0)) return 0.0;
  double lo = 0.0, hi = 1.0;
  for (int i = 0; i < 14; ++i) {
    const double mid = 0.5 * (lo + hi);
    (ok(mid) ? lo : hi) = mid;
  }
  return lo;
}

}  // namespace

// ---- limits ----

JointLimitSet JointLimitSet::Panda() {
  JointLimitSet l;
  l.q_max_rad.resize(7);
  l.q_min_rad.resize(7);
  l.qd_max_radps.resize(7);
  l.qdd_max_radps2.resize(7);
  l.q_max_rad << 2.8973, 1.7628, 2.8973, -0.0698, 2.8973, 3.7525, 2.8973;
  l.q_min_rad << -2.8973, -1.7628, -2.8973, -3.0718, -2.8973, -0.0175, -2.8973;
  l.qd_max_radps << 2.1750, 2.1750, 2.1750, 2.1750, 2.6100, 2.6100, 2.6100;
  l.qdd_max_radps2 << 15.0, 7.5, 10.0, 12.5, 15.0, 20.0, 20.0;
  return l;
}

void JointLimitSet::Validate() const {
  const Eigen::Index n = q_min_rad.size();
  if (n == 0 || q_max_rad.size() != n || qd_max_radps.size() != n || qdd_max_radps2.size() != n) {
    throw std::invalid_argument("JointLimitSet: q_min_rad, q_max_rad, qd_max_radps and qdd_max_radps2 need one value "
                                "per joint, got sizes " + std::to_string(n) + ", " + std::to_string(q_max_rad.size()) +
                                ", " + std::to_string(qd_max_radps.size()) + ", " +
                                std::to_string(qdd_max_radps2.size()));
  }
  for (Eigen::Index i = 0; i < n; ++i) {
    const std::string joint = "JointLimitSet: joint " + std::to_string(i + 1) + ": ";
    if (!(std::isfinite(q_min_rad[i]) && std::isfinite(q_max_rad[i]) && q_min_rad[i] < q_max_rad[i])) {
      throw std::invalid_argument(joint + "q_min_rad " + Num(q_min_rad[i]) + " must be below q_max_rad " +
                                  Num(q_max_rad[i]));
    }
    RequirePositive(qd_max_radps[i], (joint + "qd_max_radps").c_str());
    RequirePositive(qdd_max_radps2[i], (joint + "qdd_max_radps2").c_str());
  }
}

void CartesianLimitSet::Validate() const {
  RequirePositive(linear_velocity_mps, "CartesianLimitSet: linear_velocity_mps");
  RequirePositive(angular_velocity_radps, "CartesianLimitSet: angular_velocity_radps");
  RequirePositive(linear_acceleration_mps2, "CartesianLimitSet: linear_acceleration_mps2");
  RequirePositive(angular_acceleration_radps2, "CartesianLimitSet: angular_acceleration_radps2");
}

void SafetyConfig::Validate() const {
  joints.Validate();
  cartesian.Validate();
  if (!(std::isfinite(limit_fraction) && limit_fraction > 0.0 && limit_fraction <= 1.0)) {
    throw std::invalid_argument("SafetyConfig: limit_fraction must be in (0, 1], got " + Num(limit_fraction));
  }
}

std::string SafetyLimitNames(unsigned limited) {
  static constexpr std::pair<unsigned, const char*> kNames[] = {
      {kLimitJointPosition, "joint_position"},
      {kLimitJointVelocity, "joint_velocity"},
      {kLimitJointAcceleration, "joint_acceleration"},
      {kLimitCartesianVelocity, "cartesian_velocity"},
      {kLimitCartesianAcceleration, "cartesian_acceleration"}};
  std::string names;
  for (const auto& [bit, name] : kNames) {
    if (!(limited & bit)) continue;
    if (!names.empty()) names += '|';
    names += name;
  }
  return names.empty() ? "none" : names;
}

// ---- filter ----

SafetyFilter::SafetyFilter(const SafetyConfig& config, ForwardKinematics fk) : config_(config), fk_(std::move(fk)) {
  config_.Validate();
  limits_ = config_.joints;
  limits_.qd_max_radps *= config_.limit_fraction;
  limits_.qdd_max_radps2 *= config_.limit_fraction;
  cartesian_ = config_.cartesian;
  cartesian_.linear_velocity_mps *= config_.limit_fraction;
  cartesian_.angular_velocity_radps *= config_.limit_fraction;
  cartesian_.linear_acceleration_mps2 *= config_.limit_fraction;
  cartesian_.angular_acceleration_radps2 *= config_.limit_fraction;
}

void SafetyFilter::Reset(const Eigen::VectorXd& q_rad, const Eigen::VectorXd& qd_radps) {
  const int n = limits_.size();
  if (q_rad.size() != n || (qd_radps.size() != 0 && qd_radps.size() != n)) {
    throw std::invalid_argument("SafetyFilter::Reset: expected " + std::to_string(n) + " joints, got q " +
                                std::to_string(q_rad.size()) + ", qd " + std::to_string(qd_radps.size()));
  }
  if (!q_rad.allFinite() || !qd_radps.allFinite()) {
    throw std::invalid_argument("SafetyFilter::Reset: the state is not finite");
  }
  step_ = SafetyStep{};
  last_target_.reset();
  step_.q_rad = q_rad;
  step_.qd_radps = qd_radps.size() == 0 ? Eigen::VectorXd::Zero(n) : Eigen::VectorXd(qd_radps);
  initialized_ = true;
  twist_ = Twist{};
  if (fk_) {
    T_tcp_ = fk_(step_.q_rad);
    // the measured velocity's twist, by a 1 ms finite difference
    twist_ = TwistOf(step_.qd_radps, 1e-3, nullptr);
    step_.tcp_speed_mps = twist_.v.norm();
    step_.tcp_angular_speed_radps = twist_.w.norm();
  }
}

void SafetyFilter::CheckReady(const Eigen::VectorXd& v, const char* what, double dt_s) const {
  if (!initialized_) throw std::logic_error("SafetyFilter: Reset() must come before the first command");
  if (v.size() != limits_.size()) {
    throw std::invalid_argument(std::string("SafetyFilter: ") + what + " has " + std::to_string(v.size()) +
                                " values, expected " + std::to_string(limits_.size()));
  }
  if (!v.allFinite()) throw std::invalid_argument(std::string("SafetyFilter: ") + what + " is not finite");
  if (!(std::isfinite(dt_s) && dt_s > 0.0)) {
    throw std::invalid_argument("SafetyFilter: dt_s must be positive, got " + Num(dt_s));
  }
}

SafetyFilter::Twist SafetyFilter::TwistOf(const Eigen::VectorXd& qd, double dt_s, Eigen::Isometry3d* T_next) const {
  const Eigen::Isometry3d T = fk_(step_.q_rad + qd * dt_s);
  Twist twist;
  twist.v = (T.translation() - T_tcp_.translation()) / dt_s;
  const Eigen::AngleAxisd relative(T_tcp_.linear().transpose() * T.linear());
  twist.w = T_tcp_.linear() * relative.axis() * (relative.angle() / dt_s);
  if (T_next) *T_next = T;
  return twist;
}

const SafetyStep& SafetyFilter::FilterPosition(const Eigen::VectorXd& q_target_rad, double dt_s) {
  CheckReady(q_target_rad, "position target", dt_s);
  // (target, its velocity since the last one) -> request: the target's velocity, plus the lag
  // behind it closed no faster than every joint could still stop within its share of it
  const int n = limits_.size();
  const Eigen::VectorXd v_target =
      last_target_ ? Eigen::VectorXd((q_target_rad - *last_target_) / dt_s) : Eigen::VectorXd::Zero(n);
  last_target_ = q_target_rad;
  const Eigen::VectorXd lag = q_target_rad - step_.q_rad - v_target * dt_s;
  double scale = 1.0;
  for (int i = 0; i < n; ++i) {
    const double d = std::abs(lag[i]);
    if (d > 0.0) scale = std::min(scale, StoppingSpeed(d, limits_.qdd_max_radps2[i], dt_s) * dt_s / d);
  }
  return Apply(v_target + scale * lag / dt_s, dt_s);
}

const SafetyStep& SafetyFilter::FilterVelocity(const Eigen::VectorXd& qd_target_radps, double dt_s) {
  CheckReady(qd_target_radps, "velocity target", dt_s);
  last_target_.reset();
  return Apply(qd_target_radps, dt_s);
}

const SafetyStep& SafetyFilter::Brake(double dt_s) {
  CheckReady(step_.q_rad, "state", dt_s);
  last_target_.reset();
  return Apply(Eigen::VectorXd::Zero(limits_.size()), dt_s);
}

const SafetyStep& SafetyFilter::Apply(const Eigen::VectorXd& qd_request, double dt_s) {
  const int n = limits_.size();
  const Eigen::VectorXd q = step_.q_rad;
  const Eigen::VectorXd qd_prev = step_.qd_radps;
  unsigned limited = kLimitNone;

  // (request) -> scaled as a whole to the velocity limits and the stopping speeds
  double scale = 1.0;
  for (int i = 0; i < n; ++i) {
    const double v_max = limits_.qd_max_radps[i];
    const double a = limits_.qdd_max_radps2[i];
    const double stop_up = StoppingSpeed(limits_.q_max_rad[i] - q[i], a, dt_s);
    const double stop_down = StoppingSpeed(q[i] - limits_.q_min_rad[i], a, dt_s);
    const double hi = std::min(v_max, stop_up);
    const double lo = -std::min(v_max, stop_down);
    const double r = qd_request[i];
    if (r > hi) {
      scale = std::min(scale, hi / r);
      limited |= stop_up < v_max ? kLimitJointPosition : kLimitJointVelocity;
    } else if (r < lo) {
      scale = std::min(scale, lo / r);
      limited |= stop_down < v_max ? kLimitJointPosition : kLimitJointVelocity;
    }
  }
  Eigen::VectorXd qd = scale * qd_request;

  // (joint velocity) -> scaled to the TCP's velocity limits
  const auto within_velocity = [&](const Twist& t) {
    return t.v.norm() <= cartesian_.linear_velocity_mps && t.w.norm() <= cartesian_.angular_velocity_radps;
  };
  if (fk_ && !within_velocity(TwistOf(qd, dt_s, nullptr))) {
    limited |= kLimitCartesianVelocity;
    const Eigen::VectorXd full = qd;
    qd = Bisect([&](double s) { return within_velocity(TwistOf(s * full, dt_s, nullptr)); }) * full;
  }

  // (velocity) -> each joint's change clamped to the acceleration limit
  for (int i = 0; i < n; ++i) {
    const double dv = limits_.qdd_max_radps2[i] * dt_s;
    const double clamped = std::clamp(qd[i], qd_prev[i] - dv, qd_prev[i] + dv);
    if (clamped != qd[i]) limited |= kLimitJointAcceleration;
    qd[i] = clamped;
  }

  // (velocity) -> pulled back towards the previous one until the TCP's acceleration holds
  if (fk_) {
    const auto within = [&](const Eigen::VectorXd& x) {
      const Twist t = TwistOf(x, dt_s, nullptr);
      return within_velocity(t) &&
             (t.v - twist_.v).norm() <= cartesian_.linear_acceleration_mps2 * dt_s &&
             (t.w - twist_.w).norm() <= cartesian_.angular_acceleration_radps2 * dt_s;
    };
    if (!within(qd)) {
      limited |= kLimitCartesianAcceleration;
      const Eigen::VectorXd target = qd;
      const double lambda = Bisect([&](double s) { return within(qd_prev + s * (target - qd_prev)); });
      qd = qd_prev + lambda * (target - qd_prev);
    }
  }

  // (velocity) -> positions, never further outside a limit than now
  Eigen::VectorXd q_next = q + qd * dt_s;
  for (int i = 0; i < n; ++i) {
    const double upper = std::max(limits_.q_max_rad[i], q[i]);
    const double lower = std::min(limits_.q_min_rad[i], q[i]);
    if (q_next[i] > upper || q_next[i] < lower) {
      limited |= kLimitJointPosition;
      q_next[i] = std::clamp(q_next[i], lower, upper);
    }
  }
  step_.qd_radps = (q_next - q) / dt_s;
  step_.q_rad = q_next;
  step_.limited = limited;
  if (fk_) {
    const Eigen::Isometry3d T_previous = T_tcp_;
    const Eigen::Isometry3d T_next = fk_(q_next);
    twist_.v = (T_next.translation() - T_previous.translation()) / dt_s;
    const Eigen::AngleAxisd relative(T_previous.linear().transpose() * T_next.linear());
    twist_.w = T_previous.linear() * relative.axis() * (relative.angle() / dt_s);
    T_tcp_ = T_next;
    step_.tcp_speed_mps = twist_.v.norm();
    step_.tcp_angular_speed_radps = twist_.w.norm();
  }
  return step_;
}

// ---- watchdog ----

void WatchdogConfig::Validate() const {
  RequirePositive(max_frame_age_s, "WatchdogConfig: max_frame_age_s");
  RequirePositive(max_tracker_stall_s, "WatchdogConfig: max_tracker_stall_s");
}

std::string_view ToString(WatchdogStatus status) {
  switch (status) {
    case WatchdogStatus::kOk: return "ok";
    case WatchdogStatus::kStaleFrame: return "stale_frame";
    case WatchdogStatus::kTrackerStalled: return "tracker_stalled";
  }
  return "unknown";
}

Watchdog::Watchdog(const WatchdogConfig& config) : config_(config) { config_.Validate(); }

void Watchdog::Arm(double now_s) {
  armed_ = true;
  armed_at_s_ = now_s;
  last_frame_s_.reset();
  last_step_s_.reset();
  status_ = WatchdogStatus::kOk;
  detail_.clear();
}

void Watchdog::FrameReceived(double capture_time_s) {
  if (!last_frame_s_ || capture_time_s > *last_frame_s_) last_frame_s_ = capture_time_s;
}

void Watchdog::TrackerStepped(double now_s) {
  if (!last_step_s_ || now_s > *last_step_s_) last_step_s_ = now_s;
}

WatchdogStatus Watchdog::Check(double now_s) {
  if (!armed_ || tripped()) return status_;
  const double frame_age_s = now_s - last_frame_s_.value_or(armed_at_s_);
  const double stall_s = now_s - last_step_s_.value_or(armed_at_s_);
  std::ostringstream s;
  if (frame_age_s > config_.max_frame_age_s) {
    status_ = WatchdogStatus::kStaleFrame;
    s << "stale frame: " << (last_frame_s_ ? "the newest is " : "none since arming, ") << frame_age_s
      << " s old (limit " << config_.max_frame_age_s << " s)";
  } else if (stall_s > config_.max_tracker_stall_s) {
    status_ = WatchdogStatus::kTrackerStalled;
    s << "tracker stalled: " << (last_step_s_ ? "no step for " : "no step since arming, ") << stall_s
      << " s (limit " << config_.max_tracker_stall_s << " s)";
  } else {
    return status_;
  }
  detail_ = s.str();
  return status_;
}

// ---- ports ----

void SafeRobotPortConfig::Validate() const {
  safety.Validate();
  RequirePositive(command_period_s, "SafeRobotPortConfig: command_period_s");
}

SafeRobotPort::SafeRobotPort(core::RobotPort& inner, const SafeRobotPortConfig& config, ForwardKinematics fk,
                             Watchdog* watchdog, std::function<double()> clock_s)
    : inner_(inner),
      config_(config),
      watchdog_(watchdog),
      clock_s_(std::move(clock_s)),
      filter_(config.safety, std::move(fk)) {
  config_.Validate();
  if (config_.safety.joints.size() != inner_.num_joints()) {
    throw std::invalid_argument("SafeRobotPort: the limits have " + std::to_string(config_.safety.joints.size()) +
                                " joints, the robot " + std::to_string(inner_.num_joints()));
  }
  if (!clock_s_) {
    clock_s_ = [] {
      return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
    };
  }
  if (config_.dry_run) spdlog::info("dry run: robot commands are filtered and counted, none is sent");
}

double SafeRobotPort::StepDt() {
  const double now_s = clock_s_();
  const double period = config_.command_period_s;
  const double dt = last_command_s_ ? std::clamp(now_s - *last_command_s_, 0.25 * period, 2.0 * period) : period;
  last_command_s_ = now_s;
  return dt;
}

void SafeRobotPort::Send(const SafetyStep& step, Kind kind) {
  if (step.limited != kLimitNone) ++limited_;
  last_step_ = step;
  if (config_.dry_run) {
    ++suppressed_;
    spdlog::debug("dry run: command {} not sent (limited by {})", suppressed_, SafetyLimitNames(step.limited));
    return;
  }
  if (kind == Kind::kPosition) {
    inner_.CommandJointPositions(step.q_rad);
  } else {
    inner_.CommandJointVelocities(step.qd_radps);
  }
  ++sent_;
}

void SafeRobotPort::Command(const Eigen::VectorXd& target, Kind kind) {
  const char* what = kind == Kind::kPosition ? "position target" : "velocity target";
  if (target.size() != num_joints()) {
    throw std::invalid_argument(std::string("SafeRobotPort: ") + what + " has " + std::to_string(target.size()) +
                                " values, the robot " + std::to_string(num_joints()) + " joints");
  }
  if (!target.allFinite()) throw std::invalid_argument(std::string("SafeRobotPort: ") + what + " is not finite");
  if (!filter_.initialized()) {
    const core::JointState state = inner_.ReadState();
    filter_.Reset(state.q, state.qd);
  }
  const double now_s = clock_s_();
  if (!stopping_ && watchdog_ && watchdog_->Check(now_s) != WatchdogStatus::kOk) {
    stopping_ = true;
    stop_reason_ = watchdog_->detail();
    spdlog::warn("watchdog: {}; braking the robot to rest", stop_reason_);
  }
  const double dt = StepDt();
  if (stopping_) {
    Send(filter_.Brake(dt), Kind::kPosition);
    return;
  }
  Send(kind == Kind::kPosition ? filter_.FilterPosition(target, dt) : filter_.FilterVelocity(target, dt), kind);
}

void SafeRobotPort::CommandJointPositions(const Eigen::VectorXd& q_target) { Command(q_target, Kind::kPosition); }

void SafeRobotPort::CommandJointVelocities(const Eigen::VectorXd& qd_target) { Command(qd_target, Kind::kVelocity); }

void SafeRobotPort::Stop(std::string_view reason) {
  if (!stopping_) {
    stopping_ = true;
    stop_reason_ = std::string(reason);
    spdlog::warn("stop: {}; braking the robot to rest", stop_reason_);
  }
  if (!filter_.initialized()) {
    const core::JointState state = inner_.ReadState();
    filter_.Reset(state.q, state.qd);
  }
  Send(filter_.Brake(StepDt()), Kind::kPosition);
}

void SafeRobotPort::Resume() {
  stopping_ = false;
  stop_reason_.clear();
  if (watchdog_) watchdog_->Arm(clock_s_());
  const core::JointState state = inner_.ReadState();
  filter_.Reset(state.q, state.qd);
  last_command_s_.reset();
}

bool SafeGripperPort::MaySend(const char* what) {
  if (dry_run_) {
    ++suppressed_;
    spdlog::debug("dry run: not sending gripper {}", what);
    return false;
  }
  if (watchdog_ && watchdog_->tripped()) {
    ++suppressed_;
    spdlog::warn("watchdog tripped ({}): gripper {} refused", watchdog_->detail(), what);
    return false;
  }
  ++sent_;
  return true;
}

void SafeGripperPort::Move(double width_m, double speed_mps) {
  if (!std::isfinite(width_m) || !std::isfinite(speed_mps)) {
    throw std::invalid_argument("SafeGripperPort: Move arguments must be finite");
  }
  if (MaySend("move")) inner_.Move(width_m, speed_mps);
}

void SafeGripperPort::Grasp(double speed_mps, double force_n) {
  if (!std::isfinite(speed_mps) || !std::isfinite(force_n)) {
    throw std::invalid_argument("SafeGripperPort: Grasp arguments must be finite");
  }
  if (MaySend("grasp")) inner_.Grasp(speed_mps, force_n);
}

}  // namespace vfas::hw
