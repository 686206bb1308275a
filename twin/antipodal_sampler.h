#pragma once

/// @file
/// Antipodal grasp candidates on an object's collision geometry, for the grasp dataset.
///
/// One draw: a point p on the surface of the object's collision parts (area-weighted over the
/// convex hulls physics uses, twin/convex_polytope.h; points inside another part are not on the
/// object's surface and are redrawn) with outward normal n_p; a direction d inside the friction
/// cone around −n_p; the line p + t·d followed through the object (through every part it
/// overlaps) to where it leaves, the opposite contact q with outward normal n_q. The pair is
/// antipodal when −d lies in q's friction cone too (d · n_q >= cos atan μ) and |q − p| is
/// within the stroke. The grasp frame (core/grasp_types.h) then has y along ±d (sign drawn),
/// z (approach) drawn uniformly around y, and its origin (the TCP) `depth` ahead of the
/// contacts' midpoint along z, so the contacts sit on the fingers' pads at z = −depth.
///
/// Candidates are not checked for hand collisions: the labeller (twin/grasp_labeler.h) does.

#include <functional>
#include <random>
#include <vector>

#include <Eigen/Geometry>

#include "twin/convex_polytope.h"
#include "twin/object_model.h"

namespace vfas::twin {

/// Parameters of the sampler. Defaults: the Franka Hand (FACTS.md §3) and μ = 0.5 (a common
/// conservative friction coefficient for antipodal sampling; the twin's finger–object contacts
/// are grippier, about 0.7–1.1).
struct AntipodalSamplerConfig {
  double friction_coefficient = 0.5;  ///< μ: both contacts' friction cones have half angle atan μ
  double min_width_m = 0.002;         ///< |q − p| at least this, m
  double max_width_m = 0.076;         ///< ... and at most this: the 80 mm stroke less 2 mm a side, m
  double min_depth_m = 0.0;           ///< contacts' midpoint at z = −depth in the grasp frame, m:
  double max_depth_m = 0.03;          ///< depth uniform in [min, max] (fingers span z −0.045..0.005)
  int max_attempts_per_grasp = 200;   ///< contact draws per requested grasp before giving up
  /// Grasp frames (approach, depth, y sign) drawn per antipodal contact pair until one is
  /// accepted, when Sample() is given an `accept` test.
  int frames_per_contact_pair = 8;
  int round_segments = 48;            ///< facets around a round part's hull

  /// Throws std::invalid_argument naming the offending field and value.
  void Validate() const;
};

/// One antipodal candidate, in the object frame.
struct AntipodalGrasp {
  Eigen::Isometry3d T_object_grasp = Eigen::Isometry3d::Identity();
  /// The drawn contact p (index 0) and the opposite one q (index 1), m.
  Eigen::Vector3d p_object_contacts[2] = {Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()};
  /// Their outward unit surface normals.
  Eigen::Vector3d n_object_contacts[2] = {Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()};
  double width_m = 0.0;  ///< |q − p|
};

/// Samples antipodal grasps on one object. Immutable after construction; Sample() is const
/// and may run on several threads at once with their own generators.
class AntipodalSampler final {
 public:
  /// Builds the parts' hulls. Throws std::invalid_argument when `config` is invalid or the
  /// model has no collision parts.
  explicit AntipodalSampler(const ObjectModel& model, const AntipodalSamplerConfig& config = {});

  /// Up to `count` candidates drawn with `rng` (fewer only when count ·
  /// max_attempts_per_grasp contact draws found fewer). With `accept`, each antipodal contact
  /// pair gets up to frames_per_contact_pair frames, and the first that `accept` returns true
  /// for is kept (e.g. a hand collision screen; the test sees every frame tried, so it may also
  /// record the ones it turns down). Deterministic for a given generator state (and test).
  /// @pre count >= 0, rng not null
  std::vector<AntipodalGrasp> Sample(int count, std::mt19937_64* rng,
                                     const std::function<bool(const AntipodalGrasp&)>& accept = {}) const;

  /// min over parts of ConvexPolytope::PlaneDistance: negative inside the object, about zero on
  /// its surface, positive outside, m.
  double PlaneDistance(const Eigen::Vector3d& p_object) const;

  const std::vector<ConvexPolytope>& parts() const { return parts_; }
  const AntipodalSamplerConfig& config() const { return config_; }

 private:
  // One contact draw; false when it gave no antipodal pair. Fills the contacts and width.
  bool DrawContacts(std::mt19937_64& rng, AntipodalGrasp* out) const;
  // A grasp frame around the contacts of `grasp`: approach, depth and y sign drawn.
  void DrawFrame(std::mt19937_64& rng, AntipodalGrasp* grasp) const;
  // Where the line p + t d, t >= 0, leaves the object; false when it never enters.
  bool TraceThrough(const Eigen::Vector3d& p, const Eigen::Vector3d& d, double* t_exit,
                    Eigen::Vector3d* n_exit) const;

  AntipodalSamplerConfig config_;
  std::vector<ConvexPolytope> parts_;
  // every part's triangles, for area-weighted draws: (part, triangle) and cumulative area
  std::vector<std::pair<int, int>> triangles_;
  std::vector<double> cumulative_area_m2_;
};

}  // namespace vfas::twin
