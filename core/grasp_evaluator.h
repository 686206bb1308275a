#pragma once

/// @file
/// The grasp evaluator contract (paper §III-B): a quality Q ∈ [0, 1] for each crop of a batch.
///
/// Implementations:
/// - GeometricEvaluator (core/geometric_evaluator.h): an analytic antipodal-grasp baseline.
/// - LearnedEvaluator (core/learned/learned_evaluator.h): a PointNet++-style network in libtorch
///   (FACTS.md §1; weights in assets/models/). It consumes, per crop, the points_per_crop scene
///   points with a 4th feature 0 followed by the batch's gripper_points_grasp with feature 1
///   (all in the grasp frame; padding rows are zero; the gripper cloud comes from
///   PandaGripperSurfacePoints in core/grasp_crop.h, which the tracker puts in every batch), and
///   must heed MACHINE.md's CPU budget (a full-size network is ≥ 100 ms for 51 crops there).

#include <span>

#include "core/grasp_crop.h"

namespace vfas::core {

/// Scores grasps from their crops. Implementations may keep workspaces, hence non-const.
class GraspEvaluator {
 public:
  virtual ~GraspEvaluator() = default;

  /// (crops) -> quality: writes Q ∈ [0, 1] for crop c of `crops` to out_quality[c]; 1 is a
  /// grasp expected to succeed. A batch of zero crops is allowed and writes nothing.
  /// @pre out_quality.size() == crops.num_crops (implementations throw std::invalid_argument).
  virtual void Evaluate(const CropBatch& crops, std::span<float> out_quality) = 0;
};

}  // namespace vfas::core
