#include "core/grasp_sampler.h"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>
#include <string>

namespace vfas::core {
namespace {

void Require(bool ok, const std::string& field, double value, const std::string& rule) {
  if (ok) return;
  std::ostringstream s;
  s << "GraspSamplerConfig: " << field << " must be " << rule << ", got " << value;
  throw std::invalid_argument(s.str());
}

}  // namespace

void GraspSamplerConfig::Validate() const {
  Require(nominal_draws >= 1, "nominal_draws", nominal_draws, ">= 1");
  Require(std::isfinite(translation_range_m) && translation_range_m >= 0.0,
          "translation_range_m", translation_range_m, "finite and >= 0");
  Require(std::isfinite(pitch_range_rad) && pitch_range_rad >= 0.0, "pitch_range_rad",
          pitch_range_rad, "finite and >= 0");
  Require(std::isfinite(yaw_range_rad) && yaw_range_rad >= 0.0, "yaw_range_rad", yaw_range_rad,
          "finite and >= 0");
  Require(std::isfinite(roll_range_rad) && roll_range_rad >= 0.0, "roll_range_rad",
          roll_range_rad, "finite and >= 0");
  Require(std::isfinite(fine_draw_fraction) && fine_draw_fraction >= 0.0 && fine_draw_fraction <= 1.0,
          "fine_draw_fraction", fine_draw_fraction, "in [0, 1]");
  Require(std::isfinite(fine_region_scale) && fine_region_scale > 0.0 && fine_region_scale <= 1.0,
          "fine_region_scale", fine_region_scale, "in (0, 1]");
  Require(std::isfinite(growth_factor) && growth_factor >= 1.0, "growth_factor", growth_factor,
          "finite and >= 1");
  Require(std::isfinite(max_scale) && max_scale >= 1.0, "max_scale", max_scale,
          "finite and >= 1");
  Require(std::isfinite(good_score), "good_score", good_score, "finite");
}

int DrawsAtScale(int nominal_draws, double scale) {
  return static_cast<int>(std::lround(nominal_draws * scale));
}

Eigen::Isometry3d PerturbationTransform(const Eigen::Vector3d& p_seed_m, double pitch_rad,
                                        double yaw_rad, double roll_rad) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = (Eigen::AngleAxisd(yaw_rad, Eigen::Vector3d::UnitZ()) *
                Eigen::AngleAxisd(roll_rad, Eigen::Vector3d::UnitY()) *
                Eigen::AngleAxisd(pitch_rad, Eigen::Vector3d::UnitX()))
                   .toRotationMatrix();
  T.translation() = p_seed_m;
  return T;
}

GraspSampler::GraspSampler(const GraspSamplerConfig& config, std::uint64_t seed)
    : config_(config), rng_(seed) {
  config_.Validate();
}

void GraspSampler::Sample(const Eigen::Isometry3d& T_base_seed,
                          std::vector<Eigen::Isometry3d>* T_base_candidates) {
  if (T_base_candidates == nullptr) {
    throw std::invalid_argument("GraspSampler::Sample: T_base_candidates is null");
  }
  T_base_candidates->clear();
  T_base_candidates->reserve(static_cast<std::size_t>(max_candidates()));
  T_base_candidates->push_back(T_base_seed);

  const double t = config_.translation_range_m * scale_;
  const double pitch = config_.pitch_range_rad * scale_;
  const double yaw = config_.yaw_range_rad * scale_;
  const double roll = config_.roll_range_rad * scale_;
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  const int n = num_draws();
  const int n_fine = static_cast<int>(std::lround(n * config_.fine_draw_fraction));
  for (int i = 0; i < n; ++i) {
    // the first n_fine draws come from the fine region
    const double f = i < n_fine ? config_.fine_region_scale : 1.0;
    // draw order is fixed (x, y, z, pitch, yaw[, roll]) so a seed reproduces the candidates
    const double tx = f * t * unit(rng_);
    const double ty = f * t * unit(rng_);
    const double tz = f * t * unit(rng_);
    const double a = f * pitch * unit(rng_);
    const double b = f * yaw * unit(rng_);
    const double c = config_.roll_range_rad > 0.0 ? f * roll * unit(rng_) : 0.0;
    T_base_candidates->push_back(T_base_seed *
                                 PerturbationTransform(Eigen::Vector3d(tx, ty, tz), a, b, c));
  }
}

void GraspSampler::UpdateScale(double best_score) {
  if (best_score >= config_.good_score) {
    scale_ = 1.0;
  } else {
    scale_ = std::min(scale_ * config_.growth_factor, config_.max_scale);
  }
}

}  // namespace vfas::core
