#pragma once

/// @file
/// The VFAS tracker (paper §III): one Step per RGB-D frame turns a seed grasp into the best
/// grasp nearby.
///
///   (previous frame, frame, seed) -> motion field velocity -> seed (and the filter's last
///                                    goal) shifted by v · loop period
///   (shifted seed)                -> candidates: the seed and N perturbations (GraspSampler)
///   (frame, candidates)           -> scene points: only the depth pixels whose points can fall
///                                    in a candidate's crop box, strided to a bounded count
///   (scene, candidates)           -> crops (GraspCropper)
///   (crops)                       -> k noisy copies -> Q (GraspEvaluator) -> S (GraspScorer),
///                                    less any candidate penalty (SetCandidatePenalty)
///   (best candidate)              -> One Euro filter -> the goal
///
/// The caller feeds the goal back as the next seed (the paper's G_s update), or keeps a fixed
/// seed (the handover's wait phase). A dropped frame (RgbdSource::Next() == nullopt) is simply
/// not stepped: the tracker keeps its state and the next Step measures motion against the last
/// stepped frame.

#include <cstdint>
#include <functional>
#include <string_view>
#include <utility>
#include <vector>

#include <Eigen/Geometry>

#include "core/grasp_crop.h"
#include "core/grasp_evaluator.h"
#include "core/grasp_sampler.h"
#include "core/grasp_scoring.h"
#include "core/grasp_types.h"
#include "core/motion_field.h"
#include "core/one_euro_filter.h"
#include "core/rgbd_frame.h"

namespace vfas::core {

/// Parameters of the tracker. Defaults: FACTS.md §1 wherever it gives a value (sampler, crop,
/// scoring, the motion field's radius, the loop period); the others are ours, documented with
/// each field.
struct VfasTrackerConfig {
  GraspSamplerConfig sampler;
  GraspCropConfig crop;
  GraspScoringConfig scoring;
  PoseOneEuroConfig filter;
  MotionFieldConfig motion;
  /// Shift the seed, and the filter's last goal, by the motion field's velocity ×
  /// loop_period_s (ablation: false).
  bool motion_compensation = true;
  /// Grow the sampling region and N by λ after an iteration without a good grasp (ablation:
  /// false keeps the nominal region). The paper's "adaptive sampling off" is both flags false.
  bool adaptive_sampling = true;
  /// Time the seed is extrapolated by the measured velocity, s (the paper's 50 ms loop).
  double loop_period_s = 0.05;
  /// Most depth pixels read per Step; the pixel stride over the candidates' image window grows
  /// to stay within it.
  int max_depth_samples = 20000;
  /// Gripper surface points passed with the crops (PandaGripperSurfacePoints); not from the
  /// paper, which samples the finger meshes.
  int gripper_points = 256;
  PandaHandGeometry hand;  ///< the gripper those points describe (open)
  std::uint64_t seed = 1;  ///< seeds the sampler and the noise

  /// Throws std::invalid_argument naming the offending field and value.
  void Validate() const;
};

/// Outcome of a Step. kOk is the only valid one; the others are expected situations, not errors.
enum class TrackerStatus {
  kOk,          ///< a best grasp was chosen
  kEmptyDepth,  ///< no depth image, or not one valid depth pixel in it
  kNoPoints,    ///< no scene point in any candidate's crop box (seed out of view or in the air)
};

std::string_view ToString(TrackerStatus status);

/// Wall-clock time of each stage of one Step, ms.
struct StepTimings {
  double flow_ms = 0.0;         ///< motion field, and keeping the frame for the next Step
  double backproject_ms = 0.0;  ///< sampling and the windowed back-projection
  double crop_ms = 0.0;         ///< cropping and farthest-point sampling
  double evaluate_ms = 0.0;     ///< the evaluator on the noisy copies
  double score_ms = 0.0;        ///< noisy copies, scores, best, filter
  double total_ms = 0.0;
};

/// One scored candidate (for drawing).
struct TrackerCandidate {
  Eigen::Isometry3d T_base_grasp = Eigen::Isometry3d::Identity();
  CandidateScore score;
};

/// The result of one Step.
struct VfasStepResult {
  TrackerStatus status = TrackerStatus::kEmptyDepth;
  /// The goal: the best candidate through the One Euro filter. When not kOk: the seed, shifted
  /// by the motion field when that was measured.
  Eigen::Isometry3d T_base_grasp = Eigen::Isometry3d::Identity();
  /// The best candidate before filtering (when not kOk: as T_base_grasp).
  Eigen::Isometry3d T_base_grasp_raw = Eigen::Isometry3d::Identity();
  /// The seed the candidates were sampled around (after the motion shift).
  Eigen::Isometry3d T_base_seed = Eigen::Isometry3d::Identity();
  double score = 0.0;           ///< S of the best candidate
  double quality_mean = 0.0;    ///< its q̄
  double quality_spread = 0.0;  ///< its q_sp
  double region_scale = 1.0;    ///< sampling region scale used this Step
  int num_draws = 0;            ///< N used this Step (candidates = N + 1)
  MotionEstimate motion;        ///< velocity near the seed (valid = false when not measured)
  Eigen::Vector3d seed_shift_m = Eigen::Vector3d::Zero();  ///< applied to the seed, base frame
  int depth_stride = 0;         ///< pixel stride of the back-projection
  int num_scene_points = 0;     ///< back-projected points inside the candidates' bounds
  int num_crop_points = 0;      ///< of those, points inside at least one crop box
  int best_index = -1;          ///< into candidates (0 = the seed itself)
  std::vector<TrackerCandidate> candidates;
  StepTimings timings;
  double timestamp_s = 0.0;     ///< the frame's

  bool valid() const { return status == TrackerStatus::kOk; }
  /// The goal as the state machine consumes it.
  GraspEstimate estimate() const;
};

/// What BackProjectInBounds read.
struct BoundedCloudStats {
  int stride = 0;         ///< pixel stride used (0: the bounds project to no pixel)
  int window_pixels = 0;  ///< pixels of the image window the bounds project to
  int valid_pixels = 0;   ///< pixels read with valid depth (finite, > 0)
};

/// (frame, bounds) -> the back-projected points of `frame`, base frame, that lie inside
/// `bounds_base`, reading only the image window (and depth range) the bounds project to, at the
/// smallest stride that reads at most `max_samples` pixels of it (the whole image when the
/// bounds reach the camera). The stride grid is anchored at the image origin, so a window that
/// moves keeps its pixels. `p_base` is cleared first; its capacity is reused.
/// @pre frame.depth is CV_32FC1 of the intrinsics' size; max_samples >= 1; p_base not null.
BoundedCloudStats BackProjectInBounds(const RgbdFrame& frame,
                                      const Eigen::AlignedBox3d& bounds_base, int max_samples,
                                      std::vector<Eigen::Vector3f>* p_base);

/// The VFAS closed-loop grasp tracker.
class VfasTracker final {
 public:
  /// `evaluator` must outlive the tracker. Throws std::invalid_argument when `config` is invalid.
  VfasTracker(const VfasTrackerConfig& config, GraspEvaluator& evaluator);

  /// One iteration on `frame` around `T_base_seed` (see the file comment). The returned result
  /// is the tracker's own and stays valid until the next Step or Reset; copy it to keep it.
  /// Throws std::invalid_argument when the seed is not a finite rigid transform, the frame is
  /// malformed (depth not CV_32FC1, intrinsics invalid or not the depth's size), or its
  /// timestamp does not increase over the last stepped frame's.
  const VfasStepResult& Step(const RgbdFrame& frame, const Eigen::Isometry3d& T_base_seed);

  /// Back to the initial state: nominal region, no previous frame, filter cleared, any
  /// timestamp accepted next. The candidate penalty stays.
  void Reset();

  /// A cost subtracted from each candidate's score before the best is chosen: what the
  /// evaluator cannot see in a crop, e.g. the gripper at the grasp, or on its way in, coming
  /// near the hand that holds the object (app/loop_parts.h: HumanClearancePenalty). Called
  /// once per candidate per Step, from Step's thread; must return a finite value >= 0 (else
  /// Step throws std::runtime_error naming the candidate and the value). Empty: no penalty.
  using CandidatePenalty = std::function<double(const Eigen::Isometry3d& T_base_grasp)>;
  void SetCandidatePenalty(CandidatePenalty penalty) { penalty_ = std::move(penalty); }

  double region_scale() const { return sampler_.scale(); }
  const VfasTrackerConfig& config() const { return config_; }

 private:
  VfasTrackerConfig config_;
  GraspEvaluator* evaluator_;
  CandidatePenalty penalty_;
  GraspSampler sampler_;
  GraspCropper cropper_;
  GraspScorer scorer_;
  PoseOneEuroFilter filter_;
  MotionField motion_field_;
  // workspace, reused across Steps
  RgbdFrame previous_;
  bool has_previous_ = false;
  bool has_stepped_ = false;
  double last_timestamp_s_ = 0.0;
  std::vector<Eigen::Isometry3d> candidates_;
  std::vector<Eigen::Vector3f> scene_;
  CropBatch crops_;
  std::vector<float> copy_quality_;
  std::vector<CandidateScore> scores_;
  VfasStepResult result_;
};

}  // namespace vfas::core
