#pragma once

/// @file
/// Convex polytopes: the convex hull of a point set as outward face planes plus a flat-shaded
/// triangulation of its faces. The grasp sampler (twin/antipodal_sampler.h) reasons on an
/// object's collision parts through them (Bullet treats every convex part as such a hull, up to
/// its round surfaces' facets), and procedural objects (twin/procedural_objects.h) build their
/// tapered solids with them.

#include <span>
#include <vector>

#include <Eigen/Geometry>

#include "twin/shape.h"

namespace vfas::twin {

/// The intersection of the half-spaces n_i · x <= d_i. Units: metres, in whatever frame the
/// points were given.
struct ConvexPolytope {
  std::vector<Eigen::Vector3d> plane_normals;  ///< n_i, unit, pointing out of the solid
  std::vector<double> plane_offsets;           ///< d_i, m
  /// The faces, triangulated; every face has its own vertices, whose normals are its plane's
  /// (flat shading), wound counter-clockwise seen from outside. Index of the plane of triangle
  /// t: triangle_planes[t].
  TriangleMesh mesh;
  std::vector<int> triangle_planes;

  /// max_i (n_i · p − d_i), m: negative inside (minus the distance to the nearest face plane),
  /// positive outside (a lower bound of the distance to the solid).
  double PlaneDistance(const Eigen::Vector3d& p) const;

  /// The part of the line p + t u (u need not be unit) inside the polytope: true and its
  /// parameter interval [t_enter, t_exit] when the line crosses it; `exit_plane` gets the index
  /// of the plane the line leaves through. False when the line misses it.
  bool ClipLine(const Eigen::Vector3d& p, const Eigen::Vector3d& u, double* t_enter,
                double* t_exit, int* exit_plane) const;
};

/// The convex hull of `points` (Bullet's btConvexHullComputer), coplanar faces merged. Throws
/// std::invalid_argument when the points span no volume (fewer than 4 affinely independent
/// points) or are not finite.
ConvexPolytope MakeConvexHull(std::span<const Eigen::Vector3d> points);

/// The convex solid physics uses for a collision part, in the body frame (its T_body_shape
/// applied): the hull of a box, of a kMesh part's vertices, or of a sphere, cylinder or capsule
/// tessellated with `segments` facets around (twin/shape.h Tessellate).
ConvexPolytope PartHull(const Shape& part, int segments = 48);

}  // namespace vfas::twin
