#include "humansim/turntable.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <memory>
#include <numbers>
#include <set>
#include <stdexcept>
#include <string>

#include <btBulletDynamicsCommon.h>
#include <gtest/gtest.h>

#include "tests/support/expect_throw.h"
#include "twin/bullet_conversions.h"
#include "twin/object_model.h"
#include "twin/sim_world.h"

namespace vfas::humansim {
namespace {

using twin::SimObject;
using twin::SimWorld;
using vfas::test::ThrowsWithMessage;

constexpr double kDeg = std::numbers::pi / 180.0;
constexpr double kOmega = 2.0 * std::numbers::pi / 10.0;

// A world with a table (top at z = 0) to stand the turntable on.
std::unique_ptr<SimWorld> MakeWorld() {
  auto world = std::make_unique<SimWorld>(twin::PhysicsConfig{});
  world->AddTable(twin::TableConfig{});
  return world;
}

// Yaw of the disc body as Bullet has it, rad.
double BulletDiscYaw(const Turntable& turntable) {
  const Eigen::Matrix3d R = twin::internal::ToEigen(turntable.disc()->getWorldTransform().getBasis());
  return std::atan2(R(1, 0), R(0, 0));
}

TEST(TurntableTest, ObjectsRideAtOmegaTimesRadiusAtThePaperRadii) {
  auto world = MakeWorld();
  TurntableConfig config;
  config.direction = TurntableDirection::kCounterClockwise;
  config.goal_min_deg = config.goal_max_deg = 120.0;  // the longest run at full speed
  config.start_time_s = 0.3;
  Turntable turntable(*world, config);
  ASSERT_NEAR(turntable.goal_angle_rad(), 120.0 * kDeg, 1e-12);
  SimObject* cans[3];
  for (int i = 0; i < 3; ++i) {
    cans[i] = &world->AddObject("can" + std::to_string(i), twin::MakeCatalogObject("can"),
                                turntable.T_world_onDisc(kTurntablePaperRadiiM[i], i * 120.0 * kDeg));
  }
  const Eigen::Vector3d axis_point = config.disc_top_center_m;

  // full speed from 0.3 + 0.63 s to 0.3 + 3.33 s; judge from 0.3 s after reaching it
  const double ramp_s = kOmega / config.angular_acceleration_radps2;
  const double cruise_end_s = 0.3 + turntable.motion_duration_s() - ramp_s;
  world->StepFor(0.3 + ramp_s + 0.3);
  ASSERT_EQ(turntable.state(), TurntableState::kMoving);
  int samples = 0;
  while (world->time_s() < cruise_end_s - 0.05) {
    world->Step();
    ASSERT_NEAR(turntable.angular_velocity_radps(), kOmega, 1e-9);
    for (int i = 0; i < 3; ++i) {
      const double r = kTurntablePaperRadiiM[i];
      const Eigen::Vector3d p = cans[i]->T_world_object().translation() - axis_point;
      const Eigen::Vector3d tangent =
          Eigen::Vector3d::UnitZ().cross(Eigen::Vector3d(p.x(), p.y(), 0.0)).normalized();
      const Eigen::Vector3d v = cans[i]->v_world_object();
      ASSERT_NEAR(v.norm(), kOmega * r, 0.05 * kOmega * r) << "radius " << r << " at t " << world->time_s();
      ASSERT_GT(v.dot(tangent), 0.95 * kOmega * r) << "radius " << r << " at t " << world->time_s();
      ASSERT_NEAR(std::hypot(p.x(), p.y()), r, 0.005) << "radius " << r;
    }
    ++samples;
  }
  EXPECT_GT(samples, 2000);
}

TEST(TurntableTest, StopsWithinOneDegreeOfAGoalBetween60And120Degrees) {
  for (std::uint64_t seed : {3u, 11u, 29u}) {
    auto world = MakeWorld();
    TurntableConfig config;
    config.seed = seed;
    config.start_time_s = 0.2;
    Turntable turntable(*world, config);
    const double goal = turntable.goal_angle_rad();
    EXPECT_GE(std::abs(goal), 60.0 * kDeg) << "seed " << seed;
    EXPECT_LE(std::abs(goal), 120.0 * kDeg) << "seed " << seed;
    const double r = kTurntablePaperRadiiM[1];
    SimObject& can = world->AddObject("can", twin::MakeCatalogObject("can"), turntable.T_world_onDisc(r));

    // the disc's acceleration stays finite: Bullet's angular velocity changes by at most α dt
    // (plus 1e-5 rad/s: Bullet derives it from a quaternion difference, coarse at tiny angles)
    double previous_w = 0.0, max_dw = 0.0;
    while (turntable.state() != TurntableState::kStopped && world->time_s() < 10.0) {
      world->Step();
      const double w = turntable.disc()->getInterpolationAngularVelocity().z();
      max_dw = std::max(max_dw, std::abs(w - previous_w));
      previous_w = w;
    }
    ASSERT_EQ(turntable.state(), TurntableState::kStopped) << "seed " << seed;
    EXPECT_LE(max_dw, config.angular_acceleration_radps2 * world->time_step_s() + 1e-5) << "seed " << seed;
    world->StepFor(0.5);
    EXPECT_NEAR(turntable.angle_rad(), goal, 1.0 * kDeg) << "seed " << seed;
    EXPECT_NEAR(BulletDiscYaw(turntable), goal, 1.0 * kDeg) << "seed " << seed;
    EXPECT_EQ(turntable.angular_velocity_radps(), 0.0);
    EXPECT_NEAR(turntable.disc()->getInterpolationAngularVelocity().length(), 0.0, 1e-9);
    // the can went round with it and is at rest
    const Eigen::Vector3d p = can.T_world_object().translation() - config.disc_top_center_m;
    EXPECT_NEAR(std::atan2(p.y(), p.x()), goal, 2.0 * kDeg) << "seed " << seed;
    EXPECT_LT(can.v_world_object().norm(), 1e-3) << "seed " << seed;
  }
}

TEST(TurntableTest, SameSeedSameDrawsDifferentSeedsDiffer) {
  auto draw = [](std::uint64_t seed) {
    auto world = MakeWorld();
    TurntableConfig config;
    config.seed = seed;
    return Turntable(*world, config).goal_angle_rad();
  };
  std::set<double> goals;
  int counter_clockwise = 0;
  for (std::uint64_t seed = 0; seed < 20; ++seed) {
    const double goal = draw(seed);
    EXPECT_EQ(goal, draw(seed)) << "seed " << seed;
    EXPECT_GE(std::abs(goal), 60.0 * kDeg);
    EXPECT_LE(std::abs(goal), 120.0 * kDeg);
    goals.insert(goal);
    if (goal > 0.0) ++counter_clockwise;
  }
  EXPECT_EQ(goals.size(), 20u);
  EXPECT_GT(counter_clockwise, 0);
  EXPECT_LT(counter_clockwise, 20);

  // a fixed direction is kept whatever the seed
  for (std::uint64_t seed = 0; seed < 5; ++seed) {
    auto world = MakeWorld();
    TurntableConfig config;
    config.seed = seed;
    config.direction = TurntableDirection::kClockwise;
    EXPECT_LT(Turntable(*world, config).goal_angle_rad(), 0.0);
  }
}

TEST(TurntableTest, WaitsForStartWhenNoStartTimeIsGiven) {
  auto world = MakeWorld();
  TurntableConfig config;
  config.start_time_s.reset();
  config.goal_min_deg = config.goal_max_deg = 10.0;  // a short triangle profile
  Turntable turntable(*world, config);
  world->StepFor(0.5);
  EXPECT_EQ(turntable.state(), TurntableState::kIdle);
  EXPECT_EQ(turntable.angle_rad(), 0.0);
  turntable.Start();
  EXPECT_THROW(turntable.Start(), std::logic_error);
  world->StepFor(0.2);
  EXPECT_EQ(turntable.state(), TurntableState::kMoving);
  EXPECT_GT(turntable.angle_rad(), 0.0);
  // 10 degrees is too short for full speed: it peaks at sqrt(goal * alpha)
  EXPECT_LT(turntable.motion_duration_s(), 2.0 * kOmega / config.angular_acceleration_radps2);
  world->StepFor(1.0);
  EXPECT_EQ(turntable.state(), TurntableState::kStopped);
  EXPECT_NEAR(turntable.angle_rad(), 10.0 * kDeg, 1e-9);
  EXPECT_NEAR(*turntable.start_time_s(), 0.5, 1e-9);
}

TEST(TurntableTest, RejectsBadConfigurationsNamingTheField) {
  auto world = MakeWorld();
  auto expect_error = [&](TurntableConfig config, const std::string& field) {
    EXPECT_TRUE(ThrowsWithMessage<std::invalid_argument>([&] { Turntable turntable(*world, config); }, {field}))
        << "for " << field;
  };
  TurntableConfig c;
  c.disc_radius_m = 0.0;
  expect_error(c, "disc_radius_m");
  c = {};
  c.angular_acceleration_radps2 = -1.0;
  expect_error(c, "angular_acceleration_radps2");
  c = {};
  c.goal_min_deg = 130.0;
  expect_error(c, "goal_min_deg");
  c = {};
  c.start_time_s = std::numeric_limits<double>::quiet_NaN();
  expect_error(c, "start_time_s");

  Turntable turntable(*world, TurntableConfig{});
  EXPECT_THROW(turntable.T_world_onDisc(0.25), std::invalid_argument);
  EXPECT_NEAR(
      (turntable.T_world_onDisc(0.1, 90.0 * kDeg).translation() - Eigen::Vector3d(0.5, 0.1, 0.05)).norm(),
      0.0, 1e-12);
}

}  // namespace
}  // namespace vfas::humansim
