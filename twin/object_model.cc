#include "twin/object_model.h"

#include <HACD/hacdHACD.h>
#include <assimp/Importer.hpp>
#include <assimp/config.h>
#include <assimp/postprocess.h>
#include <assimp/scene.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <map>
#include <memory>
#include <numbers>
#include <set>
#include <sstream>
#include <stdexcept>
#include <string>
#include <string_view>
#include <tuple>
#include <utility>
#include <vector>

namespace vfas::twin {
namespace {

using Eigen::AngleAxisd;
using Eigen::Isometry3d;
using Eigen::Matrix3d;
using Eigen::Vector2d;
using Eigen::Vector3d;
using Eigen::Vector3f;

constexpr double kPi = std::numbers::pi;

// ---------------------------------------------------------------------------------------------
// Small geometry helpers.

/// A pose that only translates, metres.
Isometry3d At(double x_m, double y_m, double z_m) {
  return Isometry3d(Eigen::Translation3d(x_m, y_m, z_m));
}

/// A pose from a rotation and a translation (metres).
Isometry3d At(const Matrix3d& R, const Vector3d& p_m) {
  Isometry3d T = Isometry3d::Identity();
  T.linear() = R;
  T.translation() = p_m;
  return T;
}

Matrix3d RotZ(double angle_rad) { return AngleAxisd(angle_rad, Vector3d::UnitZ()).matrix(); }
Matrix3d RotY(double angle_rad) { return AngleAxisd(angle_rad, Vector3d::UnitY()).matrix(); }

std::string ToString(double value) {
  std::ostringstream out;
  out << value;
  return out.str();
}

std::string ToString(const Vector3f& v) {
  std::ostringstream out;
  out << "(" << v.x() << ", " << v.y() << ", " << v.z() << ")";
  return out.str();
}

/// Unit vector along `v`, or the zero vector when `v` has no usable direction.
Vector3f UnitOrZero(const Vector3f& v) {
  const float norm = v.norm();
  if (!std::isfinite(norm) || norm < 1e-12f) return Vector3f::Zero();
  return v / norm;
}

/// For each vertex, the sum of (twice) the area-weighted normals of the triangles using it.
std::vector<Vector3f> AreaWeightedNormalSums(const TriangleMesh& mesh) {
  std::vector<Vector3f> sums(mesh.vertices.size(), Vector3f::Zero());
  for (std::size_t t = 0; t < mesh.num_triangles(); ++t) {
    const std::uint32_t* tri = &mesh.indices[3 * t];
    const Vector3f n = (mesh.vertices[tri[1]] - mesh.vertices[tri[0]])
                           .cross(mesh.vertices[tri[2]] - mesh.vertices[tri[0]]);
    for (int k = 0; k < 3; ++k) sums[tri[k]] += n;
  }
  return sums;
}

// ---------------------------------------------------------------------------------------------
// Mesh checks and clean-up, shared by the file loader and the convex decomposition.

/// Throws `Error` starting with `what` when `mesh` has non-finite vertices, an index count
/// that is not a multiple of 3, or an index out of range.
template <typename Error>
void CheckMeshData(const TriangleMesh& mesh, const std::string& what) {
  if (mesh.indices.size() % 3 != 0) {
    throw Error(what + ": index count " + std::to_string(mesh.indices.size()) +
                " is not a multiple of 3");
  }
  for (std::size_t i = 0; i < mesh.vertices.size(); ++i) {
    if (!mesh.vertices[i].allFinite()) {
      throw Error(what + ": vertex " + std::to_string(i) + " is not finite " +
                  ToString(mesh.vertices[i]));
    }
  }
  for (std::size_t i = 0; i < mesh.indices.size(); ++i) {
    if (mesh.indices[i] >= mesh.vertices.size()) {
      throw Error(what + ": index " + std::to_string(i) + " = " + std::to_string(mesh.indices[i]) +
                  " is out of range (" + std::to_string(mesh.vertices.size()) + " vertices)");
    }
  }
}

/// `mesh` (checked by CheckMeshData) without its zero-area triangles and the vertices no
/// triangle uses, every vertex with a unit normal: the mesh's own where it has a usable one,
/// else the area-weighted normal of its triangles. Empty when no triangle has an area.
TriangleMesh WithoutDegenerateTriangles(const TriangleMesh& mesh) {
  Eigen::AlignedBox3d box;
  for (const Vector3f& v : mesh.vertices) box.extend(v.cast<double>());
  // A triangle is degenerate when its area is below this share of the squared bounding-box
  // diagonal (rounding noise of collinear points; real triangles are many orders larger).
  constexpr double kMinRelativeArea = 1e-12;
  const double min_twice_area = box.isEmpty() ? 0.0 : kMinRelativeArea * box.sizes().squaredNorm();

  constexpr std::uint32_t kUnused = std::numeric_limits<std::uint32_t>::max();
  std::vector<std::uint32_t> new_index(mesh.vertices.size(), kUnused);
  const bool has_normals = mesh.normals.size() == mesh.vertices.size();
  TriangleMesh out;
  for (std::size_t t = 0; t < mesh.num_triangles(); ++t) {
    const std::uint32_t* tri = &mesh.indices[3 * t];
    const Vector3d a = mesh.vertices[tri[0]].cast<double>();
    const double twice_area = (mesh.vertices[tri[1]].cast<double>() - a)
                                  .cross(mesh.vertices[tri[2]].cast<double>() - a)
                                  .norm();
    if (!(twice_area > min_twice_area)) continue;
    for (int k = 0; k < 3; ++k) {
      std::uint32_t& mapped = new_index[tri[k]];
      if (mapped == kUnused) {
        mapped = static_cast<std::uint32_t>(out.vertices.size());
        out.vertices.push_back(mesh.vertices[tri[k]]);
        out.normals.push_back(has_normals ? UnitOrZero(mesh.normals[tri[k]]) : Vector3f::Zero());
      }
      out.indices.push_back(mapped);
    }
  }
  const std::vector<Vector3f> sums = AreaWeightedNormalSums(out);
  for (std::size_t i = 0; i < out.normals.size(); ++i) {
    if (!out.normals[i].isZero()) continue;
    out.normals[i] = UnitOrZero(sums[i]);
    // Only a vertex shared by exactly opposite faces gets here: any direction is as good.
    if (out.normals[i].isZero()) out.normals[i] = Vector3f::UnitZ();
  }
  return out;
}

/// CheckMeshData, then WithoutDegenerateTriangles; throws `Error` starting with `what` when
/// no triangle of non-zero area is left.
template <typename Error>
TriangleMesh CleanMesh(const TriangleMesh& mesh, const std::string& what) {
  CheckMeshData<Error>(mesh, what);
  TriangleMesh out = WithoutDegenerateTriangles(mesh);
  if (out.indices.empty()) {
    throw Error(what + ": no triangle of non-zero area (" + std::to_string(mesh.num_triangles()) +
                " triangles, " + std::to_string(mesh.vertices.size()) + " vertices)");
  }
  return out;
}

/// Appends `part` to `mesh`.
void Append(const TriangleMesh& part, TriangleMesh* mesh) {
  const auto base = static_cast<std::uint32_t>(mesh->vertices.size());
  mesh->vertices.insert(mesh->vertices.end(), part.vertices.begin(), part.vertices.end());
  mesh->normals.insert(mesh->normals.end(), part.normals.begin(), part.normals.end());
  for (const std::uint32_t i : part.indices) mesh->indices.push_back(base + i);
}

// ---------------------------------------------------------------------------------------------
// Convex solids for the catalogue, built as meshes that are their own convex hulls.

/// A horizontal closed polygon, counter-clockwise seen from +z, at height `z_m`.
struct Ring {
  std::vector<Vector2d> points_m;
  double z_m = 0.0;
};

/// `segments` points on a circle of `radius_m`, the first on +x (so with a multiple of 4 the
/// polygon touches the circle's bounding box).
std::vector<Vector2d> CirclePoints(double radius_m, int segments) {
  std::vector<Vector2d> points;
  for (int i = 0; i < segments; ++i) {
    const double a = 2.0 * kPi * i / segments;
    points.emplace_back(radius_m * std::cos(a), radius_m * std::sin(a));
  }
  return points;
}

/// A rectangle of half sizes `half_x_m` x `half_y_m` with corners rounded to `corner_m`, each
/// corner arc sampled with `arc_segments` + 1 points (its ends on the straight sides).
std::vector<Vector2d> RoundedRectanglePoints(double half_x_m, double half_y_m, double corner_m,
                                             int arc_segments) {
  const std::array<Vector2d, 4> centres = {Vector2d(half_x_m - corner_m, half_y_m - corner_m),
                                           Vector2d(-half_x_m + corner_m, half_y_m - corner_m),
                                           Vector2d(-half_x_m + corner_m, -half_y_m + corner_m),
                                           Vector2d(half_x_m - corner_m, -half_y_m + corner_m)};
  std::vector<Vector2d> points;
  for (int c = 0; c < 4; ++c) {
    for (int i = 0; i <= arc_segments; ++i) {
      const double a = 0.5 * kPi * (c + static_cast<double>(i) / arc_segments);
      points.push_back(centres[c] + corner_m * Vector2d(std::cos(a), std::sin(a)));
    }
  }
  return points;
}

/// The closed solid through `rings` (bottom to top, all with the same number of points),
/// capped flat at both ends. Convex when the rings are convex and the profile is.
TriangleMesh LoftRings(const std::vector<Ring>& rings) {
  TriangleMesh mesh;
  const auto n = static_cast<std::uint32_t>(rings.front().points_m.size());
  auto vertex = [](const Vector2d& p, double z) {
    return Vector3f(static_cast<float>(p.x()), static_cast<float>(p.y()), static_cast<float>(z));
  };
  // side: ring i, point j is vertex i * n + j
  for (const Ring& ring : rings) {
    for (const Vector2d& p : ring.points_m) mesh.vertices.push_back(vertex(p, ring.z_m));
  }
  for (std::uint32_t i = 0; i + 1 < rings.size(); ++i) {
    for (std::uint32_t j = 0; j < n; ++j) {
      const std::uint32_t a = i * n + j, b = i * n + (j + 1) % n;
      const std::uint32_t c = b + n, d = a + n;
      mesh.indices.insert(mesh.indices.end(), {a, b, c, a, c, d});
    }
  }
  // caps: their own vertices, so the edges stay sharp
  for (const bool top : {false, true}) {
    const Ring& ring = top ? rings.back() : rings.front();
    const auto centre = static_cast<std::uint32_t>(mesh.vertices.size());
    Vector2d mean = Vector2d::Zero();
    for (const Vector2d& p : ring.points_m) mean += p / n;
    mesh.vertices.push_back(vertex(mean, ring.z_m));
    for (const Vector2d& p : ring.points_m) mesh.vertices.push_back(vertex(p, ring.z_m));
    for (std::uint32_t j = 0; j < n; ++j) {
      const std::uint32_t a = centre + 1 + j, b = centre + 1 + (j + 1) % n;
      if (top) {
        mesh.indices.insert(mesh.indices.end(), {centre, a, b});
      } else {
        mesh.indices.insert(mesh.indices.end(), {centre, b, a});
      }
    }
  }
  for (const Vector3f& sum : AreaWeightedNormalSums(mesh)) mesh.normals.push_back(sum.normalized());
  return mesh;
}

/// Shape::Mesh of a catalogue solid, placed at the object origin.
Shape SolidMesh(TriangleMesh mesh, Rgba color) {
  return Shape::Mesh(std::make_shared<const TriangleMesh>(std::move(mesh)), Isometry3d::Identity(),
                     color);
}

/// A vertical cylinder from `z0_m` to `z1_m`.
Shape VerticalCylinder(double radius_m, double z0_m, double z1_m, Rgba color) {
  return Shape::Cylinder(radius_m, z1_m - z0_m, At(0.0, 0.0, 0.5 * (z0_m + z1_m)), color);
}

/// A model whose visual and collision parts are the same.
ObjectModel SolidModel(std::string name, std::vector<Shape> parts, double mass_kg,
                       double friction) {
  ObjectModel model;
  model.name = std::move(name);
  model.visual = parts;
  model.collision = std::move(parts);
  model.mass_kg = mass_kg;
  model.friction = friction;
  return model;
}

// ---------------------------------------------------------------------------------------------
// The catalogue (FACTS.md §4). Every object: origin at the centre of the bottom face, z up.

constexpr int kRoundSegments = 32;  // a multiple of 4: polygons touch their circle's box
constexpr int kRingParts = 16;      // boxes around a thin-walled round wall

ObjectModel MakeBowl() {
  // YCB 024: Ø 0.161 m, h 0.055 m; a bottom disc and a flared ring of tilted plates whose
  // thin top edge is a rim a finger can hook.
  constexpr double kTopRadius = 0.0805, kHeight = 0.055;
  constexpr double kWall = 0.004;               // plate thickness
  constexpr double kTilt = 30.0 * kPi / 180.0;  // plates lean out by this from vertical
  constexpr double kPlateBottomZ = 0.0025;      // inner bottom edge of the plates
  constexpr Rgba kColor = {0.78f, 0.16f, 0.12f, 1.0f};
  // plate frame: x through its thickness (outwards), z up its slope; the top outer edge
  // lies on radius kTopRadius, the top inner edge at height kHeight
  const Vector2d e_n(std::cos(kTilt), -std::sin(kTilt));  // (radius, z)
  const Vector2d e_s(std::sin(kTilt), std::cos(kTilt));
  const double slope_m = (kHeight - kPlateBottomZ) / std::cos(kTilt);
  const Vector2d top_inner(kTopRadius - kWall * std::cos(kTilt), kHeight);
  const Vector2d centre = top_inner + 0.5 * kWall * e_n - 0.5 * slope_m * e_s;
  const double half_width_m = kTopRadius * std::tan(kPi / kRingParts);  // top outer corners meet

  std::vector<Shape> parts;
  parts.push_back(VerticalCylinder(0.050, 0.0, 0.005, kColor));
  for (int k = 0; k < kRingParts; ++k) {
    const Matrix3d R_azimuth = RotZ(2.0 * kPi * k / kRingParts);
    parts.push_back(Shape::Box(
        Vector3d(0.5 * kWall, half_width_m, 0.5 * slope_m),
        At(R_azimuth * RotY(kTilt), R_azimuth * Vector3d(centre.x(), 0.0, centre.y())), kColor));
  }
  return SolidModel("bowl", std::move(parts), 0.15, 0.6);
}

ObjectModel MakeCrackerBox() {
  // YCB 003 (Cheez-It): 0.072 x 0.164 x 0.213 m, 0.41-0.45 kg.
  const Vector3d half_m(0.036, 0.082, 0.1065);
  return SolidModel("cracker_box",
                    {Shape::Box(half_m, At(0.0, 0.0, half_m.z()), {0.82f, 0.12f, 0.08f, 1.0f})},
                    0.43, 0.8);
}

ObjectModel MakeBottle() {
  // A 021/065-class bottle: Ø 0.07 m, h 0.2 m; body, shoulder (a truncated cone), neck, cap.
  constexpr double kRadius = 0.035;
  constexpr Rgba kPlastic = {0.45f, 0.70f, 0.92f, 1.0f};
  constexpr Rgba kCap = {0.95f, 0.95f, 0.95f, 1.0f};
  std::vector<Shape> parts;
  parts.push_back(VerticalCylinder(kRadius, 0.0, 0.130, kPlastic));
  parts.push_back(SolidMesh(LoftRings({{CirclePoints(kRadius, kRoundSegments), 0.130},
                                       {CirclePoints(0.0145, kRoundSegments), 0.165}}),
                            kPlastic));
  parts.push_back(VerticalCylinder(0.0125, 0.165, 0.180, kPlastic));
  parts.push_back(VerticalCylinder(0.0150, 0.180, 0.200, kCap));
  return SolidModel("bottle", std::move(parts), 0.3, 0.6);
}

ObjectModel MakeCan() {
  // YCB 005 (tomato soup): Ø 0.068 m, h 0.102 m, 0.35 kg; tin rims around a red label.
  constexpr double kRadius = 0.034, kHeight = 0.102, kRim = 0.006;
  constexpr Rgba kTin = {0.74f, 0.74f, 0.77f, 1.0f};
  ObjectModel model;
  model.name = "can";
  model.visual = {VerticalCylinder(kRadius, 0.0, kRim, kTin),
                  VerticalCylinder(kRadius, kRim, kHeight - kRim, {0.80f, 0.08f, 0.06f, 1.0f}),
                  VerticalCylinder(kRadius, kHeight - kRim, kHeight, kTin)};
  model.collision = {VerticalCylinder(kRadius, 0.0, kHeight, kTin)};
  model.mass_kg = 0.35;
  model.friction = 0.6;
  return model;
}

ObjectModel MakeChipsCan() {
  // YCB 001 (Pringles): Ø 0.075 m, h 0.25 m, 0.205 kg; a red tube with a plastic lid.
  constexpr double kRadius = 0.0375, kHeight = 0.25, kLid = 0.008;
  ObjectModel model;
  model.name = "chips_can";
  model.visual = {VerticalCylinder(kRadius, 0.0, kHeight - kLid, {0.78f, 0.10f, 0.10f, 1.0f}),
                  VerticalCylinder(kRadius, kHeight - kLid, kHeight, {0.92f, 0.90f, 0.85f, 1.0f})};
  model.collision = {VerticalCylinder(kRadius, 0.0, kHeight, {})};
  model.mass_kg = 0.205;
  model.friction = 0.7;
  return model;
}

ObjectModel MakeMug() {
  // YCB 025: 0.117 (with handle) x 0.093 x 0.081 m, ~0.12 kg. A cup (bottom disc and a ring of
  // thin wall boxes, open top) on the z axis, and a D-shaped handle on +x: a chain of boxes
  // whose outer faces follow a rounded rectangle, leaving an opening of 2.25 cm (radial) x
  // 4.5 cm (vertical) with rounded outer corners. The stated extents leave the handle only
  // 2.4 cm beyond the cup wall, bar included, so the cup's diameter and the handle's reach are
  // both set 1.5 mm (within tolerance) in favour of the opening.
  constexpr double kOuterRadius = 0.04575, kHeight = 0.081, kWall = 0.0045, kWallFoot = 0.003;
  constexpr double kReach = 0.07275;                  // handle's outer face, x
  constexpr double kTop = 0.071, kBottom = 0.017;     // handle's outer faces, z
  constexpr double kCorner = 0.012;                   // outer corner radius of the D
  constexpr double kBar = 0.0045, kBarWidth = 0.012;  // handle bar: across the D, along y
  constexpr int kCornerParts = 3;
  constexpr Rgba kColor = {0.62f, 0.10f, 0.14f, 1.0f};

  std::vector<Shape> parts;
  parts.push_back(VerticalCylinder(kOuterRadius - 0.5 * kWall, 0.0, 0.006, kColor));
  const double wall_half_width = kOuterRadius * std::tan(kPi / kRingParts);  // outer corners meet
  for (int k = 0; k < kRingParts; ++k) {
    const Matrix3d R = RotZ(2.0 * kPi * k / kRingParts);
    // the wall stands on the disc, 3 mm above the bottom face: only the disc touches the table
    parts.push_back(Shape::Box(Vector3d(0.5 * kWall, wall_half_width, 0.5 * (kHeight - kWallFoot)),
                               At(R, R * Vector3d(kOuterRadius - 0.5 * kWall, 0.0, 0.5 * (kHeight + kWallFoot))),
                               kColor));
  }
  // handle: the outline (x, z) of its outer faces, from inside the wall at the top round to
  // inside the wall at the bottom; each bar spans one segment and is kBar deep towards the
  // opening, so neighbours meet at their outer corners and overlap inside
  const double wall_x = kOuterRadius - 0.5 * kWall;
  std::vector<Vector2d> outline = {{wall_x, kTop}};
  for (const double centre_z : {kTop - kCorner, kBottom + kCorner}) {
    const double first = centre_z > 0.5 * (kTop + kBottom) ? 0.5 * kPi : 0.0;
    for (int i = 0; i <= kCornerParts; ++i) {
      const double a = first - 0.5 * kPi * i / kCornerParts;
      outline.emplace_back(kReach - kCorner + kCorner * std::cos(a),
                           centre_z + kCorner * std::sin(a));
    }
  }
  outline.emplace_back(wall_x, kBottom);
  const Vector2d opening_centre(0.5 * (kOuterRadius + kReach), 0.5 * (kTop + kBottom));
  for (std::size_t i = 0; i + 1 < outline.size(); ++i) {
    const Vector2d along = (outline[i + 1] - outline[i]).normalized();
    Vector2d outwards(along.y(), -along.x());
    const Vector2d middle = 0.5 * (outline[i] + outline[i + 1]);
    if (outwards.dot(opening_centre - middle) > 0.0) outwards = -outwards;
    const Vector2d centre = middle - 0.5 * kBar * outwards;
    Matrix3d R;  // x: outwards, y: y, z: along the outline (either way)
    R.col(0) = Vector3d(outwards.x(), 0.0, outwards.y());
    R.col(1) = Vector3d::UnitY();
    R.col(2) = R.col(0).cross(R.col(1));
    parts.push_back(Shape::Box(
        Vector3d(0.5 * kBar, 0.5 * kBarWidth, 0.5 * (outline[i + 1] - outline[i]).norm()),
        At(R, Vector3d(centre.x(), 0.0, centre.y())), kColor));
  }
  return SolidModel("mug", std::move(parts), 0.12, 0.6);
}

ObjectModel MakeMustard() {
  // YCB 006: 0.097 x 0.067 x 0.191 m, 0.43-0.60 kg. A rounded box body with a tapering
  // shoulder (one convex solid), a narrower cap and its nozzle.
  constexpr int kArc = 6;
  constexpr Rgba kYellow = {0.96f, 0.80f, 0.06f, 1.0f};
  const std::vector<Vector2d> body = RoundedRectanglePoints(0.0485, 0.0335, 0.018, kArc);
  const std::vector<Vector2d> shoulder = RoundedRectanglePoints(0.026, 0.020, 0.012, kArc);
  std::vector<Shape> parts;
  parts.push_back(SolidMesh(LoftRings({{body, 0.0}, {body, 0.150}, {shoulder, 0.168}}), kYellow));
  parts.push_back(VerticalCylinder(0.016, 0.168, 0.183, {0.92f, 0.62f, 0.05f, 1.0f}));
  parts.push_back(VerticalCylinder(0.006, 0.183, 0.191, {0.80f, 0.12f, 0.08f, 1.0f}));
  return SolidModel("mustard", std::move(parts), 0.515, 0.6);
}

ObjectModel MakeSmallBox() {
  // YCB 009 (gelatin box): 0.030 x 0.074 x 0.090 m, 0.10 kg, standing on its small face.
  const Vector3d half_m(0.015, 0.037, 0.045);
  return SolidModel("small_box",
                    {Shape::Box(half_m, At(0.0, 0.0, half_m.z()), {0.86f, 0.22f, 0.36f, 1.0f})},
                    0.10, 0.8);
}

struct CatalogEntry {
  std::string_view name;
  ObjectModel (*make)();
  bool printed;  ///< carries a printed label or print (Shape::texture); YCB's bowl and mug are plain
};

/// Contrast of the printed objects' pattern (Shape::texture).
constexpr float kPrintContrast = 0.5f;

/// Sorted by name.
constexpr std::array<CatalogEntry, 8> kCatalog = {{
    {"bottle", &MakeBottle, true},
    {"bowl", &MakeBowl, false},
    {"can", &MakeCan, true},
    {"chips_can", &MakeChipsCan, true},
    {"cracker_box", &MakeCrackerBox, true},
    {"mug", &MakeMug, false},
    {"mustard", &MakeMustard, true},
    {"small_box", &MakeSmallBox, true},
}};

const CatalogEntry* FindCatalogEntry(const std::string& name) {
  for (const CatalogEntry& entry : kCatalog) {
    if (entry.name == name) return &entry;
  }
  return nullptr;
}

std::string UnknownObjectMessage(const std::string& name) {
  std::string message = "unknown catalogue object '" + name + "'; known: ";
  for (const CatalogEntry& entry : kCatalog) {
    if (&entry != &kCatalog.front()) message += ", ";
    message += entry.name;
  }
  return message;
}

// ---------------------------------------------------------------------------------------------
// Mesh files.

struct NamedPart {
  std::string name;
  TriangleMesh mesh;  ///< raw: not yet checked or cleaned
};

Eigen::Matrix4d ToEigen(const aiMatrix4x4& m) {
  Eigen::Matrix4d out;
  out << m.a1, m.a2, m.a3, m.a4, m.b1, m.b2, m.b3, m.b4, m.c1, m.c2, m.c3, m.c4, m.d1, m.d2, m.d3,
      m.d4;
  return out;
}

/// Appends one part per node of the subtree that holds triangles: its meshes, in the file's
/// frame (node transforms applied), scaled. Normals the file lacks are left zero.
void CollectParts(const aiScene& scene, const aiNode& node, const Eigen::Matrix4d& T_parent,
                  double scale, std::vector<NamedPart>* parts) {
  const Eigen::Matrix4d T = T_parent * ToEigen(node.mTransformation);
  const Matrix3d A = T.topLeftCorner<3, 3>();
  const Vector3d p = T.topRightCorner<3, 1>();
  const Matrix3d A_normal = A.inverse().transpose();
  NamedPart part{node.mName.C_Str(), {}};
  TriangleMesh& out = part.mesh;
  for (unsigned m = 0; m < node.mNumMeshes; ++m) {
    const aiMesh& mesh = *scene.mMeshes[node.mMeshes[m]];
    const auto base = static_cast<std::uint32_t>(out.vertices.size());
    for (unsigned v = 0; v < mesh.mNumVertices; ++v) {
      const aiVector3D& x = mesh.mVertices[v];
      out.vertices.push_back((scale * (A * Vector3d(x.x, x.y, x.z) + p)).cast<float>());
      if (mesh.HasNormals()) {
        const aiVector3D& n = mesh.mNormals[v];
        out.normals.push_back((A_normal * Vector3d(n.x, n.y, n.z)).cast<float>());
      } else {
        out.normals.push_back(Vector3f::Zero());
      }
    }
    for (unsigned f = 0; f < mesh.mNumFaces; ++f) {
      const aiFace& face = mesh.mFaces[f];
      if (face.mNumIndices != 3) continue;  // points and lines
      for (int k = 0; k < 3; ++k) out.indices.push_back(base + face.mIndices[k]);
    }
  }
  if (!out.indices.empty()) parts->push_back(std::move(part));
  for (unsigned c = 0; c < node.mNumChildren; ++c) {
    CollectParts(scene, *node.mChildren[c], T, scale, parts);
  }
}

/// The triangle-holding parts of a mesh file, raw. Throws std::runtime_error naming `path`.
std::vector<NamedPart> ReadMeshParts(const std::string& path, double scale) {
  if (!(std::isfinite(scale) && scale > 0.0)) {
    throw std::invalid_argument("mesh file '" + path + "': scale must be finite and > 0, got " +
                                ToString(scale));
  }
  Assimp::Importer importer;
  // keep a COLLADA file's own axes (z up in robotics files) instead of turning them y up
  importer.SetPropertyBool(AI_CONFIG_IMPORT_COLLADA_IGNORE_UP_DIRECTION, true);
  const aiScene* scene =
      importer.ReadFile(path, aiProcess_Triangulate | aiProcess_JoinIdenticalVertices |
                                  aiProcess_GenSmoothNormals | aiProcess_ValidateDataStructure);
  if (scene == nullptr) {
    throw std::runtime_error("cannot read mesh file '" + path + "': " + importer.GetErrorString());
  }
  if ((scene->mFlags & AI_SCENE_FLAGS_INCOMPLETE) != 0 || scene->mRootNode == nullptr) {
    throw std::runtime_error("mesh file '" + path +
                             "' was read incompletely: " + importer.GetErrorString());
  }
  std::vector<NamedPart> parts;
  CollectParts(*scene, *scene->mRootNode, Eigen::Matrix4d::Identity(), scale, &parts);
  if (parts.empty()) throw std::runtime_error("mesh file '" + path + "' holds no triangles");
  return parts;
}

// ---------------------------------------------------------------------------------------------
// Convex decomposition with HACD.

/// `mesh` with vertices at the same position merged, so that HACD sees the surface's
/// connectivity even where the file split vertices for normals or texture seams. No normals.
TriangleMesh WeldVertices(const TriangleMesh& mesh) {
  std::map<std::tuple<float, float, float>, std::uint32_t> index_of;
  std::vector<std::uint32_t> new_index(mesh.vertices.size());
  TriangleMesh out;
  for (std::size_t i = 0; i < mesh.vertices.size(); ++i) {
    const Vector3f& v = mesh.vertices[i];
    const auto [it, inserted] = index_of.try_emplace(
        std::make_tuple(v.x(), v.y(), v.z()), static_cast<std::uint32_t>(out.vertices.size()));
    if (inserted) out.vertices.push_back(v);
    new_index[i] = it->second;
  }
  for (const std::uint32_t i : mesh.indices) out.indices.push_back(new_index[i]);
  return out;
}

/// HACD's cost grows about with the square of the triangle count (on our machines 1000
/// triangles take about 0.6 s, 4000 about 11 s), so larger meshes are first simplified.
constexpr std::size_t kMaxHacdTriangles = 1500;

/// `welded` with its vertices merged per cubic grid cell of `cell_m` (each cell's vertices
/// become their mean), without the triangles that collapse or repeat.
TriangleMesh ClusterVertices(const TriangleMesh& welded, double cell_m) {
  Eigen::AlignedBox3d box;
  for (const Vector3f& v : welded.vertices) box.extend(v.cast<double>());
  std::map<std::array<std::int64_t, 3>, std::uint32_t> cluster_of_cell;
  std::vector<std::uint32_t> cluster(welded.vertices.size());
  std::vector<Vector3d> sums;
  std::vector<double> counts;
  for (std::size_t i = 0; i < welded.vertices.size(); ++i) {
    const Vector3d v = welded.vertices[i].cast<double>();
    const Vector3d cell = ((v - box.min()) / cell_m).array().floor();
    const std::array<std::int64_t, 3> key = {static_cast<std::int64_t>(cell.x()),
                                             static_cast<std::int64_t>(cell.y()),
                                             static_cast<std::int64_t>(cell.z())};
    const auto [it, inserted] =
        cluster_of_cell.try_emplace(key, static_cast<std::uint32_t>(sums.size()));
    if (inserted) {
      sums.push_back(Vector3d::Zero());
      counts.push_back(0.0);
    }
    cluster[i] = it->second;
    sums[it->second] += v;
    counts[it->second] += 1.0;
  }
  TriangleMesh out;
  for (std::size_t c = 0; c < sums.size(); ++c) {
    out.vertices.push_back((sums[c] / counts[c]).cast<float>());
  }
  std::set<std::array<std::uint32_t, 3>> seen;
  for (std::size_t t = 0; t < welded.num_triangles(); ++t) {
    const std::array<std::uint32_t, 3> tri = {cluster[welded.indices[3 * t]],
                                              cluster[welded.indices[3 * t + 1]],
                                              cluster[welded.indices[3 * t + 2]]};
    std::array<std::uint32_t, 3> key = tri;
    std::sort(key.begin(), key.end());
    if (key[0] == key[1] || key[1] == key[2] || !seen.insert(key).second) continue;
    out.indices.insert(out.indices.end(), tri.begin(), tri.end());
  }
  return WithoutDegenerateTriangles(out);
}

/// `welded` itself when HACD can take it, else its vertex clustering on the finest grid (cells
/// growing by 25 % from 1/128 of the bounding-box diagonal) that leaves at most
/// kMaxHacdTriangles triangles.
TriangleMesh SimplifyForHacd(const TriangleMesh& welded) {
  if (welded.num_triangles() <= kMaxHacdTriangles) return welded;
  Eigen::AlignedBox3d box;
  for (const Vector3f& v : welded.vertices) box.extend(v.cast<double>());
  for (double cell_m = box.diagonal().norm() / 128.0;; cell_m *= 1.25) {
    TriangleMesh coarse = ClusterVertices(welded, cell_m);
    if (coarse.num_triangles() <= kMaxHacdTriangles) {
      if (coarse.indices.empty()) {
        throw std::runtime_error("DecomposeConvex: the mesh vanished when simplified");
      }
      return coarse;
    }
  }
}

/// The convex hull HACD returned for a cluster, its triangles turned to face outwards, with
/// normals. Empty when the hull has no area.
TriangleMesh HullMesh(const std::vector<HACD::Vec3<HACD::Real>>& points,
                      const std::vector<HACD::Vec3<long>>& triangles) {
  TriangleMesh hull;
  Vector3d centroid = Vector3d::Zero();
  for (const HACD::Vec3<HACD::Real>& p : points) {
    hull.vertices.emplace_back(static_cast<float>(p.X()), static_cast<float>(p.Y()),
                               static_cast<float>(p.Z()));
    centroid += Vector3d(p.X(), p.Y(), p.Z()) / static_cast<double>(points.size());
  }
  for (const HACD::Vec3<long>& t : triangles) {
    std::array<std::uint32_t, 3> tri = {static_cast<std::uint32_t>(t.X()),
                                        static_cast<std::uint32_t>(t.Y()),
                                        static_cast<std::uint32_t>(t.Z())};
    const Vector3d a = hull.vertices[tri[0]].cast<double>();
    const Vector3d n =
        (hull.vertices[tri[1]].cast<double>() - a).cross(hull.vertices[tri[2]].cast<double>() - a);
    if (n.dot(a - centroid) < 0.0) std::swap(tri[1], tri[2]);
    hull.indices.insert(hull.indices.end(), tri.begin(), tri.end());
  }
  return WithoutDegenerateTriangles(hull);
}

/// HACD's parameters. Distances are in HACD's normalised units, where the bounding-box
/// diagonal of the input is 2 * 1000 (its default scale factor).
struct HacdParameters {
  std::size_t min_clusters = 1;
  double concavity = 0.0;
  double connect_distance = 0.0;  ///< components nearer than this are joined by graph edges
};

constexpr double kHacdDiagonal = 2000.0;
/// Clusters merge while their concavity stays below this share of the bounding-box diagonal.
constexpr double kConcavityShare = 0.03;
/// Default of HACD: components nearer than 1.5 % of the diagonal are joined.
constexpr double kConnectShare = 0.015;
/// Vertices per convex hull: enough for round parts, few enough for fast collision.
constexpr std::size_t kMaxHullVertices = 64;

std::vector<TriangleMesh> RunHacd(const TriangleMesh& welded, const HacdParameters& params) {
  // HACD normalises these in place (and restores them), so it gets its own copy
  std::vector<HACD::Vec3<HACD::Real>> points;
  points.reserve(welded.vertices.size());
  for (const Vector3f& v : welded.vertices) points.emplace_back(v.x(), v.y(), v.z());
  std::vector<HACD::Vec3<long>> triangles;
  triangles.reserve(welded.num_triangles());
  for (std::size_t t = 0; t < welded.num_triangles(); ++t) {
    triangles.emplace_back(welded.indices[3 * t], welded.indices[3 * t + 1],
                           welded.indices[3 * t + 2]);
  }
  HACD::HACD hacd;
  hacd.SetPoints(points.data());
  hacd.SetNPoints(points.size());
  hacd.SetTriangles(triangles.data());
  hacd.SetNTriangles(triangles.size());
  hacd.SetNClusters(params.min_clusters);
  hacd.SetConcavity(params.concavity);
  hacd.SetConnectDist(params.connect_distance);
  hacd.SetCompacityWeight(0.1);
  hacd.SetVolumeWeight(0.0);
  hacd.SetNVerticesPerCH(kMaxHullVertices);
  hacd.SetAddFacesPoints(true);  // face centres measure concavity on coarse meshes too
  hacd.SetAddExtraDistPoints(false);
  hacd.SetAddNeighboursDistPoints(false);
  if (!hacd.Compute()) throw std::runtime_error("DecomposeConvex: HACD failed");

  std::vector<TriangleMesh> parts;
  for (std::size_t c = 0; c < hacd.GetNClusters(); ++c) {
    std::vector<HACD::Vec3<HACD::Real>> hull_points(hacd.GetNPointsCH(c));
    std::vector<HACD::Vec3<long>> hull_triangles(hacd.GetNTrianglesCH(c));
    if (hull_points.empty() || hull_triangles.empty()) continue;
    hacd.GetCH(c, hull_points.data(), hull_triangles.data());
    TriangleMesh hull = HullMesh(hull_points, hull_triangles);
    if (!hull.indices.empty()) parts.push_back(std::move(hull));
  }
  if (parts.empty()) throw std::runtime_error("DecomposeConvex: HACD returned no hull");
  return parts;
}

// ---------------------------------------------------------------------------------------------
// Object configurations.

[[noreturn]] void ThrowBadConfig(const ObjectConfig& config, const std::string& what) {
  throw std::invalid_argument("ObjectConfig '" + config.name + "': " + what);
}

void CheckObjectConfig(const ObjectConfig& config) {
  if (config.model.empty() == config.mesh_path.empty()) {
    ThrowBadConfig(config, "exactly one of model and mesh_path must be set, got model '" +
                               config.model + "' and mesh_path '" + config.mesh_path + "'");
  }
  if (!config.model.empty() && FindCatalogEntry(config.model) == nullptr) {
    ThrowBadConfig(config, "model: " + UnknownObjectMessage(config.model));
  }
  if (!(std::isfinite(config.scale) && config.scale > 0.0)) {
    ThrowBadConfig(config, "scale must be finite and > 0, got " + ToString(config.scale));
  }
  if (!config.model.empty() && config.scale != 1.0) {
    ThrowBadConfig(config, "scale applies to mesh_path only, got " + ToString(config.scale) +
                               " for model '" + config.model + "'");
  }
  if (!config.model.empty() && !config.collision_paths.empty()) {
    ThrowBadConfig(config, "collision_paths apply to mesh_path only, got " +
                               std::to_string(config.collision_paths.size()) + " for model '" +
                               config.model + "'");
  }
  for (std::size_t i = 0; i < config.collision_paths.size(); ++i) {
    if (config.collision_paths[i].empty()) {
      ThrowBadConfig(config, "collision_paths[" + std::to_string(i) + "] is empty");
    }
  }
  if (config.mass_kg && !(std::isfinite(*config.mass_kg) && *config.mass_kg > 0.0)) {
    ThrowBadConfig(config, "mass_kg must be finite and > 0, got " + ToString(*config.mass_kg));
  }
  if (config.friction && !(std::isfinite(*config.friction) && *config.friction >= 0.0)) {
    ThrowBadConfig(config, "friction must be finite and >= 0, got " + ToString(*config.friction));
  }
  if (config.color) {
    const Rgba& c = *config.color;
    const std::array<std::pair<const char*, float>, 4> components = {
        {{"r", c.r}, {"g", c.g}, {"b", c.b}, {"a", c.a}}};
    for (const auto& [component, value] : components) {
      if (!(value >= 0.0f && value <= 1.0f)) {
        ThrowBadConfig(config, std::string("color.") + component + " must be in [0, 1], got " +
                                   ToString(value));
      }
    }
  }
  if (!config.T_world_object.matrix().allFinite()) {
    ThrowBadConfig(config, "T_world_object must be finite");
  }
}

/// Visual: the mesh; collision: the parts of `collision_paths`, or HACD's of the mesh.
ObjectModel MakeMeshObject(const ObjectConfig& config) {
  ObjectModel model;
  model.name = config.mesh_path;
  model.mass_kg = 0.2;
  model.friction = 0.8;
  auto mesh =
      std::make_shared<const TriangleMesh>(LoadTriangleMesh(config.mesh_path, config.scale));
  model.visual.push_back(Shape::Mesh(mesh, Isometry3d::Identity()));
  std::vector<TriangleMesh> parts;
  if (config.collision_paths.empty()) {
    parts = DecomposeConvex(*mesh);
  } else {
    for (const std::string& path : config.collision_paths) {
      for (TriangleMesh& part : LoadTriangleMeshParts(path, config.scale)) {
        parts.push_back(std::move(part));
      }
    }
  }
  for (TriangleMesh& part : parts) {
    model.collision.push_back(
        Shape::Mesh(std::make_shared<const TriangleMesh>(std::move(part)), Isometry3d::Identity()));
  }
  return model;
}

}  // namespace

std::vector<std::string> CatalogObjectNames() {
  std::vector<std::string> names;
  for (const CatalogEntry& entry : kCatalog) names.emplace_back(entry.name);
  return names;
}

ObjectModel MakeCatalogObject(const std::string& name) {
  const CatalogEntry* entry = FindCatalogEntry(name);
  if (entry == nullptr) {
    throw std::invalid_argument("MakeCatalogObject: " + UnknownObjectMessage(name));
  }
  ObjectModel model = entry->make();
  if (entry->printed) {
    for (Shape& shape : model.visual) shape.texture = kPrintContrast;
  }
  return model;
}

ObjectModel MakeObjectModel(const ObjectConfig& config) {
  CheckObjectConfig(config);
  ObjectModel model;
  if (!config.model.empty()) {
    model = MakeCatalogObject(config.model);
  } else {
    try {
      model = MakeMeshObject(config);
    } catch (const std::runtime_error& e) {
      throw std::runtime_error("ObjectConfig '" + config.name + "': " + e.what());
    }
  }
  if (!config.name.empty()) model.name = config.name;
  if (config.mass_kg) model.mass_kg = *config.mass_kg;
  if (config.friction) model.friction = *config.friction;
  if (config.color) {
    for (Shape& shape : model.visual) shape.color = *config.color;
  }
  return model;
}

TriangleMesh LoadTriangleMesh(const std::string& path, double scale) {
  TriangleMesh merged;
  for (const NamedPart& part : ReadMeshParts(path, scale)) Append(part.mesh, &merged);
  return CleanMesh<std::runtime_error>(merged, "mesh file '" + path + "'");
}

std::vector<TriangleMesh> LoadTriangleMeshParts(const std::string& path, double scale) {
  const std::vector<NamedPart> raw = ReadMeshParts(path, scale);
  std::vector<TriangleMesh> parts;
  for (std::size_t i = 0; i < raw.size(); ++i) {
    parts.push_back(CleanMesh<std::runtime_error>(
        raw[i].mesh,
        "mesh file '" + path + "', part " + std::to_string(i) + " '" + raw[i].name + "'"));
  }
  return parts;
}

std::vector<TriangleMesh> DecomposeConvex(const TriangleMesh& mesh, int max_parts) {
  if (max_parts < 1) {
    throw std::invalid_argument("DecomposeConvex: max_parts must be >= 1, got " +
                                std::to_string(max_parts));
  }
  // (mesh) -> checked, welded, small enough for HACD -> parts as concave as the threshold
  // allows; too many: again, merging down to max_parts whatever their concavity
  const TriangleMesh input = SimplifyForHacd(
      WeldVertices(CleanMesh<std::invalid_argument>(mesh, "DecomposeConvex: mesh")));
  const auto max_clusters = static_cast<std::size_t>(max_parts);
  std::vector<TriangleMesh> parts =
      RunHacd(input, {1, kConcavityShare * kHacdDiagonal, kConnectShare * kHacdDiagonal});
  if (parts.size() > max_clusters) {
    parts = RunHacd(input, {max_clusters, std::numeric_limits<double>::max(), 2.0 * kHacdDiagonal});
  }
  if (parts.size() > max_clusters) {
    throw std::runtime_error("DecomposeConvex: HACD left " + std::to_string(parts.size()) +
                             " parts, more than max_parts = " + std::to_string(max_parts));
  }
  return parts;
}

}  // namespace vfas::twin
