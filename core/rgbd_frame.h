#pragma once

/// @file
/// The data core/ consumes: one wrist RGB-D frame, wherever it came from (the twin, a
/// recording or a live camera).

#include <Eigen/Geometry>
#include <opencv2/core.hpp>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

namespace vfas::core {

/// Pinhole intrinsics of an image of `width` x `height` pixels. Pixel (u, v) with depth z
/// back-projects to the camera-frame point ((u - cx) z / fx, (v - cy) z / fy, z); the camera
/// frame follows REP-103's optical convention: z forward, x right, y down.
struct CameraIntrinsics {
  int width = 0;
  int height = 0;
  double fx = 0.0;  ///< focal length along x, pixels
  double fy = 0.0;  ///< focal length along y, pixels
  double cx = 0.0;  ///< principal point, pixels
  double cy = 0.0;

  /// Intrinsics of a camera with the given horizontal and vertical fields of view (radians),
  /// principal point at the image centre.
  static CameraIntrinsics FromFieldOfView(int width, int height, double hfov_rad,
                                          double vfov_rad);

  /// Throws std::invalid_argument naming the bad field when these cannot describe a camera.
  void Validate() const;
};

/// One RGB-D frame.
struct RgbdFrame {
  cv::Mat color;                    ///< CV_8UC3, RGB order, height x width
  cv::Mat depth;                    ///< CV_32FC1, metres along the optical axis; 0 = no data
  CameraIntrinsics intrinsics;
  Eigen::Isometry3d T_base_camera = Eigen::Isometry3d::Identity();  ///< camera pose in the base frame
  double timestamp_s = 0.0;         ///< capture time, seconds
};

/// Back-projects every pixel with valid depth (finite, > 0) to a coloured PCL cloud in the
/// robot base frame (unorganised; pixels without depth are skipped). `stride` >= 1 takes every
/// stride-th pixel along each image axis.
pcl::PointCloud<pcl::PointXYZRGB> BackProjectToBase(const RgbdFrame& frame, int stride = 1);

}  // namespace vfas::core
