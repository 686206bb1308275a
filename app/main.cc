// The `vfas` command line.

#include <cstdio>
#include <iostream>
#include <optional>
#include <stdexcept>
#include <string>

#include <CLI/CLI.hpp>
#include <spdlog/spdlog.h>

#include "app/process_memory.h"
#include "app/scenario.h"
#include "app/sim_runner.h"

namespace {

// Exit codes: 0 ok, 1 runtime failure, 2 bad input (command line or scenario).
constexpr int kExitRuntime = 1;
constexpr int kExitBadInput = 2;

int RunSimCommand(const std::string& scenario_path, const vfas::app::SimOptions& options) {
  vfas::app::Scenario scenario;
  try {
    scenario = vfas::app::LoadScenario(scenario_path);
  } catch (const vfas::app::ScenarioError& e) {
    std::cerr << "error: " << e.what() << "\n";
    return kExitBadInput;
  }
  try {
    const nlohmann::json summary = vfas::app::RunSim(scenario, options);
    std::printf("%s: %.2f s simulated in %.2f s wall (physics %.1fx real time), %d frames\n",
                scenario.name.c_str(), summary["simulated_s"].get<double>(), summary["wall_s"].get<double>(),
                summary["physics_real_time_factor"].get<double>(), summary["frames"].get<int>());
    if (!options.video_path.empty()) std::printf("video: %s\n", options.video_path.c_str());
    if (!options.frames_dir.empty()) std::printf("frames: %s\n", options.frames_dir.c_str());
    if (!options.json_path.empty()) std::printf("summary: %s\n", options.json_path.c_str());
  } catch (const std::invalid_argument& e) {
    std::cerr << "error: " << scenario_path << ": " << e.what() << "\n";
    return kExitBadInput;
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  vfas::app::KeepFreedMemoryInProcess();
  CLI::App app{"vfas: closed-loop grasping and human-to-robot handover (VFAS-Grasp) on a Panda digital twin"};
  app.set_version_flag("--version", std::string("vfas ") + VFAS_VERSION);
  app.require_subcommand(1);
  bool verbose = false;
  app.add_flag("-v,--verbose", verbose, "log progress");

  std::string scenario_path;
  vfas::app::SimOptions sim;
  double duration_s = 0.0;
  std::uint64_t seed = 0;
  CLI::App* sim_cmd = app.add_subcommand("sim", "run a scenario on the twin, the robot following its scripted trajectory");
  sim_cmd->add_option("scenario", scenario_path, "scenario YAML file")->required();
  sim_cmd->add_option("--video", sim.video_path, "write an MP4: third-person view | wrist RGB | wrist depth");
  sim_cmd->add_option("--frames", sim.frames_dir, "write PNG frames into this folder");
  auto* duration_opt = sim_cmd->add_option("--duration", duration_s, "simulated seconds (overrides the scenario)")
                           ->check(CLI::PositiveNumber);
  auto* seed_opt = sim_cmd->add_option("--seed", seed, "random seed (overrides the scenario)");
  sim_cmd->add_option("--json", sim.json_path, "write a JSON summary");

  try {
    app.parse(argc, argv);
  } catch (const CLI::Success& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    app.exit(e);
    return kExitBadInput;
  }
  spdlog::set_level(verbose ? spdlog::level::info : spdlog::level::warn);

  try {
    if (sim_cmd->parsed()) {
      if (*duration_opt) sim.duration_s = duration_s;
      if (*seed_opt) sim.seed = seed;
      return RunSimCommand(scenario_path, sim);
    }
  } catch (const std::exception& e) {
    std::cerr << "error: " << e.what() << "\n";
    return kExitRuntime;
  }
  return kExitBadInput;
}
