// The `vfas` command line: one subcommand per app/cmd_<name>.cc (app/commands.h).

#include <exception>
#include <iostream>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <spdlog/spdlog.h>

#include "app/commands.h"
#include "app/process_memory.h"

int main(int argc, char** argv) {
  namespace cli = vfas::app::cli;
  vfas::app::KeepFreedMemoryInProcess();
  CLI::App app{"vfas: closed-loop grasping and human-to-robot handover (VFAS-Grasp) on a Panda digital twin"};
  app.set_version_flag("--version", std::string("vfas ") + VFAS_VERSION);
  app.require_subcommand(1);
  bool verbose = false;
  app.add_flag("-v,--verbose", verbose, "log progress");

  const std::vector<cli::Command> commands = {
      cli::AddSimCommand(app),
      cli::AddPlanCommand(app),
      cli::AddDatasetCommand(app),
      cli::AddRunCommand(app),
      cli::AddTrainCommand(app),
      cli::AddEvalEvaluatorCommand(app),
      cli::AddCampaignCommand(app),
      cli::AddCampaignMergeCommand(app),
      cli::AddTrackCommand(app),
  };

  try {
    app.parse(argc, argv);
  } catch (const CLI::Success& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    app.exit(e);
    return cli::kExitBadInput;
  }
  spdlog::set_level(verbose ? spdlog::level::info : spdlog::level::warn);

  for (const cli::Command& command : commands) {
    if (!command.subcommand->parsed()) continue;
    try {
      return command.run();
    } catch (const std::exception& e) {
      std::cerr << "error: " << e.what() << "\n";
      return cli::kExitRuntime;
    }
  }
  return cli::kExitBadInput;
}
