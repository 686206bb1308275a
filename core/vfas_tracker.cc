#include "core/vfas_tracker.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <span>
#include <sstream>
#include <stdexcept>
#include <string>

namespace vfas::core {
namespace {

using Clock = std::chrono::steady_clock;

double MillisecondsSince(Clock::time_point start) {
  return std::chrono::duration<double, std::milli>(Clock::now() - start).count();
}

void Require(bool ok, const std::string& field, double value, const std::string& rule) {
  if (ok) return;
  std::ostringstream s;
  s << "VfasTrackerConfig: " << field << " must be " << rule << ", got " << value;
  throw std::invalid_argument(s.str());
}

/// Throws unless `T` is finite and rigid (orthonormal, right-handed rotation).
void CheckSeed(const Eigen::Isometry3d& T) {
  const Eigen::Matrix3d R = T.linear();
  const bool ok = T.matrix().allFinite() &&
                  (R.transpose() * R - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff() < 1e-6 &&
                  R.determinant() > 0.0;
  if (ok) return;
  std::ostringstream s;
  s << "VfasTracker::Step: the seed must be a finite rigid transform, got\n" << T.matrix();
  throw std::invalid_argument(s.str());
}

const VfasTrackerConfig& Validated(const VfasTrackerConfig& config) {
  config.Validate();
  return config;
}

void CheckFrame(const RgbdFrame& frame) {
  if (frame.depth.empty()) return;
  if (frame.depth.type() != CV_32FC1) {
    throw std::invalid_argument("VfasTracker::Step: depth must be CV_32FC1 metres, got type " +
                                std::to_string(frame.depth.type()));
  }
  frame.intrinsics.Validate();
  if (frame.depth.cols != frame.intrinsics.width || frame.depth.rows != frame.intrinsics.height) {
    std::ostringstream s;
    s << "VfasTracker::Step: depth is " << frame.depth.cols << " x " << frame.depth.rows
      << " but the intrinsics say " << frame.intrinsics.width << " x " << frame.intrinsics.height;
    throw std::invalid_argument(s.str());
  }
  if (!frame.T_base_camera.matrix().allFinite()) {
    throw std::invalid_argument("VfasTracker::Step: T_base_camera is not finite");
  }
}

/// Whether any pixel of a CV_32FC1 depth image holds valid depth (finite, > 0).
bool HasValidDepth(const cv::Mat& depth) {
  for (int v = 0; v < depth.rows; ++v) {
    const float* row = depth.ptr<float>(v);
    for (int u = 0; u < depth.cols; ++u) {
      if (row[u] > 0.f && row[u] < std::numeric_limits<float>::infinity()) return true;
    }
  }
  return false;
}

/// The pixels and depths where points inside `bounds` can appear.
struct DepthWindow {
  int u_begin = 0, u_end = 0, v_begin = 0, v_end = 0;  // [begin, end)
  float depth_min_m = 0.f, depth_max_m = 0.f;
};

DepthWindow ProjectBounds(const CameraIntrinsics& k, const Eigen::Isometry3d& T_camera_base,
                          const Eigen::AlignedBox3d& bounds) {
  constexpr double kNearM = 1e-3;
  Eigen::AlignedBox3d in_camera;
  for (int c = 0; c < 8; ++c) {
    in_camera.extend(T_camera_base * bounds.corner(static_cast<Eigen::AlignedBox3d::CornerType>(c)));
  }
  DepthWindow w;
  w.depth_max_m = static_cast<float>(in_camera.max().z());
  if (in_camera.max().z() <= kNearM) return w;  // behind the camera: empty window
  if (in_camera.min().z() <= kNearM) {
    // the bounds reach the camera: every pixel may see them
    w.u_end = k.width;
    w.v_end = k.height;
    return w;
  }
  // a point's X / Z over a box in front of the camera is extreme at the box's corners
  double u_lo = std::numeric_limits<double>::infinity(), u_hi = -u_lo;
  double v_lo = u_lo, v_hi = -u_lo;
  for (int c = 0; c < 8; ++c) {
    const Eigen::Vector3d p = in_camera.corner(static_cast<Eigen::AlignedBox3d::CornerType>(c));
    const double u = k.cx + k.fx * p.x() / p.z(), v = k.cy + k.fy * p.y() / p.z();
    u_lo = std::min(u_lo, u);
    u_hi = std::max(u_hi, u);
    v_lo = std::min(v_lo, v);
    v_hi = std::max(v_hi, v);
  }
  const auto clamp_to = [](double value, int size) {
    return static_cast<int>(std::clamp(value, 0.0, static_cast<double>(size)));
  };
  w.u_begin = clamp_to(std::floor(u_lo), k.width);
  w.u_end = clamp_to(std::ceil(u_hi) + 1.0, k.width);
  w.v_begin = clamp_to(std::floor(v_lo), k.height);
  w.v_end = clamp_to(std::ceil(v_hi) + 1.0, k.height);
  w.depth_min_m = static_cast<float>(in_camera.min().z());
  return w;
}

// (penalty, candidates) -> scores less the penalty; returns the new best (the first on ties)
int ApplyPenalty(const VfasTracker::CandidatePenalty& penalty, std::span<const Eigen::Isometry3d> candidates,
                 std::span<CandidateScore> scores) {
  int best = 0;
  for (std::size_t n = 0; n < candidates.size(); ++n) {
    const double p = penalty(candidates[n]);
    if (!(std::isfinite(p) && p >= 0.0)) {
      throw std::runtime_error("VfasTracker::Step: the candidate penalty must be finite and >= 0, got " +
                               std::to_string(p) + " for candidate " + std::to_string(n));
    }
    scores[n].penalty = p;
    scores[n].score -= p;
    if (scores[n].score > scores[static_cast<std::size_t>(best)].score) best = static_cast<int>(n);
  }
  return best;
}

}  // namespace

BoundedCloudStats BackProjectInBounds(const RgbdFrame& frame,
                                      const Eigen::AlignedBox3d& bounds_base, int max_samples,
                                      std::vector<Eigen::Vector3f>* p_base) {
  if (p_base == nullptr) throw std::invalid_argument("BackProjectInBounds: p_base is null");
  if (max_samples < 1) {
    throw std::invalid_argument("BackProjectInBounds: max_samples must be >= 1, got " +
                                std::to_string(max_samples));
  }
  CheckFrame(frame);
  p_base->clear();
  BoundedCloudStats stats;
  if (frame.depth.empty() || bounds_base.isEmpty()) return stats;
  const CameraIntrinsics& k = frame.intrinsics;
  const DepthWindow w = ProjectBounds(k, frame.T_base_camera.inverse(), bounds_base);
  const long area = static_cast<long>(w.u_end - w.u_begin) * (w.v_end - w.v_begin);
  if (area <= 0) return stats;
  stats.window_pixels = static_cast<int>(area);
  stats.stride = std::max(
      1, static_cast<int>(std::ceil(std::sqrt(static_cast<double>(area) / max_samples))));
  const int s = stats.stride;
  const int u_first = (w.u_begin + s - 1) / s * s;
  const int v_first = (w.v_begin + s - 1) / s * s;
  const Eigen::Matrix3f R = frame.T_base_camera.linear().cast<float>();
  const Eigen::Vector3f t = frame.T_base_camera.translation().cast<float>();
  const Eigen::Vector3f lo = bounds_base.min().cast<float>();
  const Eigen::Vector3f hi = bounds_base.max().cast<float>();
  const float inv_fx = static_cast<float>(1.0 / k.fx), inv_fy = static_cast<float>(1.0 / k.fy);
  const float cx = static_cast<float>(k.cx), cy = static_cast<float>(k.cy);
  for (int v = v_first; v < w.v_end; v += s) {
    const float* row = frame.depth.ptr<float>(v);
    const float y_over_z = (static_cast<float>(v) - cy) * inv_fy;
    for (int u = u_first; u < w.u_end; u += s) {
      const float z = row[u];
      if (!(z > 0.f && z < std::numeric_limits<float>::infinity())) continue;
      ++stats.valid_pixels;
      if (z < w.depth_min_m || z > w.depth_max_m) continue;
      const float x_over_z = (static_cast<float>(u) - cx) * inv_fx;
      const Eigen::Vector3f p = R * Eigen::Vector3f(x_over_z * z, y_over_z * z, z) + t;
      if ((p.array() >= lo.array()).all() && (p.array() <= hi.array()).all()) {
        p_base->push_back(p);
      }
    }
  }
  return stats;
}

std::string_view ToString(TrackerStatus status) {
  switch (status) {
    case TrackerStatus::kOk: return "ok";
    case TrackerStatus::kEmptyDepth: return "empty depth";
    case TrackerStatus::kNoPoints: return "no points near the seed";
  }
  return "unknown";
}

GraspEstimate VfasStepResult::estimate() const {
  GraspEstimate e;
  e.valid = valid();
  e.T_base_grasp = T_base_grasp;
  e.score = score;
  e.timestamp_s = timestamp_s;
  e.velocity_valid = motion.valid;
  if (motion.valid) e.v_base_mps = motion.v_base_mps;
  return e;
}

void VfasTrackerConfig::Validate() const {
  sampler.Validate();
  crop.Validate();
  scoring.Validate();
  filter.position.Validate();
  filter.rotation.Validate();
  hand.Validate();
  Require(std::isfinite(loop_period_s) && loop_period_s > 0.0, "loop_period_s", loop_period_s,
          "finite and > 0");
  Require(max_depth_samples >= 1, "max_depth_samples", max_depth_samples, ">= 1");
  Require(gripper_points >= 0, "gripper_points", gripper_points, ">= 0");
}

VfasTracker::VfasTracker(const VfasTrackerConfig& config, GraspEvaluator& evaluator)
    : config_(Validated(config)),
      evaluator_(&evaluator),
      sampler_(config.sampler, config.seed),
      cropper_(config.crop),
      scorer_(config.scoring, config.seed ^ 0x9e3779b97f4a7c15ULL),
      filter_(config.filter),
      motion_field_(config.motion) {
  // size every workspace for the largest Step once
  const int max_candidates = sampler_.max_candidates();
  const int per_crop = config_.crop.points_per_crop;
  candidates_.reserve(max_candidates);
  scene_.reserve(config_.max_depth_samples);
  crops_.Resize(max_candidates, per_crop);
  crops_.gripper_points_grasp = PandaGripperSurfacePoints(config_.gripper_points, config_.hand);
  copy_quality_.reserve(static_cast<std::size_t>(max_candidates) * config_.scoring.noise_copies);
  scores_.reserve(max_candidates);
  result_.candidates.reserve(max_candidates);
}

void VfasTracker::Reset() {
  sampler_.ResetScale();
  filter_.Reset();
  has_previous_ = false;
  has_stepped_ = false;
}

const VfasStepResult& VfasTracker::Step(const RgbdFrame& frame,
                                        const Eigen::Isometry3d& T_base_seed) {
  CheckSeed(T_base_seed);
  CheckFrame(frame);
  if (has_stepped_ && !(frame.timestamp_s > last_timestamp_s_)) {
    std::ostringstream s;
    s << "VfasTracker::Step: frame timestamps must increase, got " << frame.timestamp_s
      << " s after " << last_timestamp_s_ << " s";
    throw std::invalid_argument(s.str());
  }
  const Clock::time_point start = Clock::now();
  has_stepped_ = true;
  last_timestamp_s_ = frame.timestamp_s;

  VfasStepResult& r = result_;
  r.timestamp_s = frame.timestamp_s;
  r.timings = StepTimings{};
  r.motion = MotionEstimate{};
  r.seed_shift_m.setZero();
  r.candidates.clear();
  r.best_index = -1;
  r.score = r.quality_mean = r.quality_spread = 0.0;
  r.num_scene_points = r.num_crop_points = 0;
  r.depth_stride = 0;
  r.region_scale = sampler_.scale();
  r.num_draws = sampler_.num_draws();
  r.T_base_seed = r.T_base_grasp = r.T_base_grasp_raw = T_base_seed;
  if (frame.depth.empty()) {
    r.status = TrackerStatus::kEmptyDepth;
    r.timings.total_ms = MillisecondsSince(start);
    return r;
  }

  // (previous frame, frame, seed) -> velocity -> shifted seed
  Clock::time_point stage = Clock::now();
  if (config_.motion_compensation && has_previous_) {
    r.motion = motion_field_.Estimate(previous_, frame, T_base_seed.translation());
    if (r.motion.valid) {
      // the object moved: so do the seed and the filter's last goal (else the goal lags)
      r.seed_shift_m = r.motion.v_base_mps * config_.loop_period_s;
      r.T_base_seed.translation() += r.seed_shift_m;
      r.T_base_grasp = r.T_base_grasp_raw = r.T_base_seed;
      filter_.ShiftPosition(r.seed_shift_m);
    }
  }
  if (config_.motion_compensation) {
    frame.color.copyTo(previous_.color);
    frame.depth.copyTo(previous_.depth);
    previous_.intrinsics = frame.intrinsics;
    previous_.T_base_camera = frame.T_base_camera;
    previous_.timestamp_s = frame.timestamp_s;
    has_previous_ = true;
  }
  r.timings.flow_ms = MillisecondsSince(stage);

  // (shifted seed) -> candidates; (frame, candidates) -> scene points
  stage = Clock::now();
  sampler_.Sample(r.T_base_seed, &candidates_);
  const Eigen::AlignedBox3d bounds = CropBoxesBounds(config_.crop, candidates_);
  const BoundedCloudStats cloud =
      BackProjectInBounds(frame, bounds, config_.max_depth_samples, &scene_);
  r.depth_stride = cloud.stride;
  r.num_scene_points = static_cast<int>(scene_.size());
  r.timings.backproject_ms = MillisecondsSince(stage);
  if (cloud.valid_pixels == 0 && !HasValidDepth(frame.depth)) {
    r.status = TrackerStatus::kEmptyDepth;
    r.timings.total_ms = MillisecondsSince(start);
    return r;
  }

  // (scene, candidates) -> crops
  stage = Clock::now();
  const CropStats stats = cropper_.Crop(scene_, candidates_, &crops_);
  r.num_crop_points = stats.num_union;
  r.timings.crop_ms = MillisecondsSince(stage);
  if (stats.num_union == 0) {
    // nothing to grasp here: the region grows, as after any iteration without a good grasp
    r.status = TrackerStatus::kNoPoints;
    if (config_.adaptive_sampling) sampler_.UpdateScale(-std::numeric_limits<double>::infinity());
    r.timings.total_ms = MillisecondsSince(start);
    return r;
  }

  // (crops) -> noisy copies -> Q
  stage = Clock::now();
  const CropBatch& copies = scorer_.MakeNoisyCopies(crops_);
  const double copy_ms = MillisecondsSince(stage);
  stage = Clock::now();
  copy_quality_.resize(copies.num_crops);
  if (copies.num_crops > 0) evaluator_->Evaluate(copies, copy_quality_);
  r.timings.evaluate_ms = MillisecondsSince(stage);

  // (Q, candidates, seed) -> scores -> best -> filtered goal
  stage = Clock::now();
  scores_.resize(candidates_.size());
  int best = scorer_.CalcScores(crops_, copy_quality_, candidates_, r.T_base_seed, scores_);
  if (penalty_) best = ApplyPenalty(penalty_, candidates_, scores_);
  const CandidateScore& b = scores_[best];
  r.status = TrackerStatus::kOk;
  r.best_index = best;
  r.score = b.score;
  r.quality_mean = b.quality_mean;
  r.quality_spread = b.quality_spread;
  r.T_base_grasp_raw = candidates_[best];
  r.T_base_grasp = filter_.Filter(r.T_base_grasp_raw, frame.timestamp_s);
  for (std::size_t n = 0; n < candidates_.size(); ++n) {
    r.candidates.push_back({candidates_[n], scores_[n]});
  }
  if (config_.adaptive_sampling) sampler_.UpdateScale(b.score);
  r.timings.score_ms = copy_ms + MillisecondsSince(stage);
  r.timings.total_ms = MillisecondsSince(start);
  return r;
}

}  // namespace vfas::core
