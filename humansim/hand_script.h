#pragma once

/// @file
/// Motion scripts of the simulated human's hand, as plain data a scenario's YAML fills, and
/// their expansion into a concrete trajectory.
///
/// A HandScript is a start pose and a list of motion primitives played one after another from
/// t = 0 (hold, approach, hesitate, rotate, drift, retreat). Every number that a person would
/// vary between tries is a Range, drawn once per expansion from a seeded std::mt19937_64, so a
/// (script, seed) pair names one reproducible trajectory. ExpandHandScript() turns the
/// primitives into waypoints of the hand pose joined by rest-to-rest minimum-jerk segments and
/// adds physiological tremor on top.
///
/// Frames: T_world_hand is the pose of the hand frame (see human_hand.h: origin at the palm
/// centre, x towards the finger tips, z out of the palm) in the world. Times are seconds from
/// the start of the script; lengths metres; angles radians.

#include <Eigen/Geometry>
#include <array>
#include <cstdint>
#include <random>
#include <variant>
#include <vector>

namespace vfas::humansim {

/// A closed interval [min, max] of a scalar parameter, sampled uniformly. min == max is a fixed
/// value.
struct Range {
  double min = 0.0;
  double max = 0.0;

  /// A range holding only `value`.
  static constexpr Range Fixed(double value) { return {value, value}; }

  /// A uniform draw from [min, max]. Always consumes exactly one draw of `rng` (also for a
  /// fixed value), so widening one range does not change what the others draw. Throws
  /// std::invalid_argument, printing both bounds, when they are not finite or min > max.
  double Sample(std::mt19937_64& rng) const;
};

/// A hand pose to draw: a nominal pose and uniform perturbations of it.
struct PoseSample {
  /// Nominal pose of the hand frame in the world.
  Eigen::Isometry3d T_world_hand = Eigen::Isometry3d::Identity();
  /// Added to the nominal position along the world x, y, z axes, m.
  std::array<Range, 3> offset_m{};
  /// Rotation added to the nominal orientation: a rotation vector with these world x, y, z
  /// components (rad), applied about the script's pivot point (HandScript::p_hand_pivot_m):
  /// R = Exp(w) R_nominal.
  std::array<Range, 3> rotation_rad{};
};

/// Stay where the previous motion ended.
struct HoldMotion {
  Range duration_s = Range::Fixed(1.0);  ///< s, > 0
};

/// Move from where the previous motion ended to `target` (e.g. from the start pose to a
/// presentation pose in front of the robot), one minimum-jerk segment.
struct ApproachMotion {
  PoseSample target;
  Range duration_s = Range::Fixed(1.5);  ///< s, > 0
};

/// An approach that stops part way, waits, and then finishes (stop and go): two minimum-jerk
/// segments with a hold between them.
struct HesitateMotion {
  PoseSample target;
  Range duration_s = Range::Fixed(1.5);  ///< time spent moving, split between the two moves by
                                         ///< stop_fraction, s, > 0
  Range stop_fraction{0.4, 0.7};         ///< where it stops: share of the way, in (0, 1)
  Range pause_s{0.3, 1.0};               ///< how long it stops, s, >= 0
};

/// Turn the hand about an axis through the script's pivot point (typically the held object's
/// centre, so the object rotates in place while presented).
struct RotateMotion {
  Eigen::Vector3d axis_world = Eigen::Vector3d::UnitZ();  ///< rotation axis, world frame (normalised)
  Range angle_rad = Range::Fixed(0.3);                    ///< signed, right-hand rule about the axis
  Range duration_s = Range::Fixed(1.0);                   ///< s, > 0
};

/// Slow wander about the pose where the previous motion ended (the anchor): a chain of small
/// minimum-jerk moves, each to a fresh random pose near the anchor, until duration_s has passed.
struct DriftMotion {
  Range duration_s = Range::Fixed(3.0);  ///< total, s, > 0
  Range move_s{0.8, 1.5};                ///< duration of each small move, s, > 0
  /// Drawn once per drift: each small move's target is offset from the anchor by a uniform draw
  /// in [-radius, radius] on each world axis, m, >= 0.
  Range radius_m = Range::Fixed(0.01);
  /// Drawn once per drift: each target's rotation vector components (world axes, about the
  /// pivot) are uniform draws in [-angle, angle], rad, >= 0.
  Range angle_rad = Range::Fixed(0.05);
};

/// Pull the hand back from where the previous motion ended, one minimum-jerk segment.
struct RetreatMotion {
  /// Direction of the retreat in the hand frame at its start (normalised); the default pulls the
  /// palm back from what it holds.
  Eigen::Vector3d direction_hand = -Eigen::Vector3d::UnitZ();
  Range distance_m = Range::Fixed(0.2);  ///< along direction_hand, m, >= 0
  Range lower_m = Range::Fixed(0.0);     ///< added straight down (world -z), m
  Range duration_s = Range::Fixed(1.0);  ///< s, > 0
};

/// One motion primitive of a script.
using HandMotion =
    std::variant<HoldMotion, ApproachMotion, HesitateMotion, RotateMotion, DriftMotion, RetreatMotion>;

/// The name of a primitive kind in messages and files: "hold", "approach", "hesitate", "rotate",
/// "drift", "retreat".
const char* MotionName(const HandMotion& motion);

/// Physiological tremor added on top of the scripted path: in each world axis, a sum of
/// sinusoids with random phases and random frequencies spread over the band: one in the middle
/// half of each of num_components equal sub-bands, so no two beat slowly.
struct TremorSpec {
  /// RMS of the 3-D displacement, m (each axis carries rms / sqrt(3)); 0 switches it off.
  Range rms_m = Range::Fixed(0.001);
  double min_frequency_hz = 8.0;   ///< lower edge of the band, Hz, > 0
  double max_frequency_hz = 12.0;  ///< upper edge of the band, Hz, >= min_frequency_hz
  int num_components = 8;          ///< sinusoids per axis, in [1, 1000]
};

/// A motion script (the YAML `human.script` block).
struct HandScript {
  /// The hand's pose at t = 0.
  PoseSample start;
  /// Played one after another from t = 0; each starts where the previous ended.
  std::vector<HandMotion> motions;
  /// The point of the hand, in the hand frame (m), that moves in straight lines between
  /// waypoints and about which rotations turn; put it at the held object's centre.
  Eigen::Vector3d p_hand_pivot_m = Eigen::Vector3d::Zero();
  TremorSpec tremor;
};

/// s(tau) = 10 tau^3 - 15 tau^4 + 6 tau^5: minimum-jerk time scaling, tau clamped to [0, 1];
/// s, s' and s'' vanish at both ends.
double MinimumJerk(double tau);

/// One drawn tremor: the sinusoids of the three axes.
class Tremor final {
 public:
  /// No tremor.
  Tremor() = default;
  /// Draws rms, frequencies and phases from `rng`. Throws std::invalid_argument, printing the
  /// values, on a bad band, component count or RMS range.
  Tremor(const TremorSpec& spec, std::mt19937_64& rng);

  /// Displacement of the hand at time t, world frame, m.
  Eigen::Vector3d p_offset_m(double t_s) const;
  /// The drawn RMS of the 3-D displacement, m.
  double rms_m() const { return rms_m_; }

 private:
  struct Component {
    double amplitude_m = 0.0;
    double omega_rad_per_s = 0.0;
    double phase_rad = 0.0;
  };
  double rms_m_ = 0.0;
  std::array<std::vector<Component>, 3> axes_;
};

/// A hand pose at a time of the trajectory.
struct HandWaypoint {
  double t_s = 0.0;
  Eigen::Isometry3d T_world_hand = Eigen::Isometry3d::Identity();
};

/// A concrete hand trajectory: waypoints joined by rest-to-rest minimum-jerk segments (the pivot
/// point on a straight line, the rotation by slerp, both with the same time scaling), plus
/// tremor. Before the first waypoint it holds the first pose, after the last the last pose.
class HandTrajectory final {
 public:
  /// Throws std::invalid_argument, printing the offending index and values, when there are no
  /// waypoints, a time is not finite or does not increase strictly, or a pose is not finite.
  HandTrajectory(std::vector<HandWaypoint> waypoints, const Eigen::Vector3d& p_hand_pivot_m, Tremor tremor);

  /// The scripted pose with tremor.
  Eigen::Isometry3d T_world_hand(double t_s) const;
  /// The scripted pose without tremor.
  Eigen::Isometry3d T_world_hand_smooth(double t_s) const;

  /// Time of the last waypoint, s.
  double end_time_s() const { return waypoints_.back().t_s; }
  const std::vector<HandWaypoint>& waypoints() const { return waypoints_; }
  const Eigen::Vector3d& p_hand_pivot_m() const { return p_hand_pivot_m_; }
  const Tremor& tremor() const { return tremor_; }

 private:
  std::vector<HandWaypoint> waypoints_;
  Eigen::Vector3d p_hand_pivot_m_;
  Tremor tremor_;
};

/// Draws every range of `script` and expands its primitives into waypoints (the first at
/// t = 0), then draws the tremor. The primitives and the tremor use separate streams derived
/// from `seed`, so changing the tremor does not move the path. Throws std::invalid_argument
/// naming the motion (index and kind) and the field when a value is out of range.
HandTrajectory ExpandHandScript(const HandScript& script, std::uint64_t seed);

}  // namespace vfas::humansim
