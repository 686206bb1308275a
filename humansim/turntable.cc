#include "humansim/turntable.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <random>
#include <sstream>
#include <stdexcept>
#include <string>

#include <BulletDynamics/Featherstone/btMultiBodyDynamicsWorld.h>
#include <btBulletDynamicsCommon.h>

#include "twin/bullet_conversions.h"

namespace vfas::humansim {

using twin::internal::ToBullet;
using twin::internal::ToEigen;

namespace {

constexpr double kDegToRad = std::numbers::pi / 180.0;

void CheckPositive(const char* field, double value) {
  if (!(std::isfinite(value) && value > 0.0)) {
    std::ostringstream s;
    s << "Turntable: " << field << " must be positive and finite, got " << value;
    throw std::invalid_argument(s.str());
  }
}

void CheckConfig(const TurntableConfig& c) {
  if (!c.disc_top_center_m.allFinite()) {
    std::ostringstream s;
    s << "Turntable: disc_top_center_m must be finite, got " << c.disc_top_center_m.transpose();
    throw std::invalid_argument(s.str());
  }
  CheckPositive("disc_radius_m", c.disc_radius_m);
  CheckPositive("disc_height_m", c.disc_height_m);
  CheckPositive("angular_speed_radps", c.angular_speed_radps);
  CheckPositive("angular_acceleration_radps2", c.angular_acceleration_radps2);
  if (!(std::isfinite(c.base_height_m) && c.base_height_m >= 0.0)) {
    throw std::invalid_argument("Turntable: base_height_m must be >= 0 and finite, got " +
                                std::to_string(c.base_height_m));
  }
  if (c.base_height_m > 0.0) CheckPositive("base_radius_m", c.base_radius_m);
  if (!(std::isfinite(c.friction) && c.friction >= 0.0) ||
      !(std::isfinite(c.rolling_friction) && c.rolling_friction >= 0.0)) {
    std::ostringstream s;
    s << "Turntable: friction and rolling_friction must be >= 0 and finite, got " << c.friction << ", "
      << c.rolling_friction;
    throw std::invalid_argument(s.str());
  }
  if (!(c.goal_min_deg > 0.0 && c.goal_min_deg <= c.goal_max_deg && c.goal_max_deg <= 360.0)) {
    std::ostringstream s;
    s << "Turntable: need 0 < goal_min_deg <= goal_max_deg <= 360, got goal_min_deg " << c.goal_min_deg
      << ", goal_max_deg " << c.goal_max_deg;
    throw std::invalid_argument(s.str());
  }
  if (c.start_time_s && !std::isfinite(*c.start_time_s)) {
    throw std::invalid_argument("Turntable: start_time_s must be finite, got " +
                                std::to_string(*c.start_time_s));
  }
}

// A uniform draw in [0, 1) from the top 53 bits, the same on every standard library (the
// standard distributions are implementation-defined).
double Uniform01(std::mt19937_64& rng) { return static_cast<double>(rng() >> 11) * 0x1.0p-53; }

}  // namespace

Turntable::Turntable(twin::SimWorld& world, const TurntableConfig& config) : world_(world), config_(config) {
  CheckConfig(config_);

  // (seed) -> (direction, goal)
  std::mt19937_64 rng(config_.seed);
  double sign = 1.0;
  switch (config_.direction) {
    case TurntableDirection::kCounterClockwise:
      sign = 1.0;
      break;
    case TurntableDirection::kClockwise:
      sign = -1.0;
      break;
    case TurntableDirection::kRandom:
      sign = Uniform01(rng) < 0.5 ? 1.0 : -1.0;
      break;
  }
  const double goal_deg =
      config_.goal_min_deg + (config_.goal_max_deg - config_.goal_min_deg) * Uniform01(rng);
  goal_angle_rad_ = sign * goal_deg * kDegToRad;

  // (goal, ω, α) -> trapezoid (or triangle) profile
  const double distance = std::abs(goal_angle_rad_);
  const double alpha = config_.angular_acceleration_radps2;
  peak_speed_radps_ = std::min(config_.angular_speed_radps, std::sqrt(distance * alpha));
  ramp_s_ = peak_speed_radps_ / alpha;
  cruise_s_ = (distance - peak_speed_radps_ * ramp_s_) / peak_speed_radps_;
  duration_s_ = 2.0 * ramp_s_ + cruise_s_;

  // the disc: a kinematic cylinder, its body frame at the cylinder's centre
  const twin::Shape disc_shape = twin::Shape::Cylinder(config_.disc_radius_m, config_.disc_height_m,
                                                       Eigen::Isometry3d::Identity(), config_.disc_color);
  btCollisionShape* disc_collision = world_.MakeCollisionShape({disc_shape}, Eigen::Isometry3d::Identity());
  disc_motion_state_ = std::make_unique<btDefaultMotionState>(ToBullet(T_world_discBody(0.0)));
  btRigidBody::btRigidBodyConstructionInfo info(0.0, disc_motion_state_.get(), disc_collision);
  info.m_friction = config_.friction;
  info.m_rollingFriction = config_.rolling_friction;
  info.m_spinningFriction = config_.rolling_friction;
  disc_ = std::make_unique<btRigidBody>(info);
  disc_->setCollisionFlags(disc_->getCollisionFlags() | btCollisionObject::CF_KINEMATIC_OBJECT);
  disc_->setActivationState(DISABLE_DEACTIVATION);
  const int mask = twin::kGroupRobot | twin::kGroupObject | twin::kGroupHuman;
  world_.bullet().addRigidBody(disc_.get(), twin::kGroupStatic, mask);
  world_.AddVisual({disc_.get(), Eigen::Isometry3d::Identity(), disc_shape});
  // a radial stripe along the disc's +x, 1 mm proud of its top
  const double stripe_length = 0.9 * config_.disc_radius_m;
  const twin::Shape stripe = twin::Shape::Box(
      Eigen::Vector3d(0.5 * stripe_length, 0.004, 0.0005),
      Eigen::Isometry3d(Eigen::Translation3d(0.5 * stripe_length, 0.0, 0.5 * config_.disc_height_m + 0.0005)),
      config_.marker_color);
  world_.AddVisual({disc_.get(), stripe.T_body_shape, stripe});

  // the base: a static cylinder under the disc
  if (config_.base_height_m > 0.0) {
    const twin::Shape base_shape = twin::Shape::Cylinder(config_.base_radius_m, config_.base_height_m,
                                                         Eigen::Isometry3d::Identity(), config_.base_color);
    base_ = std::make_unique<btCollisionObject>();
    base_->setCollisionShape(world_.MakeCollisionShape({base_shape}, Eigen::Isometry3d::Identity()));
    const Eigen::Vector3d p_world_base =
        config_.disc_top_center_m -
        Eigen::Vector3d(0.0, 0.0, config_.disc_height_m + 0.5 * config_.base_height_m);
    base_->setWorldTransform(btTransform(btMatrix3x3::getIdentity(), ToBullet(p_world_base)));
    base_->setFriction(config_.friction);
    world_.bullet().addCollisionObject(base_.get(), twin::kGroupStatic, mask);
    world_.AddVisual({base_.get(), Eigen::Isometry3d::Identity(), base_shape});
  }
  world_.AddListener(this);
}

Turntable::~Turntable() {
  world_.RemoveListener(this);
  world_.RemoveVisuals(disc_.get());
  world_.bullet().removeRigidBody(disc_.get());
  if (base_) {
    world_.RemoveVisuals(base_.get());
    world_.bullet().removeCollisionObject(base_.get());
  }
}

void Turntable::Start() {
  if (state_ != TurntableState::kIdle) {
    throw std::logic_error("Turntable::Start: the disc has started already (at t = " +
                           std::to_string(start_time_s_.value_or(0.0)) + " s)");
  }
  start_time_s_ = world_.time_s();
  state_ = TurntableState::kMoving;
}

const btCollisionObject* Turntable::disc() const { return disc_.get(); }

const btCollisionObject* Turntable::base() const { return base_.get(); }

double Turntable::ProfileAngle(double tau_s) const {
  const double alpha = config_.angular_acceleration_radps2;
  const double distance = std::abs(goal_angle_rad_);
  double a = 0.0;
  if (tau_s <= 0.0) {
    a = 0.0;
  } else if (tau_s < ramp_s_) {
    a = 0.5 * alpha * tau_s * tau_s;
  } else if (tau_s < ramp_s_ + cruise_s_) {
    a = 0.5 * peak_speed_radps_ * ramp_s_ + peak_speed_radps_ * (tau_s - ramp_s_);
  } else if (tau_s < duration_s_) {
    const double left = duration_s_ - tau_s;
    a = distance - 0.5 * alpha * left * left;
  } else {
    a = distance;
  }
  return std::copysign(a, goal_angle_rad_);
}

double Turntable::ProfileVelocity(double tau_s) const {
  const double alpha = config_.angular_acceleration_radps2;
  double w = 0.0;
  if (tau_s <= 0.0 || tau_s >= duration_s_) {
    w = 0.0;
  } else if (tau_s < ramp_s_) {
    w = alpha * tau_s;
  } else if (tau_s < ramp_s_ + cruise_s_) {
    w = peak_speed_radps_;
  } else {
    w = alpha * (duration_s_ - tau_s);
  }
  return std::copysign(w, goal_angle_rad_);
}

Eigen::Isometry3d Turntable::T_world_discBody(double angle_rad) const {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = Eigen::AngleAxisd(angle_rad, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  T.translation() = config_.disc_top_center_m - Eigen::Vector3d(0.0, 0.0, 0.5 * config_.disc_height_m);
  return T;
}

Eigen::Isometry3d Turntable::T_world_disc() const {
  Eigen::Isometry3d T = T_world_discBody(angle_rad_);
  T.translation() = config_.disc_top_center_m;
  return T;
}

Eigen::Isometry3d Turntable::T_world_onDisc(double radius_m, double azimuth_rad) const {
  if (!(std::isfinite(radius_m) && radius_m >= 0.0 && radius_m <= config_.disc_radius_m) ||
      !std::isfinite(azimuth_rad)) {
    std::ostringstream s;
    s << "Turntable::T_world_onDisc: radius " << radius_m << " m must be in [0, " << config_.disc_radius_m
      << "] and azimuth " << azimuth_rad << " rad finite";
    throw std::invalid_argument(s.str());
  }
  Eigen::Isometry3d T_disc_point = Eigen::Isometry3d::Identity();
  T_disc_point.linear() = Eigen::AngleAxisd(azimuth_rad, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  T_disc_point.translation() = T_disc_point.linear() * Eigen::Vector3d(radius_m, 0.0, 0.0);
  return T_world_disc() * T_disc_point;
}

void Turntable::BeforeStep(double t_s, double dt_s) {
  // a configured start fires at the first step boundary at or after it (to half a step)
  if (state_ == TurntableState::kIdle && config_.start_time_s && t_s >= *config_.start_time_s - 0.5 * dt_s) {
    start_time_s_ = t_s;
    state_ = TurntableState::kMoving;
  }
  if (state_ != TurntableState::kMoving) return;
  // Bullet reads the kinematic body's pose at the end of this step from its motion state and
  // gives the disc the velocity that carries it there
  disc_motion_state_->setWorldTransform(
      ToBullet(T_world_discBody(ProfileAngle(t_s + dt_s - *start_time_s_))));
}

void Turntable::AfterStep(double t_s) {
  if (state_ != TurntableState::kMoving) return;
  const double tau = t_s - *start_time_s_;
  angle_rad_ = ProfileAngle(tau);
  angular_velocity_radps_ = ProfileVelocity(tau);
  if (tau >= duration_s_) {
    state_ = TurntableState::kStopped;
    angular_velocity_radps_ = 0.0;
  }
}

}  // namespace vfas::humansim
