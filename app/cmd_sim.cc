// `vfas sim`: a scenario open loop on the twin.

#include <cstdint>
#include <cstdio>
#include <iostream>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "app/commands.h"
#include "app/scenario.h"
#include "app/sim_runner.h"

namespace vfas::app::cli {
namespace {

struct SimArgs {
  std::string scenario_path;
  SimOptions options;
  double duration_s = 0.0;
  std::uint64_t seed = 0;
  std::vector<std::string> settings;  // --set KEY.PATH=YAML_VALUE, in order
  CLI::Option* duration_opt = nullptr;
  CLI::Option* seed_opt = nullptr;
};

int RunSimCommand(SimArgs& args) {
  if (*args.duration_opt) args.options.duration_s = args.duration_s;
  std::vector<ScenarioOverride> overrides;
  for (const std::string& setting : args.settings) {
    const std::size_t equals = setting.find('=');
    if (equals == std::string::npos || equals == 0) {
      std::cerr << "error: --set " << setting << ": expected KEY.PATH=YAML_VALUE, e.g. --set human.participant=p3\n";
      return kExitBadInput;
    }
    overrides.push_back({setting.substr(0, equals), setting.substr(equals + 1)});
  }
  // the scenario's own seed, so that the seeds derived from it (turntable, human) follow
  if (*args.seed_opt) overrides.push_back({"seed", std::to_string(args.seed)});
  Scenario scenario;
  try {
    scenario = LoadScenario(args.scenario_path, overrides);
  } catch (const ScenarioError& e) {
    std::cerr << "error: " << e.what() << "\n";
    return kExitBadInput;
  }
  const SimOptions& options = args.options;
  try {
    const nlohmann::json summary = RunSim(scenario, options);
    std::printf("%s: %.2f s simulated in %.2f s wall (physics %.1fx real time), %d frames\n",
                scenario.name.c_str(), summary["simulated_s"].get<double>(), summary["wall_s"].get<double>(),
                summary["physics_real_time_factor"].get<double>(), summary["frames"].get<int>());
    if (!options.video_path.empty()) std::printf("video: %s\n", options.video_path.c_str());
    if (!options.frames_dir.empty()) std::printf("frames: %s\n", options.frames_dir.c_str());
    if (!options.json_path.empty()) std::printf("summary: %s\n", options.json_path.c_str());
  } catch (const std::invalid_argument& e) {
    std::cerr << "error: " << args.scenario_path << ": " << e.what() << "\n";
    return kExitBadInput;
  }
  return kExitOk;
}

}  // namespace

Command AddSimCommand(CLI::App& app) {
  auto args = std::make_shared<SimArgs>();
  CLI::App* cmd = app.add_subcommand("sim", "run a scenario on the twin, the robot following its scripted trajectory");
  cmd->add_option("scenario", args->scenario_path, "scenario YAML file")->required();
  cmd->add_option("--video", args->options.video_path, "write an MP4: third-person view | wrist RGB | wrist depth");
  cmd->add_option("--frames", args->options.frames_dir, "write PNG frames into this folder");
  args->duration_opt = cmd->add_option("--duration", args->duration_s, "simulated seconds (overrides the scenario)")
                           ->check(CLI::PositiveNumber);
  args->seed_opt = cmd->add_option("--seed", args->seed,
                                   "random seed: sets the scenario's `seed` (after any --set), which every "
                                   "random choice derives from");
  cmd->add_option("--set", args->settings,
                  "KEY.PATH=YAML_VALUE: change a scenario value before it is read, e.g. "
                  "--set turntable.riders[0].radius_m=0.06 (repeatable, applied in order)")
      ->expected(1)
      ->multi_option_policy(CLI::MultiOptionPolicy::TakeAll);
  cmd->add_option("--json", args->options.json_path, "write a JSON summary");
  return {cmd, [args] { return RunSimCommand(*args); }};
}

}  // namespace vfas::app::cli
