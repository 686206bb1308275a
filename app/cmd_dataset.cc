// `vfas dataset`: labelled grasp observations for the learned evaluator (app/dataset_builder.h).

#include <cstdint>
#include <cstdio>
#include <iostream>
#include <memory>
#include <stdexcept>
#include <string>

#include "app/commands.h"
#include "app/dataset_builder.h"

namespace vfas::app::cli {
namespace {

struct DatasetArgs {
  std::string out_dir;
  std::string objects = "all";
  bool overwrite = false;
  GraspDatasetConfig config;
};

int RunDatasetCommand(DatasetArgs& args) {
  GraspDatasetConfig& config = args.config;
  try {
    config.objects = ParseDatasetObjectSet(args.objects);
    config.Validate();
  } catch (const std::invalid_argument& e) {
    std::cerr << "error: " << e.what() << "\n";
    return kExitBadInput;
  }
  std::printf("dataset: %d objects (%s), %d grasps each, seed %llu, %d jobs -> %s\n", config.num_objects,
              args.objects.c_str(), config.grasps_per_object, static_cast<unsigned long long>(config.seed),
              config.jobs, args.out_dir.c_str());
  std::fflush(stdout);
  const auto report = [](const DatasetProgress& p) {
    std::printf("dataset: object %d/%d done (%s): %ld samples, %.1f %% positive, %.0f s, %.1f samples/s\n",
                p.objects_done, p.objects_total, p.last_object.c_str(), p.samples,
                p.samples > 0 ? 100.0 * static_cast<double>(p.positives) / static_cast<double>(p.samples) : 0.0,
                p.elapsed_s, p.elapsed_s > 0 ? static_cast<double>(p.samples) / p.elapsed_s : 0.0);
    std::fflush(stdout);
  };
  nlohmann::json summary;
  try {
    summary = BuildGraspDataset(config, args.out_dir, args.overwrite, report);
  } catch (const std::invalid_argument& e) {
    std::cerr << "error: " << e.what() << "\n";
    return kExitBadInput;
  }
  const nlohmann::json& totals = summary["totals"];
  std::printf("dataset: %ld samples (%.1f %% positive) in %zu shards, %.0f s; summary: %s/summary.json\n",
              totals["samples"].get<long>(), 100.0 * totals["positive_ratio"].get<double>(), summary["shards"].size(),
              summary["timing"]["wall_s"].get<double>(), args.out_dir.c_str());
  return kExitOk;
}

}  // namespace

Command AddDatasetCommand(CLI::App& app) {
  auto args = std::make_shared<DatasetArgs>();
  GraspDatasetConfig& c = args->config;
  CLI::App* cmd = app.add_subcommand(
      "dataset",
      "make labelled grasp observations for the learned evaluator: antipodal grasps and hard negatives on "
      "catalogue and procedural objects, labelled by physics in the twin (close, shake, still held?), seen "
      "by the twin's wrist camera and cropped as the tracker does; writes DIR/shard_NNNN.vgd "
      "(core/grasp_dataset.h) and DIR/summary.json");
  cmd->add_option("--out", args->out_dir, "output folder (created if missing)")->required();
  cmd->add_option("--objects", args->objects, "object set: all (catalogue, then procedural), catalogue, procedural")
      ->capture_default_str();
  cmd->add_option("--num-objects", c.num_objects, "objects in all (catalogue: at most 8)")->capture_default_str();
  cmd->add_option("--grasps-per-object", c.grasps_per_object,
                  "collision-free antipodal candidates labelled per object")
      ->capture_default_str();
  cmd->add_option("--offsets-per-positive", c.offsets_per_positive,
                  "hard negatives (approach, lateral, rotation offsets, in turn) per positive candidate")
      ->capture_default_str();
  cmd->add_option("--collision-negatives", c.collision_negatives_per_candidate,
                  "grasps the open hand collides with, kept as negatives, per candidate")
      ->capture_default_str();
  cmd->add_option("--tabletop-fraction", c.tabletop_fraction,
                  "share of views with the object on a table (the rest float, handover-like)")
      ->capture_default_str();
  cmd->add_option("--point-noise", c.point_noise_m, "Gaussian noise on stored points, m per axis")
      ->capture_default_str();
  cmd->add_option("--seed", c.seed, "random seed: same seed and options give byte-identical shards")
      ->capture_default_str();
  cmd->add_option("--jobs,-j", c.jobs, "worker threads (objects are spread over them)")->capture_default_str();
  cmd->add_option("--shard-size", c.shard_size, "samples per shard file")->capture_default_str();
  cmd->add_option("--label-gravity", c.labeler.gravity_mps2,
                  "the labelled object's weight from the close on, m/s^2, along its own -z (0: weightless)")
      ->capture_default_str();
  cmd->add_option("--label-hang", c.labeler.hang_s, "held still under that weight after the shake, s")
      ->capture_default_str();
  cmd->add_option("--label-max-slip", c.labeler.max_slip_m,
                  "the object moved this far in the hand: slipped, m (inf: only a lost finger contact)")
      ->capture_default_str();
  cmd->add_flag("--overwrite", args->overwrite, "replace a dataset already in the output folder");
  return {cmd, [args] { return RunDatasetCommand(*args); }};
}

}  // namespace vfas::app::cli
