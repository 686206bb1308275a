#pragma once

/// @file
/// Helpers shared by tests that drive the twin's Panda (test-only).

#include <Eigen/Dense>

#include "twin/sim_robot.h"
#include "twin/twin_config.h"

namespace vfas::test {

using Vector7d = Eigen::Matrix<double, 7, 1>;

/// The ready pose: hand pointing down, TCP about 0.49 m above the base.
inline const Vector7d kPandaReady =
    (Vector7d() << 0.0, -0.785398, 0.0, -2.356194, 0.0, 1.570796, 0.785398).finished();

/// A table config with the table switched off.
inline twin::TableConfig NoTable() {
  twin::TableConfig t;
  t.enabled = false;
  return t;
}

/// Solves for arm joints 2, 4 and 6 (the pitch joints) that put the TCP at `p_target` with the
/// hand's orientation unchanged, on a kinematic copy of the robot (Gauss-Newton, numeric
/// Jacobian). The copy's state is overwritten.
inline Vector7d PitchIk(twin::SimRobot& kinematics, Vector7d q, const Eigen::Vector3d& p_target) {
  const int joints[3] = {1, 3, 5};
  kinematics.ResetState(q, 0.08);
  const Eigen::Matrix3d R_goal = kinematics.T_base_link("panda_hand_tcp").rotation();
  auto residual = [&](const Vector7d& qq) {
    kinematics.ResetState(qq, 0.08);
    const Eigen::Isometry3d T = kinematics.T_base_link("panda_hand_tcp");
    Eigen::Matrix<double, 6, 1> r;
    r.head<3>() = T.translation() - p_target;
    const Eigen::AngleAxisd e(R_goal.transpose() * T.rotation());
    r.tail<3>() = e.angle() * e.axis();
    return r;
  };
  for (int it = 0; it < 30; ++it) {
    const Eigen::Matrix<double, 6, 1> r = residual(q);
    if (r.norm() < 1e-9) break;
    Eigen::Matrix<double, 6, 3> J;
    for (int k = 0; k < 3; ++k) {
      Vector7d dq = q;
      dq[joints[k]] += 1e-6;
      J.col(k) = (residual(dq) - r) / 1e-6;
    }
    const Eigen::Vector3d step = J.colPivHouseholderQr().solve(-r);
    for (int k = 0; k < 3; ++k) q[joints[k]] += step[k];
  }
  return q;
}

}  // namespace vfas::test
