#pragma once

/// @file
/// The twin's side of the global grasp planner (core/seed_proposer.h): an external scene
/// camera, the target's segmentation, and the calibration error a real setup has.
///
///   scene camera (true pose)     -> colour and ideal depth of the whole scene, then the depth
///                                   model (range, noise, grazing holes) of a RealSense D435-class
///                                   camera
///   target alone (true pose)     -> its depth; the mask is where it is the nearest surface
///                                   (within 3 mm). A real setup would use an instance
///                                   segmentation network (Contact-GraspNet uses UOIS) or, for
///                                   known objects, a mask rendered from a pose estimate.
///   calibration error            -> the extrinsic the robot believes: a rigid error about the
///                                   camera's target point (seed_proposal.calibration_*)
///   SeedProposer (believed pose) -> the best grasp, then the planner's own scatter
///                                   (seed_proposal.grasp_*)

#include <cstdint>

#include <Eigen/Geometry>
#include <opencv2/core.hpp>

#include "app/scenario.h"
#include "core/grasp_evaluator.h"
#include "core/seed_proposer.h"
#include "twin/sim_camera.h"
#include "twin/sim_world.h"

namespace vfas::app {

/// What the scene camera saw and what the planner proposed.
struct SeedProposalResult {
  core::SeedProposal proposal;  ///< in the believed base frame
  /// The seed handed to the grasp: the proposal's best with the grasp error applied (valid when
  /// proposal.found).
  Eigen::Isometry3d T_base_seed = Eigen::Isometry3d::Identity();
  Eigen::Isometry3d T_base_camera_true = Eigen::Isometry3d::Identity();
  Eigen::Isometry3d T_base_camera_believed = Eigen::Isometry3d::Identity();
  /// The calibration error at the camera's target point: how far, m, and by what angle, rad,
  /// the believed extrinsic moves a point there.
  double calibration_error_m = 0.0;
  double calibration_error_rad = 0.0;
  double time_s = 0.0;       ///< world time of the capture
  int mask_pixels = 0;       ///< target pixels in the mask (before the depth model's holes)
  double render_ms = 0.0;    ///< both renders and the depth model
  core::RgbdFrame frame;     ///< the scene camera's frame (believed pose), for display
  cv::Mat mask;              ///< CV_8UC1, 255 on the target
};

/// Captures the scene from `spec.camera` with `renderer` (which draws `world`), segments
/// `target`, draws the calibration error and proposes a seed. `proposer_seed` seeds the
/// proposer's sampling, `error_seed` the calibration error, the depth noise and the grasp
/// error; `look` > 0 is a later look of the same setup (a re-proposal): the same calibration
/// error, the depth noise and the grasp error drawn anew. `feasibility` may be empty. Throws
/// std::invalid_argument on a bad spec or a negative `look`, std::runtime_error when the
/// target-only renderer cannot start.
SeedProposalResult ProposeSeed(const SeedProposalSpec& spec, const twin::SimWorld& world,
                               const Eigen::Isometry3d& T_world_base, twin::SceneRenderer& renderer,
                               const twin::SimObject& target, const twin::RenderConfig& render,
                               core::GraspEvaluator& evaluator, const core::GraspFeasibility& feasibility,
                               std::uint64_t proposer_seed, std::uint64_t error_seed, int look = 0);

/// A rigid error drawn as seed_proposal describes: translation N(0, σ_t²) per axis and a
/// rotation by N(0, σ_r²) about a uniform random axis through `pivot`. Deterministic for `seed`.
Eigen::Isometry3d DrawRigidError(double translation_sigma_m, double rotation_sigma_rad,
                                 const Eigen::Vector3d& pivot, std::uint64_t seed);

}  // namespace vfas::app
