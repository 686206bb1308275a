#pragma once

/// @file
/// An analytic antipodal grasp-quality evaluator: the baseline GraspEvaluator until the learned
/// one arrives, and a yardstick for it afterwards.
///
/// Model. Points are the scene crop in the grasp frame (z approach, y closing axis). A wrist
/// camera looks roughly along +z, so what lies behind an observed point (further along +z) is
/// unknown and assumed solid: each point stands for a column reaching +z (the "column model").
/// The fingers close along ∓y from their open inner faces at y = ±a and stop at the first
/// material; they sweep their footprint along +z while approaching.
///
/// With w = finger half-width (x), t = finger thickness, z_tip = finger tip, a = open half-width:
/// - footprint F = {|x| <= w, |y| < a, z <= z_tip}: material the fingers close on. F empty -> Q = 0.
/// - contacts: y_L = max_F y (left finger, +y), y_R = min_F y (right finger, -y).
/// - contact patches: P_L = {p : |x| <= w + m, |y| < a, z <= z_tip, p·v_L >= max(p·v_L) - δ},
///   P_R alike with v_R, the strips of the surface outermost along the wall normals v (below).
///   The first pass takes v = ±y; edge_refinements more passes re-cut the strips along the
///   walls just estimated, so that a tilted edge is not cut short.
/// - wall normals: whether the surface at a contact faces the camera comes from n_s, the PCA
///   normal of the points within r of the patch centroid. A cap facing the camera
///   (|n_s·z| >= c_max) has unseen walls taken perpendicular to it (a box seen from above) and
///   the cap's orientation is n_F, the PCA normal of all of F (the surface between the fingers,
///   well determined); a steep surface (|n_s·z| <= c_min) is a wall or silhouette continuing
///   along z (a can seen from the side); in between the two blend:
///   d = normalize(α n_F + (1 - α) z), α = clamp((|n_s·z| - c_min) / (c_max - c_min), 0, 1),
///   n_F taken with n_F·z >= 0. The edge direction e is the principal axis, in the plane ⊥ d, of
///   the two patches pooled, each about its own centroid (x projected, when they span less than
///   min_edge_length_m); pooling both sides halves the noise variance. The wall normal is v = e × d,
///   turned towards its finger; θ_L = ∠(v_L, +y), θ_R = ∠(v_R, -y).
/// - θ_seg = the angle of centroid(P_L) - centroid(P_R) from ±y in the y-z plane: the contact
///   segment tilted towards the approach (along x, flat pads grip any offset of the contacts).
/// - Q = f_occ · f_anti · f_centre · f_col, each in [0, 1]:
///   f_occ    = min(1, |F| / occupancy_points)                         (material between fingers)
///   f_anti   = exp(-(θ_L² + θ_R² + θ_seg²) / (2 σ_θ²))                  (antipodal contacts)
///   f_centre = exp(-½ [(e_x/σ_x)² + (e_y/σ_y)² + (e_z/σ_z)²])           (centred grasp)
///              e_x = midpoint of the centre_x_quantile and 1 - centre_x_quantile quantiles
///              of x over {|x| <= centre_half_x, |y| < a, z <= z_tip, |z - median_F z| <=
///              centre_z_band} (the object centred across the finger width, measured where the
///              footprint meets it, so that a wall seen edge-on does not pull it),
///              e_y = the mean y of the two patch centroids (centred between the fingers),
///              e_z = the contact_z_quantile of z over P_L ∪ P_R minus
///              contact_z_target_m (the contact starts mid-finger: the outer half, pads
///              included, overlaps the object).
///   f_col    = exp(-W / collision_points_scale)                        (collision penalty)
///              W = Σ min(1, depth / collision_soft_m) over points inside the finger volumes
///              {|x| <= w, a <= |y| <= a + t, z <= z_tip} (a finger and the column it sweeps) or
///              the palm {|x| <= palm_half_x, |y| <= palm_half_y, z <= palm_z_max}; depth = the
///              distance to that volume's nearest side (the larger one for a point in both:
///              HandCollisionDepth in core/grasp_crop.h).
/// The empty-grasp rule (too few closing-region points -> 0.005) belongs to the scoring
/// (core/grasp_scoring.h), not to this evaluator.

#include <numbers>
#include <span>
#include <vector>

#include "core/grasp_crop.h"
#include "core/grasp_evaluator.h"

namespace vfas::core {

/// Parameters of GeometricEvaluator (symbols of the file comment). Not from the paper: chosen
/// for the Panda hand and 2 mm point noise.
struct GeometricEvaluatorConfig {
  PandaHandGeometry hand;               ///< a, w, t, z_tip and the palm (open hand by default)
  double contact_margin_x_m = 0.005;    ///< m: patches reach this far past the finger's width
  double contact_strip_m = 0.008;       ///< δ, m: patch depth from the contact along y
  double normal_radius_m = 0.012;       ///< r, m: neighbourhood of the PCA normal
  int min_normal_points = 6;            ///< fewer neighbours: the normal is not used (α = 0)
  double cap_cos_min = 0.5;             ///< c_min
  double cap_cos_max = 0.85;            ///< c_max
  double min_edge_length_m = 0.004;     ///< m, see the edge direction above
  int edge_refinements = 2;             ///< passes re-cutting the patches along the walls
  double antipodal_sigma_rad = 12.0 * std::numbers::pi / 180.0;  ///< σ_θ
  /// m, x window of e_x: the object's extent across the fingers is measured within it; at
  /// least the finger half-width
  double centre_half_x_m = 0.04;
  double centre_z_band_m = 0.01;        ///< m, e_x uses points within this of F's median z
  double centre_x_quantile = 0.05;      ///< e_x's extent runs between these quantiles of x
  double centre_sigma_x_m = 0.015;      ///< σ_x, m
  double centre_sigma_y_m = 0.015;      ///< σ_y, m
  double centre_sigma_z_m = 0.015;      ///< σ_z, m
  double contact_z_quantile = 0.5;      ///< in [0, 1] (the median: unbiased by point noise)
  double contact_z_target_m = -0.02;    ///< m, the middle of the finger's z range
  int occupancy_points = 10;
  double collision_soft_m = 0.002;      ///< m
  double collision_points_scale = 2.0;  ///< W at which f_col = 1/e

  /// Throws std::invalid_argument naming the offending field and value.
  void Validate() const;
};

/// Q of one crop with the terms it was made of (symbols of the file comment).
struct GeometricQuality {
  double quality = 0.0;      ///< Q
  double occupancy = 0.0;    ///< f_occ
  double antipodal = 0.0;    ///< f_anti
  double centring = 0.0;     ///< f_centre
  double collision = 0.0;    ///< f_col
  int footprint_points = 0;  ///< |F|
  double contact_left_y_m = 0.0;   ///< y_L
  double contact_right_y_m = 0.0;  ///< y_R
  double angle_left_rad = 0.0;     ///< θ_L
  double angle_right_rad = 0.0;    ///< θ_R
  double angle_segment_rad = 0.0;  ///< θ_seg
  Eigen::Vector3d centre_error_m = Eigen::Vector3d::Zero();  ///< (e_x, e_y, e_z)
  double collision_weight = 0.0;   ///< W
};

/// The analytic evaluator described in the file comment.
class GeometricEvaluator final : public GraspEvaluator {
 public:
  /// Throws std::invalid_argument when `config` is invalid.
  explicit GeometricEvaluator(const GeometricEvaluatorConfig& config = {});

  void Evaluate(const CropBatch& crops, std::span<float> out_quality) override;

  /// Q of one crop: the first `num_points` (x, y, z) triples of `points_grasp`, grasp frame, m.
  /// @pre points_grasp.size() >= 3 · num_points
  GeometricQuality EvaluateCrop(std::span<const float> points_grasp, int num_points);

  const GeometricEvaluatorConfig& config() const { return config_; }

 private:
  GeometricEvaluatorConfig config_;
  // workspace, reused across crops
  std::vector<int> near_footprint_;  // points of the widened footprint
  std::vector<float> patch_z_;       // z of the patch points
  std::vector<int> centre_window_;   // points of the centre window
  std::vector<float> footprint_z_;   // z of the footprint's points
  std::vector<float> centre_x_;      // x of the centre window's points near the footprint
};

}  // namespace vfas::core
