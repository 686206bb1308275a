#include "core/grasp_predictor.h"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>
#include <string>

namespace vfas::core {
namespace {

void Require(bool ok, const std::string& field, double value, const std::string& rule) {
  if (ok) return;
  std::ostringstream s;
  s << "GraspPredictorConfig: " << field << " must be " << rule << ", got " << value;
  throw std::invalid_argument(s.str());
}

const GraspPredictorConfig& Validated(const GraspPredictorConfig& config) {
  config.Validate();
  return config;
}

// The velocity prior of a new Kalman track: ±max speed (one σ).
constexpr double kInitialSpeedSigmaShare = 1.0;

}  // namespace

void GraspPredictorConfig::Validate() const {
  const auto positive = [](double x) { return std::isfinite(x) && x > 0.0; };
  Require(positive(acceleration_sigma_mps2), "acceleration_sigma_mps2", acceleration_sigma_mps2, "finite and > 0");
  Require(positive(measurement_sigma_m), "measurement_sigma_m", measurement_sigma_m, "finite and > 0");
  Require(positive(max_speed_mps), "max_speed_mps", max_speed_mps, "finite and > 0");
  Require(positive(max_age_s), "max_age_s", max_age_s, "finite and > 0");
  Require(positive(velocity_smoothing_s), "velocity_smoothing_s", velocity_smoothing_s, "finite and > 0");
}

GraspPredictor::GraspPredictor(const GraspPredictorConfig& config) : config_(Validated(config)) {}

void GraspPredictor::Reset() {
  last_time_s_.reset();
  num_updates_ = 0;
  has_measured_velocity_ = false;
  v_.setZero();
}

void GraspPredictor::Update(const Eigen::Isometry3d& T_base_grasp, double timestamp_s,
                            const std::optional<Eigen::Vector3d>& measured_velocity_mps) {
  if (!T_base_grasp.matrix().allFinite() || !std::isfinite(timestamp_s) ||
      (measured_velocity_mps && !measured_velocity_mps->allFinite())) {
    throw std::invalid_argument("GraspPredictor::Update: the pose, timestamp and velocity must be finite");
  }
  if (last_time_s_ && !(timestamp_s > *last_time_s_)) {
    throw std::invalid_argument("GraspPredictor::Update: timestamps must increase, got " +
                                std::to_string(timestamp_s) + " s after " + std::to_string(*last_time_s_) + " s");
  }
  const Eigen::Vector3d z = T_base_grasp.translation();
  if (config_.kind == GraspPredictorConfig::Kind::kMotionField) {
    FilterMeasuredVelocity(timestamp_s, measured_velocity_mps);
    p_ = z;
  } else if (!last_time_s_ || config_.kind == GraspPredictorConfig::Kind::kNone) {
    p_ = z;
    v_.setZero();
    const double r = config_.measurement_sigma_m * config_.measurement_sigma_m;
    const double s_v = kInitialSpeedSigmaShare * config_.max_speed_mps;
    P_pp_.setConstant(r);
    P_pv_.setZero();
    P_vv_.setConstant(s_v * s_v);
  } else {
    const double dt = timestamp_s - *last_time_s_;
    if (config_.kind == GraspPredictorConfig::Kind::kConstantVelocity) {
      v_ = (z - p_) / dt;
      p_ = z;
    } else {
      // predict (p, v) and its covariance, then correct with the measured position, per axis
      const double q = config_.acceleration_sigma_mps2 * config_.acceleration_sigma_mps2;
      const double r = config_.measurement_sigma_m * config_.measurement_sigma_m;
      for (int i = 0; i < 3; ++i) {
        const double p = p_[i] + dt * v_[i];
        const double pp = P_pp_[i] + 2.0 * dt * P_pv_[i] + dt * dt * P_vv_[i] + q * dt * dt * dt * dt / 4.0;
        const double pv = P_pv_[i] + dt * P_vv_[i] + q * dt * dt * dt / 2.0;
        const double vv = P_vv_[i] + q * dt * dt;
        const double s = pp + r;
        const double k_p = pp / s, k_v = pv / s;
        const double innovation = z[i] - p;
        p_[i] = p + k_p * innovation;
        v_[i] += k_v * innovation;
        P_pp_[i] = (1.0 - k_p) * pp;
        P_pv_[i] = (1.0 - k_p) * pv;
        P_vv_[i] = vv - k_v * pv;
      }
    }
  }
  const double speed = v_.norm();
  if (speed > config_.max_speed_mps) v_ *= config_.max_speed_mps / speed;
  last_time_s_ = timestamp_s;
  ++num_updates_;
}

void GraspPredictor::FilterMeasuredVelocity(double timestamp_s,
                                            const std::optional<Eigen::Vector3d>& measured_velocity_mps) {
  // first-order low-pass of the measured velocity; without a measurement it decays to zero
  const double keep = last_time_s_ ? std::exp(-(timestamp_s - *last_time_s_) / config_.velocity_smoothing_s) : 0.0;
  if (measured_velocity_mps) {
    v_ = has_measured_velocity_ ? keep * v_ + (1.0 - keep) * *measured_velocity_mps : *measured_velocity_mps;
    has_measured_velocity_ = true;
  } else {
    v_ *= keep;
  }
}

Eigen::Vector3d GraspPredictor::Velocity(double time_s) const {
  const bool measured = config_.kind == GraspPredictorConfig::Kind::kMotionField;
  if (config_.kind == GraspPredictorConfig::Kind::kNone || !last_time_s_ ||
      (measured ? !has_measured_velocity_ : num_updates_ < 2) || time_s - *last_time_s_ > config_.max_age_s) {
    return Eigen::Vector3d::Zero();
  }
  return v_;
}

Eigen::Vector3d GraspPredictor::Displacement(double time_s) const {
  if (!last_time_s_) return Eigen::Vector3d::Zero();
  return Velocity(time_s) * std::max(0.0, time_s - *last_time_s_);
}

}  // namespace vfas::core
