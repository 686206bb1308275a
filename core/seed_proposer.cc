#include "core/seed_proposer.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <numbers>
#include <numeric>
#include <sstream>
#include <stdexcept>
#include <string>

#include <Eigen/Eigenvalues>

#include "core/vfas_tracker.h"

namespace vfas::core {
namespace {

using Clock = std::chrono::steady_clock;

double MillisecondsSince(Clock::time_point start) {
  return std::chrono::duration<double, std::milli>(Clock::now() - start).count();
}

constexpr double kDeg = std::numbers::pi / 180.0;
/// A top-down approach closer than this to the one against the normal adds nothing, degrees.
constexpr double kDistinctApproachDeg = 10.0;
// The thin-wall rule: a wall must end within this distance past the fingers' base, m.
constexpr double kRimReachM = 0.02;

void Require(bool ok, const std::string& field, double value, const std::string& rule) {
  if (ok) return;
  std::ostringstream s;
  s << "SeedProposerConfig: " << field << " must be " << rule << ", got " << value;
  throw std::invalid_argument(s.str());
}

const SeedProposerConfig& Validated(const SeedProposerConfig& config) {
  config.Validate();
  return config;
}

bool ValidDepth(float z) { return z > 0.f && z < std::numeric_limits<float>::infinity(); }

/// The grasp frame with approach `z` and closing axis `y` (both unit, perpendicular) at `p`.
Eigen::Isometry3d GraspFrame(const Eigen::Vector3d& p, const Eigen::Vector3d& y,
                             const Eigen::Vector3d& z) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear().col(0) = y.cross(z);
  T.linear().col(1) = y;
  T.linear().col(2) = z;
  T.translation() = p;
  return T;
}

}  // namespace

void SeedProposerConfig::Validate() const {
  Require(num_points >= 1, "num_points", num_points, ">= 1");
  Require(num_rotations >= 1, "num_rotations", num_rotations, ">= 1");
  Require(!depths_m.empty(), "depths_m (count)", 0, "non-empty");
  for (double d : depths_m) Require(std::isfinite(d) && std::abs(d) <= 0.1, "depths_m", d, "finite, |d| <= 0.1");
  Require(max_approach_tilt_deg > 0.0 && max_approach_tilt_deg <= 180.0, "max_approach_tilt_deg",
          max_approach_tilt_deg, "in (0, 180]");
  Require(normal_window_px >= 1 && normal_window_px <= 20, "normal_window_px", normal_window_px, "in [1, 20]");
  Require(std::isfinite(normal_max_depth_step_m) && normal_max_depth_step_m > 0.0,
          "normal_max_depth_step_m", normal_max_depth_step_m, "finite and > 0");
  Require(min_normal_points >= 3, "min_normal_points", min_normal_points, ">= 3");
  Require(antipodal_cone_deg > 0.0 && antipodal_cone_deg <= 90.0, "antipodal_cone_deg",
          antipodal_cone_deg, "in (0, 90]");
  Require(std::isfinite(opening_margin_m) && opening_margin_m >= 0.0 &&
              opening_margin_m < hand.opening_half_width_m,
          "opening_margin_m", opening_margin_m, ">= 0 and below the opening half-width");
  Require(min_side_points >= 1, "min_side_points", min_side_points, ">= 1");
  Require(std::isfinite(thin_wall_max_m) && thin_wall_max_m >= 0.0 &&
              thin_wall_max_m < hand.opening_half_width_m,
          "thin_wall_max_m", thin_wall_max_m, ">= 0 and below the opening half-width");
  Require(std::isfinite(hand_collision_depth_m) && hand_collision_depth_m >= 0.0, "hand_collision_depth_m",
          hand_collision_depth_m, "finite and >= 0");
  Require(max_scene_points >= 1, "max_scene_points", max_scene_points, ">= 1");
  Require(batch_crops >= 1, "batch_crops", batch_crops, ">= 1");
  Require(max_feasibility_checks >= 1, "max_feasibility_checks", max_feasibility_checks, ">= 1");
  Require(feasibility_weight >= 0.0 && feasibility_weight <= 1.0, "feasibility_weight",
          feasibility_weight, "in [0, 1]");
  Require(gripper_points >= 0, "gripper_points", gripper_points, ">= 0");
  crop.Validate();
  hand.Validate();
}

SeedProposer::SeedProposer(const SeedProposerConfig& config, GraspEvaluator& evaluator)
    : config_(Validated(config)), evaluator_(&evaluator), cropper_(config.crop), rng_(config.seed) {
  crops_.gripper_points_grasp = PandaGripperSurfacePoints(config_.gripper_points, config_.hand);
}

SeedProposal SeedProposer::Propose(const RgbdFrame& frame, const cv::Mat& target_mask,
                                   const GraspFeasibility& feasibility) {
  if (frame.depth.empty() || frame.depth.type() != CV_32FC1) {
    throw std::invalid_argument("SeedProposer::Propose: the frame needs a CV_32FC1 depth image");
  }
  frame.intrinsics.Validate();
  if (frame.depth.cols != frame.intrinsics.width || frame.depth.rows != frame.intrinsics.height) {
    throw std::invalid_argument("SeedProposer::Propose: depth is " + std::to_string(frame.depth.cols) + " x " +
                                std::to_string(frame.depth.rows) + " but the intrinsics say " +
                                std::to_string(frame.intrinsics.width) + " x " +
                                std::to_string(frame.intrinsics.height));
  }
  if (target_mask.type() != CV_8UC1 || target_mask.size() != frame.depth.size()) {
    throw std::invalid_argument("SeedProposer::Propose: the target mask must be CV_8UC1 of the depth's size");
  }
  if (!frame.T_base_camera.matrix().allFinite()) {
    throw std::invalid_argument("SeedProposer::Propose: T_base_camera is not finite");
  }
  const Clock::time_point start = Clock::now();
  SeedProposal out;

  // (frame, mask) -> surface points with normals -> antipodal candidates
  ExtractTarget(frame, target_mask, &out);
  SampleCandidates(&out);
  out.sample_ms = MillisecondsSince(start);
  if (candidates_.empty()) {
    out.total_ms = MillisecondsSince(start);
    return out;
  }

  // (scene, candidates) -> Q
  Clock::time_point stage = Clock::now();
  Evaluate(frame, &out);
  out.evaluate_ms = MillisecondsSince(stage);

  // (best Q first) -> feasibility -> rank
  stage = Clock::now();
  std::vector<int> order(candidates_.size());
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return quality_[a] > quality_[b]; });
  const double w = config_.feasibility_weight;
  const Eigen::Isometry3d flip(Eigen::AngleAxisd(std::numbers::pi, Eigen::Vector3d::UnitZ()));
  for (int k = 0; k < static_cast<int>(order.size()) && k < config_.max_feasibility_checks; ++k) {
    const int c = order[k];
    if (!(quality_[c] > 0.f)) break;
    ProposedGrasp g;
    g.T_base_grasp = candidates_[c];
    g.quality = quality_[c];
    if (feasibility) {
      const Eigen::Isometry3d twin = candidates_[c] * flip;
      const std::optional<double> f = feasibility(candidates_[c]);
      const std::optional<double> f_twin = feasibility(twin);
      out.num_feasibility_checks += 2;
      if (!f && !f_twin) continue;
      if (!f || (f_twin && *f_twin > *f)) {
        g.T_base_grasp = twin;
        g.feasibility = std::clamp(*f_twin, 0.0, 1.0);
      } else {
        g.feasibility = std::clamp(*f, 0.0, 1.0);
      }
    }
    g.rank = g.quality * ((1.0 - w) + w * g.feasibility);
    out.ranked.push_back(g);
  }
  std::stable_sort(out.ranked.begin(), out.ranked.end(),
                   [](const ProposedGrasp& a, const ProposedGrasp& b) { return a.rank > b.rank; });
  out.feasibility_ms = MillisecondsSince(stage);
  if (!out.ranked.empty()) {
    out.found = true;
    out.best = out.ranked.front();
  }
  out.total_ms = MillisecondsSince(start);
  return out;
}

void SeedProposer::ExtractTarget(const RgbdFrame& frame, const cv::Mat& target_mask, SeedProposal* out) {
  target_points_.clear();
  const CameraIntrinsics& k = frame.intrinsics;
  const auto point_camera = [&](int u, int v, float z) {
    return Eigen::Vector3d((u - k.cx) * z / k.fx, (v - k.cy) * z / k.fy, z);
  };
  const Eigen::Matrix3d R = frame.T_base_camera.linear();
  const int r = config_.normal_window_px;
  const float step = static_cast<float>(config_.normal_max_depth_step_m);
  for (int v = 0; v < frame.depth.rows; ++v) {
    const std::uint8_t* mask_row = target_mask.ptr<std::uint8_t>(v);
    const float* depth_row = frame.depth.ptr<float>(v);
    for (int u = 0; u < frame.depth.cols; ++u) {
      if (mask_row[u] == 0 || !ValidDepth(depth_row[u])) continue;
      ++out->num_target_pixels;
      // the pixel's target neighbours at a similar depth -> PCA normal
      const float z0 = depth_row[u];
      Eigen::Vector3d sum = Eigen::Vector3d::Zero();
      Eigen::Matrix3d sum_sq = Eigen::Matrix3d::Zero();
      int count = 0;
      for (int dv = -r; dv <= r; ++dv) {
        const int vv = v + dv;
        if (vv < 0 || vv >= frame.depth.rows) continue;
        const std::uint8_t* mrow = target_mask.ptr<std::uint8_t>(vv);
        const float* drow = frame.depth.ptr<float>(vv);
        for (int du = -r; du <= r; ++du) {
          const int uu = u + du;
          if (uu < 0 || uu >= frame.depth.cols || mrow[uu] == 0) continue;
          const float z = drow[uu];
          if (!ValidDepth(z) || std::abs(z - z0) > step) continue;
          const Eigen::Vector3d p = point_camera(uu, vv, z);
          sum += p;
          sum_sq += p * p.transpose();
          ++count;
        }
      }
      if (count < config_.min_normal_points) continue;
      const Eigen::Vector3d mean = sum / count;
      const Eigen::Matrix3d covariance = sum_sq / count - mean * mean.transpose();
      const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eigen(covariance);
      Eigen::Vector3d n = eigen.eigenvectors().col(0);
      const Eigen::Vector3d p = point_camera(u, v, z0);
      if (n.dot(-p) < 0.0) n = -n;  // towards the camera
      target_points_.push_back({frame.T_base_camera * p, (R * n).normalized()});
    }
  }
  out->num_normals = static_cast<int>(target_points_.size());
}

bool SeedProposer::IsAntipodal(const Eigen::Isometry3d& T_base_grasp, bool one_sided) const {
  const PandaHandGeometry& h = config_.hand;
  const Eigen::Isometry3d T_grasp_base = T_base_grasp.inverse();
  const Eigen::Matrix3d R_grasp_base = T_grasp_base.linear();
  // the target between the fingers: the slab they sweep, inside the opening less the margin
  const double inside_y = h.opening_half_width_m - config_.opening_margin_m;
  const auto in_slab = [&](const Eigen::Vector3d& q) {
    return std::abs(q.x()) <= h.finger_half_width_x_m && q.z() >= h.finger_z_min_m && q.z() <= h.finger_z_max_m &&
           std::abs(q.y()) < inside_y;
  };
  double y_left = -std::numeric_limits<double>::infinity();
  double y_right = std::numeric_limits<double>::infinity();
  int left = 0, right = 0, in_hand = 0;
  for (const SurfacePoint& s : target_points_) {
    const Eigen::Vector3d q = T_grasp_base * s.p_base;
    if (config_.hand_collision_depth_m > 0.0 &&
        HandCollisionDepth(h, q.x(), q.y(), q.z()) > config_.hand_collision_depth_m &&
        ++in_hand >= config_.min_side_points) {
      return false;  // the hand would arrive inside the target
    }
    if (!in_slab(q)) continue;
    if (q.y() >= 0.0) ++left; else ++right;
    y_left = std::max(y_left, q.y());
    y_right = std::min(y_right, q.y());
  }
  const double cos_cone = std::cos(config_.antipodal_cone_deg * kDeg);
  if (left < config_.min_side_points || right < config_.min_side_points) {
    // the thin-wall rule: a wall seen from one side, its points a band along the closing axis
    // whose mean normal (not a cap's) lies within the cone of it, either way
    if (!one_sided || config_.thin_wall_max_m <= 0.0 || left + right < 2 * config_.min_side_points) return false;
    // the band between the 10th and 90th percentiles (the depth noise spreads the rest)
    std::vector<double> ys;
    Eigen::Vector3d n = Eigen::Vector3d::Zero();
    for (const SurfacePoint& s : target_points_) {
      const Eigen::Vector3d q = T_grasp_base * s.p_base;
      if (!in_slab(q)) continue;
      ys.push_back(q.y());
      n += R_grasp_base * s.n_base;
    }
    const auto quantile = [&ys](double f) {
      const auto it = ys.begin() + static_cast<std::ptrdiff_t>(f * static_cast<double>(ys.size() - 1));
      std::nth_element(ys.begin(), it, ys.end());
      return *it;
    };
    const double y_low = quantile(0.1), y_high = quantile(0.9);
    if (y_high - y_low > config_.thin_wall_max_m) return false;
    // a rim within the fingers' reach: the wall must not go on past their base (the palm's way)
    int beyond = 0;
    for (const SurfacePoint& s : target_points_) {
      const Eigen::Vector3d q = T_grasp_base * s.p_base;
      if (std::abs(q.x()) <= h.finger_half_width_x_m && q.z() < h.finger_z_min_m &&
          q.z() >= h.finger_z_min_m - kRimReachM && q.y() >= y_low && q.y() <= y_high) {
        ++beyond;
      }
    }
    if (beyond >= config_.min_side_points) return false;
    if (n.norm() < 1e-9) return false;
    n.normalize();
    const Eigen::Vector2d n_xy(n.x(), n.y());
    return n_xy.norm() > 0.5 && std::abs(n_xy.y()) / n_xy.norm() >= cos_cone;
  }
  // the outermost strip of each side: its mean normal, projected on the closing plane, must lie
  // within the cone about the outward closing direction (a normal facing the approach is a cap
  // whose unseen wall runs along z: accepted). Material the fingers would hit is the
  // evaluator's to judge.
  constexpr double kStripM = 0.004;
  Eigen::Vector3d n_left = Eigen::Vector3d::Zero(), n_right = Eigen::Vector3d::Zero();
  for (const SurfacePoint& s : target_points_) {
    const Eigen::Vector3d q = T_grasp_base * s.p_base;
    if (!in_slab(q)) continue;
    if (q.y() >= y_left - kStripM) n_left += R_grasp_base * s.n_base;
    if (q.y() <= y_right + kStripM) n_right += R_grasp_base * s.n_base;
  }
  const auto within_cone = [cos_cone](Eigen::Vector3d n, double outward_sign) {
    if (n.norm() < 1e-9) return false;
    n.normalize();
    const Eigen::Vector2d n_xy(n.x(), n.y());
    if (n_xy.norm() <= 0.5) return true;  // a cap facing the approach
    return outward_sign * n_xy.y() / n_xy.norm() >= cos_cone;
  };
  return within_cone(n_left, 1.0) && within_cone(n_right, -1.0);
}

void SeedProposer::SampleCandidates(SeedProposal* out) {
  candidates_.clear();
  if (target_points_.empty()) return;
  const double cos_tilt = std::cos(config_.max_approach_tilt_deg * kDeg);
  std::uniform_int_distribution<std::size_t> pick(0, target_points_.size() - 1);
  const Eigen::Vector3d down = -Eigen::Vector3d::UnitZ();
  const double cos_distinct = std::cos(kDistinctApproachDeg * kDeg);
  for (int i = 0; i < config_.num_points; ++i) {
    const SurfacePoint& s = target_points_[pick(rng_)];
    // approaches: against the normal; and straight down, unless that is nearly the same
    Eigen::Vector3d approaches[2];
    int num_approaches = 0;
    const Eigen::Vector3d against = -s.n_base;
    if (against.dot(down) >= cos_tilt - 1e-12) approaches[num_approaches++] = against;
    if (config_.top_down && against.dot(down) < cos_distinct) approaches[num_approaches++] = down;
    for (int a = 0; a < num_approaches; ++a) {
      const Eigen::Vector3d& z = approaches[a];
      // a tangent reference, then the closing axis at num_rotations angles over [0, π); from
      // above, also the axis along the normal's part across the approach, the one that
      // straddles a wall (the thin-wall rule needs it within the cone)
      Eigen::Vector3d t0 = z.cross(Eigen::Vector3d::UnitX());
      if (t0.norm() < 1e-3) t0 = z.cross(Eigen::Vector3d::UnitY());
      t0.normalize();
      const Eigen::Vector3d t1 = z.cross(t0);
      const bool from_above = z.dot(down) >= cos_distinct;
      const Eigen::Vector3d n_across = s.n_base - s.n_base.dot(z) * z;
      const bool across_wall = from_above && config_.thin_wall_max_m > 0.0 && n_across.norm() > 0.5;
      for (int k = 0; k < config_.num_rotations + (across_wall ? 1 : 0); ++k) {
        const double theta = std::numbers::pi * k / config_.num_rotations;
        const Eigen::Vector3d y = k < config_.num_rotations
                                      ? Eigen::Vector3d(std::cos(theta) * t0 + std::sin(theta) * t1)
                                      : Eigen::Vector3d(n_across.normalized());
        for (double depth : config_.depths_m) {
          ++out->num_sampled;
          const Eigen::Isometry3d T = GraspFrame(s.p_base + depth * z, y, z);
          if (IsAntipodal(T, from_above)) candidates_.push_back(T);
        }
      }
    }
  }
  out->num_antipodal = static_cast<int>(candidates_.size());
}

void SeedProposer::Evaluate(const RgbdFrame& frame, SeedProposal* out) {
  const Eigen::AlignedBox3d bounds = CropBoxesBounds(config_.crop, candidates_);
  BackProjectInBounds(frame, bounds, config_.max_scene_points, &scene_);
  out->num_scene_points = static_cast<int>(scene_.size());
  quality_.assign(candidates_.size(), 0.f);
  constexpr int kEmptyClosingPoints = 20;  // the release's empty-grasp rule (FACTS.md §1)
  for (std::size_t begin = 0; begin < candidates_.size(); begin += config_.batch_crops) {
    const std::size_t count = std::min<std::size_t>(config_.batch_crops, candidates_.size() - begin);
    const std::span<const Eigen::Isometry3d> batch(candidates_.data() + begin, count);
    cropper_.Crop(scene_, batch, &crops_);
    evaluator_->Evaluate(crops_, std::span<float>(quality_.data() + begin, count));
    for (std::size_t c = 0; c < count; ++c) {
      if (crops_.num_closing_points[c] < kEmptyClosingPoints) quality_[begin + c] = 0.f;
    }
  }
}

}  // namespace vfas::core
