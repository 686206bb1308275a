#pragma once

/// @file
/// Grasp scoring with uncertainty (paper §III-C): k noisy copies of every crop, their mean
/// quality q̄ and spread q_sp = max - min, the empty-grasp rule, and the score
///   S_n = q̄_n - k1·T - k2·R - k3·q_sp,
/// T = ‖p_s - p_n‖ (m), R = θ with tr(R_sᵀ R_n) = 1 + 2 cos θ (rad), s the seed, n the candidate.

#include <array>
#include <cstdint>
#include <random>
#include <span>

#include <Eigen/Geometry>

#include "core/grasp_crop.h"

namespace vfas::core {

/// Parameters of the scoring. Defaults: FACTS.md §1 (paper and the authors' release).
struct GraspScoringConfig {
  int noise_copies = 3;                ///< k: noisy copies of each crop
  double noise_stddev_m = 0.002;       ///< per-axis standard deviation of the injected noise, m
  /// Empty-grasp rule: a crop with fewer scene points than this in its closing region gets
  /// quality empty_quality on every copy (and is not sent to the evaluator).
  int empty_min_closing_points = 20;
  double empty_quality = 0.005;
  double k_translation_per_m = 2.0;    ///< k1, 1/m
  double k_rotation_per_rad = 0.1;     ///< k2, 1/rad
  double k_spread = 0.6;               ///< k3

  /// Throws std::invalid_argument naming the offending field and value.
  void Validate() const;
};

/// Rotation angle between two rotations, rad in [0, π]: θ with tr(R_aᵀ R_b) = 1 + 2 cos θ,
/// the acos argument clamped to [-1, 1] (so slightly non-orthonormal input cannot give NaN).
double RotationDistance(const Eigen::Matrix3d& R_a, const Eigen::Matrix3d& R_b);

/// S = quality_mean - k1 · translation_m - k2 · rotation_rad - k3 · quality_spread.
double CalcGraspScore(const GraspScoringConfig& config, double quality_mean,
                      double quality_spread, double translation_m, double rotation_rad);

/// The score of one candidate and its parts.
struct CandidateScore {
  double quality_mean = 0.0;    ///< q̄ over the k copies
  double quality_spread = 0.0;  ///< q_sp = max - min over the k copies
  double translation_m = 0.0;   ///< T
  double rotation_rad = 0.0;    ///< R
  double penalty = 0.0;         ///< the tracker's candidate penalty, already subtracted from score
  double score = 0.0;           ///< S (less any penalty)
  bool empty = false;           ///< the empty-grasp rule applied
};

/// Makes the noisy copies and turns their qualities into scores. Owns its generator and the
/// copy batch (reused across calls; no allocation once it has held the largest batch).
///
/// Noise is N(0, noise_stddev_m²) per axis of every scene point (padding stays zero), drawn by
/// inverse-CDF lookup in a table of 4096 normal quantiles indexed by 12 random bits (five per
/// std::mt19937_64 draw). For the nominal 51 × 1000 points that takes 0.25 ms where
/// std::normal_distribution takes 3.1 ms (measured on the 2-core development machine), most of
/// a Step's budget. The table is normalised to the exact standard deviation; it never yields
/// values beyond ±3.7 σ.
class GraspScorer final {
 public:
  /// Throws std::invalid_argument when `config` is invalid.
  GraspScorer(const GraspScoringConfig& config, std::uint64_t seed);

  /// (crops) -> copies: for every crop that the empty-grasp rule does not catch, in order,
  /// noise_copies noisy copies (copy j of the m-th such crop at index m · k + j), with the
  /// crops' counts and gripper points. The returned batch lives until the next call.
  const CropBatch& MakeNoisyCopies(const CropBatch& crops);

  /// (copy qualities, candidates, seed) -> scores: out[n] for candidate n of `crops` (the batch
  /// given to MakeNoisyCopies), `copy_quality` being the evaluator's Q of the returned copies.
  /// Returns the index of the best score (the first on ties).
  /// @pre copy_quality.size() == copies made; T_base_candidates.size() == out.size() ==
  ///      crops.num_crops >= 1.
  int CalcScores(const CropBatch& crops, std::span<const float> copy_quality,
                 std::span<const Eigen::Isometry3d> T_base_candidates,
                 const Eigen::Isometry3d& T_base_seed, std::span<CandidateScore> out) const;

  /// Whether the empty-grasp rule applies to crop c of `crops`.
  bool IsEmpty(const CropBatch& crops, int c) const {
    return crops.num_closing_points[c] < config_.empty_min_closing_points;
  }

  const GraspScoringConfig& config() const { return config_; }

 private:
  static constexpr int kTableBits = 12;
  GraspScoringConfig config_;
  std::mt19937_64 rng_;
  std::array<float, 1 << kTableBits> noise_table_m_;
  CropBatch copies_;
};

}  // namespace vfas::core
