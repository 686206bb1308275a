// `vfas plan`: a replanning scenario on the twin, the arm driven by planner::GoalWrapper.

#include <cstdio>
#include <iostream>
#include <memory>
#include <stdexcept>
#include <string>

#include "app/commands.h"
#include "app/plan_runner.h"
#include "app/scenario.h"
#include "planner/replanner.h"

namespace vfas::app::cli {
namespace {

struct PlanArgs {
  std::string scenario_path;
  PlanOptions options;
  double duration_s = 0.0;
  CLI::Option* duration_opt = nullptr;
};

int RunPlanCommand(PlanArgs& args) {
  if (*args.duration_opt) args.options.duration_s = args.duration_s;
  Scenario scenario;
  try {
    scenario = LoadScenario(args.scenario_path);
  } catch (const ScenarioError& e) {
    std::cerr << "error: " << e.what() << "\n";
    return kExitBadInput;
  }
  planner::SilenceOmplInfo();
  const PlanOptions& options = args.options;
  try {
    const nlohmann::json summary = RunPlan(scenario, options);
    std::printf("%s: %.2f s simulated in %.2f s wall; goal %s, min clearance %.3f m, %d replans (median %s), %s\n",
                scenario.name.c_str(), summary["simulated_s"].get<double>(), summary["wall_s"].get<double>(),
                summary["goal_reached"].get<bool>() ? "reached" : "not reached",
                summary["min_clearance_m"].get<double>(), summary["num_replans"].get<int>(),
                summary["replan_time_median_s"].is_null()
                    ? "-"
                    : (std::to_string(summary["replan_time_median_s"].get<double>() * 1e3) + " ms").c_str(),
                summary["collision"].get<bool>() ? "COLLISION" : "no collision");
    if (!options.video_path.empty()) std::printf("video: %s\n", options.video_path.c_str());
    if (!options.json_path.empty()) std::printf("summary: %s\n", options.json_path.c_str());
  } catch (const std::invalid_argument& e) {
    std::cerr << "error: " << args.scenario_path << ": " << e.what() << "\n";
    return kExitBadInput;
  }
  return kExitOk;
}

}  // namespace

Command AddPlanCommand(CLI::App& app) {
  auto args = std::make_shared<PlanArgs>();
  CLI::App* cmd = app.add_subcommand(
      "plan", "run a replanning scenario on the twin: the scripted goal through the collision-aware GoalWrapper");
  cmd->add_option("scenario", args->scenario_path, "scenario YAML file (with a goal: section)")->required();
  cmd->add_option("--video", args->options.video_path, "write an MP4 of the third-person view");
  cmd->add_option("--json", args->options.json_path, "write a JSON summary");
  args->duration_opt = cmd->add_option("--duration", args->duration_s, "simulated seconds (overrides the scenario)")
                           ->check(CLI::PositiveNumber);
  return {cmd, [args] { return RunPlanCommand(*args); }};
}

}  // namespace vfas::app::cli
