// `vfas plan` as a user runs it: a replanning scenario, its JSON summary, and bad input.

#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>

#include <sys/wait.h>
#include <unistd.h>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "tests/app/vfas_cli.h"

namespace {

using vfas::test::CliResult;
using vfas::test::RunVfas;
using Result = CliResult;

TEST(PlanCliTest, GoesAroundTheWallWithoutCollisionAndWritesJson) {
  const auto json = std::filesystem::temp_directory_path() / ("plan_cli_" + std::to_string(::getpid()) + ".json");
  const Result r = RunVfas("plan " + std::string(VFAS_SOURCE_DIR) +
                           "/scenarios/replan_goal_behind_obstacle.yaml --duration 4.5 --json " + json.string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("no collision"), std::string::npos) << r.output;
  std::ifstream in(json);
  const nlohmann::json s = nlohmann::json::parse(in);
  EXPECT_FALSE(s["collision"].get<bool>()) << s.dump(2);
  EXPECT_GE(s["num_replans"].get<int>(), 1) << s.dump(2);
  EXPECT_GT(s["min_clearance_m"].get<double>(), 0.0);
  EXPECT_TRUE(s["replans"][0].contains("total_time_s"));
  EXPECT_TRUE(s.contains("goal_reached"));
  std::filesystem::remove(json);
}

TEST(PlanCliTest, ScenarioWithoutGoalExitsWithTwo) {
  const Result r = RunVfas("plan " + std::string(VFAS_SOURCE_DIR) + "/scenarios/default.yaml --duration 0.1");
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("no goal"), std::string::npos) << r.output;
  EXPECT_EQ(RunVfas("plan").exit_code, 2);
  EXPECT_EQ(RunVfas("plan /nonexistent/replan.yaml").exit_code, 2);
}

}  // namespace
