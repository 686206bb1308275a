// `vfas train`: trains the learned grasp evaluator on a dataset of `vfas dataset` shards.

#include <chrono>
#include <cstdint>
#include <cstdio>
#include <iostream>
#include <memory>
#include <sstream>
#include <stdexcept>
#include <string>

#include "app/commands.h"
#include "core/grasp_dataset.h"
#include "core/learned/evaluator_training.h"

namespace vfas::app::cli {
namespace {

struct TrainArgs {
  std::string data_dir;
  std::string out_path;
  std::string arch = "small";
  core::learned::EvaluatorTrainingConfig config;
};

/// The command line that reproduces this run (every setting spelled out).
std::string CanonicalCommand(const TrainArgs& a) {
  const core::learned::EvaluatorTrainingConfig& c = a.config;
  std::ostringstream s;
  s << "vfas train --data " << a.data_dir << " --out " << a.out_path << " --arch " << a.arch << " --epochs "
    << c.epochs << " --batch " << c.batch_size << " --seed " << c.seed << " --val-objects " << c.held_out_objects
    << " --val-grasps " << c.val_grasp_fraction << " --lr " << c.learning_rate << " --final-lr "
    << c.final_learning_rate << " --point-noise " << c.point_noise_m << " --dropout " << c.max_point_dropout
    << " --threads " << c.num_threads;
  if (!c.init_path.empty()) s << " --init " << c.init_path.string();
  return s.str();
}

int RunTrainCommand(TrainArgs& args) {
  using Clock = std::chrono::steady_clock;
  const Clock::time_point start = Clock::now();
  core::learned::EvaluatorTrainingConfig& config = args.config;
  core::GraspDataset data;
  try {
    config.arch = core::learned::PointNetEvaluatorConfig::FromName(args.arch);
    config.out_path = args.out_path;
    config.command = CanonicalCommand(args);
    config.Validate();
    data = core::LoadGraspDataset(args.data_dir);
  } catch (const std::exception& e) {
    std::cerr << "error: " << e.what() << "\n";
    return kExitBadInput;
  }
  int successes = 0;
  for (std::uint8_t l : data.label) successes += l;
  std::printf("%s\ndataset %s: %d samples of %zu objects, %d successes (%.1f %%), %d points per crop\n",
              config.command.c_str(), args.data_dir.c_str(), data.size(), data.object_names.size(), successes,
              100.0 * successes / std::max(1, data.size()), data.points_per_crop);
  std::fflush(stdout);
  core::learned::TrainingResult result;
  try {
    result = core::learned::TrainEvaluator(data, config, &std::cout);
  } catch (const std::invalid_argument& e) {
    std::cerr << "error: " << e.what() << "\n";
    return kExitBadInput;
  }
  const core::learned::EpochStats& last = result.epochs.back();
  std::printf("wrote %s after %.1f min; held-out objects:", args.out_path.c_str(),
              std::chrono::duration<double>(Clock::now() - start).count() / 60.0);
  for (const std::string& name : result.split.held_out_objects) std::printf(" %s", name.c_str());
  std::printf("\nheld-out AUC %.4f, validation-grasp AUC %.4f\n", last.held_out.auc, last.val_grasps.auc);
  return kExitOk;
}

}  // namespace

Command AddTrainCommand(CLI::App& app) {
  auto args = std::make_shared<TrainArgs>();
  core::learned::EvaluatorTrainingConfig& c = args->config;
  CLI::App* cmd = app.add_subcommand("train", "train the learned grasp evaluator on `vfas dataset` shards");
  cmd->add_option("--data", args->data_dir, "dataset folder (shard_*.vgd)")->required();
  cmd->add_option("--out", args->out_path, "weights file, written after every epoch")->required();
  cmd->add_option("--arch", args->arch, "network size: small (real time) or full (6-DOF GraspNet layout)")
      ->capture_default_str();
  cmd->add_option("--epochs", c.epochs, "passes over the training samples")->capture_default_str();
  cmd->add_option("--batch", c.batch_size, "samples per batch")->capture_default_str();
  cmd->add_option("--seed", c.seed, "seed of the split, initialisation and augmentation")->capture_default_str();
  cmd->add_option("--val-objects", c.held_out_objects, "objects held out of training")->capture_default_str();
  cmd->add_option("--val-grasps", c.val_grasp_fraction, "share of the training objects' grasps held out")
      ->capture_default_str();
  cmd->add_option("--lr", c.learning_rate, "Adam's initial learning rate")->capture_default_str();
  cmd->add_option("--final-lr", c.final_learning_rate, "learning rate at the end of the cosine decay")
      ->capture_default_str();
  cmd->add_option("--point-noise", c.point_noise_m,
                  "σ of the Gaussian noise added to every coordinate, m (FACTS.md: 0.002; 0 for data that "
                  "already carries it)")
      ->capture_default_str();
  cmd->add_option("--dropout", c.max_point_dropout, "largest share of a crop's points dropped at random")
      ->capture_default_str();
  cmd->add_option("--init", c.init_path,
                  "weights to start from (fine-tuning; same --arch), e.g. the shipped model on relabelled data")
      ->check(CLI::ExistingFile);
  cmd->add_option("--threads", c.num_threads, "torch intra-op threads")->capture_default_str();
  cmd->add_option("--log-every", c.log_every_batches, "a progress line every this many batches")
      ->capture_default_str();
  return {cmd, [args] { return RunTrainCommand(*args); }};
}

}  // namespace vfas::app::cli
