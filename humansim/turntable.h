#pragma once

/// @file
/// A motorised turntable for the paper's moving-object experiment (FACTS.md §1): a disc that
/// turns about the world z axis at ω = 2π/10 rad/s through a random goal angle of 60°–120° in
/// a random direction, then stops. Objects on it ride along by friction.

#include <cstdint>
#include <memory>
#include <optional>

#include <Eigen/Geometry>

#include "twin/shape.h"
#include "twin/sim_world.h"

class btCollisionObject;
class btMotionState;
class btRigidBody;

namespace vfas::humansim {

/// Which way the disc turns, seen from above (+z): counter-clockwise is a positive angle.
enum class TurntableDirection { kRandom, kCounterClockwise, kClockwise };

/// What the disc is doing.
enum class TurntableState {
  kIdle,     ///< waiting for its start time or Start()
  kMoving,   ///< accelerating, at full speed or braking
  kStopped,  ///< at rest at its goal angle (final)
};

/// The paper's object radii on the turntable, m (FACTS.md §1).
inline constexpr double kTurntablePaperRadiiM[3] = {0.06, 0.10, 0.14};

/// Geometry, motion profile and random choices of a turntable. World frame, z up.
struct TurntableConfig {
  /// Centre of the disc's top face (the surface objects stand on), world frame, m.
  Eigen::Vector3d disc_top_center_m = {0.5, 0.0, 0.05};
  double disc_radius_m = 0.2;
  double disc_height_m = 0.02;
  /// The static base: a cylinder of this radius whose top touches the disc's bottom face and
  /// whose height reaches down by `base_height_m` (0: no base).
  double base_radius_m = 0.1;
  double base_height_m = 0.03;
  /// Coulomb friction coefficient of the disc's surface (Bullet combines it by product with the
  /// object's).
  double friction = 0.8;
  double rolling_friction = 0.0005;
  /// Full angular speed, rad/s (paper: 2π/10).
  double angular_speed_radps = 0.6283185307179586;
  /// Angular acceleration (and deceleration) used to start and stop, rad/s^2; finite, so an
  /// object's acceleration at radius r is bounded by (α² + ω⁴)^½ r.
  double angular_acceleration_radps2 = 1.0;
  /// World time at which the disc starts turning, s; unset: it waits for Start().
  std::optional<double> start_time_s = 0.5;
  TurntableDirection direction = TurntableDirection::kRandom;
  /// The goal's magnitude is drawn uniformly from [goal_min_deg, goal_max_deg] (equal bounds:
  /// a fixed goal); its sign is the direction's. Paper: 60°–120°.
  double goal_min_deg = 60.0;
  double goal_max_deg = 120.0;
  /// Seed of the direction (when kRandom) and goal draws.
  std::uint64_t seed = 0;
  twin::Rgba disc_color = {0.25f, 0.25f, 0.28f, 1.0f};
  twin::Rgba base_color = {0.15f, 0.15f, 0.15f, 1.0f};
  /// A radial stripe drawn on the disc top (visual only) so cameras see it turn.
  twin::Rgba marker_color = {0.85f, 0.85f, 0.85f, 1.0f};
};

/// A kinematic disc on a static base in a SimWorld, driven by a trapezoidal speed profile
/// (accelerate at α to ω, turn, brake at α to rest exactly at the goal; a triangle profile when
/// the goal is too near for full speed). Every step the disc's motion state is set to the pose
/// at the end of the step, so Bullet derives the disc's velocity and objects on it ride along
/// by friction.
///
/// Both bodies are in collision group kGroupStatic, colliding with robot, objects and human
/// (not with the table or other static bodies). The turntable registers itself as a listener of
/// the world and must be destroyed before it; its destructor removes its visuals from the world.
class Turntable final : public twin::PhysicsListener {
 public:
  /// Adds the disc and base to `world` and draws the direction and goal from `config.seed`.
  /// Throws std::invalid_argument naming the field and value when the configuration is out of
  /// range (non-positive sizes, speed or acceleration, goal bounds outside (0°, 360°] or
  /// reversed, a non-finite centre or start time).
  Turntable(twin::SimWorld& world, const TurntableConfig& config);
  ~Turntable() override;
  Turntable(const Turntable&) = delete;
  Turntable& operator=(const Turntable&) = delete;

  /// Starts the disc at the current world time (the start of the next step).
  /// Throws std::logic_error when it is not idle.
  void Start();

  /// Disc angle about world +z relative to its initial pose, rad, at the world's current time.
  double angle_rad() const { return angle_rad_; }
  /// Disc angular velocity about world +z, rad/s, at the world's current time.
  double angular_velocity_radps() const { return angular_velocity_radps_; }
  TurntableState state() const { return state_; }
  /// The drawn goal angle, rad (signed: positive is counter-clockwise).
  double goal_angle_rad() const { return goal_angle_rad_; }
  /// World time the disc started, s (unset while idle).
  std::optional<double> start_time_s() const { return start_time_s_; }
  /// Duration of the whole motion from start to rest, s.
  double motion_duration_s() const { return duration_s_; }

  /// The disc's collision object (a support surface for the judge).
  const btCollisionObject* disc() const;
  /// The base's collision object, or nullptr when the base height is 0.
  const btCollisionObject* base() const;
  /// Pose of the disc frame (centre of its top face, z up, x along the initial 0 azimuth) in
  /// the world, at the world's current time.
  Eigen::Isometry3d T_world_disc() const;

  /// Pose in the world of a point on the disc top at `radius_m` from the axis and `azimuth_rad`
  /// about +z from the disc's current x axis, z up, yawed by `azimuth_rad` as well. Catalogue
  /// objects have their frame at the centre of their bottom face, so this pose stands one on
  /// the disc. Throws std::invalid_argument when the radius is negative or beyond the disc.
  Eigen::Isometry3d T_world_onDisc(double radius_m, double azimuth_rad = 0.0) const;

  // PhysicsListener
  void BeforeStep(double t_s, double dt_s) override;
  void AfterStep(double t_s) override;

 private:
  // Angle and angular velocity of the profile `tau_s` after the start.
  double ProfileAngle(double tau_s) const;
  double ProfileVelocity(double tau_s) const;
  Eigen::Isometry3d T_world_discBody(double angle_rad) const;

  twin::SimWorld& world_;
  TurntableConfig config_;
  double goal_angle_rad_ = 0.0;
  double peak_speed_radps_ = 0.0;  // ω, or less for a triangle profile
  double ramp_s_ = 0.0;            // duration of the acceleration (and of the braking)
  double cruise_s_ = 0.0;          // duration at peak speed
  double duration_s_ = 0.0;
  std::optional<double> start_time_s_;
  TurntableState state_ = TurntableState::kIdle;
  double angle_rad_ = 0.0;
  double angular_velocity_radps_ = 0.0;
  std::unique_ptr<btMotionState> disc_motion_state_;
  std::unique_ptr<btRigidBody> disc_;
  std::unique_ptr<btCollisionObject> base_;
};

}  // namespace vfas::humansim
