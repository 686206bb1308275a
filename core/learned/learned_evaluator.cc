#include "core/learned/learned_evaluator.h"

#include <stdexcept>
#include <string>

#include "core/learned/pointnet_model.h"

namespace vfas::core::learned {

std::filesystem::path DefaultEvaluatorWeightsPath() {
  return std::filesystem::path(VFAS_SOURCE_DIR) / "assets" / "models" / "vfas_evaluator_small.pt";
}

struct LearnedEvaluator::Impl {
  EvaluatorModelInfo info;
  PointNetEvaluatorNet net{nullptr};
  std::unique_ptr<PointNetGraspEvaluator> evaluator;
};

LearnedEvaluator::LearnedEvaluator(const std::filesystem::path& weights_path, int num_threads)
    : impl_(std::make_unique<Impl>()) {
  if (num_threads < 0) {
    throw std::invalid_argument("LearnedEvaluator: num_threads must be >= 0, got " + std::to_string(num_threads));
  }
  if (num_threads > 0) torch::set_num_threads(num_threads);
  impl_->net = LoadEvaluatorModel(weights_path, &impl_->info);
  impl_->evaluator = std::make_unique<PointNetGraspEvaluator>(*impl_->net);
}

LearnedEvaluator::~LearnedEvaluator() = default;

void LearnedEvaluator::Evaluate(const CropBatch& crops, std::span<float> out_quality) {
  impl_->evaluator->Evaluate(crops, out_quality);
}

const EvaluatorModelInfo& LearnedEvaluator::info() const { return impl_->info; }

}  // namespace vfas::core::learned
