#pragma once

/// @file
/// Test-only reference for the Franka Panda: forward kinematics computed by hand from the
/// published chain (docs/FACTS.md §3), independent of any URDF or kinematics library, and the
/// FCI joint limits. Tests compare what is built from assets/panda/panda.urdf against this.

#include <array>
#include <cmath>
#include <numbers>

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace vfas::test {

/// Number of arm joints.
inline constexpr int kPandaDof = 7;

// Joint limits of the arm (Franka FCI documentation, FACTS.md §3), joints 1..7.
/// Lower position limits q_min (rad).
inline constexpr std::array<double, kPandaDof> kPandaQMin = {-2.8973, -1.7628, -2.8973, -3.0718,
                                                             -2.8973, -0.0175, -2.8973};
/// Upper position limits q_max (rad).
inline constexpr std::array<double, kPandaDof> kPandaQMax = {2.8973, 1.7628, 2.8973, -0.0698,
                                                             2.8973, 3.7525, 2.8973};
/// Velocity limits (rad/s).
inline constexpr std::array<double, kPandaDof> kPandaQdMax = {2.1750, 2.1750, 2.1750, 2.1750,
                                                              2.6100, 2.6100, 2.6100};
/// Torque limits (N·m).
inline constexpr std::array<double, kPandaDof> kPandaEffortMax = {87.0, 87.0, 87.0, 87.0,
                                                                  12.0, 12.0, 12.0};

/// Origin of one joint frame in its parent link's frame, URDF form: translation xyz, then
/// rotation Rz(yaw)·Ry(pitch)·Rx(roll) (fixed-axis roll, pitch, yaw).
struct PandaJointOrigin {
  std::array<double, 3> xyz_m;
  std::array<double, 3> rpy_rad;
};

/// Joints 1..7 (FACTS.md §3); each turns about its own local z after this origin.
inline constexpr std::array<PandaJointOrigin, kPandaDof> kPandaArmJointOrigins = {{
    {{0.0, 0.0, 0.333}, {0.0, 0.0, 0.0}},
    {{0.0, 0.0, 0.0}, {-std::numbers::pi / 2, 0.0, 0.0}},
    {{0.0, -0.316, 0.0}, {std::numbers::pi / 2, 0.0, 0.0}},
    {{0.0825, 0.0, 0.0}, {std::numbers::pi / 2, 0.0, 0.0}},
    {{-0.0825, 0.384, 0.0}, {-std::numbers::pi / 2, 0.0, 0.0}},
    {{0.0, 0.0, 0.0}, {std::numbers::pi / 2, 0.0, 0.0}},
    {{0.088, 0.0, 0.0}, {std::numbers::pi / 2, 0.0, 0.0}},
}};
/// Fixed frames after link7: flange (panda_link8) in link7, hand in flange, TCP in hand.
inline constexpr PandaJointOrigin kPandaFlangeInLink7 = {{0.0, 0.0, 0.107}, {0.0, 0.0, 0.0}};
inline constexpr PandaJointOrigin kPandaHandInFlange = {{0.0, 0.0, 0.0},
                                                        {0.0, 0.0, -std::numbers::pi / 4}};
inline constexpr PandaJointOrigin kPandaTcpInHand = {{0.0, 0.0, 0.1034}, {0.0, 0.0, 0.0}};
/// Finger joints: origin in the hand; the left finger slides along +y, the right along -y.
inline constexpr PandaJointOrigin kPandaFingerInHand = {{0.0, 0.0, 0.0584}, {0.0, 0.0, 0.0}};
inline constexpr double kPandaFingerMin_m = 0.0;
inline constexpr double kPandaFingerMax_m = 0.04;
inline constexpr double kPandaFingerVelocityMax_mps = 0.2;
inline constexpr double kPandaFingerEffortMax_N = 70.0;

/// Poses of the Panda's frames in the base frame (panda_link0) at one configuration.
struct PandaReferencePoses {
  std::array<Eigen::Isometry3d, kPandaDof> T_base_link;  ///< [i] is panda_link(i+1)
  Eigen::Isometry3d T_base_flange;                       ///< panda_link8
  Eigen::Isometry3d T_base_hand;                         ///< panda_hand
  Eigen::Isometry3d T_base_tcp;                          ///< panda_hand_tcp
};

namespace internal {

inline Eigen::Matrix3d RotX(double a_rad) {
  const double c = std::cos(a_rad), s = std::sin(a_rad);
  Eigen::Matrix3d r;
  // clang-format off
  r << 1, 0, 0,
       0, c, -s,
       0, s, c;
  // clang-format on
  return r;
}

inline Eigen::Matrix3d RotY(double a_rad) {
  const double c = std::cos(a_rad), s = std::sin(a_rad);
  Eigen::Matrix3d r;
  // clang-format off
  r << c, 0, s,
       0, 1, 0,
       -s, 0, c;
  // clang-format on
  return r;
}

inline Eigen::Matrix3d RotZ(double a_rad) {
  const double c = std::cos(a_rad), s = std::sin(a_rad);
  Eigen::Matrix3d r;
  // clang-format off
  r << c, -s, 0,
       s, c, 0,
       0, 0, 1;
  // clang-format on
  return r;
}

/// T_parent_joint of a joint origin (URDF rpy convention).
inline Eigen::Isometry3d OriginTransform(const PandaJointOrigin& o) {
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.linear() = RotZ(o.rpy_rad[2]) * RotY(o.rpy_rad[1]) * RotX(o.rpy_rad[0]);
  t.translation() = Eigen::Vector3d(o.xyz_m[0], o.xyz_m[1], o.xyz_m[2]);
  return t;
}

}  // namespace internal

/// Forward kinematics of the arm and hand for joint angles q (rad), straight from the chain of
/// FACTS.md §3: T_base_link(i) = T_base_link(i-1) · Origin(i) · Rz(q_i).
inline PandaReferencePoses CalcPandaReferencePoses(const Eigen::Matrix<double, kPandaDof, 1>& q) {
  PandaReferencePoses poses;
  Eigen::Isometry3d T_base_prev = Eigen::Isometry3d::Identity();
  for (int i = 0; i < kPandaDof; ++i) {
    Eigen::Isometry3d T_origin_link = Eigen::Isometry3d::Identity();
    T_origin_link.linear() = internal::RotZ(q[i]);
    T_base_prev = T_base_prev * internal::OriginTransform(kPandaArmJointOrigins[i]) * T_origin_link;
    poses.T_base_link[i] = T_base_prev;
  }
  poses.T_base_flange = T_base_prev * internal::OriginTransform(kPandaFlangeInLink7);
  poses.T_base_hand = poses.T_base_flange * internal::OriginTransform(kPandaHandInFlange);
  poses.T_base_tcp = poses.T_base_hand * internal::OriginTransform(kPandaTcpInHand);
  return poses;
}

}  // namespace vfas::test
