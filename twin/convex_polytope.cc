#include "twin/convex_polytope.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include <LinearMath/btConvexHullComputer.h>

namespace vfas::twin {

namespace {

// Face planes closer than this in direction (1 − cos) and offset (m) are one plane.
constexpr double kSamePlaneCos = 1e-9;
constexpr double kSamePlaneOffsetM = 1e-9;

}  // namespace

double ConvexPolytope::PlaneDistance(const Eigen::Vector3d& p) const {
  double d = -std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < plane_normals.size(); ++i) {
    d = std::max(d, plane_normals[i].dot(p) - plane_offsets[i]);
  }
  return d;
}

bool ConvexPolytope::ClipLine(const Eigen::Vector3d& p, const Eigen::Vector3d& u, double* t_enter,
                              double* t_exit, int* exit_plane) const {
  double lo = -std::numeric_limits<double>::infinity();
  double hi = std::numeric_limits<double>::infinity();
  int hi_plane = -1;
  for (std::size_t i = 0; i < plane_normals.size(); ++i) {
    const double nu = plane_normals[i].dot(u);
    const double gap = plane_offsets[i] - plane_normals[i].dot(p);  // >= 0: p on the inner side
    if (std::abs(nu) < 1e-15) {
      if (gap < 0.0) return false;  // parallel and outside
      continue;
    }
    const double t = gap / nu;
    if (nu > 0.0) {
      if (t < hi) {
        hi = t;
        hi_plane = static_cast<int>(i);
      }
    } else {
      lo = std::max(lo, t);
    }
  }
  if (!(lo <= hi) || hi_plane < 0) return false;
  *t_enter = lo;
  *t_exit = hi;
  *exit_plane = hi_plane;
  return true;
}

ConvexPolytope MakeConvexHull(std::span<const Eigen::Vector3d> points) {
  for (const Eigen::Vector3d& p : points) {
    if (!p.allFinite()) throw std::invalid_argument("MakeConvexHull: a point is not finite");
  }
  if (points.size() < 4) {
    throw std::invalid_argument("MakeConvexHull: need at least 4 points, got " +
                                std::to_string(points.size()));
  }
  std::vector<double> coords;
  coords.reserve(3 * points.size());
  for (const Eigen::Vector3d& p : points) coords.insert(coords.end(), {p.x(), p.y(), p.z()});
  btConvexHullComputer hull;
  hull.compute(coords.data(), 3 * static_cast<int>(sizeof(double)),
               static_cast<int>(points.size()), 0.0, 0.0);
  if (hull.faces.size() < 4 || hull.vertices.size() < 4) {
    throw std::invalid_argument("MakeConvexHull: the " + std::to_string(points.size()) +
                                " points span no volume");
  }
  Eigen::Vector3d inner = Eigen::Vector3d::Zero();  // a point inside the hull
  for (int i = 0; i < hull.vertices.size(); ++i) {
    const btVector3& v = hull.vertices[i];
    inner += Eigen::Vector3d(v.x(), v.y(), v.z()) / static_cast<double>(hull.vertices.size());
  }

  ConvexPolytope out;
  for (int f = 0; f < hull.faces.size(); ++f) {
    std::vector<Eigen::Vector3d> polygon;
    const btConvexHullComputer::Edge* first = &hull.edges[hull.faces[f]];
    const btConvexHullComputer::Edge* edge = first;
    do {
      const btVector3& v = hull.vertices[edge->getSourceVertex()];
      polygon.emplace_back(v.x(), v.y(), v.z());
      edge = edge->getNextEdgeOfFace();
    } while (edge != first && polygon.size() <= static_cast<std::size_t>(hull.vertices.size()));
    if (polygon.size() < 3) continue;
    // Newell's normal, turned outwards
    Eigen::Vector3d n = Eigen::Vector3d::Zero();
    Eigen::Vector3d mean = Eigen::Vector3d::Zero();
    for (std::size_t i = 0; i < polygon.size(); ++i) {
      n += polygon[i].cross(polygon[(i + 1) % polygon.size()]);
      mean += polygon[i] / static_cast<double>(polygon.size());
    }
    if (!(n.norm() > 0.0)) continue;
    n.normalize();
    const bool flipped = n.dot(mean - inner) < 0.0;
    if (flipped) n = -n;
    const double offset = n.dot(mean);
    int plane = -1;
    for (std::size_t i = 0; i < out.plane_normals.size(); ++i) {
      if (1.0 - out.plane_normals[i].dot(n) < kSamePlaneCos &&
          std::abs(out.plane_offsets[i] - offset) < kSamePlaneOffsetM) {
        plane = static_cast<int>(i);
        break;
      }
    }
    if (plane < 0) {
      plane = static_cast<int>(out.plane_normals.size());
      out.plane_normals.push_back(n);
      out.plane_offsets.push_back(offset);
    }
    // fan triangulation, counter-clockwise seen from outside
    const auto base = static_cast<std::uint32_t>(out.mesh.vertices.size());
    for (const Eigen::Vector3d& v : polygon) {
      out.mesh.vertices.push_back(v.cast<float>());
      out.mesh.normals.push_back(n.cast<float>());
    }
    for (std::uint32_t i = 1; i + 1 < polygon.size(); ++i) {
      if (flipped) {
        out.mesh.indices.insert(out.mesh.indices.end(), {base, base + i + 1, base + i});
      } else {
        out.mesh.indices.insert(out.mesh.indices.end(), {base, base + i, base + i + 1});
      }
      out.triangle_planes.push_back(plane);
    }
  }
  if (out.plane_normals.size() < 4) {
    throw std::invalid_argument("MakeConvexHull: the " + std::to_string(points.size()) +
                                " points span no volume");
  }
  return out;
}

ConvexPolytope PartHull(const Shape& part, int segments) {
  std::vector<Eigen::Vector3d> points;
  if (part.kind == ShapeKind::kBox) {
    const Eigen::Vector3d& h = part.half_extents_m;
    for (int i = 0; i < 8; ++i) {
      points.emplace_back((i & 1 ? 1 : -1) * h.x(), (i & 2 ? 1 : -1) * h.y(), (i & 4 ? 1 : -1) * h.z());
    }
  } else if (part.kind == ShapeKind::kMesh) {
    if (!part.mesh) throw std::invalid_argument("PartHull: a kMesh part without a mesh");
    for (const Eigen::Vector3f& v : part.mesh->vertices) points.push_back(v.cast<double>());
  } else {
    for (const Eigen::Vector3f& v : Tessellate(part, segments).vertices) points.push_back(v.cast<double>());
  }
  for (Eigen::Vector3d& p : points) p = part.T_body_shape * p;
  return MakeConvexHull(points);
}

}  // namespace vfas::twin
