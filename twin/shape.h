#pragma once

/// @file
/// Geometry shared by physics (Bullet) and rendering (EGL): primitive shapes and triangle
/// meshes, each placed in the frame of the body that carries it.

#include <cstdint>
#include <memory>
#include <vector>

#include <Eigen/Geometry>

namespace vfas::twin {

/// Linear RGBA colour, components in [0, 1].
struct Rgba {
  float r = 0.7f, g = 0.7f, b = 0.7f, a = 1.0f;
};

/// An indexed triangle mesh with per-vertex normals (counter-clockwise winding seen from
/// outside). Units: metres.
struct TriangleMesh {
  std::vector<Eigen::Vector3f> vertices;
  std::vector<Eigen::Vector3f> normals;     ///< one per vertex, unit length
  std::vector<std::uint32_t> indices;       ///< three per triangle

  std::size_t num_triangles() const { return indices.size() / 3; }
};

enum class ShapeKind { kBox, kSphere, kCylinder, kCapsule, kMesh };

/// One geometric part of a body. Cylinders and capsules run along the part's local z axis
/// and are centred on its origin.
struct Shape {
  ShapeKind kind = ShapeKind::kBox;
  Eigen::Vector3d half_extents_m = Eigen::Vector3d::Constant(0.05);  ///< kBox
  double radius_m = 0.05;   ///< kSphere, kCylinder, kCapsule
  double length_m = 0.1;    ///< kCylinder: full height; kCapsule: distance between sphere centres
  /// kMesh: an immutable mesh, shared between the physics and render copies of a body
  /// (and between bodies made from one file). Already scaled.
  std::shared_ptr<const TriangleMesh> mesh;
  Eigen::Isometry3d T_body_shape = Eigen::Isometry3d::Identity();  ///< placement in the body frame
  Rgba color;
  /// Contrast of a printed pattern on the surface, fixed in the shape's frame, in [0, 1] (0: one
  /// flat colour). Real objects carry labels and print; optical flow needs that texture: inside a
  /// flat-coloured outline it measures nothing, and the motion field reads the camera's own
  /// motion there.
  float texture = 0.0f;

  static Shape Box(const Eigen::Vector3d& half_extents_m, const Eigen::Isometry3d& T_body_shape,
                   Rgba color = {});
  static Shape Sphere(double radius_m, const Eigen::Isometry3d& T_body_shape, Rgba color = {});
  static Shape Cylinder(double radius_m, double length_m, const Eigen::Isometry3d& T_body_shape,
                        Rgba color = {});
  static Shape Capsule(double radius_m, double length_m, const Eigen::Isometry3d& T_body_shape,
                       Rgba color = {});
  static Shape Mesh(std::shared_ptr<const TriangleMesh> mesh,
                    const Eigen::Isometry3d& T_body_shape, Rgba color = {});
};

/// Triangulates a shape in its own frame (T_body_shape is not applied). `segments` sets the
/// resolution of round surfaces (around the axis; rings along it scale with it).
/// kMesh returns a copy of the mesh.
TriangleMesh Tessellate(const Shape& shape, int segments = 24);

}  // namespace vfas::twin
