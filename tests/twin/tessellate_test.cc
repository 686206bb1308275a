#include <algorithm>
#include <array>
#include <cmath>
#include <map>
#include <memory>
#include <numbers>
#include <stdexcept>
#include <string>
#include <tuple>

#include <gtest/gtest.h>

#include "twin/shape.h"

namespace vfas::twin {
namespace {

using Eigen::Isometry3d;
using Eigen::Vector3d;
using Eigen::Vector3f;

constexpr double kPi = std::numbers::pi;

/// Enclosed volume by the divergence theorem, m^3 (positive for outward winding).
double EnclosedVolume(const TriangleMesh& mesh) {
  double six_volume = 0.0;
  for (std::size_t t = 0; t < mesh.indices.size(); t += 3) {
    const Vector3d a = mesh.vertices[mesh.indices[t]].cast<double>();
    const Vector3d b = mesh.vertices[mesh.indices[t + 1]].cast<double>();
    const Vector3d c = mesh.vertices[mesh.indices[t + 2]].cast<double>();
    six_volume += a.dot(b.cross(c));
  }
  return six_volume / 6.0;
}

/// Checks what every tessellation promises: indices in range, unit normals, every triangle
/// counter-clockwise seen from outside (its geometric normal agrees with its vertex
/// normals and, the shapes being convex and centred, points away from the origin), and a
/// closed surface (each directed edge, by position, meets its reverse exactly once).
void ExpectWellFormedClosedConvex(const TriangleMesh& mesh) {
  ASSERT_EQ(mesh.vertices.size(), mesh.normals.size());
  ASSERT_EQ(mesh.indices.size() % 3, 0u);
  ASSERT_GT(mesh.num_triangles(), 0u);
  for (const std::uint32_t i : mesh.indices) ASSERT_LT(i, mesh.vertices.size());
  for (const Vector3f& n : mesh.normals) EXPECT_NEAR(n.norm(), 1.0f, 1e-5f);

  using Key = std::tuple<long, long, long>;
  const auto key = [](const Vector3f& p) {
    return Key{std::lround(p.x() * 1e6), std::lround(p.y() * 1e6), std::lround(p.z() * 1e6)};
  };
  std::map<std::pair<Key, Key>, int> directed_edges;
  for (std::size_t t = 0; t < mesh.indices.size(); t += 3) {
    const std::array<std::uint32_t, 3> v = {mesh.indices[t], mesh.indices[t + 1],
                                            mesh.indices[t + 2]};
    const Vector3f& a = mesh.vertices[v[0]];
    const Vector3f& b = mesh.vertices[v[1]];
    const Vector3f& c = mesh.vertices[v[2]];
    const Vector3f face_normal = (b - a).cross(c - a);
    ASSERT_GT(face_normal.norm(), 0.0f) << "degenerate triangle " << t / 3;
    for (const std::uint32_t i : v) {
      EXPECT_GT(face_normal.dot(mesh.normals[i]), 0.0f) << "triangle " << t / 3;
    }
    EXPECT_GT(face_normal.dot((a + b + c) / 3.0f), 0.0f) << "triangle " << t / 3;
    for (int e = 0; e < 3; ++e) {
      ++directed_edges[{key(mesh.vertices[v[e]]), key(mesh.vertices[v[(e + 1) % 3]])}];
    }
  }
  for (const auto& [edge, count] : directed_edges) {
    EXPECT_EQ(count, 1);
    const auto reverse = directed_edges.find({edge.second, edge.first});
    ASSERT_NE(reverse, directed_edges.end()) << "open edge";
    EXPECT_EQ(reverse->second, 1);
  }
}

TEST(TessellateTest, BoxHas24FlatShadedVerticesOnItsFaces) {
  const Vector3d half(0.1, 0.2, 0.05);
  const TriangleMesh mesh = Tessellate(Shape::Box(half, Isometry3d::Identity()));
  EXPECT_EQ(mesh.vertices.size(), 24u);
  EXPECT_EQ(mesh.num_triangles(), 12u);
  ExpectWellFormedClosedConvex(mesh);
  for (std::size_t i = 0; i < mesh.vertices.size(); ++i) {
    const Vector3d p = mesh.vertices[i].cast<double>();
    const Vector3d n = mesh.normals[i].cast<double>();
    // Each vertex is a corner, and its normal is the axis of the face it belongs to.
    EXPECT_TRUE(p.cwiseAbs().isApprox(half, 1e-6)) << p.transpose();
    EXPECT_NEAR(n.cwiseAbs().maxCoeff(), 1.0, 1e-9);
    Eigen::Index axis = 0;
    n.cwiseAbs().maxCoeff(&axis);
    EXPECT_NEAR(p[axis], n[axis] * half[axis], 1e-7);
  }
  EXPECT_NEAR(EnclosedVolume(mesh), 8.0 * half.prod(), 1e-9);
}

TEST(TessellateTest, SphereVerticesOnSurfaceWithRadialNormals) {
  const double r = 0.07;
  for (const int segments : {3, 8, 48}) {
    SCOPED_TRACE("segments " + std::to_string(segments));
    const TriangleMesh mesh = Tessellate(Shape::Sphere(r, Isometry3d::Identity()), segments);
    ExpectWellFormedClosedConvex(mesh);
    for (std::size_t i = 0; i < mesh.vertices.size(); ++i) {
      const Vector3d p = mesh.vertices[i].cast<double>();
      EXPECT_NEAR(p.norm(), r, 1e-7);
      EXPECT_TRUE(mesh.normals[i].cast<double>().isApprox(p / r, 1e-5));
    }
  }
  const TriangleMesh fine = Tessellate(Shape::Sphere(r, Isometry3d::Identity()), 48);
  EXPECT_NEAR(EnclosedVolume(fine), 4.0 / 3.0 * kPi * r * r * r,
              0.02 * 4.0 / 3.0 * kPi * r * r * r);
}

TEST(TessellateTest, CylinderAlongZWithFlatCaps) {
  const double r = 0.04;
  const double length = 0.15;
  for (const int segments : {3, 8, 48}) {
    SCOPED_TRACE("segments " + std::to_string(segments));
    const TriangleMesh mesh =
        Tessellate(Shape::Cylinder(r, length, Isometry3d::Identity()), segments);
    ExpectWellFormedClosedConvex(mesh);
    for (std::size_t i = 0; i < mesh.vertices.size(); ++i) {
      const Vector3d p = mesh.vertices[i].cast<double>();
      const Vector3d n = mesh.normals[i].cast<double>();
      const double rho = p.head<2>().norm();
      EXPECT_LE(std::abs(p.z()), 0.5 * length + 1e-7);
      EXPECT_LE(rho, r + 1e-7);
      if (std::abs(n.z()) > 0.5) {
        // cap vertex: flat normal along the axis, on the end face
        EXPECT_NEAR(std::abs(n.z()), 1.0, 1e-6);
        EXPECT_NEAR(p.z(), n.z() * 0.5 * length, 1e-7);
      } else {
        // side vertex: radial normal, on the curved surface
        EXPECT_NEAR(rho, r, 1e-7);
        EXPECT_NEAR(n.z(), 0.0, 1e-6);
        EXPECT_TRUE(n.head<2>().isApprox(p.head<2>() / r, 1e-5));
      }
    }
  }
  const TriangleMesh fine = Tessellate(Shape::Cylinder(r, length, Isometry3d::Identity()), 48);
  const double volume = kPi * r * r * length;
  EXPECT_NEAR(EnclosedVolume(fine), volume, 0.02 * volume);
}

TEST(TessellateTest, CapsuleIsCylinderWithHemisphericalEnds) {
  const double r = 0.03;
  for (const double length : {0.0, 0.12}) {
    for (const int segments : {3, 8, 48}) {
      SCOPED_TRACE("length " + std::to_string(length) + " segments " + std::to_string(segments));
      const TriangleMesh mesh =
          Tessellate(Shape::Capsule(r, length, Isometry3d::Identity()), segments);
      ExpectWellFormedClosedConvex(mesh);
      for (std::size_t i = 0; i < mesh.vertices.size(); ++i) {
        const Vector3d p = mesh.vertices[i].cast<double>();
        // distance to the axis segment between the sphere centres
        const Vector3d on_axis(0.0, 0.0, std::clamp(p.z(), -0.5 * length, 0.5 * length));
        EXPECT_NEAR((p - on_axis).norm(), r, 1e-7);
        EXPECT_TRUE(mesh.normals[i].cast<double>().isApprox((p - on_axis) / r, 1e-5));
      }
    }
    const TriangleMesh fine = Tessellate(Shape::Capsule(r, length, Isometry3d::Identity()), 48);
    const double volume = kPi * r * r * length + 4.0 / 3.0 * kPi * r * r * r;
    EXPECT_NEAR(EnclosedVolume(fine), volume, 0.02 * volume);
  }
}

TEST(TessellateTest, MeshIsCopied) {
  auto source =
      std::make_shared<TriangleMesh>(Tessellate(Shape::Sphere(0.1, Isometry3d::Identity()), 6));
  const TriangleMesh copy = Tessellate(Shape::Mesh(source, Isometry3d::Identity()));
  EXPECT_EQ(copy.indices, source->indices);
  EXPECT_EQ(copy.vertices, source->vertices);
  EXPECT_EQ(copy.normals, source->normals);
}

TEST(TessellateTest, PlacementIsNotApplied) {
  const Isometry3d T_body_shape(Eigen::Translation3d(1.0, 2.0, 3.0));
  const TriangleMesh mesh = Tessellate(Shape::Sphere(0.1, T_body_shape), 8);
  for (const Vector3f& p : mesh.vertices) EXPECT_NEAR(p.norm(), 0.1f, 1e-6f);
}

TEST(TessellateTest, BadArgumentsNameTheValue) {
  const auto message = [](const Shape& shape, int segments) -> std::string {
    try {
      Tessellate(shape, segments);
    } catch (const std::invalid_argument& e) {
      return e.what();
    }
    return "no exception";
  };
  const Isometry3d I = Isometry3d::Identity();
  EXPECT_NE(message(Shape::Sphere(0.1, I), 2).find("got 2"), std::string::npos);
  EXPECT_NE(message(Shape::Sphere(-0.25, I), 8).find("-0.25"), std::string::npos);
  EXPECT_NE(message(Shape::Cylinder(0.1, 0.0, I), 8).find("length_m"), std::string::npos);
  EXPECT_NE(message(Shape::Capsule(0.1, -1.5, I), 8).find("-1.5"), std::string::npos);
  EXPECT_NE(message(Shape::Box(Vector3d(0.1, 0.0, 0.1), I), 8).find("half_extents_m[1]"),
            std::string::npos);
  Shape null_mesh;
  null_mesh.kind = ShapeKind::kMesh;
  EXPECT_NE(message(null_mesh, 8).find("null mesh"), std::string::npos);
}

}  // namespace
}  // namespace vfas::twin
