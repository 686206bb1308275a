#pragma once

/// @file
/// The learned grasp evaluator (paper §III-B): a GraspEvaluator running the PointNet++-style
/// network of core/learned/pointnet_config.h from a weights file. Torch-free header (the
/// network lives behind a pointer), so code that only scores grasps does not compile libtorch.
///
/// Per crop the network sees the crop's num_points scene points with feature 0 followed by the
/// batch's gripper_points_grasp with feature 1, all in the grasp frame (padding rows are not
/// points). The batch must carry as many gripper points as the network was trained with
/// (info().config.gripper_points; the tracker's default, VfasTrackerConfig::gripper_points, is
/// 256, and so is the shipped model's).

#include <filesystem>
#include <memory>
#include <span>

#include "core/grasp_crop.h"
#include "core/grasp_evaluator.h"
#include "core/learned/pointnet_config.h"

namespace vfas::core::learned {

/// The shipped real-time model: assets/models/vfas_evaluator_small.pt in the source tree.
std::filesystem::path DefaultEvaluatorWeightsPath();

/// Scores crops with a trained network. Buffers grow to the largest batch seen and are reused.
class LearnedEvaluator final : public GraspEvaluator {
 public:
  /// Loads `weights_path` (core/learned/pointnet_model.h describes the file). Sets torch's
  /// intra-op threads to `num_threads` when it is > 0 (process-wide; MACHINE.md: torch picks 1
  /// on these machines, 2 are needed). Throws std::runtime_error "<path>: <problem>" for a
  /// missing, corrupt or mismatched file, std::invalid_argument for num_threads < 0.
  explicit LearnedEvaluator(const std::filesystem::path& weights_path, int num_threads = 2);
  ~LearnedEvaluator() override;
  LearnedEvaluator(const LearnedEvaluator&) = delete;
  LearnedEvaluator& operator=(const LearnedEvaluator&) = delete;

  /// @pre out_quality.size() == crops.num_crops; crops.num_gripper_points() ==
  /// info().config.gripper_points (std::invalid_argument otherwise).
  void Evaluate(const CropBatch& crops, std::span<float> out_quality) override;

  /// The architecture, held-out objects and provenance stored with the weights.
  const EvaluatorModelInfo& info() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace vfas::core::learned
