#pragma once

/// @file
/// Object models: the paper's eight objects built from convex parts, and objects loaded from
/// OBJ/STL meshes with a convex decomposition.

#include <string>
#include <vector>

#include "twin/shape.h"
#include "twin/twin_config.h"

namespace vfas::twin {

/// A rigid object: what it looks like, what it collides as, and its physical properties.
/// All geometry is in the object frame.
struct ObjectModel {
  std::string name;
  std::vector<Shape> visual;     ///< what the cameras see
  /// What physics sees: convex parts only (box, sphere, cylinder, capsule, or kMesh parts that
  /// are each treated as their convex hull). Concave objects (mug, bowl) are compounds of
  /// several, so a finger can enter a handle or hook a rim.
  std::vector<Shape> collision;
  double mass_kg = 0.1;
  double friction = 0.8;
  double rolling_friction = 0.0005;
  double restitution = 0.05;
};

/// Names of the catalogue models, sorted.
std::vector<std::string> CatalogObjectNames();

/// Builds a catalogue model (sizes and masses of FACTS.md §4). Frame: origin at the centre
/// of the bottom face, z up. Throws std::invalid_argument listing the known names when
/// `name` is not one.
ObjectModel MakeCatalogObject(const std::string& name);

/// Builds the model an ObjectConfig describes: a catalogue model, or a mesh object (visual
/// from the mesh, collision from `collision_paths` or HACD), with the config's overrides of
/// mass, friction and colour applied. Throws std::runtime_error naming the file on I/O or
/// parse failure, std::invalid_argument on bad values.
ObjectModel MakeObjectModel(const ObjectConfig& config);

/// Loads every mesh in an OBJ/STL/DAE/PLY file into one triangle mesh (metres after `scale`),
/// with per-vertex normals. Throws std::runtime_error naming the file when it cannot be read
/// or holds no triangles.
TriangleMesh LoadTriangleMesh(const std::string& path, double scale = 1.0);

/// Loads each mesh (object/group) in a file as its own part; for user-given convex
/// decompositions (e.g. V-HACD output). Same errors as LoadTriangleMesh.
std::vector<TriangleMesh> LoadTriangleMeshParts(const std::string& path, double scale = 1.0);

/// Decomposes a (possibly concave) mesh into approximately convex parts with Bullet's HACD.
/// `max_parts` bounds the number of parts returned.
std::vector<TriangleMesh> DecomposeConvex(const TriangleMesh& mesh, int max_parts = 16);

}  // namespace vfas::twin
