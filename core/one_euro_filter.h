#pragma once

/// @file
/// The One Euro filter (Casiez, Roussel and Vogel, CHI 2012): a first-order low-pass filter
/// whose cutoff rises with the signal's speed, f_c = min_cutoff + beta · |ẋ̂|, ẋ̂ being the
/// derivative low-passed at d_cutoff. Slow motion is smoothed hard (jitter goes), fast motion
/// passes with little lag. Each step: α(f) = 1 / (1 + 1 / (2π f Δt)),
///   ẋ̂ = ẋ̂ + α(d_cutoff) · ((x - x̂)/Δt - ẋ̂),   x̂ = x̂ + α(f_c) · (x - x̂).
/// The first sample passes unchanged. Here for scalars and for SE(3) poses (the VFAS goal).

#include <array>
#include <optional>

#include <Eigen/Geometry>

namespace vfas::core {

/// Parameters of one One Euro filter.
struct OneEuroConfig {
  double min_cutoff_hz = 1.0;  ///< cutoff at rest, Hz
  /// Cutoff increase per unit of speed, Hz per (signal unit / s): 1/m for positions, 1/rad for
  /// rotations.
  double beta = 0.0;
  double d_cutoff_hz = 1.0;    ///< cutoff of the derivative estimate, Hz

  /// Throws std::invalid_argument naming the offending field and value.
  void Validate() const;
};

/// A One Euro filter on one scalar signal.
class OneEuroFilter final {
 public:
  /// Throws std::invalid_argument when `config` is invalid.
  explicit OneEuroFilter(const OneEuroConfig& config = {});

  /// The filtered value of `value` sampled at `timestamp_s` (seconds).
  /// Throws std::invalid_argument when `value` is not finite or the timestamp does not
  /// increase.
  double Filter(double value, double timestamp_s);

  /// Forgets the signal: the next sample passes unchanged.
  void Reset() { state_.reset(); }
  /// Moves the filtered value by `offset` (a known motion of what the signal measures), leaving
  /// the derivative estimate: the filter then smooths only the motion that was not predicted.
  /// No effect before the first sample.
  void Shift(double offset) {
    if (state_) state_->value += offset;
  }
  bool initialized() const { return state_.has_value(); }
  const OneEuroConfig& config() const { return config_; }

 private:
  struct State {
    double value;
    double derivative;
    double timestamp_s;
  };
  OneEuroConfig config_;
  std::optional<State> state_;
};

/// Parameters of the pose filter, tuned for the 20 Hz VFAS loop: jitter of a few mm and
/// degrees at rest is smoothed with a ~0.16 s time constant; at 0.1 m/s (a turntable's rim) the
/// position cutoff reaches ~3 Hz, ~0.05 s.
struct PoseOneEuroConfig {
  OneEuroConfig position{1.0, 20.0, 1.0};  ///< per axis, beta in 1/m
  OneEuroConfig rotation{1.0, 2.0, 1.0};   ///< on the rotation increment, beta in 1/rad
};

/// A One Euro filter on SE(3) poses: position per axis (three scalar filters); rotation as one
/// filter on the increment from the last filtered rotation to the new one. With q̂ the last
/// filtered orientation and q the new sample (sign chosen so that q̂⁻¹q has w >= 0, handling the
/// quaternion double cover), δ = log(q̂⁻¹ q) is the increment's rotation vector (rad, in the
/// filtered frame), ω = δ / Δt its rate, ω̂ the rate low-passed at d_cutoff, and
/// q̂ ← q̂ · exp(α(min_cutoff + beta · |ω̂|) · δ), a slerp from q̂ towards q.
class PoseOneEuroFilter final {
 public:
  /// Throws std::invalid_argument when `config` is invalid.
  explicit PoseOneEuroFilter(const PoseOneEuroConfig& config = {});

  /// The filtered pose of `T` (rigid; its rotation is re-orthonormalised through a quaternion)
  /// sampled at `timestamp_s`. Throws std::invalid_argument when `T` is not finite or the
  /// timestamp does not increase.
  Eigen::Isometry3d Filter(const Eigen::Isometry3d& T, double timestamp_s);

  /// Forgets the signal: the next sample passes unchanged.
  void Reset();
  /// Moves the filtered position by `offset_m` (base frame), e.g. the object motion the motion
  /// field measured, so that a moving target is smoothed without lagging. No effect before the
  /// first sample.
  void ShiftPosition(const Eigen::Vector3d& offset_m);
  bool initialized() const { return rotation_.has_value(); }
  const PoseOneEuroConfig& config() const { return config_; }

 private:
  struct RotationState {
    Eigen::Quaterniond q;
    Eigen::Vector3d rate_rad_s;
    double timestamp_s;
  };
  PoseOneEuroConfig config_;
  std::array<OneEuroFilter, 3> position_;
  std::optional<RotationState> rotation_;
};

}  // namespace vfas::core
