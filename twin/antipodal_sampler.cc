#include "twin/antipodal_sampler.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <sstream>
#include <stdexcept>
#include <string>

namespace vfas::twin {

namespace {

// A point this far inside another part is not on the object's surface, m.
constexpr double kInsideToleranceM = 1e-4;
// Parts whose intervals along the traced line are this close count as touching, m.
constexpr double kJoinToleranceM = 1e-5;

template <typename T>
void Require(bool ok, const char* field, T value, const char* rule) {
  if (ok) return;
  std::ostringstream s;
  s << "AntipodalSamplerConfig: " << field << " must be " << rule << ", got " << value;
  throw std::invalid_argument(s.str());
}

/// A unit vector orthogonal to unit `v`.
Eigen::Vector3d AnyOrthogonal(const Eigen::Vector3d& v) {
  const Eigen::Vector3d a = std::abs(v.x()) < 0.9 ? Eigen::Vector3d::UnitX() : Eigen::Vector3d::UnitY();
  return v.cross(a).normalized();
}

}  // namespace

void AntipodalSamplerConfig::Validate() const {
  Require(std::isfinite(friction_coefficient) && friction_coefficient > 0.0, "friction_coefficient",
          friction_coefficient, "finite and > 0");
  Require(std::isfinite(min_width_m) && min_width_m >= 0.0, "min_width_m", min_width_m, ">= 0");
  Require(std::isfinite(max_width_m) && max_width_m > min_width_m && max_width_m <= 0.08, "max_width_m",
          max_width_m, "in (min_width_m, 0.08] (the stroke)");
  Require(std::isfinite(min_depth_m) && min_depth_m >= -0.005, "min_depth_m", min_depth_m,
          ">= -0.005 (the finger tips)");
  Require(std::isfinite(max_depth_m) && max_depth_m >= min_depth_m && max_depth_m <= 0.045, "max_depth_m",
          max_depth_m, "in [min_depth_m, 0.045] (the finger base)");
  Require(max_attempts_per_grasp >= 1, "max_attempts_per_grasp", max_attempts_per_grasp, ">= 1");
  Require(round_segments >= 8, "round_segments", round_segments, ">= 8");
  Require(frames_per_contact_pair >= 1, "frames_per_contact_pair", frames_per_contact_pair, ">= 1");
}

AntipodalSampler::AntipodalSampler(const ObjectModel& model, const AntipodalSamplerConfig& config)
    : config_(config) {
  config_.Validate();
  if (model.collision.empty()) {
    throw std::invalid_argument("AntipodalSampler: object '" + model.name + "' has no collision parts");
  }
  double total = 0.0;
  for (const Shape& shape : model.collision) {
    parts_.push_back(PartHull(shape, config_.round_segments));
    const ConvexPolytope& part = parts_.back();
    for (std::size_t t = 0; t < part.mesh.num_triangles(); ++t) {
      const Eigen::Vector3d a = part.mesh.vertices[part.mesh.indices[3 * t]].cast<double>();
      const Eigen::Vector3d b = part.mesh.vertices[part.mesh.indices[3 * t + 1]].cast<double>();
      const Eigen::Vector3d c = part.mesh.vertices[part.mesh.indices[3 * t + 2]].cast<double>();
      total += 0.5 * (b - a).cross(c - a).norm();
      triangles_.emplace_back(static_cast<int>(parts_.size()) - 1, static_cast<int>(t));
      cumulative_area_m2_.push_back(total);
    }
  }
}

double AntipodalSampler::PlaneDistance(const Eigen::Vector3d& p_object) const {
  double d = std::numeric_limits<double>::infinity();
  for (const ConvexPolytope& part : parts_) d = std::min(d, part.PlaneDistance(p_object));
  return d;
}

bool AntipodalSampler::TraceThrough(const Eigen::Vector3d& p, const Eigen::Vector3d& d, double* t_exit,
                                    Eigen::Vector3d* n_exit) const {
  // (line) -> the parts' intervals; their union's connected piece from t = 0 ends where the
  // line leaves the object
  double end = 0.0;
  Eigen::Vector3d normal = Eigen::Vector3d::Zero();
  bool entered = false;
  for (bool grew = true; grew;) {
    grew = false;
    for (const ConvexPolytope& part : parts_) {
      double t0 = 0.0, t1 = 0.0;
      int plane = -1;
      if (!part.ClipLine(p, d, &t0, &t1, &plane)) continue;
      if (t0 <= end + kJoinToleranceM && t1 > end + kJoinToleranceM) {
        end = t1;
        normal = part.plane_normals[static_cast<std::size_t>(plane)];
        entered = true;
        grew = true;
      }
    }
  }
  *t_exit = end;
  *n_exit = normal;
  return entered;
}

bool AntipodalSampler::DrawContacts(std::mt19937_64& rng, AntipodalGrasp* out) const {
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  // (area) -> a surface point of one part, with its face's outward normal
  const double pick = unit(rng) * cumulative_area_m2_.back();
  const auto it = std::upper_bound(cumulative_area_m2_.begin(), cumulative_area_m2_.end(), pick);
  const auto index = static_cast<std::size_t>(
      std::min<std::ptrdiff_t>(it - cumulative_area_m2_.begin(), static_cast<std::ptrdiff_t>(triangles_.size()) - 1));
  const auto [part_index, triangle] = triangles_[index];
  const ConvexPolytope& part = parts_[static_cast<std::size_t>(part_index)];
  const std::uint32_t* tri = &part.mesh.indices[3 * static_cast<std::size_t>(triangle)];
  double u = unit(rng), v = unit(rng);
  if (u + v > 1.0) {
    u = 1.0 - u;
    v = 1.0 - v;
  }
  const Eigen::Vector3d a = part.mesh.vertices[tri[0]].cast<double>();
  const Eigen::Vector3d p = a + u * (part.mesh.vertices[tri[1]].cast<double>() - a) +
                            v * (part.mesh.vertices[tri[2]].cast<double>() - a);
  const Eigen::Vector3d n_p =
      part.plane_normals[static_cast<std::size_t>(part.triangle_planes[static_cast<std::size_t>(triangle)])];
  for (std::size_t j = 0; j < parts_.size(); ++j) {
    if (static_cast<int>(j) != part_index && parts_[j].PlaneDistance(p) < -kInsideToleranceM) return false;
  }

  // (p, n_p) -> a direction d in p's friction cone (uniform over the cone's solid angle)
  const double cos_cone = 1.0 / std::sqrt(1.0 + config_.friction_coefficient * config_.friction_coefficient);
  const double cos_theta = 1.0 - unit(rng) * (1.0 - cos_cone);
  const double sin_theta = std::sqrt(std::max(0.0, 1.0 - cos_theta * cos_theta));
  const double phi = 2.0 * std::numbers::pi * unit(rng);
  const Eigen::Vector3d e1 = AnyOrthogonal(n_p), e2 = n_p.cross(e1);
  const Eigen::Vector3d d =
      (-cos_theta * n_p + sin_theta * (std::cos(phi) * e1 + std::sin(phi) * e2)).normalized();

  // (p, d) -> the opposite contact q, antipodal within both cones and the stroke
  double width = 0.0;
  Eigen::Vector3d n_q;
  if (!TraceThrough(p, d, &width, &n_q)) return false;
  if (width < config_.min_width_m || width > config_.max_width_m) return false;
  if (d.dot(n_q) < cos_cone) return false;
  out->p_object_contacts[0] = p;
  out->p_object_contacts[1] = p + width * d;
  out->n_object_contacts[0] = n_p;
  out->n_object_contacts[1] = n_q;
  out->width_m = width;
  return true;
}

void AntipodalSampler::DrawFrame(std::mt19937_64& rng, AntipodalGrasp* grasp) const {
  // (p, q) -> the grasp frame: y along the pair, z around it, origin ahead of the midpoint
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  const Eigen::Vector3d& p = grasp->p_object_contacts[0];
  const Eigen::Vector3d& q = grasp->p_object_contacts[1];
  const Eigen::Vector3d d = (q - p).normalized();
  const Eigen::Vector3d y = unit(rng) < 0.5 ? d : Eigen::Vector3d(-d);
  const Eigen::Vector3d b1 = AnyOrthogonal(y), b2 = y.cross(b1);
  const double approach = 2.0 * std::numbers::pi * unit(rng);
  const Eigen::Vector3d z = std::cos(approach) * b1 + std::sin(approach) * b2;
  const double depth = config_.min_depth_m + unit(rng) * (config_.max_depth_m - config_.min_depth_m);
  grasp->T_object_grasp.linear().col(0) = y.cross(z);
  grasp->T_object_grasp.linear().col(1) = y;
  grasp->T_object_grasp.linear().col(2) = z;
  grasp->T_object_grasp.translation() = 0.5 * (p + q) + depth * z;
}

std::vector<AntipodalGrasp> AntipodalSampler::Sample(
    int count, std::mt19937_64* rng, const std::function<bool(const AntipodalGrasp&)>& accept) const {
  if (count < 0) throw std::invalid_argument("AntipodalSampler::Sample: count must be >= 0, got " + std::to_string(count));
  if (rng == nullptr) throw std::invalid_argument("AntipodalSampler::Sample: rng is null");
  std::vector<AntipodalGrasp> grasps;
  grasps.reserve(static_cast<std::size_t>(count));
  const long max_draws = static_cast<long>(count) * config_.max_attempts_per_grasp;
  const int frames = accept ? config_.frames_per_contact_pair : 1;
  AntipodalGrasp grasp;
  for (long draw = 0; draw < max_draws && static_cast<int>(grasps.size()) < count; ++draw) {
    if (!DrawContacts(*rng, &grasp)) continue;
    for (int f = 0; f < frames; ++f) {
      DrawFrame(*rng, &grasp);
      if (!accept || accept(grasp)) {
        grasps.push_back(grasp);
        break;
      }
    }
  }
  return grasps;
}

}  // namespace vfas::twin
