#pragma once

/// @file
/// A global grasp planner that proposes the seed grasp from one view of the whole scene (the
/// paper used Contact-GraspNet on an external camera): antipodal grasps sampled on the target's
/// segmented cloud, ranked by the grasp evaluator on crops of the whole scene and by a
/// kinematic-feasibility score the caller supplies (e.g. the planner's IK distance from the
/// joint limits).
///
///   (frame, target mask)      -> the target's pixels, each with a normal: PCA over its pixel
///                                neighbourhood (points within normal_window_px, depth within
///                                normal_max_depth_step_m), turned towards the camera
///   (target pixels)           -> sampled surface points p with normals n
///   (p, n)                    -> candidates: approach z = −n (tilted no more than
///                                max_approach_tilt_deg from straight down the base z) and,
///                                with top_down, z = base −z (a mug's rim, a box's edge), the
///                                closing axis y at num_rotations angles in the tangent plane
///                                over [0, π) (from straight down, with the thin-wall rule,
///                                also y along n's part across z: across a wall), the TCP at
///                                each of depths_m past p along z
///   (candidates, target cloud) -> the antipodal test: in the slab the fingers sweep
///                                (|x| <= finger half-width, finger z range) inside the opening
///                                less opening_margin_m, the target's points must reach both
///                                sides of the grasp centre along y, and the outermost strip on
///                                each side must carry a normal within antipodal_cone_deg of the
///                                closing axis (pointing away from the centre): a contact pair
///                                inside the friction cone. A normal facing the approach (a cap
///                                seen from above, whose walls the camera cannot see) passes,
///                                unless the target's own points stand in the open hand
///                                (hand_collision_depth_m): a finger, the column it sweeps on
///                                its way in, or the palm. A
///                                candidate from straight down on a thin wall seen from one
///                                side passes the thin-wall rule instead (thin_wall_max_m).
///   (scene cloud, survivors)  -> crops (GraspCropper) -> Q (GraspEvaluator), in batches
///   (best Q first)            -> feasibility f ∈ [0, 1] of the grasp and of its twin turned
///                                by π about the approach (the Panda hand is symmetric), the
///                                better kept; rank = Q · ((1 − w) + w · f), w =
///                                feasibility_weight; an unreachable grasp (f absent) is dropped
///
/// The frame's T_base_camera is what the caller believes (a calibrated extrinsic): its error
/// moves every proposal with it, as on a real robot.

#include <cstdint>
#include <functional>
#include <optional>
#include <random>
#include <vector>

#include <Eigen/Geometry>
#include <opencv2/core.hpp>

#include "core/grasp_crop.h"
#include "core/grasp_evaluator.h"
#include "core/rgbd_frame.h"

namespace vfas::core {

/// Parameters of the seed proposer (symbols of the file comment). Ours, chosen for the Panda
/// hand and a scene camera about a metre from the table.
struct SeedProposerConfig {
  int num_points = 64;                   ///< surface points sampled on the target
  int num_rotations = 6;                 ///< closing-axis angles per point, over [0, π)
  /// TCP depths past the surface point along the approach, m. The geometric evaluator wants
  /// the contacts mid-finger, about 2 cm behind the TCP.
  std::vector<double> depths_m = {0.01, 0.02, 0.03};
  double max_approach_tilt_deg = 90.0;   ///< approach at most this far from base −z
  /// Also sample every point straight down the base −z (rims and edges, whose PCA normals the
  /// scene camera's resolution smears; the evaluator judges them).
  bool top_down = true;
  int normal_window_px = 3;              ///< normals: PCA over a (2r+1)² pixel window
  double normal_max_depth_step_m = 0.01; ///< neighbours deeper or shallower than this are left out
  int min_normal_points = 6;             ///< fewer neighbours: the pixel gets no normal
  double antipodal_cone_deg = 30.0;      ///< contact normals within this of the closing axis
  double opening_margin_m = 0.005;       ///< contacts at least this far inside the opening, m
  int min_side_points = 3;               ///< target points needed on each side of the centre
  /// The thin-wall rule, for the approaches straight down: one view sees a thin wall (a mug's, a
  /// bowl's) from one side only, so its points in the slab lie on one side of the centre. The
  /// candidate still passes when the slab's points lie within a band this wide along the
  /// closing axis (10th to 90th percentile: the wall, its far face hidden behind its near
  /// one), number at least 2 min_side_points, their mean normal lies within the cone of the
  /// closing axis, and the wall ends within 2 cm past the fingers' base (a rim the fingers
  /// reach; else the palm would hit it). The fingers straddle the wall and close on its
  /// unseen face. 0: both sides must be seen.
  double thin_wall_max_m = 0.01;
  /// The hand rule: a candidate with min_side_points of the target's points deeper than this
  /// inside the open hand (HandCollisionDepth: the fingers, the columns they sweep along the
  /// approach, the palm) fails, m; 0: off (the evaluator judges it). A can's side seen level
  /// has its top face's edge on one side of the slab and the wall facing the approach on the
  /// other, which passes as a cap: closing along the can's axis, the lower finger would
  /// arrive inside the can.
  double hand_collision_depth_m = 0.003;
  /// Scene points read around the target for the crops (pixel stride grows to stay within).
  int max_scene_points = 30000;
  int batch_crops = 128;                 ///< crops per evaluator call
  int max_feasibility_checks = 128;      ///< best-Q candidates given to the feasibility callback
  double feasibility_weight = 0.5;       ///< w, in [0, 1]
  GraspCropConfig crop;                  ///< the evaluator's crops (FACTS.md §1 defaults)
  PandaHandGeometry hand;                ///< the open hand (antipodal test, gripper points)
  int gripper_points = 256;              ///< PandaGripperSurfacePoints passed with the crops
  std::uint64_t seed = 1;                ///< of the point sampling

  /// Throws std::invalid_argument naming the offending field and value.
  void Validate() const;
};

/// Feasibility of a grasp pose (base frame): nullopt when the robot cannot reach it, else a
/// score in [0, 1], 1 best (e.g. IK distance from the joint limits).
using GraspFeasibility = std::function<std::optional<double>(const Eigen::Isometry3d& T_base_grasp)>;

/// One ranked candidate.
struct ProposedGrasp {
  Eigen::Isometry3d T_base_grasp = Eigen::Isometry3d::Identity();
  double quality = 0.0;      ///< Q of the evaluator
  double feasibility = 1.0;  ///< f (1 when no feasibility callback was given)
  double rank = 0.0;         ///< Q · ((1 − w) + w · f)
};

/// What one Propose() did and found.
struct SeedProposal {
  bool found = false;           ///< a candidate passed every stage
  ProposedGrasp best;           ///< valid when found
  std::vector<ProposedGrasp> ranked;  ///< the feasibility-checked candidates, best rank first
  int num_target_pixels = 0;    ///< pixels of the mask with valid depth
  int num_normals = 0;          ///< of those, pixels that got a normal
  int num_sampled = 0;          ///< candidates sampled (points × approaches × rotations × depths)
  int num_antipodal = 0;        ///< candidates that passed the antipodal test
  int num_scene_points = 0;     ///< scene points the crops were cut from
  int num_feasibility_checks = 0;  ///< grasps given to the callback (twins included)
  double sample_ms = 0.0;       ///< normals, sampling, antipodal test
  double evaluate_ms = 0.0;     ///< crops and evaluator
  double feasibility_ms = 0.0;  ///< the callback
  double total_ms = 0.0;
};

/// The seed proposer of the file comment.
class SeedProposer final {
 public:
  /// `evaluator` must outlive the proposer. Throws std::invalid_argument when `config` is
  /// invalid.
  SeedProposer(const SeedProposerConfig& config, GraspEvaluator& evaluator);

  /// (scene frame, target mask) -> ranked grasps. `target_mask` is CV_8UC1 of the frame's size,
  /// non-zero on the target's pixels; `feasibility` may be empty (every grasp counts as
  /// reachable with f = 1). Throws std::invalid_argument on a malformed frame or mask.
  /// Deterministic for a given config seed and call sequence.
  SeedProposal Propose(const RgbdFrame& frame, const cv::Mat& target_mask,
                       const GraspFeasibility& feasibility = {});

  const SeedProposerConfig& config() const { return config_; }

 private:
  struct SurfacePoint {
    Eigen::Vector3d p_base;
    Eigen::Vector3d n_base;  // unit, towards the camera
  };

  // (frame, mask) -> target_points_ with normals (points without one are dropped)
  void ExtractTarget(const RgbdFrame& frame, const cv::Mat& target_mask, SeedProposal* out);
  // (p, n) -> candidates_ that pass the antipodal test
  void SampleCandidates(SeedProposal* out);
  // `one_sided`: a wall seen from one side only may pass (the thin-wall rule)
  bool IsAntipodal(const Eigen::Isometry3d& T_base_grasp, bool one_sided) const;
  // (frame, candidates_) -> quality_
  void Evaluate(const RgbdFrame& frame, SeedProposal* out);

  SeedProposerConfig config_;
  GraspEvaluator* evaluator_;
  GraspCropper cropper_;
  std::mt19937_64 rng_;
  std::vector<SurfacePoint> target_points_;
  std::vector<Eigen::Isometry3d> candidates_;
  std::vector<float> quality_;
  std::vector<Eigen::Vector3f> scene_;
  CropBatch crops_;
};

}  // namespace vfas::core
