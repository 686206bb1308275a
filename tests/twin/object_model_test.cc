#include "twin/object_model.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <numbers>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "tests/support/expect_throw.h"

namespace vfas::twin {
namespace {

using Eigen::Isometry3d;
using Eigen::Matrix3d;
using Eigen::Vector3d;
using Eigen::Vector3f;
using vfas::test::ThrowsWithMessage;

// ---------------------------------------------------------------------------------------------
// Geometry of parts, computed here without tessellating.

/// Axis-aligned bounds of a part in the body frame, from the primitive's analytic extent.
Eigen::AlignedBox3d PartBounds(const Shape& shape) {
  const Matrix3d& R = shape.T_body_shape.linear();
  const Vector3d& p = shape.T_body_shape.translation();
  Vector3d half = Vector3d::Zero();
  switch (shape.kind) {
    case ShapeKind::kBox:
      half = R.cwiseAbs() * shape.half_extents_m;
      break;
    case ShapeKind::kSphere:
      half.setConstant(shape.radius_m);
      break;
    case ShapeKind::kCylinder:
    case ShapeKind::kCapsule: {
      const Vector3d axis = R.col(2);
      for (int i = 0; i < 3; ++i) {
        const double along = 0.5 * shape.length_m * std::abs(axis[i]);
        half[i] = shape.kind == ShapeKind::kCylinder
                      ? along + shape.radius_m * std::sqrt(std::max(0.0, 1.0 - axis[i] * axis[i]))
                      : along + shape.radius_m;
      }
      break;
    }
    case ShapeKind::kMesh: {
      Eigen::AlignedBox3d box;
      for (const Vector3f& v : shape.mesh->vertices) {
        box.extend(shape.T_body_shape * v.cast<double>());
      }
      return box;
    }
  }
  return Eigen::AlignedBox3d(p - half, p + half);
}

Eigen::AlignedBox3d Bounds(const std::vector<Shape>& shapes) {
  Eigen::AlignedBox3d box;
  for (const Shape& shape : shapes) box.extend(PartBounds(shape));
  return box;
}

/// An oriented box in the body frame.
struct OrientedBox {
  Isometry3d T_body_box = Isometry3d::Identity();
  Vector3d half_m = Vector3d::Zero();
};

/// An oriented box that contains the part: the box itself, or the box around a round part or
/// a mesh. Checks against it are conservative: a probe that misses it misses the part.
OrientedBox EnclosingBox(const Shape& shape) {
  switch (shape.kind) {
    case ShapeKind::kBox:
      return {shape.T_body_shape, shape.half_extents_m};
    case ShapeKind::kSphere:
      return {shape.T_body_shape, Vector3d::Constant(shape.radius_m)};
    case ShapeKind::kCylinder:
      return {shape.T_body_shape, Vector3d(shape.radius_m, shape.radius_m, 0.5 * shape.length_m)};
    case ShapeKind::kCapsule:
      return {shape.T_body_shape,
              Vector3d(shape.radius_m, shape.radius_m, 0.5 * shape.length_m + shape.radius_m)};
    case ShapeKind::kMesh: {
      Eigen::AlignedBox3d box;
      for (const Vector3f& v : shape.mesh->vertices) box.extend(v.cast<double>());
      return {shape.T_body_shape * Eigen::Translation3d(box.center()), 0.5 * box.sizes()};
    }
  }
  return {};
}

/// Separating-axis test of two oriented boxes; touching counts as intersecting.
bool Intersect(const OrientedBox& a, const OrientedBox& b) {
  const Matrix3d& A = a.T_body_box.linear();
  const Matrix3d& B = b.T_body_box.linear();
  const Vector3d d = b.T_body_box.translation() - a.T_body_box.translation();
  std::vector<Vector3d> axes;
  for (int i = 0; i < 3; ++i) {
    axes.push_back(A.col(i));
    axes.push_back(B.col(i));
    for (int j = 0; j < 3; ++j) {
      const Vector3d c = A.col(i).cross(B.col(j));
      if (c.squaredNorm() > 1e-12) axes.push_back(c.normalized());
    }
  }
  for (const Vector3d& axis : axes) {
    const double ra = (A.transpose() * axis).cwiseAbs().dot(a.half_m);
    const double rb = (B.transpose() * axis).cwiseAbs().dot(b.half_m);
    if (std::abs(d.dot(axis)) > ra + rb) return false;
  }
  return true;
}

/// Indices of the parts the probe box may touch (conservatively).
std::vector<int> PartsTouched(const OrientedBox& probe, const std::vector<Shape>& parts) {
  std::vector<int> touched;
  for (std::size_t i = 0; i < parts.size(); ++i) {
    if (Intersect(probe, EnclosingBox(parts[i]))) touched.push_back(static_cast<int>(i));
  }
  return touched;
}

OrientedBox ProbeAt(const Vector3d& centre_m, const Vector3d& half_m) {
  return {Isometry3d(Eigen::Translation3d(centre_m)), half_m};
}

/// Whether `p` lies inside the convex hull of `mesh`'s vertices by more than `margin`
/// (each triangle's plane tested against the side the mesh's centroid is on).
bool InsideConvexMesh(const TriangleMesh& mesh, const Vector3d& p, double margin) {
  Vector3d centroid = Vector3d::Zero();
  for (const Vector3f& v : mesh.vertices) centroid += v.cast<double>() / mesh.vertices.size();
  for (std::size_t t = 0; t < mesh.num_triangles(); ++t) {
    const Vector3d a = mesh.vertices[mesh.indices[3 * t]].cast<double>();
    const Vector3d b = mesh.vertices[mesh.indices[3 * t + 1]].cast<double>();
    const Vector3d c = mesh.vertices[mesh.indices[3 * t + 2]].cast<double>();
    Vector3d n = (b - a).cross(c - a);
    if (n.squaredNorm() == 0.0) continue;
    n.normalize();
    if (n.dot(centroid - a) > 0.0) n = -n;  // outwards
    if (n.dot(p - a) > -margin) return false;
  }
  return true;
}

Eigen::AlignedBox3d MeshBounds(const TriangleMesh& mesh) {
  Eigen::AlignedBox3d box;
  for (const Vector3f& v : mesh.vertices) box.extend(v.cast<double>());
  return box;
}

/// Volume enclosed by a closed mesh, positive when its triangles face outwards, m^3.
double SignedVolume(const TriangleMesh& mesh) {
  double six_volume = 0.0;
  for (std::size_t t = 0; t < mesh.num_triangles(); ++t) {
    const Vector3d a = mesh.vertices[mesh.indices[3 * t]].cast<double>();
    const Vector3d b = mesh.vertices[mesh.indices[3 * t + 1]].cast<double>();
    const Vector3d c = mesh.vertices[mesh.indices[3 * t + 2]].cast<double>();
    six_volume += a.dot(b.cross(c));
  }
  return six_volume / 6.0;
}

Eigen::AlignedBox3d Box(const Vector3d& min_m, const Vector3d& max_m) {
  return Eigen::AlignedBox3d(min_m, max_m);
}

/// Whether the corners of two boxes are within `tolerance_m` of each other, on every axis.
::testing::AssertionResult BoxesNear(const Eigen::AlignedBox3d& actual,
                                     const Eigen::AlignedBox3d& expected, double tolerance_m) {
  const double error = std::max((actual.min() - expected.min()).cwiseAbs().maxCoeff(),
                                (actual.max() - expected.max()).cwiseAbs().maxCoeff());
  if (error <= tolerance_m) return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure()
         << "box [" << actual.min().transpose() << "] .. [" << actual.max().transpose() << "] is "
         << error << " m from [" << expected.min().transpose() << "] .. ["
         << expected.max().transpose() << "]";
}

// ---------------------------------------------------------------------------------------------
// Test meshes, written as OBJ files.

/// A per-test temporary directory, removed afterwards.
class ObjectModelFilesTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const ::testing::TestInfo* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = std::filesystem::path(::testing::TempDir()) /
           (std::string("vfas_object_model_") + info->test_suite_name() + "_" + info->name());
    std::filesystem::remove_all(dir_);
    std::filesystem::create_directories(dir_);
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }

  std::string Write(const std::string& name, const std::string& text) const {
    const std::filesystem::path path = dir_ / name;
    std::ofstream(path) << text;
    return path.string();
  }

  std::filesystem::path dir_;
};

/// An axis-aligned box from `lo` to `hi` in OBJ text, vertices numbered from `first` (1-based),
/// faces counter-clockwise seen from outside.
std::string ObjBox(const Vector3d& lo, const Vector3d& hi, int first) {
  std::ostringstream text;
  for (int k = 0; k < 8; ++k) {
    // 0..3: bottom (0,0) (1,0) (1,1) (0,1); 4..7: the same on top
    const int i = k % 4;
    text << "v " << ((i == 1 || i == 2) ? hi.x() : lo.x()) << " " << (i >= 2 ? hi.y() : lo.y())
         << " " << (k >= 4 ? hi.z() : lo.z()) << "\n";
  }
  const int faces[6][4] = {{1, 4, 3, 2}, {5, 6, 7, 8}, {1, 2, 6, 5},
                           {4, 8, 7, 3}, {1, 5, 8, 4}, {2, 3, 7, 6}};
  for (const auto& face : faces) {
    text << "f";
    for (const int v : face) text << " " << first + v - 1;
    text << "\n";
  }
  return text.str();
}

/// A U: the outline (x, z) (0,0) (3,0) (3,2) (2,2) (2,1) (1,1) (1,2) (0,2) extruded over
/// y in [0, 1]; its gap is x in (1, 2), z in (1, 2].
std::string ObjU() {
  const std::array<std::array<int, 2>, 8> outline = {
      {{0, 0}, {3, 0}, {3, 2}, {2, 2}, {2, 1}, {1, 1}, {1, 2}, {0, 2}}};
  std::ostringstream text;
  for (int y = 0; y <= 1; ++y) {
    for (const auto& [x, z] : outline) text << "v " << x << " " << y << " " << z << "\n";
  }
  // front (y = 0, seen from -y) and back (y = 1) faces: a triangulation of the outline
  const int front[6][3] = {{1, 2, 5}, {2, 3, 4}, {2, 4, 5}, {1, 5, 6}, {1, 6, 7}, {1, 7, 8}};
  for (const auto& t : front) {
    text << "f " << t[0] << " " << t[1] << " " << t[2] << "\n";
    text << "f " << t[0] + 8 << " " << t[2] + 8 << " " << t[1] + 8 << "\n";
  }
  // sides: one quad per outline edge i -> j
  for (int i = 1; i <= 8; ++i) {
    const int j = i % 8 + 1;
    text << "f " << i << " " << i + 8 << " " << j + 8 << " " << j << "\n";
  }
  return text.str();
}

/// What the test expects of a catalogue object (FACTS.md §4).
struct Expected {
  Vector3d size_m;
  double mass_kg;
};

const std::map<std::string, Expected>& ExpectedCatalog() {
  static const std::map<std::string, Expected> kExpected = {
      {"bowl", {{0.161, 0.161, 0.055}, 0.15}},      {"cracker_box", {{0.072, 0.164, 0.213}, 0.43}},
      {"bottle", {{0.07, 0.07, 0.2}, 0.3}},         {"can", {{0.068, 0.068, 0.102}, 0.35}},
      {"chips_can", {{0.075, 0.075, 0.25}, 0.205}}, {"mug", {{0.117, 0.093, 0.081}, 0.12}},
      {"mustard", {{0.097, 0.067, 0.191}, 0.515}},  {"small_box", {{0.030, 0.074, 0.090}, 0.10}},
  };
  return kExpected;
}

constexpr double kSizeTolerance = 0.002 + 1e-9;

// ---------------------------------------------------------------------------------------------
// The catalogue.

TEST(ObjectModelTest, CatalogNamesAreTheEightObjectsSorted) {
  const std::vector<std::string> names = CatalogObjectNames();
  EXPECT_TRUE(std::is_sorted(names.begin(), names.end()));
  std::vector<std::string> expected;
  for (const auto& [name, unused] : ExpectedCatalog()) expected.push_back(name);
  EXPECT_EQ(names, expected);
}

TEST(ObjectModelTest, CatalogObjectsMatchFactsSizesAndMasses) {
  for (const std::string& name : CatalogObjectNames()) {
    SCOPED_TRACE(name);
    const ObjectModel model = MakeCatalogObject(name);
    const Expected& expected = ExpectedCatalog().at(name);
    EXPECT_EQ(model.name, name);
    EXPECT_DOUBLE_EQ(model.mass_kg, expected.mass_kg);
    EXPECT_GE(model.friction, 0.6);
    EXPECT_LE(model.friction, 1.0);
    ASSERT_FALSE(model.collision.empty());
    ASSERT_FALSE(model.visual.empty());

    const Eigen::AlignedBox3d box = Bounds(model.collision);
    for (int i = 0; i < 3; ++i) {
      EXPECT_NEAR(box.sizes()[i], expected.size_m[i], kSizeTolerance) << "axis " << i;
    }
    // frame at the bottom-face centre, z up (the mug's centre is its cup's axis)
    EXPECT_NEAR(box.min().z(), 0.0, 1e-6);
    EXPECT_NEAR(box.center().y(), 0.0, 1e-6);
    if (name != "mug") {
      EXPECT_NEAR(box.center().x(), 0.0, 1e-6);
    }

    // what the cameras see is where the physics is
    const Eigen::AlignedBox3d visual = Bounds(model.visual);
    EXPECT_TRUE(BoxesNear(visual, box, 1e-6));
  }
}

TEST(ObjectModelTest, CatalogCollisionPartsAreConvexPrimitivesOrHulls) {
  for (const std::string& name : CatalogObjectNames()) {
    SCOPED_TRACE(name);
    for (const Shape& part : MakeCatalogObject(name).collision) {
      if (part.kind != ShapeKind::kMesh) continue;
      ASSERT_NE(part.mesh, nullptr);
      EXPECT_GT(part.mesh->num_triangles(), 0u);
      EXPECT_EQ(part.mesh->normals.size(), part.mesh->vertices.size());
      // a closed mesh, facing outwards, that is its own convex hull
      EXPECT_TRUE(InsideConvexMesh(*part.mesh, MeshBounds(*part.mesh).center(), 1e-4));
      EXPECT_GT(SignedVolume(*part.mesh), 0.0);
    }
  }
}

TEST(ObjectModelTest, MugHandleLetsAFingerThrough) {
  const ObjectModel mug = MakeCatalogObject("mug");
  const Eigen::AlignedBox3d box = Bounds(mug.collision);
  const double wall_x = -box.min().x();  // the cup's outer radius
  // the opening runs 2.25 cm out from the wall and from z = 2.15 cm to 6.65 cm
  const Vector3d opening(wall_x + 0.0112, 0.0, 0.044);
  // a Panda finger, about 2 cm wide and 1 cm thick, passing along y through the handle:
  // upright (1 cm radial) and flat (2 cm radial)
  for (const Vector3d& half : {Vector3d(0.005, 0.03, 0.010), Vector3d(0.010, 0.03, 0.005)}) {
    SCOPED_TRACE(half.transpose());
    EXPECT_TRUE(PartsTouched(ProbeAt(opening, half), mug.collision).empty());
  }
  // the opening is over 4 cm tall
  EXPECT_TRUE(PartsTouched(ProbeAt(opening, {0.005, 0.03, 0.02}), mug.collision).empty());
  // ... and the handle is around it: moved out, up or down, the finger hits it
  const Vector3d upright(0.005, 0.03, 0.010);
  for (const Vector3d& shift :
       {Vector3d(0.02, 0.0, 0.0), Vector3d(0.0, 0.0, 0.03), Vector3d(0.0, 0.0, -0.03)}) {
    SCOPED_TRACE(shift.transpose());
    EXPECT_FALSE(PartsTouched(ProbeAt(opening + shift, upright), mug.collision).empty());
  }
}

TEST(ObjectModelTest, MugAndBowlAreEmptyInside) {
  const std::map<std::string, OrientedBox> probes = {
      {"mug", ProbeAt({0.0, 0.0, 0.04}, {0.025, 0.025, 0.03})},
      {"bowl", ProbeAt({0.0, 0.0, 0.027}, {0.03, 0.03, 0.02})},
  };
  for (const auto& [name, probe] : probes) {
    SCOPED_TRACE(name);
    const ObjectModel model = MakeCatalogObject(name);
    EXPECT_TRUE(PartsTouched(probe, model.collision).empty());
    // the check does see the walls and the bottom
    OrientedBox wider = probe;
    wider.half_m.x() += 0.03;
    EXPECT_FALSE(PartsTouched(wider, model.collision).empty());
    OrientedBox lower = probe;
    lower.T_body_box.translation().z() -= 0.02;
    EXPECT_FALSE(PartsTouched(lower, model.collision).empty());
  }
}

TEST(ObjectModelTest, BowlRimCanBePinched) {
  // fingertips (2 cm along the rim, 1 cm across) inside the flared wall and under the rim
  // outside it, with the wall between them
  const ObjectModel bowl = MakeCatalogObject("bowl");
  EXPECT_TRUE(
      PartsTouched(ProbeAt({0.060, 0.0, 0.045}, {0.005, 0.01, 0.005}), bowl.collision).empty());
  EXPECT_TRUE(
      PartsTouched(ProbeAt({0.077, 0.0, 0.030}, {0.005, 0.01, 0.005}), bowl.collision).empty());
  EXPECT_FALSE(
      PartsTouched(ProbeAt({0.0685, 0.0, 0.035}, {0.002, 0.01, 0.002}), bowl.collision).empty());
}

TEST(ObjectModelTest, UnknownCatalogNameListsTheKnownNames) {
  std::vector<std::string> parts = CatalogObjectNames();
  parts.insert(parts.begin(), "teapot");
  EXPECT_TRUE(ThrowsWithMessage<std::invalid_argument>([] { MakeCatalogObject("teapot"); }, parts));
}

// ---------------------------------------------------------------------------------------------
// Mesh files and the convex decomposition.

TEST_F(ObjectModelFilesTest, LoadsAScaledCube) {
  const std::string path = Write("cube.obj", ObjBox({-1, -1, -1}, {1, 1, 1}, 1));
  const TriangleMesh mesh = LoadTriangleMesh(path, 0.05);
  EXPECT_EQ(mesh.num_triangles(), 12u);
  ASSERT_EQ(mesh.normals.size(), mesh.vertices.size());
  for (const Vector3f& n : mesh.normals) EXPECT_NEAR(n.norm(), 1.0f, 1e-5f);
  const Eigen::AlignedBox3d box = MeshBounds(mesh);
  EXPECT_TRUE(BoxesNear(box, Box(Vector3d::Constant(-0.05), Vector3d::Constant(0.05)), 1e-7));
}

TEST_F(ObjectModelFilesTest, DecomposesAUIntoPartsThatLeaveTheGapEmpty) {
  const TriangleMesh u = LoadTriangleMesh(Write("u.obj", ObjU()), 0.1);
  const Eigen::AlignedBox3d u_box = MeshBounds(u);
  EXPECT_TRUE(BoxesNear(u_box, Box(Vector3d::Zero(), Vector3d(0.3, 0.1, 0.2)), 1e-7));

  const std::vector<TriangleMesh> parts = DecomposeConvex(u);
  ASSERT_GE(parts.size(), 2u);
  EXPECT_LE(parts.size(), 16u);
  Eigen::AlignedBox3d covered;
  double volume = 0.0;
  for (const TriangleMesh& part : parts) {
    covered.extend(MeshBounds(part));
    EXPECT_GT(SignedVolume(part), 0.0);  // faces outwards
    volume += SignedVolume(part);
  }
  EXPECT_TRUE(BoxesNear(covered, u_box, 1e-6));
  EXPECT_NEAR(volume, SignedVolume(u), 0.05 * SignedVolume(u));  // a tiling, no overlaps
  // no part reaches into the gap (x in (0.1, 0.2), z above 0.1)
  for (const Vector3d& p :
       {Vector3d(0.15, 0.05, 0.15), Vector3d(0.15, 0.05, 0.19), Vector3d(0.11, 0.05, 0.19),
        Vector3d(0.19, 0.05, 0.19), Vector3d(0.15, 0.05, 0.11)}) {
    for (std::size_t i = 0; i < parts.size(); ++i) {
      EXPECT_FALSE(InsideConvexMesh(parts[i], p, 1e-4))
          << "part " << i << " holds " << p.transpose();
    }
  }
  // deterministic
  const std::vector<TriangleMesh> again = DecomposeConvex(u);
  ASSERT_EQ(again.size(), parts.size());
  for (std::size_t i = 0; i < parts.size(); ++i) {
    EXPECT_EQ(again[i].vertices, parts[i].vertices);
    EXPECT_EQ(again[i].indices, parts[i].indices);
  }
}

TEST_F(ObjectModelFilesTest, DecompositionHonoursMaxParts) {
  const TriangleMesh u = LoadTriangleMesh(Write("u.obj", ObjU()), 0.1);
  const std::vector<TriangleMesh> one = DecomposeConvex(u, 1);
  ASSERT_EQ(one.size(), 1u);
  EXPECT_TRUE(BoxesNear(MeshBounds(one[0]), MeshBounds(u), 1e-6));
  EXPECT_THROW(DecomposeConvex(u, 0), std::invalid_argument);
}

TEST(ObjectModelTest, DecomposesADenseTorusQuickly) {
  // 128 x 64 quads: far too many for HACD itself (~1 min); the simplified mesh takes ~1 s
  constexpr int kAround = 128, kAcross = 64;
  constexpr double kRadius = 0.05, kTube = 0.015;
  TriangleMesh torus;
  for (int i = 0; i < kAround; ++i) {
    for (int j = 0; j < kAcross; ++j) {
      const double u = 2.0 * std::numbers::pi * i / kAround,
                   v = 2.0 * std::numbers::pi * j / kAcross;
      const double r = kRadius + kTube * std::cos(v);
      torus.vertices.emplace_back(r * std::cos(u), r * std::sin(u), kTube * std::sin(v));
    }
  }
  auto index = [](int i, int j) {
    return static_cast<std::uint32_t>((i % kAround) * kAcross + j % kAcross);
  };
  for (int i = 0; i < kAround; ++i) {
    for (int j = 0; j < kAcross; ++j) {
      torus.indices.insert(torus.indices.end(),
                           {index(i, j), index(i + 1, j), index(i + 1, j + 1), index(i, j),
                            index(i + 1, j + 1), index(i, j + 1)});
    }
  }
  const std::vector<TriangleMesh> parts = DecomposeConvex(torus);
  ASSERT_GE(parts.size(), 4u);
  EXPECT_LE(parts.size(), 16u);
  Eigen::AlignedBox3d covered;
  for (const TriangleMesh& part : parts) covered.extend(MeshBounds(part));
  EXPECT_TRUE(BoxesNear(covered, MeshBounds(torus), 0.001));
  for (std::size_t i = 0; i < parts.size(); ++i) {
    EXPECT_FALSE(InsideConvexMesh(parts[i], Vector3d::Zero(), 0.0)) << "part " << i;
  }
}

TEST_F(ObjectModelFilesTest, ConvexMeshStaysOnePart) {
  const TriangleMesh cube = LoadTriangleMesh(Write("cube.obj", ObjBox({0, 0, 0}, {2, 1, 1}, 1)));
  const std::vector<TriangleMesh> parts = DecomposeConvex(cube);
  ASSERT_EQ(parts.size(), 1u);
  EXPECT_TRUE(BoxesNear(MeshBounds(parts[0]), MeshBounds(cube), 1e-6));
}

TEST_F(ObjectModelFilesTest, LoadsEachObjectOfAFileAsAPart) {
  const std::string path = Write("two.obj", "o first\n" + ObjBox({0, 0, 0}, {1, 1, 1}, 1) +
                                                "o second\n" + ObjBox({3, 0, 0}, {4, 2, 1}, 9));
  const std::vector<TriangleMesh> parts = LoadTriangleMeshParts(path, 0.01);
  ASSERT_EQ(parts.size(), 2u);
  EXPECT_TRUE(
      BoxesNear(MeshBounds(parts[0]), Box(Vector3d::Zero(), Vector3d(0.01, 0.01, 0.01)), 1e-7));
  EXPECT_TRUE(BoxesNear(MeshBounds(parts[1]),
                        Box(Vector3d(0.03, 0.0, 0.0), Vector3d(0.04, 0.02, 0.01)), 1e-7));
  // the whole file as one mesh
  EXPECT_EQ(LoadTriangleMesh(path).num_triangles(), 24u);
}

TEST_F(ObjectModelFilesTest, MissingFileErrorNamesThePath) {
  const std::string path = (dir_ / "no_such_mesh.obj").string();
  for (const bool parts : {false, true}) {
    EXPECT_TRUE(ThrowsWithMessage<std::runtime_error>(
        [&] {
          if (parts) {
            LoadTriangleMeshParts(path);
          } else {
            LoadTriangleMesh(path);
          }
        },
        {path}));
  }
}

TEST_F(ObjectModelFilesTest, DegenerateFilesGiveErrorsNamingThePath) {
  const std::map<std::string, std::string> files = {
      {"nan.obj", "v nan 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n"},
      {"flat.obj", "v 0 0 0\nv 1 0 0\nv 2 0 0\nf 1 2 3\n"},
      {"point.obj", "v 1 1 1\nv 1 1 1\nv 1 1 1\nf 1 2 3\n"},
      {"no_faces.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\n"},
      {"empty.obj", ""},
  };
  for (const auto& [name, text] : files) {
    SCOPED_TRACE(name);
    const std::string path = Write(name, text);
    EXPECT_TRUE(ThrowsWithMessage<std::runtime_error>([&] { LoadTriangleMesh(path); }, {path}));
    EXPECT_THROW(LoadTriangleMeshParts(path), std::runtime_error);
  }
  EXPECT_THROW(LoadTriangleMesh(Write("cube.obj", ObjBox({0, 0, 0}, {1, 1, 1}, 1)), 0.0),
               std::invalid_argument);
}

TEST(ObjectModelTest, DecomposeConvexRejectsDegenerateMeshes) {
  TriangleMesh triangle;
  triangle.vertices = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
  triangle.indices = {0, 1, 2};

  TriangleMesh nan = triangle;
  nan.vertices[1].x() = std::numeric_limits<float>::quiet_NaN();
  TriangleMesh collinear = triangle;
  collinear.vertices[2] = {2, 0, 0};
  TriangleMesh out_of_range = triangle;
  out_of_range.indices[2] = 3;
  TriangleMesh ragged = triangle;
  ragged.indices.push_back(0);

  for (const TriangleMesh& mesh : {TriangleMesh{}, nan, collinear, out_of_range, ragged}) {
    EXPECT_THROW(DecomposeConvex(mesh), std::invalid_argument);
  }
  // a flat but real triangle is a (flat) part, not a hang or a crash
  EXPECT_EQ(DecomposeConvex(triangle).size(), 1u);
}

// ---------------------------------------------------------------------------------------------
// Object configurations.

TEST(ObjectModelTest, ConfigOverridesAreApplied) {
  ObjectConfig config;
  config.name = "red_mustard";
  config.model = "mustard";
  config.mass_kg = 0.5;
  config.friction = 0.3;
  config.color = Rgba{0.9f, 0.1f, 0.2f, 1.0f};
  const ObjectModel model = MakeObjectModel(config);
  EXPECT_EQ(model.name, "red_mustard");
  EXPECT_DOUBLE_EQ(model.mass_kg, 0.5);
  EXPECT_DOUBLE_EQ(model.friction, 0.3);
  ASSERT_FALSE(model.visual.empty());
  for (const Shape& shape : model.visual) {
    EXPECT_EQ(shape.color.r, 0.9f);
    EXPECT_EQ(shape.color.g, 0.1f);
    EXPECT_EQ(shape.color.b, 0.2f);
  }
  EXPECT_EQ(model.collision.size(), MakeCatalogObject("mustard").collision.size());

  ObjectConfig plain;
  plain.model = "can";
  const ObjectModel can = MakeObjectModel(plain);
  EXPECT_EQ(can.name, "can");
  EXPECT_DOUBLE_EQ(can.mass_kg, 0.35);
}

TEST_F(ObjectModelFilesTest, MeshObjectFromConfig) {
  ObjectConfig config;
  config.name = "u_part";
  config.mesh_path = Write("u.obj", ObjU());
  config.scale = 0.1;
  const ObjectModel model = MakeObjectModel(config);
  EXPECT_EQ(model.name, "u_part");
  EXPECT_DOUBLE_EQ(model.mass_kg, 0.2);
  EXPECT_DOUBLE_EQ(model.friction, 0.8);
  ASSERT_EQ(model.visual.size(), 1u);
  EXPECT_EQ(model.visual[0].kind, ShapeKind::kMesh);
  EXPECT_GE(model.collision.size(), 2u);
  for (const Shape& part : model.collision) EXPECT_EQ(part.kind, ShapeKind::kMesh);

  // user-given convex parts instead of HACD, scaled like the mesh
  config.collision_paths = {Write("parts.obj", "o a\n" + ObjBox({0, 0, 0}, {1, 1, 2}, 1) + "o b\n" +
                                                   ObjBox({2, 0, 0}, {3, 1, 2}, 9)),
                            Write("bar.obj", ObjBox({1, 0, 0}, {2, 1, 1}, 1))};
  config.mass_kg = 0.3;
  const ObjectModel with_parts = MakeObjectModel(config);
  EXPECT_EQ(with_parts.collision.size(), 3u);
  EXPECT_TRUE(BoxesNear(Bounds(with_parts.collision),
                        Box(Vector3d::Zero(), Vector3d(0.3, 0.1, 0.2)), 1e-7));
  EXPECT_DOUBLE_EQ(with_parts.mass_kg, 0.3);

  config.collision_paths = {(dir_ / "missing_parts.obj").string()};
  EXPECT_TRUE(ThrowsWithMessage<std::runtime_error>(
      [&] { MakeObjectModel(config); },
      {"missing_parts.obj", "u_part"}));
}

TEST(ObjectModelTest, InvalidConfigsNameTheFieldAndTheObject) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  struct Case {
    std::string field;
    ObjectConfig config;
  };
  auto catalog = [](auto edit) {
    ObjectConfig config;
    config.name = "thing";
    config.model = "can";
    edit(config);
    return config;
  };
  const std::vector<Case> cases = {
      {"mesh_path", catalog([](ObjectConfig& c) { c.mesh_path = "x.obj"; })},
      {"mesh_path", catalog([](ObjectConfig& c) { c.model.clear(); })},
      {"model", catalog([](ObjectConfig& c) { c.model = "teapot"; })},
      {"scale", catalog([](ObjectConfig& c) { c.scale = 0.0; })},
      {"scale", catalog([nan](ObjectConfig& c) { c.scale = nan; })},
      {"scale", catalog([](ObjectConfig& c) { c.scale = 2.0; })},
      {"scale", catalog([](ObjectConfig& c) {
         c.model.clear();
         c.mesh_path = "x.obj";
         c.scale = -1.0;
       })},
      {"collision_paths", catalog([](ObjectConfig& c) { c.collision_paths = {"a.obj"}; })},
      {"mass_kg", catalog([](ObjectConfig& c) { c.mass_kg = 0.0; })},
      {"mass_kg", catalog([](ObjectConfig& c) { c.mass_kg = -0.1; })},
      {"mass_kg", catalog([nan](ObjectConfig& c) { c.mass_kg = nan; })},
      {"friction", catalog([](ObjectConfig& c) { c.friction = -0.1; })},
      {"friction", catalog([inf](ObjectConfig& c) { c.friction = inf; })},
      {"color.g", catalog([](ObjectConfig& c) {
         c.color = Rgba{0.5f, std::numeric_limits<float>::quiet_NaN(), 0.5f, 1.0f};
       })},
      {"color.a", catalog([](ObjectConfig& c) {
         c.color = Rgba{0.5f, 0.5f, 0.5f, 2.0f};
       })},
      {"T_world_object",
       catalog([nan](ObjectConfig& c) { c.T_world_object.translation().x() = nan; })},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.field);
    EXPECT_TRUE(ThrowsWithMessage<std::invalid_argument>([&] { MakeObjectModel(c.config); }, {c.field, "'thing'"}));
  }
}

}  // namespace
}  // namespace vfas::twin
