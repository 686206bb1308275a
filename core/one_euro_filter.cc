#include "core/one_euro_filter.h"

#include <cmath>
#include <numbers>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <string>

namespace vfas::core {
namespace {

/// Smoothing factor of a first-order low-pass at `cutoff_hz` for a step of `dt_s`.
double Alpha(double cutoff_hz, double dt_s) {
  const double tau_s = 1.0 / (2.0 * std::numbers::pi * cutoff_hz);
  return 1.0 / (1.0 + tau_s / dt_s);
}

/// Throws unless `timestamp_s` is finite and later than `previous_s` (when there is one).
void CheckTimestamp(const char* who, std::optional<double> previous_s, double timestamp_s) {
  if (std::isfinite(timestamp_s) && (!previous_s || timestamp_s > *previous_s)) return;
  std::ostringstream s;
  s << who << ": timestamps must be finite and increase, got " << timestamp_s << " s";
  if (previous_s) s << " after " << *previous_s << " s";
  throw std::invalid_argument(s.str());
}

/// Rotation vector (axis · angle, rad) of a unit quaternion with w >= 0.
Eigen::Vector3d Log(const Eigen::Quaterniond& q) {
  const double s = q.vec().norm();
  if (s < 1e-12) return 2.0 * q.vec();  // first order; exact to double precision here
  return (2.0 * std::atan2(s, q.w()) / s) * q.vec();
}

Eigen::Quaterniond Exp(const Eigen::Vector3d& v) {
  const double angle = v.norm();
  if (angle < 1e-12) return Eigen::Quaterniond(1.0, 0.5 * v.x(), 0.5 * v.y(), 0.5 * v.z());
  return Eigen::Quaterniond(Eigen::AngleAxisd(angle, v / angle));
}

}  // namespace

void OneEuroConfig::Validate() const {
  const auto check = [](bool ok, const char* field, double value, const char* rule) {
    if (ok) return;
    std::ostringstream s;
    s << "OneEuroConfig: " << field << " must be " << rule << ", got " << value;
    throw std::invalid_argument(s.str());
  };
  check(std::isfinite(min_cutoff_hz) && min_cutoff_hz > 0.0, "min_cutoff_hz", min_cutoff_hz,
        "finite and > 0");
  check(std::isfinite(beta) && beta >= 0.0, "beta", beta, "finite and >= 0");
  check(std::isfinite(d_cutoff_hz) && d_cutoff_hz > 0.0, "d_cutoff_hz", d_cutoff_hz,
        "finite and > 0");
}

OneEuroFilter::OneEuroFilter(const OneEuroConfig& config) : config_(config) {
  config_.Validate();
}

double OneEuroFilter::Filter(double value, double timestamp_s) {
  if (!std::isfinite(value)) {
    throw std::invalid_argument("OneEuroFilter: value must be finite, got " +
                                std::to_string(value));
  }
  CheckTimestamp("OneEuroFilter",
                 state_ ? std::optional<double>(state_->timestamp_s) : std::nullopt, timestamp_s);
  if (!state_) {
    state_ = State{value, 0.0, timestamp_s};
    return value;
  }
  const double dt = timestamp_s - state_->timestamp_s;
  const double rate = (value - state_->value) / dt;
  state_->derivative += Alpha(config_.d_cutoff_hz, dt) * (rate - state_->derivative);
  const double cutoff = config_.min_cutoff_hz + config_.beta * std::abs(state_->derivative);
  state_->value += Alpha(cutoff, dt) * (value - state_->value);
  state_->timestamp_s = timestamp_s;
  return state_->value;
}

PoseOneEuroFilter::PoseOneEuroFilter(const PoseOneEuroConfig& config)
    : config_(config),
      position_{OneEuroFilter(config.position), OneEuroFilter(config.position),
                OneEuroFilter(config.position)} {
  config_.rotation.Validate();
}

void PoseOneEuroFilter::Reset() {
  for (OneEuroFilter& f : position_) f.Reset();
  rotation_.reset();
}

void PoseOneEuroFilter::ShiftPosition(const Eigen::Vector3d& offset_m) {
  if (!offset_m.allFinite()) {
    std::ostringstream s;
    s << "PoseOneEuroFilter::ShiftPosition: offset must be finite, got " << offset_m.transpose();
    throw std::invalid_argument(s.str());
  }
  for (int axis = 0; axis < 3; ++axis) position_[axis].Shift(offset_m(axis));
}

Eigen::Isometry3d PoseOneEuroFilter::Filter(const Eigen::Isometry3d& T, double timestamp_s) {
  if (!T.matrix().allFinite()) {
    std::ostringstream s;
    s << "PoseOneEuroFilter: pose must be finite, got\n" << T.matrix();
    throw std::invalid_argument(s.str());
  }
  Eigen::Quaterniond q(T.linear());
  q.normalize();
  CheckTimestamp("PoseOneEuroFilter",
                 rotation_ ? std::optional<double>(rotation_->timestamp_s) : std::nullopt,
                 timestamp_s);

  Eigen::Isometry3d out = Eigen::Isometry3d::Identity();
  for (int axis = 0; axis < 3; ++axis) {
    out.translation()(axis) = position_[axis].Filter(T.translation()(axis), timestamp_s);
  }
  if (!rotation_) {
    rotation_ = RotationState{q, Eigen::Vector3d::Zero(), timestamp_s};
  } else {
    RotationState& r = *rotation_;
    const double dt = timestamp_s - r.timestamp_s;
    Eigen::Quaterniond increment = r.q.conjugate() * q;
    if (increment.w() < 0.0) increment.coeffs() = -increment.coeffs();  // double cover
    const Eigen::Vector3d delta = Log(increment);
    r.rate_rad_s += Alpha(config_.rotation.d_cutoff_hz, dt) * (delta / dt - r.rate_rad_s);
    const double cutoff =
        config_.rotation.min_cutoff_hz + config_.rotation.beta * r.rate_rad_s.norm();
    r.q = (r.q * Exp(Alpha(cutoff, dt) * delta)).normalized();
    r.timestamp_s = timestamp_s;
  }
  out.linear() = rotation_->q.toRotationMatrix();
  return out;
}

}  // namespace vfas::core
