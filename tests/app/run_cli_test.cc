// `vfas run` as a user runs it: help, and bad command lines exit with 2 and say why.

#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>

#include <sys/wait.h>

#include <gtest/gtest.h>

#include "tests/app/vfas_cli.h"

namespace {

using vfas::test::CliResult;
using vfas::test::RunVfas;
using Result = CliResult;

const std::string kDemo = std::string(VFAS_SOURCE_DIR) + "/scenarios/demo_handover.yaml";

TEST(RunCliTest, HelpListsTheOptions) {
  const Result top = RunVfas("--help");
  EXPECT_EQ(top.exit_code, 0);
  EXPECT_NE(top.output.find("run"), std::string::npos) << top.output;
  const Result help = RunVfas("run --help");
  EXPECT_EQ(help.exit_code, 0) << help.output;
  for (const char* option : {"--video", "--json", "--seed", "--latency", "--method", "--record", "--set", "fixed:50ms"}) {
    EXPECT_NE(help.output.find(option), std::string::npos) << option << "\n" << help.output;
  }
}

TEST(RunCliTest, BadLatencyExitsWithTwoAndSaysWhatIsAccepted) {
  for (const char* latency : {"fast", "fixed:50", "fixed:-5ms", "fixed:ms", "fixed:20s"}) {
    const Result r = RunVfas("run " + kDemo + " --latency " + latency);
    EXPECT_EQ(r.exit_code, 2) << latency << "\n" << r.output;
    EXPECT_NE(r.output.find("latency"), std::string::npos) << r.output;
    EXPECT_NE(r.output.find("fixed:50ms"), std::string::npos) << r.output;
  }
}

TEST(RunCliTest, UnknownMethodExitsWithTwo) {
  const Result r = RunVfas("run " + kDemo + " --method blind");
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("--method"), std::string::npos) << r.output;
}

TEST(RunCliTest, AScenarioWithoutAJudgeExitsWithTwo) {
  const auto path = std::filesystem::temp_directory_path() / ("run_no_judge_" + std::to_string(::getpid()) + ".yaml");
  std::ofstream(path) << "duration_s: 1.0\nobjects:\n  - {name: can, model: can, pose: {xyz: [0.5, 0.0, 0.0]}}\n";
  const Result r = RunVfas("run " + path.string());
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("judge"), std::string::npos) << r.output;
  std::filesystem::remove(path);
}

TEST(RunCliTest, MissingScenarioExitsWithTwo) {
  const Result r = RunVfas("run /nonexistent/scenario.yaml --latency fixed:50ms");
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("/nonexistent/scenario.yaml"), std::string::npos) << r.output;
}

}  // namespace
