#pragma once

/// @file
/// The learned evaluator's network in libtorch (architecture: core/learned/pointnet_config.h):
/// the trainable module, the allocation-free inference engine that runs its weights with the
/// BatchNorm folded, the batched grouping that feeds both, and the weights file.
///
/// This header includes torch; code outside core/learned reaches the network through
/// core/learned/learned_evaluator.h and core/learned/evaluator_training.h, which do not.
///
/// Weights file: a torch::serialize archive (zip) with
/// - "vfas_format": the string kEvaluatorModelFormat,
/// - "config": PointNetEvaluatorConfig::ToJson(), "held_out_objects": a JSON list of names,
///   "training": EvaluatorModelInfo::training_json,
/// - "param/<name>" and "buffer/<name>": every parameter and buffer of the module.
/// Loading checks each of them (presence, shape, finiteness) against the architecture the
/// file names.

#include <filesystem>
#include <span>
#include <vector>

#include <torch/torch.h>

#include "core/grasp_evaluator.h"
#include "core/learned/point_grouping.h"
#include "core/learned/pointnet_config.h"

namespace vfas::core::learned {

/// The format tag of the weights file.
inline constexpr const char* kEvaluatorModelFormat = "vfas-grasp-evaluator/1";

/// A batch's layer inputs (GroupCrop's layout, core/learned/point_grouping.h) as float32 /
/// int64 CPU tensors over reused storage: views of the first num_crops crops.
class GroupedBatch {
 public:
  /// (crops) -> layer inputs. Crop c's num_points[c] scene points are the x y z triples at
  /// points_xyz[3 · c · points_per_crop …] (grasp frame, m), followed by the gripper points
  /// (x y z triples, shared by all crops). Runs over crops on torch's intra-op threads. Grows
  /// the storage when the batch is larger than any before, else allocates nothing large.
  void Group(const PointNetEvaluatorConfig& config, std::span<const float> points_xyz,
             int points_per_crop, std::span<const int> num_points, std::span<const float> gripper_xyz);

  int num_crops() const { return num_crops_; }
  const torch::Tensor& sa1_input() const { return sa1_input_; }        ///< [B·S1·K1, 4]
  const torch::Tensor& sa2_input() const { return sa2_input_; }        ///< [B·S2·K2, 3 + C1]
  const torch::Tensor& sa2_index() const { return sa2_index_; }        ///< [B·S2·K2], into [B·S1]
  const torch::Tensor& global_input() const { return global_input_; }  ///< [B·S2, 3 + C2]

 private:
  int num_crops_ = 0;
  int capacity_ = 0;
  PointNetEvaluatorConfig config_;
  torch::Tensor sa1_storage_, sa2_storage_, index_storage_, global_storage_;
  torch::Tensor sa1_input_, sa2_input_, sa2_index_, global_input_;
  std::vector<CropGroupingScratch> scratch_;  // one per thread
};

/// The trainable network: GroupedBatch -> logits [B] (Q = sigmoid(logit)).
class PointNetEvaluatorNetImpl : public torch::nn::Module {
 public:
  /// Throws std::invalid_argument when `config` is invalid.
  explicit PointNetEvaluatorNetImpl(const PointNetEvaluatorConfig& config);

  /// Logits of the batch's crops, [B]. In training mode BatchNorm uses batch statistics and the
  /// head applies dropout.
  torch::Tensor forward(const GroupedBatch& batch);

  const PointNetEvaluatorConfig& config() const { return config_; }

  /// One shared MLP: Linear → BatchNorm → ReLU per layer.
  struct Mlp {
    std::vector<torch::nn::Linear> linear;
    std::vector<torch::nn::BatchNorm1d> norm;
  };
  const Mlp& sa1() const { return sa1_; }
  const Mlp& sa2() const { return sa2_; }
  const Mlp& global() const { return global_; }
  const Mlp& head() const { return head_; }
  const torch::nn::Linear& output() const { return output_; }

 private:
  Mlp MakeMlp(const std::string& name, int in, const std::vector<int>& widths);
  torch::Tensor RunMlp(Mlp& mlp, torch::Tensor x, double dropout);

  PointNetEvaluatorConfig config_;
  Mlp sa1_, sa2_, global_, head_;
  torch::nn::Linear output_{nullptr};
};
TORCH_MODULE(PointNetEvaluatorNet);

/// Inference with a network's weights, BatchNorm folded into the linear layers. Crops are
/// independent, so each runs through the whole network on its own: one crop's activations
/// (≤ 1 MB for Small()) stay in cache, the crops are shared among torch's intra-op threads in
/// one parallel region, each thread with a workspace sized once and reused (MACHINE.md: fresh
/// memory is slow here), and the BLAS runs single-threaded inside it (OpenBLAS's own threads
/// would contend with those). Matches PointNetEvaluatorNet in eval mode.
class PointNetInference {
 public:
  /// Copies the weights of `net` (its running statistics; `net` may be in either mode).
  explicit PointNetInference(const PointNetEvaluatorNetImpl& net);

  /// (crops) -> Q ∈ [0, 1] per crop, for crops laid out as in GroupedBatch::Group.
  /// @pre out_quality.size() == num_points.size() (std::invalid_argument otherwise)
  void Run(std::span<const float> points_xyz, int points_per_crop, std::span<const int> num_points,
           std::span<const float> gripper_xyz, std::span<float> out_quality);

  const PointNetEvaluatorConfig& config() const { return config_; }

 private:
  struct Layer {
    torch::Tensor weight_t;    // [in, out], BatchNorm folded
    std::vector<float> bias;   // [out], BatchNorm folded
    bool relu = true;
  };
  /// One thread's buffers for one crop at a time.
  struct Workspace {
    CropGroupingScratch scratch;
    torch::Tensor sa1_input, sa2_input, global_input, head_input;  // layer inputs
    std::vector<torch::Tensor> sa1, sa2, global, head;             // each layer's output
    std::vector<std::int64_t> sa2_index;
    torch::Tensor sa1_features;   // [S1 × C1], pooled
    torch::Tensor sa2_projected;  // [S1 × W0]: level 2's first layer on each level-1 feature
  };
  std::vector<Layer> FoldMlp(const PointNetEvaluatorNetImpl::Mlp& mlp) const;
  Workspace MakeWorkspace() const;
  /// (one crop's layer inputs in `w`) -> its logit.
  float RunCrop(Workspace& w) const;

  PointNetEvaluatorConfig config_;
  std::vector<Layer> sa1_, sa2_, global_, head_;
  torch::Tensor sa2_feature_weight_t_;     // [C1, W0]: the feature rows of sa2_[0].weight_t
  std::vector<float> sa2_offset_weight_;   // [3 × W0]: its offset rows
  std::vector<Workspace> workspaces_;  // one per thread
};

/// A GraspEvaluator over a PointNetInference: groups each CropBatch (its scene points and
/// gripper points) and runs the network. What LearnedEvaluator runs once it has loaded a file.
class PointNetGraspEvaluator final : public GraspEvaluator {
 public:
  explicit PointNetGraspEvaluator(const PointNetEvaluatorNetImpl& net) : inference_(net) {}

  /// @pre out_quality.size() == crops.num_crops; crops.num_gripper_points() ==
  /// config().gripper_points (std::invalid_argument otherwise).
  void Evaluate(const CropBatch& crops, std::span<float> out_quality) override;

  const PointNetEvaluatorConfig& config() const { return inference_.config(); }

 private:
  PointNetInference inference_;
};

/// Writes `net` and `info` (info.config must equal net.config()) to `path` atomically (a
/// temporary beside it, then a rename). Throws std::runtime_error naming the file.
void SaveEvaluatorModel(const std::filesystem::path& path, const PointNetEvaluatorNetImpl& net,
                        const EvaluatorModelInfo& info);

/// Reads a weights file into a new network (in eval mode) and its info. Throws
/// std::runtime_error "<path>: <problem>" for a missing or unreadable file, a file that is not a
/// weights archive, another format version, a bad architecture, or a missing, misshapen or
/// non-finite tensor.
PointNetEvaluatorNet LoadEvaluatorModel(const std::filesystem::path& path, EvaluatorModelInfo* info);

}  // namespace vfas::core::learned
