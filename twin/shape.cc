#include "twin/shape.h"

#include <stdexcept>
#include <utility>

namespace vfas::twin {

Shape Shape::Box(const Eigen::Vector3d& half_extents_m, const Eigen::Isometry3d& T_body_shape,
                 Rgba color) {
  Shape s;
  s.kind = ShapeKind::kBox;
  s.half_extents_m = half_extents_m;
  s.T_body_shape = T_body_shape;
  s.color = color;
  return s;
}

Shape Shape::Sphere(double radius_m, const Eigen::Isometry3d& T_body_shape, Rgba color) {
  Shape s;
  s.kind = ShapeKind::kSphere;
  s.radius_m = radius_m;
  s.T_body_shape = T_body_shape;
  s.color = color;
  return s;
}

Shape Shape::Cylinder(double radius_m, double length_m, const Eigen::Isometry3d& T_body_shape,
                      Rgba color) {
  Shape s;
  s.kind = ShapeKind::kCylinder;
  s.radius_m = radius_m;
  s.length_m = length_m;
  s.T_body_shape = T_body_shape;
  s.color = color;
  return s;
}

Shape Shape::Capsule(double radius_m, double length_m, const Eigen::Isometry3d& T_body_shape,
                     Rgba color) {
  Shape s = Cylinder(radius_m, length_m, T_body_shape, color);
  s.kind = ShapeKind::kCapsule;
  return s;
}

Shape Shape::Mesh(std::shared_ptr<const TriangleMesh> mesh, const Eigen::Isometry3d& T_body_shape,
                  Rgba color) {
  if (!mesh) throw std::invalid_argument("Shape::Mesh: null mesh");
  Shape s;
  s.kind = ShapeKind::kMesh;
  s.mesh = std::move(mesh);
  s.T_body_shape = T_body_shape;
  s.color = color;
  return s;
}

}  // namespace vfas::twin
