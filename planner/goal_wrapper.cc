#include "planner/goal_wrapper.h"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

namespace vfas::planner {

namespace {

// Rigid interpolation from T0 (t = 0) to T1 (t = 1): lerp of the position, slerp of the rotation.
Eigen::Isometry3d Interpolate(const Eigen::Isometry3d& T0, const Eigen::Isometry3d& T1, double t) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.translation() = (1.0 - t) * T0.translation() + t * T1.translation();
  T.linear() = Eigen::Quaterniond(T0.linear()).slerp(t, Eigen::Quaterniond(T1.linear())).toRotationMatrix();
  return T;
}

// The largest factor in [0, 1] that keeps |v_i| * factor <= limit_i for every i.
double LimitScale(const Eigen::VectorXd& v, const Eigen::VectorXd& limit) {
  double scale = 1.0;
  for (Eigen::Index i = 0; i < v.size(); ++i) {
    if (std::abs(v[i]) > limit[i]) scale = std::min(scale, limit[i] / std::abs(v[i]));
  }
  return scale;
}

}  // namespace

std::string_view to_string(WrapperStatus status) {
  switch (status) {
    case WrapperStatus::kServo: return "servo";
    case WrapperStatus::kPlanning: return "planning";
    case WrapperStatus::kFollowingPlan: return "following_plan";
    case WrapperStatus::kStoppedForSafety: return "stopped_for_safety";
    case WrapperStatus::kUnreachable: return "unreachable";
    case WrapperStatus::kHolding: return "holding";
    case WrapperStatus::kEscaping: return "escaping";
  }
  return "unknown";
}

void GoalWrapperConfig::Validate() const {
  std::ostringstream bad;
  auto positive = [&](const char* name, double v) {
    if (!(std::isfinite(v) && v > 0.0)) bad << " " << name << " " << v << " (> 0);";
  };
  auto unit = [&](const char* name, double v) {
    if (!(std::isfinite(v) && v > 0.0 && v <= 1.0)) bad << " " << name << " " << v << " ((0, 1]);";
  };
  auto non_negative = [&](const char* name, double v) {
    if (!(std::isfinite(v) && v >= 0.0)) bad << " " << name << " " << v << " (>= 0);";
  };
  positive("max_speed_mps", max_speed_mps);
  positive("max_angular_speed_radps", max_angular_speed_radps);
  positive("position_gain_per_s", position_gain_per_s);
  positive("rotation_gain_per_s", rotation_gain_per_s);
  positive("damping", damping);
  non_negative("null_space_gain_per_s", null_space_gain_per_s);
  unit("velocity_scale", velocity_scale);
  unit("acceleration_scale", acceleration_scale);
  non_negative("joint_limit_buffer_rad", joint_limit_buffer_rad);
  positive("slowdown_distance_m", slowdown_distance_m);
  unit("min_speed_scale", min_speed_scale);
  positive("lookahead_m", lookahead_m);
  positive("lookahead_rad", lookahead_rad);
  positive("lookahead_step_m", lookahead_step_m);
  positive("lookahead_step_rad", lookahead_step_rad);
  positive("stall_tolerance_m", stall_tolerance_m);
  non_negative("detour_slow_distance_m", detour_slow_distance_m);
  positive("detour_deceleration_mps2", detour_deceleration_mps2);
  positive("replan_position_tolerance_m", replan_position_tolerance_m);
  positive("replan_rotation_tolerance_rad", replan_rotation_tolerance_rad);
  positive("retry_period_s", retry_period_s);
  positive("resync_tolerance_rad", resync_tolerance_rad);
  if (!bad.str().empty()) throw std::invalid_argument("GoalWrapperConfig:" + bad.str());
  replanner.Validate();
}

GoalWrapper::GoalWrapper(const CollisionWorld& world, const GoalWrapperConfig& config)
    : world_(world), kinematics_(world.kinematics()), config_((config.Validate(), config)),
      replanner_(world, config.replanner) {
  v_max_ = kinematics_.limits().velocity * config_.velocity_scale;
  a_max_ = kinematics_.limits().acceleration * config_.acceleration_scale;
}

void GoalWrapper::Reset() {
  started_ = false;
  ClearPlan();
  retry_at_s_ = 0.0;
}

void GoalWrapper::ClearPlan() {
  plan_.clear();
  plan_started_ = false;
  segment_ = 0;
  s_rad_ = 0.0;
  sdot_radps_ = 0.0;
}

bool GoalWrapper::BrakeStep(double dt_s, TargetContact contact, Eigen::VectorXd* q, Eigen::VectorXd* qd) const {
  // (q, qd) -> qd scaled down uniformly by as much as every joint's deceleration allows:
  // |qd_i| (1 − keep) <= a_i dt for all i
  double keep = 0.0;
  for (Eigen::Index i = 0; i < qd->size(); ++i) {
    const double v = std::abs((*qd)[i]);
    if (v > 0.0) keep = std::max(keep, 1.0 - a_max_[i] * dt_s / v);
  }
  const Eigen::VectorXd q_next = *q + keep * (*qd) * dt_s;
  if (!world_.IsMotionValid(*q, q_next, contact)) return false;
  *q = q_next;
  *qd *= keep;
  return true;
}

bool GoalWrapper::Brake(double dt_s, TargetContact contact) {
  if (qd_cmd_.isZero(0.0)) return true;
  if (BrakeStep(dt_s, contact, &q_cmd_, &qd_cmd_)) return true;
  qd_cmd_.setZero();
  return false;
}

std::optional<Eigen::VectorXd> GoalWrapper::PredictStop(double dt_s, TargetContact contact) const {
  Eigen::VectorXd q = q_cmd_;
  Eigen::VectorXd qd = qd_cmd_;
  while (!qd.isZero(0.0)) {
    if (!BrakeStep(dt_s, contact, &q, &qd)) return std::nullopt;
  }
  return q;
}

Eigen::VectorXd GoalWrapper::ResolveRates(const Eigen::VectorXd& q, const Jacobian& J,
                                          const Eigen::Matrix<double, 6, 1>& twist) const {
  // (J, twist) -> J⁺ twist + (I − J⁺ J) k (q_mid − q), J⁺ = Jᵀ (J Jᵀ + λ² I)⁻¹
  const int n = kinematics_.num_joints();
  const double lambda2 = config_.damping * config_.damping;
  const Eigen::Matrix<double, 6, 6> A = J * J.transpose() + lambda2 * Eigen::Matrix<double, 6, 6>::Identity();
  const auto solver = A.ldlt();
  JointVector qd = J.transpose() * solver.solve(twist);
  if (config_.null_space_gain_per_s > 0.0) {
    const Eigen::VectorXd& mid = kinematics_.mid_range();
    const Eigen::VectorXd half_range = 0.5 * (kinematics_.limits().upper - kinematics_.limits().lower);
    // a joint at its limit is pulled at null_space_gain_per_s rad/s, one at mid-range not at all
    const JointVector pull = config_.null_space_gain_per_s * (mid - q).cwiseQuotient(half_range);
    const JointVector projected = pull - J.transpose() * solver.solve(J * pull);
    qd += projected;
  }
  return Eigen::VectorXd(qd.head(n));
}

Eigen::VectorXd GoalWrapper::ServoLower() const {
  return (kinematics_.limits().lower.array() + config_.joint_limit_buffer_rad).min(q_cmd_.array()).matrix();
}

Eigen::VectorXd GoalWrapper::ServoUpper() const {
  return (kinematics_.limits().upper.array() - config_.joint_limit_buffer_rad).max(q_cmd_.array()).matrix();
}

bool GoalWrapper::RolloutFree(const Eigen::Isometry3d& T_base_goal, TargetContact contact) const {
  const Eigen::Isometry3d T0 = kinematics_.ForwardKinematics(q_cmd_);
  const Eigen::Matrix<double, 6, 1> e = PoseError(T0, T_base_goal);
  const double distance = e.head<3>().norm();
  const double angle = e.tail<3>().norm();
  double fraction = 1.0;
  if (distance > config_.lookahead_m) fraction = std::min(fraction, config_.lookahead_m / distance);
  if (angle > config_.lookahead_rad) fraction = std::min(fraction, config_.lookahead_rad / angle);
  const int steps = std::max(1, static_cast<int>(std::ceil(std::max(fraction * distance / config_.lookahead_step_m,
                                                                    fraction * angle / config_.lookahead_step_rad))));
  const Eigen::VectorXd lo = ServoLower();
  const Eigen::VectorXd hi = ServoUpper();
  Eigen::VectorXd q = q_cmd_;
  Eigen::Isometry3d T_step = T0;
  for (int i = 1; i <= steps; ++i) {
    T_step = Interpolate(T0, T_base_goal, fraction * i / steps);
    // (q, T_step) -> two resolved-rate corrections onto the line, within the limits
    Eigen::VectorXd q_next = q;
    for (int k = 0; k < 2; ++k) {
      Eigen::Isometry3d T;
      const Jacobian J = kinematics_.CalcJacobian(q_next, &T);
      q_next += ResolveRates(q_next, J, PoseError(T, T_step));
      q_next = q_next.cwiseMax(lo).cwiseMin(hi);
    }
    if (!world_.IsMotionValid(q, q_next, contact)) return false;
    q = q_next;
  }
  const Eigen::Matrix<double, 6, 1> residual = PoseError(kinematics_.ForwardKinematics(q), T_step);
  return residual.head<3>().norm() < config_.stall_tolerance_m &&
         residual.tail<3>().norm() < config_.stall_tolerance_m * 10.0;
}

void GoalWrapper::ServoCommand(const Eigen::Isometry3d& T_base_goal, double dt_s, double speed_cap_mps,
                               double speed_scale, Eigen::VectorXd* q_next, Eigen::VectorXd* qd_next) const {
  Eigen::Isometry3d T;
  const Jacobian J = kinematics_.CalcJacobian(q_cmd_, &T);
  const Eigen::Matrix<double, 6, 1> e = PoseError(T, T_base_goal);
  // (error) -> tool twist, speed-capped and scaled by the clearance
  Eigen::Matrix<double, 6, 1> twist;
  Eigen::Vector3d v = config_.position_gain_per_s * e.head<3>();
  Eigen::Vector3d w = config_.rotation_gain_per_s * e.tail<3>();
  const double v_cap = speed_cap_mps * speed_scale;
  const double w_cap = config_.max_angular_speed_radps * speed_scale;
  if (v.norm() > v_cap) v *= v_cap / v.norm();
  if (w.norm() > w_cap) w *= w_cap / w.norm();
  twist << v, w;
  // (twist) -> joint rates within the velocity, then the acceleration limits, then the position limits
  Eigen::VectorXd qd = ResolveRates(q_cmd_, J, twist);
  qd *= LimitScale(qd, v_max_);
  const Eigen::VectorXd change = qd - qd_cmd_;
  qd = qd_cmd_ + change * LimitScale(change, a_max_ * dt_s);
  const Eigen::VectorXd lo = ServoLower();
  const Eigen::VectorXd hi = ServoUpper();
  Eigen::VectorXd q = q_cmd_ + qd * dt_s;
  for (Eigen::Index i = 0; i < q.size(); ++i) {
    const double clamped = std::clamp(q[i], lo[i], hi[i]);
    if (clamped != q[i]) {
      q[i] = clamped;
      qd[i] = (q[i] - q_cmd_[i]) / dt_s;
    }
  }
  *q_next = std::move(q);
  *qd_next = std::move(qd);
}

bool GoalWrapper::ServoStep(const Eigen::Isometry3d& T_base_goal, double dt_s, double speed_cap_mps,
                            double speed_scale, TargetContact contact, Eigen::VectorXd* q_next,
                            Eigen::VectorXd* qd_next) const {
  Eigen::VectorXd q, qd;
  ServoCommand(T_base_goal, dt_s, speed_cap_mps, speed_scale, &q, &qd);
  if (!world_.IsMotionValid(q_cmd_, q, contact)) return false;
  *q_next = std::move(q);
  *qd_next = std::move(qd);
  return true;
}

bool GoalWrapper::EscapeStep(const Eigen::Isometry3d& T_base_goal, double dt_s, double speed_cap_mps,
                             double clearance_m, TargetContact contact, Eigen::VectorXd* q_next,
                             Eigen::VectorXd* qd_next) const {
  // one tick moves at most speed × dt (a few millimetres): its end's clearance decides
  const double horizon = world_.config().margin_m + config_.slowdown_distance_m;
  double best = clearance_m;
  bool found = false;
  const auto consider = [&](const Eigen::Isometry3d& T_goal) {
    Eigen::VectorXd q, qd;
    ServoCommand(T_goal, dt_s, speed_cap_mps, config_.min_speed_scale, &q, &qd);
    const double clearance = world_.Clearance(q, contact, horizon);
    if (clearance > best + 1e-6) {
      best = clearance;
      *q_next = std::move(q);
      *qd_next = std::move(qd);
      found = true;
    }
  };
  consider(T_base_goal);
  if (found) return true;
  const Eigen::Isometry3d T = kinematics_.ForwardKinematics(q_cmd_);
  constexpr double kEscapeM = 0.05;  // goal distance of each direction (the speed caps the step)
  const Eigen::Vector3d directions[] = {Eigen::Vector3d::UnitX(),  -Eigen::Vector3d::UnitX(),
                                        Eigen::Vector3d::UnitY(),  -Eigen::Vector3d::UnitY(),
                                        Eigen::Vector3d::UnitZ(),  -Eigen::Vector3d::UnitZ(),
                                        -T.linear().col(2)};
  for (const Eigen::Vector3d& d : directions) consider(Eigen::Translation3d(kEscapeM * d) * T);
  if (found || best > 0.0) return found;
  // touching or overlapping: the distance is 0 everywhere near, so the tool moves the way that
  // takes the touching capsule (one of the tool's) away from what it touches, if that step
  // touches nothing new
  const ClearanceReport touching = world_.ClearanceWithPair(q_cmd_, contact, horizon);
  if (touching.away_base.isZero() || !touching.on_tool) return false;  // not a part the tool's motion moves away
  Eigen::VectorXd q, qd;
  ServoCommand(Eigen::Translation3d(kEscapeM * touching.away_base) * T, dt_s, speed_cap_mps, config_.min_speed_scale,
               &q, &qd);
  const ClearanceReport after = world_.ClearanceWithPair(q, contact, horizon);
  if (after.distance_m <= 0.0 && (after.robot_link != touching.robot_link || after.other != touching.other)) {
    return false;
  }
  *q_next = std::move(q);
  *qd_next = std::move(qd);
  return true;
}

bool GoalWrapper::RetargetPlan(const Eigen::Isometry3d& T_base_goal, TargetContact contact) {
  // (moved goal) -> an IK solution near the plan's end, reached by a free straight motion from
  // the plan's second-to-last waypoint (replacing the end, when that segment is still ahead)
  // or from its end (appended)
  IkOptions ik = config_.replanner.ik;
  ik.num_random_seeds = 0;
  ik.max_solutions = 1;
  const Eigen::VectorXd seeds[] = {plan_.back()};
  const auto free = [&](const Eigen::VectorXd& q) { return world_.IsValid(q, contact); };
  const std::vector<IkSolution> solutions = kinematics_.SolveIk(T_base_goal, seeds, ik, free);
  if (solutions.empty()) return false;
  const Eigen::VectorXd& q_goal = solutions.front().q;
  const std::size_t n = plan_.size();
  if (plan_started_ && segment_ + 2 < n && world_.IsMotionValid(plan_[n - 2], q_goal, contact)) {
    plan_.back() = q_goal;
  } else if (world_.IsMotionValid(plan_.back(), q_goal, contact)) {
    plan_.push_back(q_goal);
  } else {
    return false;
  }
  T_base_plan_goal_ = T_base_goal;
  return true;
}

WrapperStatus GoalWrapper::FollowPlan(double dt_s, double speed_cap_mps, double detour_cap_mps,
                                      TargetContact contact) {
  if (!plan_started_) {
    // brake first; then start the plan from where the arm stopped
    if (!Brake(dt_s, contact)) {
      ClearPlan();
      return WrapperStatus::kStoppedForSafety;
    }
    if (!qd_cmd_.isZero(0.0)) return WrapperStatus::kPlanning;
    if ((q_cmd_ - plan_.front()).norm() > 1e-12) {
      if (!world_.IsMotionValid(q_cmd_, plan_.front(), contact)) {
        ClearPlan();
        return WrapperStatus::kStoppedForSafety;
      }
      plan_.insert(plan_.begin(), q_cmd_);
    }
    plan_started_ = true;
  }
  const Eigen::VectorXd& w0 = plan_[segment_];
  const Eigen::VectorXd& w1 = plan_[segment_ + 1];
  const double length = (w1 - w0).norm();
  const Eigen::VectorXd u = length > 0.0 ? Eigen::VectorXd((w1 - w0) / length) : Eigen::VectorXd::Zero(w0.size());
  // the rest of the segment must still be free (obstacles move)
  if (!world_.IsMotionValid(q_cmd_, w1, contact)) {
    if (!Brake(dt_s, contact)) qd_cmd_.setZero();
    ClearPlan();
    return WrapperStatus::kStoppedForSafety;
  }
  // (segment, speed) -> trapezoidal path speed within the joint and tool limits, zero at the end
  double sdot_max = std::numeric_limits<double>::infinity();
  double sddot_max = std::numeric_limits<double>::infinity();
  for (Eigen::Index i = 0; i < u.size(); ++i) {
    if (std::abs(u[i]) < 1e-12) continue;
    sdot_max = std::min(sdot_max, v_max_[i] / std::abs(u[i]));
    sddot_max = std::min(sddot_max, a_max_[i] / std::abs(u[i]));
  }
  Eigen::Isometry3d T;
  const Jacobian J = kinematics_.CalcJacobian(q_cmd_, &T);
  const Eigen::Matrix<double, 6, 1> tool_rate = J * u;  // tool twist per unit path speed
  double cap_mps = speed_cap_mps;
  if (detour_cap_mps > speed_cap_mps) {
    const double beyond = (T.translation() - T_base_plan_goal_.translation()).norm() - config_.detour_slow_distance_m;
    if (beyond > 0.0) {
      cap_mps = std::min(detour_cap_mps, std::sqrt(speed_cap_mps * speed_cap_mps +
                                                   2.0 * config_.detour_deceleration_mps2 * beyond));
    }
  }
  if (tool_rate.head<3>().norm() > 1e-9) sdot_max = std::min(sdot_max, cap_mps / tool_rate.head<3>().norm());
  if (tool_rate.tail<3>().norm() > 1e-9) {
    sdot_max = std::min(sdot_max, config_.max_angular_speed_radps / tool_rate.tail<3>().norm());
  }
  const double remaining = length - s_rad_;
  const double a = sddot_max;
  // the fastest speed from which discrete braking at `a` still stops within `remaining`
  const double stoppable = -0.5 * a * dt_s + std::sqrt(0.25 * a * a * dt_s * dt_s + 2.0 * a * std::max(0.0, remaining));
  double sdot = std::min({sdot_radps_ + a * dt_s, sdot_max, stoppable});
  sdot = std::max(sdot, std::max(0.0, sdot_radps_ - a * dt_s));
  double s = s_rad_ + sdot * dt_s;
  bool segment_done = false;
  if (s >= length - 1e-9 || (sdot <= 1e-9 && remaining < 1e-6)) {
    s = length;
    sdot = 0.0;
    segment_done = true;
  }
  const Eigen::VectorXd q_next = w0 + s * u;
  if (!world_.IsMotionValid(q_cmd_, q_next, contact)) {
    qd_cmd_.setZero();
    ClearPlan();
    return WrapperStatus::kStoppedForSafety;
  }
  qd_cmd_ = (q_next - q_cmd_) / dt_s;
  if (segment_done) qd_cmd_.setZero();
  q_cmd_ = q_next;
  s_rad_ = s;
  sdot_radps_ = sdot;
  if (segment_done) {
    ++segment_;
    s_rad_ = 0.0;
    if (segment_ + 1 >= plan_.size()) ClearPlan();
  }
  return WrapperStatus::kFollowingPlan;
}

TickResult GoalWrapper::Tick(const Eigen::Isometry3d& T_base_goal, const core::JointState& measured, double dt_s,
                             const TickOptions& options) {
  CheckRigid(T_base_goal, "GoalWrapper::Tick: T_base_goal");
  kinematics_.CheckJoints(measured.q, "GoalWrapper::Tick: measured.q");
  if (!(std::isfinite(dt_s) && dt_s > 0.0)) {
    throw std::invalid_argument("GoalWrapper::Tick: dt_s must be positive and finite, got " + std::to_string(dt_s));
  }
  if (std::isnan(options.max_speed_mps) || options.max_speed_mps < 0.0) {
    throw std::invalid_argument("GoalWrapper::Tick: options.max_speed_mps must be >= 0, got " +
                                std::to_string(options.max_speed_mps));
  }
  if (!(options.detour_speed_mps >= 0.0)) {
    throw std::invalid_argument("GoalWrapper::Tick: options.detour_speed_mps must be >= 0, got " +
                                std::to_string(options.detour_speed_mps));
  }
  time_s_ += dt_s;
  if (!started_ || (measured.q - q_cmd_).cwiseAbs().maxCoeff() > config_.resync_tolerance_rad) {
    q_cmd_ = measured.q.cwiseMax(kinematics_.limits().lower).cwiseMin(kinematics_.limits().upper);
    qd_cmd_ = Eigen::VectorXd::Zero(q_cmd_.size());
    ClearPlan();
    started_ = true;
  }
  const TargetContact contact = options.contact;
  const double speed_cap = std::min(options.max_speed_mps, config_.max_speed_mps);
  const double detour_cap = std::min(std::max(options.detour_speed_mps, speed_cap), config_.max_speed_mps);
  TickResult result;
  const double margin = world_.config().margin_m;
  result.clearance_m = world_.Clearance(q_cmd_, contact, margin + config_.slowdown_distance_m);
  const double speed_scale =
      std::clamp((result.clearance_m - margin) / config_.slowdown_distance_m, config_.min_speed_scale, 1.0);
  auto finish = [&](WrapperStatus status) {
    result.status = status;
    result.q_target = q_cmd_;
    result.qd_target = qd_cmd_;
    return result;
  };

  if (options.hold) {
    ClearPlan();
    Brake(dt_s, contact);
    return finish(WrapperStatus::kHolding);
  }
  // the command within a margin (something came to the robot): step out of it first
  if (!world_.IsValid(q_cmd_, contact)) {
    ClearPlan();
    Eigen::VectorXd q_next, qd_next;
    if (EscapeStep(T_base_goal, dt_s, speed_cap, result.clearance_m, contact, &q_next, &qd_next)) {
      q_cmd_ = q_next;
      qd_cmd_ = qd_next;
      return finish(WrapperStatus::kEscaping);
    }
    qd_cmd_.setZero();  // nothing widens it: hold
    return finish(WrapperStatus::kStoppedForSafety);
  }
  if (!plan_.empty()) {
    const Eigen::Matrix<double, 6, 1> moved = PoseError(T_base_plan_goal_, T_base_goal);
    const bool goal_moved = moved.head<3>().norm() > config_.replan_position_tolerance_m ||
                            moved.tail<3>().norm() > config_.replan_rotation_tolerance_rad;
    if (!goal_moved || RetargetPlan(T_base_goal, contact)) {
      return finish(FollowPlan(dt_s, speed_cap, detour_cap, contact));
    }
    ClearPlan();
  }

  // no plan: servo while the straight motion is free
  if (RolloutFree(T_base_goal, contact)) {
    Eigen::VectorXd q_next, qd_next;
    if (ServoStep(T_base_goal, dt_s, speed_cap, speed_scale, contact, &q_next, &qd_next)) {
      q_cmd_ = q_next;
      qd_cmd_ = qd_next;
      return finish(WrapperStatus::kServo);
    }
  }
  // blocked: brake while waiting for a retry, else plan from where braking stops
  if (time_s_ < retry_at_s_) {
    if (!Brake(dt_s, contact)) return finish(WrapperStatus::kStoppedForSafety);
    return finish(failure_status_);
  }
  const std::optional<Eigen::VectorXd> q_stop = PredictStop(dt_s, contact);
  if (!q_stop) qd_cmd_.setZero();  // braking is not free: hold here and plan from here
  const Eigen::VectorXd start = q_stop ? *q_stop : q_cmd_;
  result.plan = replanner_.PlanToPose(start, T_base_goal, contact);
  ++num_replans_;
  const PlanResult& plan = *result.plan;
  const bool moves = plan.status == PlanStatus::kSolved && (plan.path.back() - plan.path.front()).norm() > 1e-6;
  if (!moves) {
    failure_status_ = plan.status == PlanStatus::kNoIkSolution ? WrapperStatus::kUnreachable
                                                               : WrapperStatus::kStoppedForSafety;
    retry_at_s_ = time_s_ + config_.retry_period_s;
    if (!Brake(dt_s, contact)) return finish(WrapperStatus::kStoppedForSafety);
    return finish(failure_status_);
  }
  plan_ = plan.path;
  T_base_plan_goal_ = T_base_goal;
  plan_started_ = false;
  segment_ = 0;
  s_rad_ = 0.0;
  sdot_radps_ = 0.0;
  const WrapperStatus status = FollowPlan(dt_s, speed_cap, detour_cap, contact);
  return finish(status == WrapperStatus::kFollowingPlan ? WrapperStatus::kPlanning : status);
}

}  // namespace vfas::planner
