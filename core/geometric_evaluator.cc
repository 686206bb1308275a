#include "core/geometric_evaluator.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <string>

#include <Eigen/Eigenvalues>

namespace vfas::core {
namespace {

void Require(bool ok, const std::string& field, double value, const std::string& rule) {
  if (ok) return;
  std::ostringstream s;
  s << "GeometricEvaluatorConfig: " << field << " must be " << rule << ", got " << value;
  throw std::invalid_argument(s.str());
}

/// Count, sum and sum of outer products of points taken relative to `origin`.
struct Moments {
  Eigen::Vector3d origin = Eigen::Vector3d::Zero();
  int count = 0;
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  Eigen::Matrix3d outer = Eigen::Matrix3d::Zero();

  void Add(const Eigen::Vector3d& p) {
    const Eigen::Vector3d q = p - origin;
    ++count;
    sum += q;
    outer.noalias() += q * q.transpose();
  }
  Eigen::Vector3d Mean() const { return origin + sum / count; }
  Eigen::Matrix3d Covariance() const {
    const Eigen::Vector3d m = sum / count;
    return outer / count - m * m.transpose();
  }
};

/// The q-quantile (the element at rank floor(q · (n - 1))) of a non-empty set; reorders it.
double Quantile(double q, std::vector<float>* values) {
  const auto k = static_cast<std::ptrdiff_t>(std::floor(q * static_cast<double>(values->size() - 1)));
  std::nth_element(values->begin(), values->begin() + k, values->end());
  return (*values)[k];
}

double ClampedAngle(double cosine) { return std::acos(std::clamp(cosine, -1.0, 1.0)); }

/// Unit eigenvector of the smallest (column 0) or largest (column 2) eigenvalue.
Eigen::Vector3d Eigenvector(const Eigen::Matrix3d& covariance, int column, double* eigenvalue) {
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> solver;
  solver.computeDirect(covariance);
  if (eigenvalue != nullptr) *eigenvalue = solver.eigenvalues()(column);
  return solver.eigenvectors().col(column);
}

/// The wall normal at one contact, turned so that its y has the sign `side` (+1 left, -1
/// right); see the file comment of geometric_evaluator.h.
Eigen::Vector3d WallNormal(const Eigen::Matrix3d& edge_covariance, bool has_edge,
                           const Moments& neighbourhood, const Eigen::Vector3d& cap_normal,
                           double side, const GeometricEvaluatorConfig& config) {
  const Eigen::Vector3d z = Eigen::Vector3d::UnitZ();
  Eigen::Vector3d d = z;
  if (neighbourhood.count >= config.min_normal_points) {
    const double steepness = std::abs(Eigenvector(neighbourhood.Covariance(), 0, nullptr).z());
    const double alpha = std::clamp(
        (steepness - config.cap_cos_min) / (config.cap_cos_max - config.cap_cos_min), 0.0, 1.0);
    d = (alpha * cap_normal + (1.0 - alpha) * z).normalized();
  }
  const Eigen::Matrix3d P = Eigen::Matrix3d::Identity() - d * d.transpose();
  Eigen::Vector3d edge = Eigen::Vector3d::UnitX();
  if (has_edge) {
    double variance = 0.0;
    const Eigen::Vector3d principal = Eigenvector(P * edge_covariance * P, 2, &variance);
    if (std::sqrt(12.0 * std::max(variance, 0.0)) >= config.min_edge_length_m) edge = principal;
  }
  edge = P * edge;
  if (edge.norm() < 1e-9) edge = P * Eigen::Vector3d::UnitY().cross(d);
  Eigen::Vector3d v = edge.normalized().cross(d).normalized();
  if (side * v.y() < 0.0) v = -v;
  return v;
}

}  // namespace

void GeometricEvaluatorConfig::Validate() const {
  hand.Validate();
  const auto non_negative = [](double v, const char* name) {
    Require(std::isfinite(v) && v >= 0.0, name, v, "finite and >= 0");
  };
  const auto positive = [](double v, const char* name) {
    Require(std::isfinite(v) && v > 0.0, name, v, "finite and > 0");
  };
  non_negative(contact_margin_x_m, "contact_margin_x_m");
  non_negative(contact_strip_m, "contact_strip_m");
  positive(normal_radius_m, "normal_radius_m");
  Require(min_normal_points >= 3, "min_normal_points", min_normal_points, ">= 3");
  Require(std::isfinite(cap_cos_min) && cap_cos_min >= 0.0 && cap_cos_min < 1.0, "cap_cos_min",
          cap_cos_min, "in [0, 1)");
  Require(std::isfinite(cap_cos_max) && cap_cos_max > cap_cos_min && cap_cos_max <= 1.0,
          "cap_cos_max", cap_cos_max, "in (cap_cos_min, 1]");
  non_negative(min_edge_length_m, "min_edge_length_m");
  Require(edge_refinements >= 0, "edge_refinements", edge_refinements, ">= 0");
  Require(std::isfinite(centre_x_quantile) && centre_x_quantile >= 0.0 &&
              centre_x_quantile <= 0.5,
          "centre_x_quantile", centre_x_quantile, "in [0, 0.5]");
  positive(antipodal_sigma_rad, "antipodal_sigma_rad");
  positive(centre_z_band_m, "centre_z_band_m");
  Require(std::isfinite(centre_half_x_m) && centre_half_x_m >= hand.finger_half_width_x_m,
          "centre_half_x_m", centre_half_x_m, "finite and >= hand.finger_half_width_x_m");
  positive(centre_sigma_x_m, "centre_sigma_x_m");
  positive(centre_sigma_y_m, "centre_sigma_y_m");
  positive(centre_sigma_z_m, "centre_sigma_z_m");
  Require(std::isfinite(contact_z_quantile) && contact_z_quantile >= 0.0 &&
              contact_z_quantile <= 1.0,
          "contact_z_quantile", contact_z_quantile, "in [0, 1]");
  Require(std::isfinite(contact_z_target_m), "contact_z_target_m", contact_z_target_m, "finite");
  Require(occupancy_points >= 1, "occupancy_points", occupancy_points, ">= 1");
  positive(collision_soft_m, "collision_soft_m");
  positive(collision_points_scale, "collision_points_scale");
}

GeometricEvaluator::GeometricEvaluator(const GeometricEvaluatorConfig& config)
    : config_(config) {
  config_.Validate();
}

void GeometricEvaluator::Evaluate(const CropBatch& crops, std::span<float> out_quality) {
  if (out_quality.size() != static_cast<std::size_t>(crops.num_crops)) {
    std::ostringstream s;
    s << "GeometricEvaluator::Evaluate: out_quality has " << out_quality.size()
      << " entries for " << crops.num_crops << " crops";
    throw std::invalid_argument(s.str());
  }
  for (int c = 0; c < crops.num_crops; ++c) {
    out_quality[c] = static_cast<float>(EvaluateCrop(crops.crop(c), crops.num_points[c]).quality);
  }
}

GeometricQuality GeometricEvaluator::EvaluateCrop(std::span<const float> points_grasp,
                                                  int num_points) {
  if (num_points < 0 || points_grasp.size() < static_cast<std::size_t>(num_points) * 3) {
    std::ostringstream s;
    s << "GeometricEvaluator::EvaluateCrop: " << num_points << " points need "
      << 3 * static_cast<long>(num_points) << " floats, got " << points_grasp.size();
    throw std::invalid_argument(s.str());
  }
  const PandaHandGeometry& hand = config_.hand;
  const double a = hand.opening_half_width_m;
  const double w = hand.finger_half_width_x_m, z_tip = hand.finger_z_max_m;
  const double w_patch = w + config_.contact_margin_x_m;
  const auto point = [&](int i) {
    return Eigen::Vector3d(points_grasp[3 * i], points_grasp[3 * i + 1], points_grasp[3 * i + 2]);
  };
  GeometricQuality q;

  // (crop) -> collision weight, footprint contacts, centre window, widened footprint
  double y_left = -std::numeric_limits<double>::infinity();
  double y_right = std::numeric_limits<double>::infinity();
  near_footprint_.clear();
  centre_window_.clear();
  footprint_z_.clear();
  Moments footprint;
  footprint.origin = Eigen::Vector3d(0.0, 0.0, 0.5 * (hand.finger_z_min_m + z_tip));
  for (int i = 0; i < num_points; ++i) {
    const double x = points_grasp[3 * i], y = points_grasp[3 * i + 1], z = points_grasp[3 * i + 2];
    const double ax = std::abs(x), ay = std::abs(y);
    q.collision_weight +=
        std::min(1.0, HandCollisionDepth(hand, x, y, z) / config_.collision_soft_m);
    if (z > z_tip || ay >= a) continue;
    if (ax <= w) {
      ++q.footprint_points;
      footprint.Add(Eigen::Vector3d(x, y, z));
      footprint_z_.push_back(static_cast<float>(z));
      y_left = std::max(y_left, y);
      y_right = std::min(y_right, y);
    }
    if (ax <= w_patch) near_footprint_.push_back(i);
    if (ax <= config_.centre_half_x_m) centre_window_.push_back(i);
  }
  q.collision = std::exp(-q.collision_weight / config_.collision_points_scale);
  if (q.footprint_points == 0) return q;
  q.contact_left_y_m = y_left;
  q.contact_right_y_m = y_right;
  q.occupancy = std::min(1.0, static_cast<double>(q.footprint_points) / config_.occupancy_points);

  // (footprint) -> the orientation of the surface between the fingers
  Eigen::Vector3d cap_normal = Eigen::Vector3d::UnitZ();
  if (footprint.count >= config_.min_normal_points) {
    cap_normal = Eigenvector(footprint.Covariance(), 0, nullptr);
    if (cap_normal.z() < 0.0) cap_normal = -cap_normal;
  }

  // (widened footprint, wall normals) -> contact patches -> wall normals, refined: each pass
  // cuts the patches parallel to the last pass's walls (the first pass cuts along x)
  Eigen::Vector3d v_left = Eigen::Vector3d::UnitY(), v_right = -Eigen::Vector3d::UnitY();
  Moments left, right, near_left, near_right;
  for (int pass = 0; pass <= config_.edge_refinements; ++pass) {
    double out_left = -std::numeric_limits<double>::infinity(), out_right = out_left;
    for (const int i : near_footprint_) {
      out_left = std::max(out_left, point(i).dot(v_left));
      out_right = std::max(out_right, point(i).dot(v_right));
    }
    left = right = Moments{};
    left.origin = right.origin = Eigen::Vector3d(0.0, 0.5 * (y_left + y_right), 0.0);
    patch_z_.clear();
    for (const int i : near_footprint_) {
      const Eigen::Vector3d p = point(i);
      const bool in_left = p.dot(v_left) >= out_left - config_.contact_strip_m;
      const bool in_right = p.dot(v_right) >= out_right - config_.contact_strip_m;
      if (in_left) left.Add(p);
      if (in_right) right.Add(p);
      if (in_left || in_right) patch_z_.push_back(static_cast<float>(p.z()));
    }
    if (pass == 0) {
      // (crop, patch centroids) -> neighbourhoods: does each contact face the camera?
      near_left.origin = left.Mean();
      near_right.origin = right.Mean();
      const double r2 = config_.normal_radius_m * config_.normal_radius_m;
      for (int i = 0; i < num_points; ++i) {
        const Eigen::Vector3d p = point(i);
        if ((p - near_left.origin).squaredNorm() <= r2) near_left.Add(p);
        if ((p - near_right.origin).squaredNorm() <= r2) near_right.Add(p);
      }
    }
    // the edge direction from both patches, each about its own centroid
    const int patch_points = left.count + right.count;
    const Eigen::Matrix3d edge_covariance =
        (left.count * left.Covariance() + right.count * right.Covariance()) / patch_points;
    const bool has_edge = patch_points >= 3;
    v_left = WallNormal(edge_covariance, has_edge, near_left, cap_normal, 1.0, config_);
    v_right = WallNormal(edge_covariance, has_edge, near_right, cap_normal, -1.0, config_);
  }
  const Eigen::Vector3d c_left = left.Mean(), c_right = right.Mean();

  // (wall normals, patch centroids) -> antipodality
  q.angle_left_rad = ClampedAngle(v_left.y());
  q.angle_right_rad = ClampedAngle(-v_right.y());
  // the contact segment's tilt towards the approach axis, in the y-z plane
  const Eigen::Vector2d segment(c_left.y() - c_right.y(), c_left.z() - c_right.z());
  q.angle_segment_rad =
      segment.norm() < 1e-3 ? 0.0 : ClampedAngle(std::abs(segment.x()) / segment.norm());
  const double s2 = config_.antipodal_sigma_rad * config_.antipodal_sigma_rad;
  q.antipodal = std::exp(-(q.angle_left_rad * q.angle_left_rad +
                           q.angle_right_rad * q.angle_right_rad +
                           q.angle_segment_rad * q.angle_segment_rad) /
                         (2.0 * s2));

  // (contacts, centre window, patch depths) -> centring
  // the object's extent across the fingers, at the height the footprint meets it (so that a
  // wall seen edge-on, dense at one end, does not pull the extent)
  const double z_ref = Quantile(0.5, &footprint_z_);
  centre_x_.clear();
  for (const int i : centre_window_) {
    if (std::abs(points_grasp[3 * i + 2] - z_ref) <= config_.centre_z_band_m) {
      centre_x_.push_back(points_grasp[3 * i]);
    }
  }
  const double x_lo = Quantile(config_.centre_x_quantile, &centre_x_);
  const double x_hi = Quantile(1.0 - config_.centre_x_quantile, &centre_x_);
  q.centre_error_m =
      Eigen::Vector3d(0.5 * (x_lo + x_hi), 0.5 * (c_left.y() + c_right.y()),
                      Quantile(config_.contact_z_quantile, &patch_z_) - config_.contact_z_target_m);
  const Eigen::Vector3d sigma(config_.centre_sigma_x_m, config_.centre_sigma_y_m,
                              config_.centre_sigma_z_m);
  q.centring = std::exp(-0.5 * q.centre_error_m.cwiseQuotient(sigma).squaredNorm());

  q.quality = q.occupancy * q.antipodal * q.centring * q.collision;
  return q;
}

}  // namespace vfas::core
