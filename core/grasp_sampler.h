#pragma once

/// @file
/// Grasp sampling around a seed grasp (paper §III-A): N perturbations G_n = G_s · T_perturb of a
/// nominal region, and the adaptive scale that grows the region (and N) by λ per iteration
/// without a good grasp and resets it as soon as one is found.

#include <cstdint>
#include <numbers>
#include <random>
#include <vector>

#include <Eigen/Geometry>

namespace vfas::core {

/// Parameters of the sampler. Defaults: FACTS.md §1 (paper and the authors' release).
struct GraspSamplerConfig {
  /// N at scale 1: perturbed draws per iteration; the seed itself is re-scored in addition.
  int nominal_draws = 16;
  /// Half-range of the uniform translation on each grasp-frame axis at scale 1, m.
  double translation_range_m = 0.02;
  /// Half-range of the uniform rotation about the grasp x axis (pitch) at scale 1, rad.
  double pitch_range_rad = 5.0 * std::numbers::pi / 180.0;
  /// Half-range of the uniform rotation about the grasp z axis (yaw, the approach) at scale 1,
  /// rad.
  double yaw_range_rad = 5.0 * std::numbers::pi / 180.0;
  /// Half-range of the uniform rotation about the closing axis y (roll) at scale 1, rad: 0 in
  /// the paper ("not such an important factor in grasp quality"); when 0 no roll is drawn.
  double roll_range_rad = 0.0;
  /// Fraction of the N draws taken from a smaller, concentric region (fine_region_scale times
  /// the current one), to refine a grasp the coarse draws have already found. 0 is the paper's
  /// single region; see Sample().
  double fine_draw_fraction = 0.25;
  double fine_region_scale = 0.25;  ///< size of the fine region relative to the current one
  double growth_factor = 1.3;  ///< λ: scale multiplier per iteration without a good grasp
  double max_scale = 3.0;      ///< the scale never exceeds this multiple of the nominal region
  /// An iteration whose best score is >= this found a good grasp (the release's 0.7; the
  /// paper's text says 0.5); below it the region grows.
  double good_score = 0.7;

  /// Throws std::invalid_argument naming the offending field and value.
  void Validate() const;
};

/// Number of perturbed draws at region scale `scale`: round(nominal_draws · scale), rounding
/// half away from zero (std::lround). E.g. 16 at scales 1, 1.3, 1.69, 2.197, 2.8561, 3 gives
/// 16, 21, 27, 35, 46, 48.
int DrawsAtScale(int nominal_draws, double scale);

/// The perturbation T_perturb (in the seed's grasp frame) with translation `p_seed_m` and
/// rotation R = Rz(yaw) · Ry(roll) · Rx(pitch): a rotation about the grasp z axis, then about
/// the (rotated) closing axis y, then about the (twice rotated) x axis, i.e. intrinsic z-y'-x''
/// Euler angles. With roll = 0 (the paper's sampling) R(2,0) = 0 exactly, pitch =
/// atan2(R(2,1), R(2,2)) and yaw = atan2(R(1,0), R(0,0)).
Eigen::Isometry3d PerturbationTransform(const Eigen::Vector3d& p_seed_m, double pitch_rad,
                                        double yaw_rad, double roll_rad = 0.0);

/// Draws candidate grasps around a seed and keeps the adaptive region scale. Deterministic for
/// a given seed and call sequence (it owns its std::mt19937_64).
class GraspSampler final {
 public:
  /// Throws std::invalid_argument when `config` is invalid.
  GraspSampler(const GraspSamplerConfig& config, std::uint64_t seed);

  /// (seed grasp) -> candidates: writes T_base_seed itself as candidate 0, then num_draws()
  /// grasps T_base_seed · T_perturb with translations uniform in ±translation_range_m·scale()
  /// per axis, pitch uniform in ±pitch_range_rad·scale(), yaw uniform in ±yaw_range_rad·scale()
  /// and roll uniform in ±roll_range_rad·scale() (see PerturbationTransform). `T_base_candidates` is cleared first; it is reserved for
  /// max_candidates() so repeated calls do not allocate.
  void Sample(const Eigen::Isometry3d& T_base_seed,
              std::vector<Eigen::Isometry3d>* T_base_candidates);

  /// Adapts the region to the best score S of the iteration just scored: below good_score the
  /// scale is multiplied by growth_factor (capped at max_scale), otherwise it returns to 1.
  void UpdateScale(double best_score);

  /// Returns the region to its nominal size.
  void ResetScale() { scale_ = 1.0; }

  double scale() const { return scale_; }
  /// Perturbed draws of the next Sample(): DrawsAtScale(nominal_draws, scale()).
  int num_draws() const { return DrawsAtScale(config_.nominal_draws, scale_); }
  /// Largest number of candidates (seed included) a Sample() can produce.
  int max_candidates() const { return 1 + DrawsAtScale(config_.nominal_draws, config_.max_scale); }
  const GraspSamplerConfig& config() const { return config_; }

 private:
  GraspSamplerConfig config_;
  std::mt19937_64 rng_;
  double scale_ = 1.0;
};

}  // namespace vfas::core
