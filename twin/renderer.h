#pragma once

/// @file
/// Headless OpenGL rendering through EGL: colour, metric depth and incidence angle of a set
/// of meshes, seen by a pinhole camera. Works on CPU machines (Mesa llvmpipe on the
/// surfaceless platform) and on NVIDIA machines (the EGL device platform).

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Geometry>
#include <opencv2/core.hpp>

#include "core/rgbd_frame.h"
#include "twin/shape.h"

namespace vfas::twin {

/// Which EGL platform to open the display on.
enum class EglPlatform {
  kAuto,         ///< device platform when a GPU device is enumerable, else surfaceless Mesa
  kSurfaceless,  ///< EGL_PLATFORM_SURFACELESS_MESA (CPU rendering with llvmpipe)
  kDevice,       ///< EGL_EXT_device_enumeration / EGL_PLATFORM_DEVICE_EXT (GPU)
};

/// Parses "auto", "surfaceless" or "device"; throws std::invalid_argument naming the value.
EglPlatform ParseEglPlatform(const std::string& name);

/// Handle of a mesh uploaded to the renderer.
using MeshId = std::uint32_t;

/// One mesh instance to draw.
struct DrawItem {
  MeshId mesh = 0;
  Eigen::Isometry3d T_world_mesh = Eigen::Isometry3d::Identity();
  Rgba color;
  float texture = 0.0f;  ///< Shape::texture: contrast of the printed pattern, in the mesh frame
};

/// `shape` drawn with `mesh` (its tessellation) at T_world_mesh, in the shape's colour and print.
DrawItem ShapeItem(MeshId mesh, const Shape& shape, const Eigen::Isometry3d& T_world_mesh);

/// A pinhole view: intrinsics, pose of the optical frame (z forward, x right, y down) in the
/// world, and clip range. Geometry outside [near_m, far_m] along the optical axis is not drawn.
struct CameraView {
  core::CameraIntrinsics intrinsics;
  Eigen::Isometry3d T_world_camera = Eigen::Isometry3d::Identity();
  double near_m = 0.01;
  double far_m = 10.0;
};

/// What one render produces, sized to the view's intrinsics. Row 0 is the top of the image.
struct RenderOutput {
  cv::Mat color;          ///< CV_8UC3, RGB; background is `background` colour
  cv::Mat depth;          ///< CV_32FC1, metres along the optical axis; 0 where nothing was hit
  cv::Mat cos_incidence;  ///< CV_32FC1, |cos| of the angle between surface normal and the view
                          ///< ray through the pixel; 0 where nothing was hit
};

/// Options of a Renderer.
struct RendererOptions {
  EglPlatform platform = EglPlatform::kAuto;
  int device_index = 0;  ///< kDevice only: which enumerated EGL device
  Rgba background = {0.0f, 0.0f, 0.0f, 1.0f};
};

/// An offscreen renderer that owns its EGL context. Not thread-safe; one per thread.
/// Buffers are allocated once per image size and reused across Render() calls.
class Renderer final {
 public:
  /// Opens the EGL display and creates a GL context. Throws std::runtime_error naming the EGL
  /// call and error code when no display or context can be had.
  explicit Renderer(const RendererOptions& options = {});
  ~Renderer();
  Renderer(const Renderer&) = delete;
  Renderer& operator=(const Renderer&) = delete;

  /// Uploads a mesh once; the returned id is valid for this renderer's lifetime.
  MeshId AddMesh(const TriangleMesh& mesh);

  /// Renders `items` into `out` (resized as needed). Lighting: a headlight plus ambient, so
  /// colours read true where a surface faces the camera.
  void Render(const std::vector<DrawItem>& items, const CameraView& view, RenderOutput* out);

  /// GL_RENDERER and the EGL platform used, e.g. "llvmpipe (LLVM 15.0.6, 256 bits) [surfaceless]".
  const std::string& description() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace vfas::twin
