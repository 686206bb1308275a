#pragma once

/// @file
/// The twin's cameras: a scene renderer over a SimWorld's visuals, the wrist RGB-D camera
/// (a RealSense D405 model with range limits and a depth-noise model) and a third-person view.

#include <cstdint>
#include <optional>
#include <string>
#include <unordered_map>
#include <vector>

#include <opencv2/core.hpp>

#include "core/rgbd_frame.h"
#include "core/robot_ports.h"
#include "twin/renderer.h"
#include "twin/sim_robot.h"
#include "twin/sim_world.h"
#include "twin/twin_config.h"

namespace vfas::twin {

/// Draws everything a SimWorld holds (its VisualInstances, at their bodies' current poses).
class SceneRenderer final {
 public:
  SceneRenderer(const SimWorld& world, const RenderConfig& config);

  /// Uploads visuals added to the world since the last call, then renders `view` (removed
  /// visuals are simply no longer drawn).
  void Render(const CameraView& view, RenderOutput* out);
  const std::string& description() const { return renderer_.description(); }

 private:
  void SyncMeshes();

  const SimWorld& world_;
  Renderer renderer_;
  std::unordered_map<std::uint64_t, MeshId> mesh_ids_;  // by VisualInstance::id
  std::vector<DrawItem> items_;
};

/// The camera pose that looks from `eye` at `target` with `up` pointing up in the image, in
/// the optical convention (z forward, x right, y down). Throws std::invalid_argument when eye
/// and target coincide or up is parallel to the view direction.
Eigen::Isometry3d LookAt(const Eigen::Vector3d& eye, const Eigen::Vector3d& target,
                         const Eigen::Vector3d& up);

/// Applies the depth model of a WristCameraConfig in place: range limits, grazing-angle holes
/// and distance-dependent Gaussian noise. Deterministic for a given `rng` state.
void ApplyDepthModel(const WristCameraConfig& config, const cv::Mat& cos_incidence, cv::RNG& rng,
                     cv::Mat* depth);

/// The simulated wrist camera, rigidly attached to a robot link.
class SimWristCamera final : public core::RgbdSource {
 public:
  /// Throws std::invalid_argument when the config is out of range or the robot has no link
  /// named config.frame.
  SimWristCamera(SceneRenderer& renderer, const SimWorld& world, const SimRobot& robot,
                 const WristCameraConfig& config, std::uint64_t seed);

  /// A frame when one is due at the world's current time (at config.fps), else nullopt.
  std::optional<core::RgbdFrame> Next() override;
  /// Renders a frame now, regardless of the frame rate.
  core::RgbdFrame Capture();

  const core::CameraIntrinsics& intrinsics() const { return view_.intrinsics; }
  const WristCameraConfig& config() const { return config_; }
  /// The last render before the depth model was applied (ideal depth); valid after Capture().
  const RenderOutput& last_render() const { return render_; }

 private:
  SceneRenderer& renderer_;
  const SimWorld& world_;
  const SimRobot& robot_;
  WristCameraConfig config_;
  CameraView view_;
  cv::RNG rng_;
  RenderOutput render_;
  std::int64_t next_index_ = 0;  // index of the next frame Next() may take
};

/// The CameraView of a fixed third-person camera.
CameraView MakeViewCamera(const ViewCameraConfig& config);

}  // namespace vfas::twin
