// The replanning sections of a scenario (`vfas plan`): planner, obstacles, goal, human_arm:
// defaults, values, the shipped replan_*.yaml files, and errors that name file:line:col and key.

#include <gtest/gtest.h>

#include "app/plan_runner.h"
#include "app/scenario.h"
#include "tests/app/scenario_errors.h"

namespace vfas::app {
namespace {

const std::string kScenarios = std::string(VFAS_SOURCE_DIR) + "/scenarios/";

// `yaml` fails to load, naming `where` and `what`
void ExpectError(const std::string& yaml, std::string_view where, std::string_view what) {
  vfas::test::ExpectScenarioError(yaml, {where, what});
}

const std::string kCan = "objects:\n  - {name: can, model: can}\n";
const std::string kGoal = "goal:\n  waypoints: [{time_s: 0, pose: {xyz: [0.4, 0, 0.3]}}]\n";

TEST(ScenarioPlannerTest, DefaultsAndValues) {
  const Scenario none = LoadScenarioFromString("{}", "t.yaml");
  EXPECT_FALSE(none.replan.goal);
  EXPECT_FALSE(none.replan.human_arm);
  EXPECT_TRUE(none.replan.obstacles.empty());
  EXPECT_DOUBLE_EQ(none.replan.planner.margin_m, 0.02);
  const Scenario s = LoadScenarioFromString(
      kCan +
          "planner: {margin_m: 0.03, human_margin_m: 0.05, self_margin_m: 0.0, control_rate_hz: 250,\n"
          "          max_speed_mps: 0.4, slowdown_distance_m: 0.1, replan_time_s: 0.05}\n"
          "obstacles:\n  - {name: wall, size_m: [0.1, 0.2, 0.3], pose: {xyz: [0.5, 0, 0.15]}, friction: 0.5}\n"
          "goal:\n  target: can\n  tolerance_m: 0.02\n  tolerance_deg: 10\n  waypoints:\n"
          "    - {time_s: 0, pose: {xyz: [0.4, 0, 0.3]}}\n"
          "    - {time_s: 1.5, pose: {xyz: [0.5, 0, 0.2]}, target_contact: true}\n"
          "human_arm:\n  shoulder_m: [1, 0, 0.4]\n  waypoints: [{time_s: 0.5, pose: {xyz: [0.6, 0, 0.3]}}]\n",
      "t.yaml");
  EXPECT_DOUBLE_EQ(s.replan.planner.margin_m, 0.03);
  EXPECT_DOUBLE_EQ(s.replan.planner.control_rate_hz, 250.0);
  EXPECT_DOUBLE_EQ(s.replan.planner.replan_time_s, 0.05);
  ASSERT_EQ(s.replan.obstacles.size(), 1u);
  EXPECT_EQ(s.replan.obstacles[0].name, "wall");
  EXPECT_DOUBLE_EQ(s.replan.obstacles[0].size_m.z(), 0.3);
  ASSERT_TRUE(s.replan.goal);
  EXPECT_EQ(s.replan.goal->target, "can");
  EXPECT_NEAR(s.replan.goal->tolerance_rad, 10.0 * M_PI / 180.0, 1e-12);
  ASSERT_EQ(s.replan.goal->waypoints.size(), 2u);
  EXPECT_TRUE(s.replan.goal->waypoints[1].target_contact);
  ASSERT_TRUE(s.replan.human_arm);
  EXPECT_DOUBLE_EQ(s.replan.human_arm->p_world_shoulder_m.x(), 1.0);
  // the goal between waypoints: linear in position, contact from the waypoint's time on
  const ScriptedGoal mid = GoalAt(*s.replan.goal, 0.75);
  EXPECT_NEAR(mid.T_world_goal.translation().x(), 0.45, 1e-12);
  EXPECT_FALSE(mid.target_contact);
  EXPECT_TRUE(GoalAt(*s.replan.goal, 2.0).target_contact);
  EXPECT_NEAR(HandAt(*s.replan.human_arm, 0.0).translation().x(), 0.6, 1e-12);
}

TEST(ScenarioPlannerTest, ShippedReplanScenariosLoad) {
  for (const char* name : {"replan_human_crossing", "replan_goal_behind_obstacle", "replan_joint_limits", "replan_shelf"}) {
    const Scenario s = LoadScenario(kScenarios + name + ".yaml");
    EXPECT_TRUE(s.replan.goal) << name;
    EXPECT_FALSE(s.human) << name;
  }
}

TEST(ScenarioPlannerTest, BadKeysNameLineAndKeyPath) {
  ExpectError("planner: {margin: 0.02}\n", "t.yaml:1:11: planner.margin", "unknown key");
  ExpectError("planner: {margin_m: 0.5}\n", "planner.margin_m", "out of range [0, 0.2]");
  ExpectError("planner: {max_speed_mps: 2.0}\n", "planner.max_speed_mps", "out of range (0, 1.7]");
  ExpectError("planner: {control_rate_hz: 5}\n", "planner.control_rate_hz", "out of range");
  ExpectError("obstacles:\n  - {size_m: [1, 1, 1]}\n", "t.yaml:2:5: obstacles[0]", "missing key 'name'");
  ExpectError("obstacles:\n  - {name: a, size_m: [1, 0, 1]}\n", "obstacles[0].size_m", "out of range");
  ExpectError("obstacles:\n  - {name: a, size_m: [1, 1]}\n", "obstacles[0].size_m", "3 numbers");
  ExpectError("obstacles:\n  - {name: a, size_m: [1, 1, 1]}\n  - {name: a, size_m: [1, 1, 1]}\n",
              "t.yaml:3:12: obstacles[1].name", "duplicate obstacle name 'a'");
  ExpectError("goal: {}\n", "t.yaml:1:7: goal", "missing key 'waypoints'");
  ExpectError("goal: {waypoints: []}\n", "goal.waypoints", "at least one waypoint");
  ExpectError("goal:\n  waypoints: [{time_s: 1, pose: {}}, {time_s: 1, pose: {}}]\n", "goal.waypoints[1].time_s",
              "not after the previous waypoint's time");
  ExpectError("goal:\n  waypoints: [{time_s: 0}]\n", "goal.waypoints[0]", "missing key 'pose'");
  ExpectError("goal:\n  waypoints: [{time_s: 0, pose: {xyz: [0, 0, 0]}, contact: true}]\n",
              "goal.waypoints[0].contact", "unknown key");
  ExpectError("goal:\n  waypoints: [{time_s: 0, pose: {}, target_contact: true}]\n",
              "goal.waypoints[0].target_contact", "needs goal.target");
  ExpectError(kCan + "goal: {target: mug, waypoints: [{time_s: 0, pose: {}}]}\n", "goal.target",
              "no object named 'mug' (objects: can)");
  ExpectError(kGoal + "  tolerance_deg: 0\n", "goal.tolerance_deg", "out of range (0, 180]");
  ExpectError("human_arm: {shoulder_m: [1, 0]}\n", "human_arm.shoulder_m", "3 numbers");
  ExpectError("human_arm:\n  waypoints: [{time_s: -1, pose: {}}]\n", "human_arm.waypoints[0].time_s", "out of range");
}

}  // namespace
}  // namespace vfas::app
