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

}  // namespace vfas::app::cli
