#pragma once

/// @file
/// Synthetic scenes for the tracker's tests and benchmarks: boxes (and a table plane) ray-cast
/// into a pinhole RGB-D frame, box surfaces sampled as point clouds, and the wrist camera's
/// mounting from assets/panda/panda.urdf.

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <numbers>
#include <optional>
#include <random>
#include <vector>

#include <Eigen/Geometry>
#include <opencv2/core.hpp>

#include "core/rgbd_frame.h"

namespace vfas::core::synthetic {

/// A box with its centre and axes at T_base_box, half extents in its own axes, m.
struct SceneBox {
  Eigen::Isometry3d T_base_box = Eigen::Isometry3d::Identity();
  Eigen::Vector3d half_extents_m = Eigen::Vector3d::Constant(0.02);
};

/// The D405 optical frame in the grasp (TCP) frame: assets/panda/panda.urdf puts it at
/// (-0.0611, 0, 0.0458) in the hand frame, 0.1034 m behind the TCP, its z axis tilted 20°
/// from the hand's z towards +x, its x axis along the hand's -y.
inline Eigen::Isometry3d GraspFromCamera() {
  const double a = 20.0 * std::numbers::pi / 180.0;
  Eigen::Matrix3d R;
  R.col(0) = Eigen::Vector3d(0.0, -1.0, 0.0);
  R.col(1) = Eigen::Vector3d(std::cos(a), 0.0, -std::sin(a));
  R.col(2) = Eigen::Vector3d(std::sin(a), 0.0, std::cos(a));
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = R;
  T.translation() = Eigen::Vector3d(-0.0611, 0.0, 0.0458 - 0.1034);
  return T;
}

/// The D405-like intrinsics of the twin's wrist camera (640 x 480, 87° x 58°).
inline CameraIntrinsics WristIntrinsics() {
  const double deg = std::numbers::pi / 180.0;
  return CameraIntrinsics::FromFieldOfView(640, 480, 87.0 * deg, 58.0 * deg);
}

/// Distance along the ray (origin o, unit direction d, box frame) to the box's surface, or
/// +inf when it misses (slab method).
inline double RayBox(const Eigen::Vector3d& o, const Eigen::Vector3d& d, const Eigen::Vector3d& h) {
  double t_near = -std::numeric_limits<double>::infinity();
  double t_far = std::numeric_limits<double>::infinity();
  for (int i = 0; i < 3; ++i) {
    if (std::abs(d(i)) < 1e-12) {
      if (std::abs(o(i)) > h(i)) return std::numeric_limits<double>::infinity();
      continue;
    }
    double t0 = (-h(i) - o(i)) / d(i), t1 = (h(i) - o(i)) / d(i);
    if (t0 > t1) std::swap(t0, t1);
    t_near = std::max(t_near, t0);
    t_far = std::min(t_far, t1);
  }
  if (t_near > t_far || t_far <= 0.0) return std::numeric_limits<double>::infinity();
  return t_near > 0.0 ? t_near : std::numeric_limits<double>::infinity();
}

/// A grey level for the surface point `p` (m): a sum of gratings of 4-11 mm periods, smooth
/// texture that optical flow can follow at the wrist camera's distances.
inline unsigned char Texture(const Eigen::Vector3d& p) {
  constexpr double k = 2.0 * std::numbers::pi;
  const double g = 128.0 + 40.0 * std::sin(k * p.x() / 0.007) + 35.0 * std::sin(k * p.y() / 0.011) +
                   30.0 * std::sin(k * (p.x() + p.y() + p.z()) / 0.0045) +
                   20.0 * std::sin(k * (p.y() - p.z()) / 0.006);
  return static_cast<unsigned char>(std::clamp(g, 0.0, 255.0));
}

/// Ray-casts `boxes` and, when given, the horizontal plane z = table_z_m (base frame) into a
/// frame seen from T_base_camera. Depth outside [min_range_m, max_range_m] reads 0 (no data).
/// Colour is a grey texture (Texture) painted on each box (in its own frame) and on the table,
/// so that optical flow sees the boxes move. With depth_noise_m > 0,
/// seeded Gaussian noise is added to every valid depth.
inline RgbdFrame RenderFrame(const CameraIntrinsics& k, const Eigen::Isometry3d& T_base_camera,
                             const std::vector<SceneBox>& boxes, std::optional<double> table_z_m,
                             double timestamp_s, double depth_noise_m = 0.0,
                             std::uint64_t seed = 7, double min_range_m = 0.07,
                             double max_range_m = 0.5) {
  RgbdFrame frame;
  frame.intrinsics = k;
  frame.T_base_camera = T_base_camera;
  frame.timestamp_s = timestamp_s;
  frame.depth = cv::Mat(k.height, k.width, CV_32FC1, cv::Scalar(0.f));
  frame.color = cv::Mat(k.height, k.width, CV_8UC3, cv::Scalar(0, 0, 0));
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> noise(0.0, depth_noise_m > 0.0 ? depth_noise_m : 1.0);
  const Eigen::Vector3d o_base = T_base_camera.translation();
  for (int v = 0; v < k.height; ++v) {
    for (int u = 0; u < k.width; ++u) {
      const Eigen::Vector3d d_camera((u - k.cx) / k.fx, (v - k.cy) / k.fy, 1.0);
      const Eigen::Vector3d d_base = T_base_camera.linear() * d_camera.normalized();
      double best = std::numeric_limits<double>::infinity();
      const SceneBox* hit_box = nullptr;  // none: the table (or nothing)
      for (const SceneBox& box : boxes) {
        const Eigen::Isometry3d T_box_base = box.T_base_box.inverse();
        const double t = RayBox(T_box_base * o_base, T_box_base.linear() * d_base,
                                box.half_extents_m);
        if (t < best) {
          best = t;
          hit_box = &box;
        }
      }
      if (table_z_m && std::abs(d_base.z()) > 1e-12) {
        const double t = (*table_z_m - o_base.z()) / d_base.z();
        if (t > 0.0 && t < best) {
          best = t;
          hit_box = nullptr;
        }
      }
      if (!std::isfinite(best)) continue;
      double z = best * d_camera.normalized().z();  // depth along the optical axis
      if (depth_noise_m > 0.0) z += noise(rng);
      if (z < min_range_m || z > max_range_m) continue;
      frame.depth.at<float>(v, u) = static_cast<float>(z);
      // the texture moves with what it is painted on
      const Eigen::Vector3d hit = o_base + best * d_base;
      const Eigen::Vector3d p = hit_box ? Eigen::Vector3d(hit_box->T_base_box.inverse() * hit) : hit;
      const unsigned char g = Texture(p);
      frame.color.at<cv::Vec3b>(v, u) = cv::Vec3b(g, g, g);
    }
  }
  return frame;
}

/// Points on the faces of `box`, in the frame of its T_base_box's parent, on a grid of about
/// `spacing_m`. When `viewpoint` is given, only faces whose outward normal points towards it.
inline std::vector<Eigen::Vector3f> SampleBoxSurface(
    const SceneBox& box, double spacing_m, std::optional<Eigen::Vector3d> viewpoint = {}) {
  std::vector<Eigen::Vector3f> points;
  const Eigen::Vector3d& h = box.half_extents_m;
  for (int axis = 0; axis < 3; ++axis) {
    for (const double sign : {-1.0, 1.0}) {
      Eigen::Vector3d normal = Eigen::Vector3d::Zero();
      normal(axis) = sign;
      const Eigen::Vector3d centre = box.T_base_box * Eigen::Vector3d(h(axis) * normal);
      if (viewpoint &&
          (box.T_base_box.linear() * normal).dot(*viewpoint - centre) <= 0.0) {
        continue;
      }
      const int a1 = (axis + 1) % 3, a2 = (axis + 2) % 3;
      const int n1 = std::max(1, static_cast<int>(std::lround(2.0 * h(a1) / spacing_m)));
      const int n2 = std::max(1, static_cast<int>(std::lround(2.0 * h(a2) / spacing_m)));
      for (int i = 0; i <= n1; ++i) {
        for (int j = 0; j <= n2; ++j) {
          Eigen::Vector3d p = Eigen::Vector3d::Zero();
          p(axis) = sign * h(axis);
          p(a1) = -h(a1) + 2.0 * h(a1) * i / n1;
          p(a2) = -h(a2) + 2.0 * h(a2) * j / n2;
          points.push_back((box.T_base_box * p).cast<float>());
        }
      }
    }
  }
  return points;
}

/// A translation by `p` then a rotation of `angle_rad` about `axis`.
inline Eigen::Isometry3d Pose(const Eigen::Vector3d& p, double angle_rad = 0.0,
                              const Eigen::Vector3d& axis = Eigen::Vector3d::UnitZ()) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.translation() = p;
  T.linear() = Eigen::AngleAxisd(angle_rad, axis.normalized()).toRotationMatrix();
  return T;
}

/// The tabletop scene the tracker tests and benchmarks use: a 4 x 5 x 6 cm box (x, y, z) on a
/// table at z = 0, and its best top-down grasp for the geometric evaluator: centred, closing
/// along the box's 5 cm side, the top face 2 cm up the fingers.
struct TabletopScene {
  SceneBox box{Pose({0.5, 0.0, 0.03}), {0.02, 0.025, 0.03}};
  double table_z_m = 0.0;
  Eigen::Isometry3d T_base_best = [] {
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.linear().col(0) = Eigen::Vector3d(-1.0, 0.0, 0.0);
    T.linear().col(1) = Eigen::Vector3d(0.0, 1.0, 0.0);
    T.linear().col(2) = Eigen::Vector3d(0.0, 0.0, -1.0);
    T.translation() = Eigen::Vector3d(0.5, 0.0, 0.04);
    return T;
  }();

  /// The wrist camera of the hand at the pre-grasp (8 cm back along the approach) of T_base_grasp.
  static Eigen::Isometry3d CameraAtPreGrasp(const Eigen::Isometry3d& T_base_grasp) {
    return T_base_grasp * Pose({0.0, 0.0, -0.08}) * GraspFromCamera();
  }
  RgbdFrame Render(const Eigen::Isometry3d& T_base_camera, double timestamp_s,
                   double depth_noise_m = 0.0) const {
    return RenderFrame(WristIntrinsics(), T_base_camera, {box}, table_z_m, timestamp_s,
                       depth_noise_m);
  }
};

}  // namespace vfas::core::synthetic
