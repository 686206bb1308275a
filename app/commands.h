#pragma once

/// @file
/// The `vfas` subcommands. Each one lives in its own app/cmd_<name>.cc and registers itself on
/// the CLI11 app through an Add<Name>Command function listed in main.cc.

#include <functional>

#include <CLI/CLI.hpp>

namespace vfas::app::cli {

// Exit codes: 0 ok, 1 runtime failure, 2 bad input (command line, scenario, data files).
inline constexpr int kExitOk = 0;
inline constexpr int kExitRuntime = 1;
inline constexpr int kExitBadInput = 2;

/// A registered subcommand: `run` is called once, after parsing, when `subcommand` was given.
/// It returns the exit code; it may throw (main reports std::exception as a runtime failure).
struct Command {
  CLI::App* subcommand = nullptr;
  std::function<int()> run;
};

/// `vfas sim SCENARIO`: the scenario open loop, the robot following its scripted trajectory.
Command AddSimCommand(CLI::App& app);

/// `vfas plan SCENARIO`: a replanning scenario, the scripted goal through planner::GoalWrapper.
Command AddPlanCommand(CLI::App& app);

/// `vfas dataset --out DIR ...`: labelled grasp observations for the learned evaluator
/// (app/dataset_builder.h).
Command AddDatasetCommand(CLI::App& app);
/// `vfas run SCENARIO`: one closed-loop grasp or handover episode (app/episode_runner.h).
Command AddRunCommand(CLI::App& app);

/// `vfas train --data DIR --out MODEL.pt`: trains the learned grasp evaluator (app/cmd_train.cc).
Command AddTrainCommand(CLI::App& app);

/// `vfas eval-evaluator --data DIR --model MODEL.pt`: learned vs geometric evaluator metrics.
Command AddEvalEvaluatorCommand(CLI::App& app);
/// `vfas campaign CAMPAIGN.yaml --out DIR`: a campaign's episodes, its tables, plots and videos.
Command AddCampaignCommand(CLI::App& app);
/// `vfas campaign-merge OUT SHARD_DIR...`: joins the shards of a campaign run with --shard.
Command AddCampaignMergeCommand(CLI::App& app);
/// `vfas track RECORDING --seed-pose "x y z qx qy qz qw"`: the tracker alone on a recording
/// (app/track_runner.h).
Command AddTrackCommand(CLI::App& app);

}  // namespace vfas::app::cli
