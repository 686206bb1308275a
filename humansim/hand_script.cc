#include "humansim/hand_script.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <sstream>
#include <stdexcept>
#include <string>
#include <utility>

namespace vfas::humansim {
namespace {

using Eigen::Isometry3d;
using Eigen::Vector3d;

// A uniform draw in [0, 1) from the top 53 bits (the same on every standard library).
double Uniform01(std::mt19937_64& rng) { return static_cast<double>(rng() >> 11) * 0x1.0p-53; }

// A generator for one stream of a seed (streams: 0 path, 1 tremor).
std::mt19937_64 StreamGenerator(std::uint64_t seed, std::uint32_t stream) {
  std::seed_seq seq{static_cast<std::uint32_t>(seed), static_cast<std::uint32_t>(seed >> 32), stream};
  return std::mt19937_64(seq);
}

// The pose whose rotation is R and whose pivot point sits at c_world.
Isometry3d PoseFromPivot(const Eigen::Matrix3d& R, const Vector3d& c_world, const Vector3d& p_hand_pivot) {
  Isometry3d T = Isometry3d::Identity();
  T.linear() = R;
  T.translation() = c_world - R * p_hand_pivot;
  return T;
}

// The pose a share s of the way from a to b: pivot on the straight line, rotation by slerp.
Isometry3d Interpolate(const Isometry3d& a, const Isometry3d& b, double s, const Vector3d& p_hand_pivot) {
  const Eigen::Quaterniond qa(a.rotation()), qb(b.rotation());
  const Vector3d ca = a * p_hand_pivot, cb = b * p_hand_pivot;
  return PoseFromPivot(qa.slerp(s, qb).toRotationMatrix(), ca + s * (cb - ca), p_hand_pivot);
}

// `T` turned by the world rotation R about its pivot point.
Isometry3d RotatedAboutPivot(const Isometry3d& T, const Eigen::Matrix3d& R, const Vector3d& p_hand_pivot) {
  return PoseFromPivot(R * T.rotation(), T * p_hand_pivot, p_hand_pivot);
}

// Exp of a rotation vector.
Eigen::Matrix3d ExpRotation(const Vector3d& w) {
  const double angle = w.norm();
  if (angle < 1e-15) return Eigen::Matrix3d::Identity();
  return Eigen::AngleAxisd(angle, w / angle).toRotationMatrix();
}

// Builds the waypoints of one expansion, checking values as it draws them.
class Expander {
 public:
  Expander(const HandScript& script, std::mt19937_64& rng) : script_(script), rng_(rng) {}

  std::vector<HandWaypoint> Run() {
    context_ = "start";
    current_ = DrawPose(script_.start);
    waypoints_.push_back({0.0, current_});
    for (std::size_t i = 0; i < script_.motions.size(); ++i) {
      context_ = "motion " + std::to_string(i) + " (" + MotionName(script_.motions[i]) + ")";
      std::visit([this](const auto& m) { Expand(m); }, script_.motions[i]);
    }
    return std::move(waypoints_);
  }

 private:
  [[noreturn]] void Fail(const std::string& field, const std::string& what) const {
    throw std::invalid_argument("HandScript: " + context_ + ": " + field + " " + what);
  }

  double Draw(const Range& range, const std::string& field) {
    try {
      return range.Sample(rng_);
    } catch (const std::invalid_argument& e) {
      Fail(field, e.what());
    }
  }

  double DrawPositive(const Range& range, const std::string& field) {
    const double v = Draw(range, field);
    if (!(v > 0.0)) Fail(field, "must be > 0, drew " + std::to_string(v) + " s");
    return v;
  }

  double DrawNonNegative(const Range& range, const std::string& field) {
    const double v = Draw(range, field);
    if (!(v >= 0.0)) Fail(field, "must be >= 0, drew " + std::to_string(v));
    return v;
  }

  Vector3d Unit(const Vector3d& v, const std::string& field) const {
    const double n = v.norm();
    if (!std::isfinite(n) || n < 1e-9) {
      std::ostringstream s;
      s << "must be a finite non-zero vector, got (" << v.transpose() << ")";
      Fail(field, s.str());
    }
    return v / n;
  }

  Isometry3d DrawPose(const PoseSample& pose) {
    if (!pose.T_world_hand.matrix().allFinite()) Fail("T_world_hand", "is not finite");
    Vector3d offset, rotation;
    for (int k = 0; k < 3; ++k) offset[k] = Draw(pose.offset_m[k], "offset_m[" + std::to_string(k) + "]");
    for (int k = 0; k < 3; ++k)
      rotation[k] = Draw(pose.rotation_rad[k], "rotation_rad[" + std::to_string(k) + "]");
    Isometry3d T = RotatedAboutPivot(pose.T_world_hand, ExpRotation(rotation), script_.p_hand_pivot_m);
    T.translation() += offset;
    return T;
  }

  // Appends a waypoint `duration` after the last one.
  void MoveTo(double duration_s, const Isometry3d& T) {
    waypoints_.push_back({waypoints_.back().t_s + duration_s, T});
    current_ = T;
  }

  void Expand(const HoldMotion& m) { MoveTo(DrawPositive(m.duration_s, "duration_s"), current_); }

  void Expand(const ApproachMotion& m) {
    const Isometry3d target = DrawPose(m.target);
    MoveTo(DrawPositive(m.duration_s, "duration_s"), target);
  }

  void Expand(const HesitateMotion& m) {
    const Isometry3d target = DrawPose(m.target);
    const double duration = DrawPositive(m.duration_s, "duration_s");
    const double fraction = Draw(m.stop_fraction, "stop_fraction");
    if (!(fraction > 0.0 && fraction < 1.0)) {
      Fail("stop_fraction", "must be in (0, 1), drew " + std::to_string(fraction));
    }
    const double pause = DrawNonNegative(m.pause_s, "pause_s");
    const Isometry3d stop = Interpolate(current_, target, fraction, script_.p_hand_pivot_m);
    MoveTo(fraction * duration, stop);
    if (pause > 0.0) MoveTo(pause, stop);
    MoveTo((1.0 - fraction) * duration, target);
  }

  void Expand(const RotateMotion& m) {
    const Vector3d axis = Unit(m.axis_world, "axis_world");
    const double angle = Draw(m.angle_rad, "angle_rad");
    const double duration = DrawPositive(m.duration_s, "duration_s");
    MoveTo(duration, RotatedAboutPivot(current_, Eigen::AngleAxisd(angle, axis).toRotationMatrix(),
                                       script_.p_hand_pivot_m));
  }

  void Expand(const DriftMotion& m) {
    const double duration = DrawPositive(m.duration_s, "duration_s");
    const double radius = DrawNonNegative(m.radius_m, "radius_m");
    const double angle = DrawNonNegative(m.angle_rad, "angle_rad");
    const Isometry3d anchor = current_;
    for (double elapsed = 0.0; elapsed < duration - 1e-9;) {
      double move = DrawPositive(m.move_s, "move_s");
      // the last move takes what is left (never less than half a move)
      if (duration - (elapsed + move) < 0.5 * move) move = duration - elapsed;
      Vector3d offset, rotation;
      for (int k = 0; k < 3; ++k) offset[k] = Range{-radius, radius}.Sample(rng_);
      for (int k = 0; k < 3; ++k) rotation[k] = Range{-angle, angle}.Sample(rng_);
      Isometry3d target = RotatedAboutPivot(anchor, ExpRotation(rotation), script_.p_hand_pivot_m);
      target.translation() += offset;
      MoveTo(move, target);
      elapsed += move;
    }
  }

  void Expand(const RetreatMotion& m) {
    const Vector3d direction = Unit(m.direction_hand, "direction_hand");
    const double distance = DrawNonNegative(m.distance_m, "distance_m");
    const double lower = Draw(m.lower_m, "lower_m");
    const double duration = DrawPositive(m.duration_s, "duration_s");
    Isometry3d target = current_;
    target.translation() += distance * (current_.rotation() * direction) - lower * Vector3d::UnitZ();
    MoveTo(duration, target);
  }

  const HandScript& script_;
  std::mt19937_64& rng_;
  std::string context_;
  Isometry3d current_ = Isometry3d::Identity();
  std::vector<HandWaypoint> waypoints_;
};

}  // namespace

double Range::Sample(std::mt19937_64& rng) const {
  const double u = Uniform01(rng);
  if (!std::isfinite(min) || !std::isfinite(max) || min > max) {
    std::ostringstream s;
    s << "range [" << min << ", " << max << "] must be finite with min <= max";
    throw std::invalid_argument(s.str());
  }
  return min + (max - min) * u;
}

const char* MotionName(const HandMotion& motion) {
  struct Namer {
    const char* operator()(const HoldMotion&) const { return "hold"; }
    const char* operator()(const ApproachMotion&) const { return "approach"; }
    const char* operator()(const HesitateMotion&) const { return "hesitate"; }
    const char* operator()(const RotateMotion&) const { return "rotate"; }
    const char* operator()(const DriftMotion&) const { return "drift"; }
    const char* operator()(const RetreatMotion&) const { return "retreat"; }
  };
  return std::visit(Namer{}, motion);
}

double MinimumJerk(double tau) {
  const double t = std::clamp(tau, 0.0, 1.0);
  return t * t * t * (10.0 + t * (-15.0 + 6.0 * t));
}

Tremor::Tremor(const TremorSpec& spec, std::mt19937_64& rng) {
  if (!(std::isfinite(spec.min_frequency_hz) && std::isfinite(spec.max_frequency_hz) &&
        spec.min_frequency_hz > 0.0 && spec.min_frequency_hz <= spec.max_frequency_hz)) {
    std::ostringstream s;
    s << "TremorSpec: band [" << spec.min_frequency_hz << ", " << spec.max_frequency_hz
      << "] Hz must be finite with 0 < min <= max";
    throw std::invalid_argument(s.str());
  }
  if (spec.num_components < 1 || spec.num_components > 1000) {
    throw std::invalid_argument("TremorSpec: num_components must be in [1, 1000], got " +
                                std::to_string(spec.num_components));
  }
  try {
    rms_m_ = spec.rms_m.Sample(rng);
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(std::string("TremorSpec: rms_m ") + e.what());
  }
  if (!(rms_m_ >= 0.0)) {
    throw std::invalid_argument("TremorSpec: rms_m must be >= 0, drew " + std::to_string(rms_m_));
  }
  // each axis carries a third of the variance; a sinusoid of amplitude a has variance a^2 / 2
  const int n = spec.num_components;
  const double amplitude = rms_m_ / std::sqrt(3.0) * std::sqrt(2.0 / n);
  const double sub_band_hz = (spec.max_frequency_hz - spec.min_frequency_hz) / n;
  for (auto& axis : axes_) {
    axis.resize(static_cast<std::size_t>(n));
    for (int k = 0; k < n; ++k) {
      const double f_hz = spec.min_frequency_hz + (k + 0.25 + 0.5 * Uniform01(rng)) * sub_band_hz;
      axis[static_cast<std::size_t>(k)] = {amplitude, 2.0 * std::numbers::pi * f_hz,
                                           2.0 * std::numbers::pi * Uniform01(rng)};
    }
  }
}

Vector3d Tremor::p_offset_m(double t_s) const {
  Vector3d p = Vector3d::Zero();
  for (int k = 0; k < 3; ++k) {
    for (const Component& c : axes_[static_cast<std::size_t>(k)]) {
      p[k] += c.amplitude_m * std::sin(c.omega_rad_per_s * t_s + c.phase_rad);
    }
  }
  return p;
}

HandTrajectory::HandTrajectory(std::vector<HandWaypoint> waypoints, const Vector3d& p_hand_pivot_m,
                               Tremor tremor)
    : waypoints_(std::move(waypoints)), p_hand_pivot_m_(p_hand_pivot_m), tremor_(std::move(tremor)) {
  if (waypoints_.empty()) throw std::invalid_argument("HandTrajectory: needs at least one waypoint");
  if (!p_hand_pivot_m_.allFinite()) throw std::invalid_argument("HandTrajectory: pivot is not finite");
  for (std::size_t i = 0; i < waypoints_.size(); ++i) {
    const HandWaypoint& w = waypoints_[i];
    if (!std::isfinite(w.t_s) || !w.T_world_hand.matrix().allFinite()) {
      throw std::invalid_argument("HandTrajectory: waypoint " + std::to_string(i) +
                                  " has a non-finite time or pose (t = " + std::to_string(w.t_s) + " s)");
    }
    if (i > 0 && !(w.t_s > waypoints_[i - 1].t_s)) {
      throw std::invalid_argument("HandTrajectory: waypoint times must increase strictly, waypoint " +
                                  std::to_string(i) + " is at " + std::to_string(w.t_s) + " s after " +
                                  std::to_string(waypoints_[i - 1].t_s) + " s");
    }
  }
}

Isometry3d HandTrajectory::T_world_hand_smooth(double t_s) const {
  if (t_s <= waypoints_.front().t_s) return waypoints_.front().T_world_hand;
  if (t_s >= waypoints_.back().t_s) return waypoints_.back().T_world_hand;
  const auto next = std::upper_bound(waypoints_.begin(), waypoints_.end(), t_s,
                                     [](double t, const HandWaypoint& w) { return t < w.t_s; });
  const HandWaypoint& b = *next;
  const HandWaypoint& a = *(next - 1);
  const double s = MinimumJerk((t_s - a.t_s) / (b.t_s - a.t_s));
  return Interpolate(a.T_world_hand, b.T_world_hand, s, p_hand_pivot_m_);
}

Isometry3d HandTrajectory::T_world_hand(double t_s) const {
  Isometry3d T = T_world_hand_smooth(t_s);
  T.translation() += tremor_.p_offset_m(t_s);
  return T;
}

HandTrajectory ExpandHandScript(const HandScript& script, std::uint64_t seed) {
  if (!script.p_hand_pivot_m.allFinite()) {
    throw std::invalid_argument("HandScript: p_hand_pivot_m is not finite");
  }
  std::mt19937_64 path_rng = StreamGenerator(seed, 0);
  std::mt19937_64 tremor_rng = StreamGenerator(seed, 1);
  std::vector<HandWaypoint> waypoints = Expander(script, path_rng).Run();
  return HandTrajectory(std::move(waypoints), script.p_hand_pivot_m, Tremor(script.tremor, tremor_rng));
}

}  // namespace vfas::humansim
