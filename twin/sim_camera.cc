#include "twin/sim_camera.h"

#include <cmath>
#include <numbers>
#include <sstream>
#include <stdexcept>

#include <btBulletCollisionCommon.h>

#include "twin/bullet_conversions.h"

namespace vfas::twin {

namespace {

double DegToRad(double deg) { return deg * std::numbers::pi / 180.0; }

void CheckWristConfig(const WristCameraConfig& c) {
  std::ostringstream s;
  if (c.width < 16 || c.height < 16) s << "image size " << c.width << " x " << c.height << " is below 16 x 16";
  else if (!(c.hfov_deg > 0 && c.hfov_deg < 170 && c.vfov_deg > 0 && c.vfov_deg < 170))
    s << "fields of view must be in (0, 170) deg, got " << c.hfov_deg << " x " << c.vfov_deg;
  else if (!(c.min_range_m > 0 && c.max_range_m > c.min_range_m && std::isfinite(c.max_range_m)))
    s << "range must satisfy 0 < min < max, got [" << c.min_range_m << ", " << c.max_range_m << "]";
  else if (!(c.fps > 0 && std::isfinite(c.fps)))
    s << "fps must be positive, got " << c.fps;
  else if (!(c.grazing_dropout >= 0 && c.grazing_dropout <= 1))
    s << "grazing_dropout must be in [0, 1], got " << c.grazing_dropout;
  else if (!(c.depth_noise_base_m >= 0 && c.depth_noise_quadratic_per_m >= 0))
    s << "depth noise parameters must be >= 0";
  if (!s.str().empty()) throw std::invalid_argument("WristCameraConfig: " + s.str());
}

}  // namespace

// ---------------------------------------------------------------------------------------------
// SceneRenderer

SceneRenderer::SceneRenderer(const SimWorld& world, const RenderConfig& config)
    : world_(world), renderer_(RendererOptions{config.platform, config.device_index, {0.08f, 0.09f, 0.11f, 1.0f}}) {}

void SceneRenderer::SyncMeshes() {
  for (const VisualInstance& v : world_.visuals()) {
    if (!mesh_ids_.count(v.id)) mesh_ids_.emplace(v.id, renderer_.AddMesh(Tessellate(v.shape)));
  }
}

void SceneRenderer::Render(const CameraView& view, RenderOutput* out) {
  SyncMeshes();
  const auto& visuals = world_.visuals();
  items_.resize(visuals.size());
  for (size_t i = 0; i < visuals.size(); ++i) {
    const VisualInstance& v = visuals[i];
    const Eigen::Isometry3d T_world_body =
        v.body ? internal::ToEigen(v.body->getWorldTransform()) : Eigen::Isometry3d::Identity();
    items_[i] = ShapeItem(mesh_ids_.at(v.id), v.shape, T_world_body * v.T_body_shape);
  }
  renderer_.Render(items_, view, out);
}

// ---------------------------------------------------------------------------------------------

Eigen::Isometry3d LookAt(const Eigen::Vector3d& eye, const Eigen::Vector3d& target,
                         const Eigen::Vector3d& up) {
  const Eigen::Vector3d forward = target - eye;
  if (!eye.allFinite() || !target.allFinite() || !up.allFinite() || forward.norm() < 1e-9) {
    throw std::invalid_argument("LookAt: eye and target must be finite and distinct");
  }
  const Eigen::Vector3d z = forward.normalized();
  const Eigen::Vector3d x_raw = z.cross(up);
  if (x_raw.norm() < 1e-9) throw std::invalid_argument("LookAt: up is parallel to the view direction");
  const Eigen::Vector3d x = x_raw.normalized();
  const Eigen::Vector3d y = z.cross(x);
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear().col(0) = x;
  T.linear().col(1) = y;
  T.linear().col(2) = z;
  T.translation() = eye;
  return T;
}

CameraView MakeViewCamera(const ViewCameraConfig& config) {
  CameraView view;
  const double hfov = DegToRad(config.hfov_deg);
  const double vfov = 2.0 * std::atan(std::tan(0.5 * hfov) * config.height / config.width);
  view.intrinsics = core::CameraIntrinsics::FromFieldOfView(config.width, config.height, hfov, vfov);
  view.T_world_camera = LookAt(config.eye_m, config.target_m, config.up);
  view.near_m = 0.05;
  view.far_m = 20.0;
  return view;
}

void ApplyDepthModel(const WristCameraConfig& config, const cv::Mat& cos_incidence, cv::RNG& rng,
                     cv::Mat* depth) {
  CV_Assert(depth->type() == CV_32FC1 && cos_incidence.type() == CV_32FC1 &&
            depth->size() == cos_incidence.size());
  const float cos_grazing = static_cast<float>(std::cos(DegToRad(config.grazing_angle_deg)));
  const float min_range = static_cast<float>(config.min_range_m);
  const float max_range = static_cast<float>(config.max_range_m);
  const float base = static_cast<float>(config.depth_noise_base_m);
  const float quadratic = static_cast<float>(config.depth_noise_quadratic_per_m);
  // one draw of N(0, 1) and U(0, 1) per pixel, in a fixed order
  cv::Mat gaussian(depth->size(), CV_32FC1), uniform(depth->size(), CV_32FC1);
  if (config.noise) {
    rng.fill(gaussian, cv::RNG::NORMAL, 0.0, 1.0);
    rng.fill(uniform, cv::RNG::UNIFORM, 0.0, 1.0);
  }
  for (int v = 0; v < depth->rows; ++v) {
    float* d = depth->ptr<float>(v);
    const float* c = cos_incidence.ptr<float>(v);
    const float* g = gaussian.ptr<float>(v);
    const float* u = uniform.ptr<float>(v);
    for (int x = 0; x < depth->cols; ++x) {
      float z = d[x];
      if (z <= 0.f) continue;
      if (config.noise) {
        if (c[x] < cos_grazing && u[x] < config.grazing_dropout) {
          d[x] = 0.f;
          continue;
        }
        z += g[x] * (base + quadratic * z * z);
      }
      d[x] = (z < min_range || z > max_range) ? 0.f : z;
    }
  }
}

// ---------------------------------------------------------------------------------------------
// SimWristCamera

SimWristCamera::SimWristCamera(SceneRenderer& renderer, const SimWorld& world, const SimRobot& robot,
                               const WristCameraConfig& config, std::uint64_t seed)
    : renderer_(renderer), world_(world), robot_(robot), config_(config), rng_(seed ^ 0x9E3779B97F4A7C15ull) {
  CheckWristConfig(config);
  if (!robot.HasLink(config.frame)) {
    throw std::invalid_argument("SimWristCamera: the robot has no link '" + config.frame +
                                "' to mount the wrist camera on");
  }
  view_.intrinsics = core::CameraIntrinsics::FromFieldOfView(config.width, config.height,
                                                             DegToRad(config.hfov_deg), DegToRad(config.vfov_deg));
  // draw a little nearer and farther than the sensor's range; the depth model cuts to range
  view_.near_m = 0.5 * config.min_range_m;
  view_.far_m = 4.0 * config.max_range_m;
}

std::optional<core::RgbdFrame> SimWristCamera::Next() {
  // frame k is due at k / fps; a late call takes the latest due frame, never a backlog
  const auto index = static_cast<std::int64_t>(std::floor(world_.time_s() * config_.fps + 1e-9));
  if (index < next_index_) return std::nullopt;
  next_index_ = index + 1;
  return Capture();
}

core::RgbdFrame SimWristCamera::Capture() {
  view_.T_world_camera = robot_.T_world_link(config_.frame);
  renderer_.Render(view_, &render_);
  core::RgbdFrame frame;
  frame.color = render_.color.clone();
  frame.depth = render_.depth.clone();
  ApplyDepthModel(config_, render_.cos_incidence, rng_, &frame.depth);
  frame.intrinsics = view_.intrinsics;
  frame.T_base_camera = robot_.T_world_base().inverse() * view_.T_world_camera;
  frame.timestamp_s = world_.time_s();
  return frame;
}

}  // namespace vfas::twin
