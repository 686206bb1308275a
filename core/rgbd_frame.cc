#include "core/rgbd_frame.h"

#include <cmath>
#include <sstream>
#include <stdexcept>

namespace vfas::core {

CameraIntrinsics CameraIntrinsics::FromFieldOfView(int width, int height, double hfov_rad,
                                                   double vfov_rad) {
  CameraIntrinsics k;
  k.width = width;
  k.height = height;
  k.fx = 0.5 * width / std::tan(0.5 * hfov_rad);
  k.fy = 0.5 * height / std::tan(0.5 * vfov_rad);
  k.cx = 0.5 * width;
  k.cy = 0.5 * height;
  k.Validate();
  return k;
}

void CameraIntrinsics::Validate() const {
  auto fail = [](const std::string& what) {
    throw std::invalid_argument("CameraIntrinsics: " + what);
  };
  if (width <= 0 || height <= 0) {
    std::ostringstream s;
    s << "image size must be positive, got " << width << " x " << height;
    fail(s.str());
  }
  if (!(std::isfinite(fx) && fx > 0 && std::isfinite(fy) && fy > 0)) {
    std::ostringstream s;
    s << "focal lengths must be finite and positive, got fx=" << fx << " fy=" << fy;
    fail(s.str());
  }
  if (!(std::isfinite(cx) && std::isfinite(cy))) {
    fail("principal point must be finite");
  }
}

pcl::PointCloud<pcl::PointXYZRGB> BackProjectToBase(const RgbdFrame& frame, int stride) {
  if (stride < 1) throw std::invalid_argument("BackProjectToBase: stride must be >= 1");
  if (frame.depth.type() != CV_32FC1) {
    throw std::invalid_argument("BackProjectToBase: depth must be CV_32FC1 metres");
  }
  const bool has_color = !frame.color.empty();
  if (has_color && (frame.color.type() != CV_8UC3 || frame.color.size() != frame.depth.size())) {
    throw std::invalid_argument("BackProjectToBase: color must be CV_8UC3 of the depth's size");
  }
  const CameraIntrinsics& k = frame.intrinsics;
  const Eigen::Matrix3f R = frame.T_base_camera.rotation().cast<float>();
  const Eigen::Vector3f t = frame.T_base_camera.translation().cast<float>();
  pcl::PointCloud<pcl::PointXYZRGB> cloud;
  cloud.reserve(static_cast<size_t>(frame.depth.rows / stride + 1) *
                 static_cast<size_t>(frame.depth.cols / stride + 1));
  for (int v = 0; v < frame.depth.rows; v += stride) {
    const float* d_row = frame.depth.ptr<float>(v);
    const cv::Vec3b* c_row = has_color ? frame.color.ptr<cv::Vec3b>(v) : nullptr;
    for (int u = 0; u < frame.depth.cols; u += stride) {
      const float z = d_row[u];
      if (!(std::isfinite(z) && z > 0.f)) continue;
      const Eigen::Vector3f p_camera(static_cast<float>((u - k.cx) * z / k.fx),
                                     static_cast<float>((v - k.cy) * z / k.fy), z);
      pcl::PointXYZRGB point;
      point.getVector3fMap() = R * p_camera + t;
      if (c_row) {
        point.r = c_row[u][0];
        point.g = c_row[u][1];
        point.b = c_row[u][2];
      }
      cloud.push_back(point);
    }
  }
  return cloud;
}

}  // namespace vfas::core
