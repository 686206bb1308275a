#pragma once

/// @file
/// Conversions between Eigen and Bullet types (internal to twin/ and humansim/).

#include <Eigen/Geometry>
#include <LinearMath/btTransform.h>

namespace vfas::twin::internal {

inline btVector3 ToBullet(const Eigen::Vector3d& v) { return btVector3(v.x(), v.y(), v.z()); }

inline btMatrix3x3 ToBullet(const Eigen::Matrix3d& m) {
  return btMatrix3x3(m(0, 0), m(0, 1), m(0, 2), m(1, 0), m(1, 1), m(1, 2), m(2, 0), m(2, 1),
                     m(2, 2));
}

inline btTransform ToBullet(const Eigen::Isometry3d& T) {
  return btTransform(ToBullet(Eigen::Matrix3d(T.rotation())), ToBullet(Eigen::Vector3d(T.translation())));
}

inline btQuaternion ToBulletQuat(const Eigen::Matrix3d& R) {
  const Eigen::Quaterniond q(R);
  return btQuaternion(q.x(), q.y(), q.z(), q.w());
}

inline Eigen::Vector3d ToEigen(const btVector3& v) { return {v.x(), v.y(), v.z()}; }

inline Eigen::Matrix3d ToEigen(const btMatrix3x3& m) {
  Eigen::Matrix3d r;
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) r(i, j) = m[i][j];
  }
  return r;
}

inline Eigen::Isometry3d ToEigen(const btTransform& T) {
  Eigen::Isometry3d r = Eigen::Isometry3d::Identity();
  r.linear() = ToEigen(T.getBasis());
  r.translation() = ToEigen(T.getOrigin());
  return r;
}

}  // namespace vfas::twin::internal
