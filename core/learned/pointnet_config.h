#pragma once

/// @file
/// The architecture of the learned grasp evaluator (paper §III-B, FACTS.md §1): a PointNet++
/// backbone of two set-abstraction levels (farthest-point sampled centres, ball-query
/// neighbourhoods, a shared MLP and a max over each neighbourhood) and a global level (a shared
/// MLP over the second level's centres and a max over all of them), then an MLP head and a
/// sigmoid: Q ∈ [0, 1]. Torch-free: this header is what code that only picks an architecture
/// includes.
///
/// Input, per crop, in the grasp frame (core/grasp_types.h): the crop's real scene points with
/// a 4th feature 0 followed by the gripper surface points (core/grasp_crop.h,
/// PandaGripperSurfacePoints) with feature 1; padding rows are not points and are ignored.
///
/// Features of each level (each MLP layer is Linear → BatchNorm → ReLU; inference folds the
/// BatchNorm into the Linear):
/// - level 1: for each of sa1.centres centres, the first sa1.neighbours points within
///   sa1.radius_m of it (in input order; repeated when fewer), each as
///   ((p − c) / sa1.radius_m, feature): 4 inputs.
/// - level 2: centres farthest-point sampled among level 1's centres, neighbours among level 1's
///   centres, each as ((p − c) / sa2.radius_m, level-1 features): 3 + sa1.mlp.back() inputs.
/// - global: each level-2 centre as (c / kGlobalCoordinateScaleM, level-2 features).
/// - head: the global feature through head_mlp, then one linear output (the logit).

#include <cstdint>
#include <string>
#include <vector>

namespace vfas::core::learned {

/// Absolute coordinates entering the global level are divided by this, m (the crop box's
/// half-extent along its longest axis, so that they span about [-1, 1]).
inline constexpr double kGlobalCoordinateScaleM = 0.1;

/// One set-abstraction level.
struct SetAbstractionConfig {
  int centres = 128;        ///< farthest-point sampled centres
  double radius_m = 0.02;   ///< ball-query radius, m
  int neighbours = 16;      ///< points grouped per centre
  std::vector<int> mlp;     ///< output widths of the shared MLP layers (non-empty)

  bool operator==(const SetAbstractionConfig&) const = default;
};

/// The network's shape. Presets: Small() (the shipped real-time model) and Full() (the 6-DOF
/// GraspNet layout of FACTS.md §1, for comparison).
struct PointNetEvaluatorConfig {
  std::string name = "small";  ///< the preset's name, kept in the weights file
  SetAbstractionConfig sa1{128, 0.02, 16, {32, 32, 64}};
  SetAbstractionConfig sa2{32, 0.04, 16, {64, 64, 128}};
  std::vector<int> global_mlp{128, 256};  ///< output widths of the global level's MLP (non-empty)
  std::vector<int> head_mlp{128, 64};     ///< hidden widths of the head (may be empty)
  double head_dropout = 0.3;              ///< dropout before each hidden head layer in training
  /// Gripper surface points the network was trained with; a batch must carry this many.
  int gripper_points = 256;

  /// The real-time model: ~33 MFLOP per crop.
  static PointNetEvaluatorConfig Small();
  /// The 6-DOF GraspNet layout (128 × 32 with 64-64-128, 32 × 64 with 128-128-256, global
  /// 256-512-1024, head 512-256): ~0.4 GFLOP per crop.
  static PointNetEvaluatorConfig Full();
  /// Small() or Full() by name ("small", "full"). Throws std::invalid_argument for another name.
  static PointNetEvaluatorConfig FromName(const std::string& name);

  /// Throws std::invalid_argument naming the offending field and value.
  void Validate() const;

  /// Floating-point operations (a multiply-add counts 2) of the network's layers for one crop;
  /// the sampling and grouping are not counted (they are comparisons and copies).
  double FlopsPerCrop() const;
  /// Trainable parameters (BatchNorm statistics excluded).
  std::int64_t NumParameters() const;

  /// Round trip through JSON text (the weights file's metadata). FromJson validates and throws
  /// std::invalid_argument naming the missing or bad field.
  std::string ToJson() const;
  static PointNetEvaluatorConfig FromJson(const std::string& json_text);

  bool operator==(const PointNetEvaluatorConfig&) const = default;
};

/// What a weights file says besides the weights.
struct EvaluatorModelInfo {
  PointNetEvaluatorConfig config;
  /// Objects kept out of training (by name), for `vfas eval-evaluator --split heldout`.
  std::vector<std::string> held_out_objects;
  /// Provenance as JSON text: the training settings, dataset and final metrics (free-form).
  std::string training_json = "{}";
};

}  // namespace vfas::core::learned
