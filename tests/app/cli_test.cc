// The `vfas` executable as a user runs it: exit codes and messages.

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

std::string WriteScenario(const std::string& name, const std::string& text) {
  const auto path = std::filesystem::temp_directory_path() / (name + "_" + std::to_string(::getpid()) + ".yaml");
  std::ofstream(path) << text;
  return path.string();
}

TEST(CliTest, VersionAndHelp) {
  const Result version = RunVfas("--version");
  EXPECT_EQ(version.exit_code, 0);
  EXPECT_NE(version.output.find("vfas 0."), std::string::npos) << version.output;
  const Result help = RunVfas("--help");
  EXPECT_EQ(help.exit_code, 0);
  EXPECT_NE(help.output.find("sim"), std::string::npos);
}

TEST(CliTest, MissingScenarioFileExitsWithTwo) {
  const Result r = RunVfas("sim /nonexistent/scenario.yaml");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.output.find("/nonexistent/scenario.yaml"), std::string::npos) << r.output;
}

TEST(CliTest, UnknownKeyExitsWithTwoNamingFileLineAndKey) {
  const std::string path = WriteScenario("unknown_key", "duration_s: 1.0\nphysics:\n  time_stp_s: 0.001\n");
  const Result r = RunVfas("sim " + path);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.output.find(path + ":3:"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("time_stp_s"), std::string::npos) << r.output;
  std::filesystem::remove(path);
}

TEST(CliTest, ConfigurationTheTwinRejectsExitsWithTwo) {
  // joint 4 of the Panda cannot be positive
  const std::string path = WriteScenario("bad_q", "duration_s: 0.1\nrobot:\n  q_initial: [0, 0, 0, 0.5, 0, 1.5, 0.7]\n");
  const Result r = RunVfas("sim " + path);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.output.find("panda_joint4"), std::string::npos) << r.output;
  std::filesystem::remove(path);
}

TEST(CliTest, BadCommandLineExitsWithTwo) {
  EXPECT_EQ(RunVfas("sim").exit_code, 2);
  EXPECT_EQ(RunVfas("sim x.yaml --duration -3").exit_code, 2);
  EXPECT_EQ(RunVfas("fly").exit_code, 2);
}

TEST(CliTest, RunsTheDefaultScenarioAndWritesJson) {
  const auto json = std::filesystem::temp_directory_path() / ("cli_default_" + std::to_string(::getpid()) + ".json");
  const Result r = RunVfas("sim " + std::string(VFAS_SOURCE_DIR) + "/scenarios/default.yaml --duration 0.2 --seed 3 --json " + json.string());
  EXPECT_EQ(r.exit_code, 0) << r.output;
  std::ifstream in(json);
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_NE(text.find("\"seed\": 3"), std::string::npos) << text;
  std::filesystem::remove(json);
}

}  // namespace
