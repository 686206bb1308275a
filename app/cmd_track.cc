// `vfas track`: the VFAS tracker alone on a recording.

#include <cstdint>
#include <cstdio>
#include <iostream>
#include <memory>
#include <stdexcept>
#include <string>

#include "app/commands.h"
#include "app/track_runner.h"
#include "hw/tum_recording.h"

namespace vfas::app::cli {
namespace {

struct TrackArgs {
  TrackOptions options;
  std::string seed_pose;
  std::string evaluator = "learned";
  bool fixed_seed = false;
  std::uint64_t tracker_seed = 1;
  double max_association_difference_s = 0.02;
};

int RunTrackCommand(TrackArgs& args) {
  TrackOptions& options = args.options;
  try {
    options.T_base_seed = ParseSeedPose(args.seed_pose);
    if (args.evaluator == "geometric") {
      options.evaluator = EvaluatorKind::kGeometric;
    } else if (args.evaluator == "learned") {
      options.evaluator = EvaluatorKind::kLearned;
    } else {
      throw std::invalid_argument("unknown evaluator '" + args.evaluator + "' (known: geometric, learned)");
    }
    options.follow = !args.fixed_seed;
    options.tracker.seed = args.tracker_seed;
    options.reader.max_association_difference_s = args.max_association_difference_s;
    options.Validate();
  } catch (const std::invalid_argument& e) {
    std::cerr << "error: " << e.what() << "\n";
    return kExitBadInput;
  }
  nlohmann::json summary;
  try {
    summary = RunTrack(options);
  } catch (const hw::RecordingError& e) {
    std::cerr << "error: " << e.what() << "\n";
    return kExitBadInput;
  } catch (const std::invalid_argument& e) {
    std::cerr << "error: " << options.recording_dir << ": " << e.what() << "\n";
    return kExitBadInput;
  }
  std::printf("%s: %d of %d frames tracked (mean score %.3f, %.1f ms per step), %.2f s wall\n",
              options.recording_dir.c_str(), summary["frames_valid"].get<int>(),
              summary["frames_stepped"].get<int>(), summary["mean_score"].get<double>(),
              summary["mean_step_ms"].get<double>(), summary["wall_s"].get<double>());
  const nlohmann::json& reader = summary["reader"];
  const int left_out = reader["unpaired_rgb"].get<int>() + reader["frames_without_pose"].get<int>();
  if (left_out > 0) {
    std::printf("left out: %d colour images without depth, %d frames without a pose\n",
                reader["unpaired_rgb"].get<int>(), reader["frames_without_pose"].get<int>());
  }
  if (!options.video_path.empty()) std::printf("video: %s\n", options.video_path.c_str());
  if (!options.json_path.empty()) std::printf("trajectory: %s\n", options.json_path.c_str());
  return kExitOk;
}

}  // namespace

Command AddTrackCommand(CLI::App& app) {
  auto args = std::make_shared<TrackArgs>();
  CLI::App* cmd = app.add_subcommand(
      "track", "run the VFAS tracker alone on a recording (TUM RGB-D layout with camera.yaml; docs/hardware.md)");
  cmd->add_option("recording", args->options.recording_dir, "recording folder")->required();
  cmd->add_option("--seed-pose", args->seed_pose,
                  "first seed grasp \"x y z qx qy qz qw\" in the recording's base frame (m; the camera frame "
                  "when the recording has no extrinsics)")
      ->required();
  cmd->add_option("--video", args->options.video_path, "write an MP4: wrist RGB with the tracked grasp | depth | chart");
  cmd->add_option("--json", args->options.json_path, "write the tracked grasp trajectory, per frame");
  cmd->add_option("--evaluator", args->evaluator, "grasp evaluator: learned (the shipped network) or geometric")
      ->capture_default_str();
  cmd->add_option("--weights", args->options.weights_path,
                  "learned evaluator weights (default: the shipped assets/models/vfas_evaluator_small.pt)");
  cmd->add_flag("--fixed-seed", args->fixed_seed, "sample around the first seed on every frame (no G_s update)");
  cmd->add_option("--tracker-seed", args->tracker_seed, "seed of the tracker's sampling and noise")
      ->capture_default_str();
  cmd->add_option("--max-frames", args->options.max_frames, "stop after this many frames (0: all)")
      ->check(CLI::NonNegativeNumber);
  cmd->add_option("--max-depth", args->options.video_max_depth_m, "far end of the depth panel's colours, m")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  cmd->add_option("--max-association", args->max_association_difference_s,
                  "largest colour-depth timestamp difference paired, s (TUM's associate.py: 0.02)")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  return {cmd, [args] { return RunTrackCommand(*args); }};
}

}  // namespace vfas::app::cli
