#include "core/grasp_scoring.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

namespace vfas::core {
namespace {

void Require(bool ok, const std::string& field, double value, const std::string& rule) {
  if (ok) return;
  std::ostringstream s;
  s << "GraspScoringConfig: " << field << " must be " << rule << ", got " << value;
  throw std::invalid_argument(s.str());
}

double NormalCdf(double x) { return 0.5 * std::erfc(-x / std::numbers::sqrt2); }

/// x with Φ(x) = p for the standard normal CDF Φ, by Newton's method from `start` (quadratic
/// convergence when started near the root, as from the previous entry of an increasing table).
double NormalQuantile(double p, double start) {
  double x = start;
  for (int i = 0; i < 8; ++i) {
    const double density = std::exp(-0.5 * x * x) / std::sqrt(2.0 * std::numbers::pi);
    x -= (NormalCdf(x) - p) / density;
  }
  return x;
}

}  // namespace

void GraspScoringConfig::Validate() const {
  Require(noise_copies >= 1, "noise_copies", noise_copies, ">= 1");
  Require(std::isfinite(noise_stddev_m) && noise_stddev_m >= 0.0, "noise_stddev_m",
          noise_stddev_m, "finite and >= 0");
  Require(empty_min_closing_points >= 0, "empty_min_closing_points", empty_min_closing_points,
          ">= 0");
  Require(std::isfinite(empty_quality), "empty_quality", empty_quality, "finite");
  Require(std::isfinite(k_translation_per_m), "k_translation_per_m", k_translation_per_m,
          "finite");
  Require(std::isfinite(k_rotation_per_rad), "k_rotation_per_rad", k_rotation_per_rad, "finite");
  Require(std::isfinite(k_spread), "k_spread", k_spread, "finite");
}

double RotationDistance(const Eigen::Matrix3d& R_a, const Eigen::Matrix3d& R_b) {
  // tr(R_aᵀ R_b) without forming the product
  const double trace = R_a.cwiseProduct(R_b).sum();
  return std::acos(std::clamp(0.5 * (trace - 1.0), -1.0, 1.0));
}

double CalcGraspScore(const GraspScoringConfig& config, double quality_mean,
                      double quality_spread, double translation_m, double rotation_rad) {
  return quality_mean - config.k_translation_per_m * translation_m -
         config.k_rotation_per_rad * rotation_rad - config.k_spread * quality_spread;
}

GraspScorer::GraspScorer(const GraspScoringConfig& config, std::uint64_t seed)
    : config_(config), rng_(seed) {
  config_.Validate();
  // quantiles at the bin centres, then normalised to unit variance
  const int n = static_cast<int>(noise_table_m_.size());
  std::vector<double> quantiles(n);
  double sum_sq = 0.0;
  // the lowest quantile (~ -3.7) from a start below it, each next one from its predecessor
  double start = -3.5;
  for (int i = 0; i < n; ++i) {
    quantiles[i] = start = NormalQuantile((i + 0.5) / n, start);
    sum_sq += quantiles[i] * quantiles[i];
  }
  const double scale = config_.noise_stddev_m / std::sqrt(sum_sq / n);
  for (int i = 0; i < n; ++i) noise_table_m_[i] = static_cast<float>(scale * quantiles[i]);
}

const CropBatch& GraspScorer::MakeNoisyCopies(const CropBatch& crops) {
  const int k = config_.noise_copies;
  int kept = 0;
  for (int c = 0; c < crops.num_crops; ++c) kept += IsEmpty(crops, c) ? 0 : 1;
  copies_.Resize(kept * k, crops.points_per_crop);
  copies_.gripper_points_grasp.assign(crops.gripper_points_grasp.begin(),
                                      crops.gripper_points_grasp.end());
  constexpr std::uint64_t kMask = (std::uint64_t{1} << kTableBits) - 1;
  constexpr int kPerDraw = 64 / kTableBits;
  std::uint64_t bits = 0;
  int bits_left = 0;
  int dst_index = 0;
  for (int c = 0; c < crops.num_crops; ++c) {
    if (IsEmpty(crops, c)) continue;
    const std::span<const float> src = crops.crop(c);
    const int floats = 3 * crops.num_points[c];
    for (int j = 0; j < k; ++j, ++dst_index) {
      float* dst = copies_.mutable_crop(dst_index).data();
      for (int f = 0; f < floats; ++f) {
        if (bits_left == 0) {
          bits = rng_();
          bits_left = kPerDraw;
        }
        dst[f] = src[f] + noise_table_m_[bits & kMask];
        bits >>= kTableBits;
        --bits_left;
      }
      std::fill(dst + floats, dst + 3 * crops.points_per_crop, 0.f);
      copies_.num_points[dst_index] = crops.num_points[c];
      copies_.num_closing_points[dst_index] = crops.num_closing_points[c];
    }
  }
  return copies_;
}

int GraspScorer::CalcScores(const CropBatch& crops, std::span<const float> copy_quality,
                            std::span<const Eigen::Isometry3d> T_base_candidates,
                            const Eigen::Isometry3d& T_base_seed,
                            std::span<CandidateScore> out) const {
  const std::size_t n = static_cast<std::size_t>(crops.num_crops);
  if (n == 0 || T_base_candidates.size() != n || out.size() != n) {
    std::ostringstream s;
    s << "GraspScorer::CalcScores: " << crops.num_crops << " crops, "
      << T_base_candidates.size() << " candidates and " << out.size()
      << " outputs must be equal and >= 1";
    throw std::invalid_argument(s.str());
  }
  const int k = config_.noise_copies;
  int kept = 0;
  for (int c = 0; c < crops.num_crops; ++c) kept += IsEmpty(crops, c) ? 0 : 1;
  if (copy_quality.size() != static_cast<std::size_t>(kept) * k) {
    std::ostringstream s;
    s << "GraspScorer::CalcScores: " << copy_quality.size() << " copy qualities for " << kept
      << " non-empty crops x " << k << " copies";
    throw std::invalid_argument(s.str());
  }
  int best = 0;
  int copy = 0;
  for (int c = 0; c < crops.num_crops; ++c) {
    CandidateScore& s = out[c];
    s.empty = IsEmpty(crops, c);
    if (s.empty) {
      s.quality_mean = config_.empty_quality;
      s.quality_spread = 0.0;
    } else {
      const std::span<const float> q = copy_quality.subspan(static_cast<std::size_t>(copy), k);
      copy += k;
      double sum = 0.0;
      float lo = q[0], hi = q[0];
      for (const float v : q) {
        sum += v;
        lo = std::min(lo, v);
        hi = std::max(hi, v);
      }
      s.quality_mean = sum / k;
      s.quality_spread = static_cast<double>(hi) - lo;
    }
    s.translation_m = (T_base_seed.translation() - T_base_candidates[c].translation()).norm();
    s.rotation_rad = RotationDistance(T_base_seed.linear(), T_base_candidates[c].linear());
    s.score = CalcGraspScore(config_, s.quality_mean, s.quality_spread, s.translation_m,
                             s.rotation_rad);
    if (s.score > out[best].score) best = c;
  }
  return best;
}

}  // namespace vfas::core
