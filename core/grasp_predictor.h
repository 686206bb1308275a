#pragma once

/// @file
/// A motion predictor on the tracked grasp (an option beyond the paper, whose stated
/// limitation is that faster objects need feed-forward): it estimates the grasp's linear
/// velocity from the tracked estimates and extrapolates its position, so the caller can feed
/// the motion forward into the tracker's next seed and the controller's goal. Orientation is
/// held (objects in the paper's experiments translate far more than they turn between frames).
///
/// - kConstantVelocity: v = (p_k − p_{k−1}) / (t_k − t_{k−1}) of the last two estimates.
/// - kKalman: a constant-velocity Kalman filter per axis, state (p, v), white-acceleration
///   process noise of density σ_a² (Q = σ_a² [dt⁴/4, dt³/2; dt³/2, dt²]) and position
///   measurements of variance σ_m².
/// - kMotionField: v is the motion field's velocity measured near the grasp (optical flow and
///   depth, camera motion removed; core/motion_field.h), passed to Update with each estimate
///   and low-pass filtered with time constant velocity_smoothing_s; an update without a
///   measurement lets it decay with the same time constant. Unlike the two above it does not
///   difference tracked grasps, which jump by the sampling's spread between iterations.
/// The speed is capped at max_speed_mps; an estimate older than max_age_s is not extrapolated
/// (prediction = last position).

#include <optional>

#include <Eigen/Geometry>

namespace vfas::core {

/// Parameters of the predictor.
struct GraspPredictorConfig {
  enum class Kind { kNone, kConstantVelocity, kKalman, kMotionField };
  Kind kind = Kind::kNone;
  double acceleration_sigma_mps2 = 1.0;  ///< σ_a (Kalman), m/s²
  double measurement_sigma_m = 0.005;    ///< σ_m (Kalman), m
  double velocity_smoothing_s = 0.1;     ///< time constant of the measured velocity's filter (motion field), s
  double max_speed_mps = 1.0;            ///< cap on the estimated speed, m/s
  double max_age_s = 0.5;                ///< no extrapolation beyond this after the last update, s

  /// Throws std::invalid_argument naming the offending field and value.
  void Validate() const;
};

/// The predictor of the file comment.
class GraspPredictor final {
 public:
  /// Throws std::invalid_argument when `config` is invalid.
  explicit GraspPredictor(const GraspPredictorConfig& config = {});

  /// A tracked grasp at `timestamp_s` (its frame's time), with the velocity measured near it
  /// when there is one (kMotionField uses it; the other kinds ignore it). Throws
  /// std::invalid_argument on a non-finite pose, velocity or timestamp, or a timestamp that
  /// does not increase.
  void Update(const Eigen::Isometry3d& T_base_grasp, double timestamp_s,
              const std::optional<Eigen::Vector3d>& measured_velocity_mps = std::nullopt);
  /// Forgets the track (e.g. after the track was lost).
  void Reset();

  /// The velocity estimate, base frame, m/s (zero for kNone, before two updates — before the
  /// first measured velocity for kMotionField — or when the last update is older than
  /// max_age_s at `time_s`).
  Eigen::Vector3d Velocity(double time_s) const;
  /// How far the grasp has moved from its last update to `time_s`: Velocity(time_s) ·
  /// (time_s − last update), m.
  Eigen::Vector3d Displacement(double time_s) const;
  bool initialized() const { return last_time_s_.has_value(); }
  const GraspPredictorConfig& config() const { return config_; }

 private:
  // kMotionField: v_ <- the low-pass filter of the measured velocity (Update caps its speed)
  void FilterMeasuredVelocity(double timestamp_s, const std::optional<Eigen::Vector3d>& measured_velocity_mps);

  GraspPredictorConfig config_;
  std::optional<double> last_time_s_;
  int num_updates_ = 0;
  bool has_measured_velocity_ = false;  // kMotionField: a velocity has been measured since the reset
  Eigen::Vector3d p_ = Eigen::Vector3d::Zero();  // last measured (constant velocity) or filtered position
  Eigen::Vector3d v_ = Eigen::Vector3d::Zero();
  // Kalman covariance per axis: [P_pp, P_pv, P_vv]
  Eigen::Vector3d P_pp_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d P_pv_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d P_vv_ = Eigen::Vector3d::Zero();
};

}  // namespace vfas::core
