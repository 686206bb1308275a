#include "twin/shape.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <numbers>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

namespace vfas::twin {
namespace {

/// One point of a profile curve in the (radius, z) half-plane, with its outward unit normal
/// in that half-plane. Revolving it about z gives a ring (or a single pole vertex when r = 0).
struct ProfilePoint {
  double r = 0.0;
  double z = 0.0;
  double normal_r = 0.0;
  double normal_z = 0.0;
};

void ThrowUnlessPositive(const char* shape, const char* field, double value) {
  if (!(std::isfinite(value) && value > 0.0)) {
    std::ostringstream s;
    s << "Tessellate(" << shape << "): " << field << " must be finite and positive, got " << value;
    throw std::invalid_argument(s.str());
  }
}

std::uint32_t AddVertex(const Eigen::Vector3d& p, const Eigen::Vector3d& n, TriangleMesh* mesh) {
  mesh->vertices.push_back(p.cast<float>());
  mesh->normals.push_back(n.normalized().cast<float>());
  return static_cast<std::uint32_t>(mesh->vertices.size() - 1);
}

void AddTriangle(std::uint32_t a, std::uint32_t b, std::uint32_t c, TriangleMesh* mesh) {
  mesh->indices.insert(mesh->indices.end(), {a, b, c});
}

/// Six faces of four vertices each (flat normals), two counter-clockwise triangles per face.
TriangleMesh TessellateBox(const Eigen::Vector3d& half_extents_m) {
  for (int axis = 0; axis < 3; ++axis) {
    const std::string field = "half_extents_m[" + std::to_string(axis) + "]";
    ThrowUnlessPositive("box", field.c_str(), half_extents_m[axis]);
  }
  TriangleMesh mesh;
  mesh.vertices.reserve(24);
  mesh.normals.reserve(24);
  mesh.indices.reserve(36);
  for (int axis = 0; axis < 3; ++axis) {
    for (const double sign : {1.0, -1.0}) {
      const Eigen::Vector3d n = sign * Eigen::Vector3d::Unit(axis);
      // (u, v, n) right-handed, so increasing angle in (u, v) is counter-clockwise seen from n.
      Eigen::Vector3d u = Eigen::Vector3d::Unit((axis + 1) % 3);
      Eigen::Vector3d v = Eigen::Vector3d::Unit((axis + 2) % 3);
      if (sign < 0) std::swap(u, v);
      const Eigen::Vector3d centre = n.cwiseProduct(half_extents_m);
      const Eigen::Vector3d du = u.cwiseProduct(half_extents_m);
      const Eigen::Vector3d dv = v.cwiseProduct(half_extents_m);
      const std::uint32_t first = AddVertex(centre - du - dv, n, &mesh);
      AddVertex(centre + du - dv, n, &mesh);
      AddVertex(centre + du + dv, n, &mesh);
      AddVertex(centre - du + dv, n, &mesh);
      AddTriangle(first, first + 1, first + 2, &mesh);
      AddTriangle(first, first + 2, first + 3, &mesh);
    }
  }
  return mesh;
}

/// Revolves `profile` (ordered from the top, +z, downwards along the surface) about z with
/// `segments` vertices per ring, sharing vertices between neighbouring bands (smooth normals).
/// Points with r = 0 become a single pole vertex.
void AddSurfaceOfRevolution(const std::vector<ProfilePoint>& profile, int segments,
                            TriangleMesh* mesh) {
  // Unit circle, computed once for all rings.
  std::vector<Eigen::Vector2d> circle(static_cast<std::size_t>(segments));
  for (int j = 0; j < segments; ++j) {
    const double phi = 2.0 * std::numbers::pi * j / segments;
    circle[static_cast<std::size_t>(j)] = {std::cos(phi), std::sin(phi)};
  }
  // Index of the first vertex of each profile point's ring (or of its pole vertex).
  std::vector<std::uint32_t> first(profile.size());
  for (std::size_t k = 0; k < profile.size(); ++k) {
    const ProfilePoint& q = profile[k];
    first[k] = static_cast<std::uint32_t>(mesh->vertices.size());
    if (q.r == 0.0) {
      AddVertex({0.0, 0.0, q.z}, {0.0, 0.0, q.normal_z}, mesh);
      continue;
    }
    for (const Eigen::Vector2d& c : circle) {
      AddVertex({q.r * c.x(), q.r * c.y(), q.z},
                {q.normal_r * c.x(), q.normal_r * c.y(), q.normal_z}, mesh);
    }
  }
  // (downwards along the profile, around z) is right-handed about the outward normal, so
  // (k, j) -> (k + 1, j) -> (k + 1, j + 1) is counter-clockwise seen from outside.
  const auto s = static_cast<std::uint32_t>(segments);
  for (std::size_t k = 0; k + 1 < profile.size(); ++k) {
    const bool upper_pole = profile[k].r == 0.0;
    const bool lower_pole = profile[k + 1].r == 0.0;
    for (std::uint32_t j = 0; j < s; ++j) {
      const std::uint32_t j1 = (j + 1) % s;
      const std::uint32_t a = first[k] + (upper_pole ? 0 : j);
      const std::uint32_t d = first[k] + (upper_pole ? 0 : j1);
      const std::uint32_t b = first[k + 1] + (lower_pole ? 0 : j);
      const std::uint32_t c = first[k + 1] + (lower_pole ? 0 : j1);
      if (!lower_pole) AddTriangle(a, b, c, mesh);
      if (!upper_pole) AddTriangle(a, c, d, mesh);
    }
  }
}

/// Appends `bands` profile points of an arc of a circle of `radius` centred at (0, z_centre),
/// from polar angle theta_begin (excluded) to theta_end (included), radians from +z.
/// Sines and cosines within 1e-12 of zero are snapped to it, so that poles get r = 0 exactly
/// and equators meet the neighbouring rings without cracks.
void AppendArc(double radius, double z_centre, double theta_begin, double theta_end, int bands,
               std::vector<ProfilePoint>* profile) {
  const auto snap = [](double x) { return std::abs(x) < 1e-12 ? 0.0 : x; };
  for (int i = 1; i <= bands; ++i) {
    const double theta = theta_begin + (theta_end - theta_begin) * i / bands;
    const double sin_t = snap(std::sin(theta));
    const double cos_t = snap(std::cos(theta));
    profile->push_back({radius * sin_t, z_centre + radius * cos_t, sin_t, cos_t});
  }
}

TriangleMesh TessellateSphere(double radius_m, int segments) {
  ThrowUnlessPositive("sphere", "radius_m", radius_m);
  const int bands = std::max(2, segments / 2);
  std::vector<ProfilePoint> profile = {{0.0, radius_m, 0.0, 1.0}};
  AppendArc(radius_m, 0.0, 0.0, std::numbers::pi, bands, &profile);
  TriangleMesh mesh;
  AddSurfaceOfRevolution(profile, segments, &mesh);
  return mesh;
}

/// A flat disk at height z facing `normal_z` (+1 or -1): a fan around a centre vertex.
void AddCap(double radius_m, double z, double normal_z, int segments, TriangleMesh* mesh) {
  const Eigen::Vector3d n(0.0, 0.0, normal_z);
  const std::uint32_t centre = AddVertex({0.0, 0.0, z}, n, mesh);
  for (int j = 0; j < segments; ++j) {
    const double phi = 2.0 * std::numbers::pi * j / segments;
    AddVertex({radius_m * std::cos(phi), radius_m * std::sin(phi), z}, n, mesh);
  }
  const auto s = static_cast<std::uint32_t>(segments);
  for (std::uint32_t j = 0; j < s; ++j) {
    const std::uint32_t a = centre + 1 + j;
    const std::uint32_t b = centre + 1 + (j + 1) % s;
    // Increasing angle is counter-clockwise seen from +z.
    if (normal_z > 0) {
      AddTriangle(centre, a, b, mesh);
    } else {
      AddTriangle(centre, b, a, mesh);
    }
  }
}

TriangleMesh TessellateCylinder(double radius_m, double length_m, int segments) {
  ThrowUnlessPositive("cylinder", "radius_m", radius_m);
  ThrowUnlessPositive("cylinder", "length_m", length_m);
  const double h = 0.5 * length_m;
  TriangleMesh mesh;
  AddSurfaceOfRevolution({{radius_m, h, 1.0, 0.0}, {radius_m, -h, 1.0, 0.0}}, segments, &mesh);
  AddCap(radius_m, h, 1.0, segments, &mesh);
  AddCap(radius_m, -h, -1.0, segments, &mesh);
  return mesh;
}

TriangleMesh TessellateCapsule(double radius_m, double length_m, int segments) {
  ThrowUnlessPositive("capsule", "radius_m", radius_m);
  if (!(std::isfinite(length_m) && length_m >= 0.0)) {
    std::ostringstream s;
    s << "Tessellate(capsule): length_m must be finite and >= 0, got " << length_m;
    throw std::invalid_argument(s.str());
  }
  const double h = 0.5 * length_m;
  const int bands = std::max(1, segments / 4);
  const double half_pi = 0.5 * std::numbers::pi;
  std::vector<ProfilePoint> profile = {{0.0, h + radius_m, 0.0, 1.0}};
  AppendArc(radius_m, h, 0.0, half_pi, bands, &profile);
  if (length_m > 0.0) profile.push_back({radius_m, -h, 1.0, 0.0});
  AppendArc(radius_m, -h, half_pi, std::numbers::pi, bands, &profile);
  TriangleMesh mesh;
  AddSurfaceOfRevolution(profile, segments, &mesh);
  return mesh;
}

}  // namespace

TriangleMesh Tessellate(const Shape& shape, int segments) {
  if (segments < 3) {
    throw std::invalid_argument("Tessellate: segments must be >= 3, got " +
                                std::to_string(segments));
  }
  switch (shape.kind) {
    case ShapeKind::kBox:
      return TessellateBox(shape.half_extents_m);
    case ShapeKind::kSphere:
      return TessellateSphere(shape.radius_m, segments);
    case ShapeKind::kCylinder:
      return TessellateCylinder(shape.radius_m, shape.length_m, segments);
    case ShapeKind::kCapsule:
      return TessellateCapsule(shape.radius_m, shape.length_m, segments);
    case ShapeKind::kMesh:
      if (!shape.mesh) throw std::invalid_argument("Tessellate(mesh): null mesh");
      return *shape.mesh;
  }
  throw std::invalid_argument("Tessellate: unknown ShapeKind " +
                              std::to_string(static_cast<int>(shape.kind)));
}

}  // namespace vfas::twin
