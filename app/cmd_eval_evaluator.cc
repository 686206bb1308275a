// `vfas eval-evaluator`: the learned evaluator beside the geometric one on a dataset's samples
// (by default those of the objects the model was trained without).

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <iostream>
#include <map>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "app/commands.h"
#include "core/geometric_evaluator.h"
#include "core/grasp_crop.h"
#include "core/grasp_dataset.h"
#include "core/learned/evaluator_metrics.h"
#include "core/learned/evaluator_training.h"
#include "core/learned/learned_evaluator.h"

namespace vfas::app::cli {
namespace {

using core::learned::BinaryMetrics;
using core::learned::CalcBinaryMetrics;

struct EvalArgs {
  std::string data_dir;
  std::string model_path;
  std::string split = "heldout";
  int batch = 64;
  int threads = 2;
};

void PrintRow(const char* name, const BinaryMetrics& m, double ms_per_crop) {
  std::printf("  %-10s accuracy %.4f  precision %.4f  recall %.4f  AUC %.4f  (%.3f ms/crop)\n", name, m.accuracy,
              m.precision, m.recall, m.auc, ms_per_crop);
}

int RunEvalCommand(const EvalArgs& args) {
  using Clock = std::chrono::steady_clock;
  core::GraspDataset data;
  std::unique_ptr<core::learned::LearnedEvaluator> learned;
  try {
    data = core::LoadGraspDataset(args.data_dir);
    learned = std::make_unique<core::learned::LearnedEvaluator>(args.model_path, args.threads);
  } catch (const std::exception& e) {
    std::cerr << "error: " << e.what() << "\n";
    return kExitBadInput;
  }
  const core::learned::EvaluatorModelInfo& info = learned->info();
  std::vector<int> indices;
  if (args.split == "heldout") {
    indices = core::learned::SamplesOfObjects(data, info.held_out_objects);
    if (indices.empty()) {
      std::cerr << "error: " << args.data_dir << " has no samples of the model's held-out objects (";
      for (const std::string& name : info.held_out_objects) std::cerr << " " << name;
      std::cerr << " ); use --split all\n";
      return kExitBadInput;
    }
  } else {
    indices.resize(data.size());
    for (int i = 0; i < data.size(); ++i) indices[i] = i;
  }
  const std::vector<std::uint8_t> labels = core::learned::LabelsOf(data, indices);
  const std::vector<float> gripper = core::PandaGripperSurfacePoints(info.config.gripper_points);

  // (samples) -> qualities, by both evaluators on the same crops
  Clock::time_point t0 = Clock::now();
  const std::vector<float> q_learned = core::learned::EvaluateSamples(*learned, data, indices, gripper, args.batch);
  const double learned_ms = std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
  core::GeometricEvaluator geometric;
  t0 = Clock::now();
  const std::vector<float> q_geometric = core::learned::EvaluateSamples(geometric, data, indices, gripper, args.batch);
  const double geometric_ms = std::chrono::duration<double, std::milli>(Clock::now() - t0).count();

  int successes = 0;
  for (std::uint8_t l : labels) successes += l;
  std::printf("model %s (%s, %.1f MFLOP/crop); data %s; split %s: %zu samples, %d successes (%.1f %%)\n",
              args.model_path.c_str(), info.config.name.c_str(), info.config.FlopsPerCrop() / 1e6,
              args.data_dir.c_str(), args.split.c_str(), indices.size(), successes,
              100.0 * successes / std::max<std::size_t>(1, indices.size()));
  std::printf("held-out objects of the model:");
  for (const std::string& name : info.held_out_objects) std::printf(" %s", name.c_str());
  std::printf("\noverall (a quality above 0.5 predicts success):\n");
  const BinaryMetrics learned_all = CalcBinaryMetrics(q_learned, labels);
  PrintRow("learned", learned_all, learned_ms / std::max<std::size_t>(1, indices.size()));
  PrintRow("geometric", CalcBinaryMetrics(q_geometric, labels), geometric_ms / std::max<std::size_t>(1, indices.size()));

  // per object, in name order
  std::map<std::string, std::vector<int>> by_object;  // positions into indices
  for (std::size_t k = 0; k < indices.size(); ++k) by_object[data.object_names[data.object_index[indices[k]]]].push_back(static_cast<int>(k));
  std::printf("per object:%*s learned: acc   prec  rec   AUC    | geometric: acc   prec  rec   AUC\n", 18, "");
  for (const auto& [name, positions] : by_object) {
    std::vector<float> ql, qg;
    std::vector<std::uint8_t> l;
    for (int k : positions) {
      ql.push_back(q_learned[k]);
      qg.push_back(q_geometric[k]);
      l.push_back(labels[k]);
    }
    const BinaryMetrics a = CalcBinaryMetrics(ql, l), b = CalcBinaryMetrics(qg, l);
    std::printf("  %-20s n %5d succ %5.1f %% | %.3f %.3f %.3f %.4f | %.3f %.3f %.3f %.4f\n", name.c_str(), a.count,
                100.0 * a.positives / std::max(1, a.count), a.accuracy, a.precision, a.recall, a.auc, b.accuracy,
                b.precision, b.recall, b.auc);
  }
  std::printf("AUC %.4f\n", learned_all.auc);
  return kExitOk;
}

}  // namespace

Command AddEvalEvaluatorCommand(CLI::App& app) {
  auto args = std::make_shared<EvalArgs>();
  CLI::App* cmd = app.add_subcommand(
      "eval-evaluator", "accuracy, precision, recall and AUC of the learned evaluator beside the geometric one");
  cmd->add_option("--data", args->data_dir, "dataset folder (shard_*.vgd)")->required();
  cmd->add_option("--model", args->model_path, "weights file of `vfas train`")->required();
  cmd->add_option("--split", args->split, "heldout: the model's held-out objects; all: every sample")
      ->check(CLI::IsMember({"heldout", "all"}))
      ->capture_default_str();
  cmd->add_option("--batch", args->batch, "crops per evaluator call")->check(CLI::PositiveNumber)->capture_default_str();
  cmd->add_option("--threads", args->threads, "torch intra-op threads")->check(CLI::NonNegativeNumber)->capture_default_str();
  return {cmd, [args] { return RunEvalCommand(*args); }};
}

}  // namespace vfas::app::cli
