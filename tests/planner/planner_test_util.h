#pragma once

/// @file
/// Helpers shared by the planner tests (test-only): the ready pose, random configurations,
/// scenes, and a reference collision check that shares no code with CollisionWorld's narrow
/// phase (segments sampled densely, exact point–box and point–segment distances).

#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

#include <Eigen/Geometry>

#include "humansim/human_hand.h"
#include "planner/collision_world.h"
#include "planner/kinematics.h"

namespace vfas::test {

/// The ready pose: hand pointing down, TCP about 0.49 m above the base.
inline Eigen::VectorXd PandaReady() {
  Eigen::VectorXd q(7);
  q << 0.0, -0.785398, 0.0, -2.356194, 0.0, 1.570796, 0.785398;
  return q;
}

/// A configuration uniform within the joint limits.
inline Eigen::VectorXd RandomConfiguration(const planner::Kinematics& kinematics, std::mt19937_64& rng) {
  const planner::JointLimits& limits = kinematics.limits();
  Eigen::VectorXd q(kinematics.num_joints());
  for (int j = 0; j < q.size(); ++j) {
    q[j] = std::uniform_real_distribution<double>(limits.lower[j], limits.upper[j])(rng);
  }
  return q;
}

/// An axis-aligned box from its centre and full size, base frame.
inline planner::Box AxisBox(const Eigen::Vector3d& center_m, const Eigen::Vector3d& size_m) {
  planner::Box box;
  box.T_base_box.translation() = center_m;
  box.size_m = size_m;
  return box;
}

/// The twin's default table (1.0 × 1.2 × 0.05 m, top at z = 0, from x = 0.05 to 1.05 m).
inline planner::Box DefaultTable() { return AxisBox({0.55, 0.0, -0.025}, {1.0, 1.2, 0.05}); }

/// A right human hand (relaxed) at T_base_hand with its forearm and upper arm reaching back to
/// a shoulder at p_shoulder: 18 capsules, as humansim builds them.
inline std::vector<planner::Capsule> HumanArmCapsules(const Eigen::Isometry3d& T_base_hand,
                                                      const Eigen::Vector3d& p_shoulder) {
  const humansim::HumanHandConfig config;
  std::vector<planner::Capsule> capsules;
  for (const humansim::WorldCapsule& c : humansim::HandCapsulesInHandFrame(config, humansim::FingerPosture::Relaxed())) {
    capsules.push_back({T_base_hand * c.p0_m, T_base_hand * c.p1_m, c.radius_m});
  }
  const Eigen::Vector3d wrist = T_base_hand * humansim::WristInHandFrame(config);
  // elbow halfway, dropped so both segments keep their lengths where they can
  const Eigen::Vector3d mid = 0.5 * (wrist + p_shoulder);
  const double half = 0.5 * (wrist - p_shoulder).norm();
  const double drop = std::sqrt(std::max(0.0, config.upper_arm_length_m * config.upper_arm_length_m - half * half));
  const Eigen::Vector3d elbow = mid - Eigen::Vector3d(0, 0, drop);
  capsules.push_back({wrist, elbow, config.forearm_radius_m});
  capsules.push_back({elbow, p_shoulder, config.upper_arm_radius_m});
  return capsules;
}

/// Distance from point p to the segment a–b.
inline double PointSegmentDistance(const Eigen::Vector3d& p, const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  const Eigen::Vector3d d = b - a;
  const double t = d.squaredNorm() > 0 ? std::clamp((p - a).dot(d) / d.squaredNorm(), 0.0, 1.0) : 0.0;
  return (a + t * d - p).norm();
}

/// Distance from point p to a solid box (0 inside).
inline double PointBoxDistance(const Eigen::Vector3d& p, const planner::Box& box) {
  const Eigen::Vector3d local = box.T_base_box.inverse() * p;
  const Eigen::Vector3d half = 0.5 * box.size_m;
  return (local.cwiseAbs() - half).cwiseMax(0.0).norm();
}

/// Reference surface distance between a capsule and a box, sampling the axis every
/// `resolution_m` (an upper bound that converges from above as the resolution shrinks; at most
/// resolution / 2 too large for the nearest point's neighbourhood).
inline double ReferenceCapsuleBoxDistance(const planner::Capsule& c, const planner::Box& box,
                                          double resolution_m = 0.0005) {
  const int n = std::max(1, static_cast<int>(std::ceil((c.p1_m - c.p0_m).norm() / resolution_m)));
  double best = std::numeric_limits<double>::infinity();
  for (int i = 0; i <= n; ++i) {
    const Eigen::Vector3d p = c.p0_m + (c.p1_m - c.p0_m) * (static_cast<double>(i) / n);
    best = std::min(best, PointBoxDistance(p, box));
  }
  return best - c.radius_m;
}

/// Reference surface distance between two capsules, sampling the first's axis.
inline double ReferenceCapsuleCapsuleDistance(const planner::Capsule& c, const planner::Capsule& d,
                                              double resolution_m = 0.0005) {
  const int n = std::max(1, static_cast<int>(std::ceil((c.p1_m - c.p0_m).norm() / resolution_m)));
  double best = std::numeric_limits<double>::infinity();
  for (int i = 0; i <= n; ++i) {
    const Eigen::Vector3d p = c.p0_m + (c.p1_m - c.p0_m) * (static_cast<double>(i) / n);
    best = std::min(best, PointSegmentDistance(p, d.p0_m, d.p1_m));
  }
  return best - c.radius_m - d.radius_m;
}

/// An independent scene description for the reference check.
struct ReferenceScene {
  std::vector<planner::Box> boxes;
  std::vector<planner::Capsule> capsules;
};

/// Smallest reference distance from the robot's capsules at `q` (the kTargetPalm proxy
/// excluded) to the scene, m (negative: penetration, to within the sampling resolution).
inline double ReferenceSceneClearance(const planner::CollisionWorld& world, const Eigen::VectorXd& q,
                                      const ReferenceScene& scene, double resolution_m = 0.001) {
  const std::vector<planner::Capsule> robot = world.RobotCapsulesAt(q);
  const auto& model = world.config().robot;
  double best = std::numeric_limits<double>::infinity();
  for (std::size_t k = 0; k < robot.size(); ++k) {
    if (model[k].region == planner::RobotRegion::kTargetPalm) continue;
    for (const planner::Box& box : scene.boxes) {
      best = std::min(best, ReferenceCapsuleBoxDistance(robot[k], box, resolution_m));
    }
    for (const planner::Capsule& c : scene.capsules) {
      best = std::min(best, ReferenceCapsuleCapsuleDistance(robot[k], c, resolution_m));
    }
  }
  return best;
}

}  // namespace vfas::test
