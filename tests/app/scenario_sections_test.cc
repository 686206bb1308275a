// The humansim sections of a scenario: turntable, human, judge.

#include <cmath>

#include <gtest/gtest.h>

#include "app/scenario.h"
#include "app/sim_runner.h"
#include "tests/app/scenario_errors.h"

namespace vfas::app {
namespace {

const std::string kScenarios = std::string(VFAS_SOURCE_DIR) + "/scenarios/";

// `yaml` fails to load, naming `where` and `what`
void ExpectError(const std::string& yaml, std::string_view where, std::string_view what) {
  vfas::test::ExpectScenarioError(yaml, {where, what});
}

const std::string kCan = "objects:\n  - {name: can, model: can}\n";

TEST(ScenarioSectionsTest, BadSectionsNameLineAndKey) {
  ExpectError(kCan + "judge: {target: mug}\n", "t.yaml:3:", "no object named 'mug' (objects: can)");
  ExpectError(kCan + "human: {participant: p9, object: can}\n", "human.participant", "unknown participant 'p9'");
  ExpectError(kCan + "turntable:\n  riders: [{object: can, radius_m: 0.5}]\n", "turntable.riders[0]", "off the disc");
  ExpectError(kCan + "turntable: {direction: sideways}\n", "turntable.direction", "unknown direction 'sideways'");
  ExpectError(kCan + "turntable: {goal_deg: [120, 60]}\n", "turntable.goal_deg", "min must not exceed max");
  ExpectError(kCan + "human: {object: can, toward_human: [0, 0, 1]}\n", "human.toward_human", "horizontal");
  ExpectError(kCan + "human: {object: can, grip_stiffness_npm: 0}\n", "human.grip_stiffness_npm", "out of range (0, 100000]");
  ExpectError(kCan + "human: {object: can, grip_rigid: true, grip_stiffness_npm: 500}\n", "human.grip_stiffness_npm",
              "a rigid grip (grip_rigid: true) takes no stiffness");
  ExpectError(kCan + "human: {object: can, withdraw_collides: sometimes}\n", "human.withdraw_collides",
              "expected true or false, got 'sometimes'");
  ExpectError(kCan + "tracker: {evaluator: geometric, human_penalty: -1}\n", "tracker.human_penalty", "out of range [0, 10]");
  ExpectError(kCan + "tracker: {object_pregrasp_clearance_m: 0}\n", "tracker.object_pregrasp_clearance_m", "out of range");
  ExpectError(kCan + "tracker: {evaluator: geometric, human_grasp_clearance_m: 0}\n", "tracker.human_grasp_clearance_m",
              "out of range (0, 0.5]");
}

TEST(ScenarioSectionsTest, HumanGripAndPenaltyKeys) {
  const Scenario defaults = LoadScenarioFromString(kCan + "human: {object: can}\ntracker: {evaluator: geometric}\n", "d.yaml");
  EXPECT_DOUBLE_EQ(defaults.human->grip_stiffness_npm, 1000.0);
  EXPECT_DOUBLE_EQ(defaults.human->grip_damping_nspm, 30.0);
  EXPECT_TRUE(defaults.human->withdraw_collides);
  EXPECT_DOUBLE_EQ(defaults.tracker.human_penalty.weight, 1.0);
  EXPECT_DOUBLE_EQ(defaults.tracker.human_penalty.grasp_clearance_m, 0.01);
  EXPECT_DOUBLE_EQ(defaults.tracker.human_penalty.pregrasp_clearance_m, 0.04);
  EXPECT_DOUBLE_EQ(defaults.tracker.object_penalty.weight, 1.0);
  EXPECT_DOUBLE_EQ(defaults.tracker.object_penalty.grasp_clearance_m, 0.01);
  EXPECT_DOUBLE_EQ(defaults.tracker.object_penalty.pregrasp_clearance_m, 0.02);
  EXPECT_DOUBLE_EQ(defaults.tracker.scene_penalty.weight, 1.0);
  EXPECT_DOUBLE_EQ(defaults.tracker.scene_penalty.grasp_clearance_m, 0.01);
  EXPECT_DOUBLE_EQ(defaults.tracker.scene_penalty.pregrasp_clearance_m, 0.02);
  const Scenario rigid = LoadScenarioFromString(
      kCan + "human: {object: can, grip_rigid: true, grip_damping_nspm: 5, withdraw_collides: false}\n"
             "tracker: {evaluator: geometric, human_penalty: 0, human_pregrasp_clearance_m: 0.06}\n",
      "r.yaml");
  EXPECT_TRUE(std::isinf(rigid.human->grip_stiffness_npm));
  EXPECT_DOUBLE_EQ(rigid.human->grip_damping_nspm, 5.0);
  EXPECT_FALSE(rigid.human->withdraw_collides) << "HandoverSim's release";
  EXPECT_DOUBLE_EQ(rigid.tracker.human_penalty.weight, 0.0);
  EXPECT_DOUBLE_EQ(rigid.tracker.human_penalty.pregrasp_clearance_m, 0.06);
  const Scenario scene = LoadScenarioFromString(
      kCan + "tracker: {evaluator: geometric, scene_penalty: 0.5, scene_grasp_clearance_m: 0.02}\n", "s.yaml");
  EXPECT_DOUBLE_EQ(scene.tracker.scene_penalty.weight, 0.5);
  EXPECT_DOUBLE_EQ(scene.tracker.scene_penalty.grasp_clearance_m, 0.02);
  EXPECT_DOUBLE_EQ(scene.tracker.scene_penalty.pregrasp_clearance_m, 0.02);
  ExpectError(kCan + "tracker: {evaluator: geometric, scene_penalty: 11}\n", "tracker.scene_penalty", "out of range [0, 10]");
  ExpectError(kCan + "tracker: {evaluator: geometric, scene_pregrasp_clearance_m: 0}\n", "tracker.scene_pregrasp_clearance_m",
              "out of range (0, 0.5]");
  // the arm's, on the same three keys
  EXPECT_DOUBLE_EQ(defaults.tracker.arm_penalty.weight, 1.0);
  EXPECT_DOUBLE_EQ(defaults.tracker.arm_penalty.grasp_clearance_m, 0.01);
  EXPECT_DOUBLE_EQ(defaults.tracker.arm_penalty.pregrasp_clearance_m, 0.02);
  const Scenario arm = LoadScenarioFromString(
      kCan + "tracker: {evaluator: geometric, arm_penalty: 0, arm_pregrasp_clearance_m: 0.03}\n", "a.yaml");
  EXPECT_DOUBLE_EQ(arm.tracker.arm_penalty.weight, 0.0);
  EXPECT_DOUBLE_EQ(arm.tracker.arm_penalty.pregrasp_clearance_m, 0.03);
  ExpectError(kCan + "tracker: {evaluator: geometric, arm_grasp_clearance_m: 0.6}\n", "tracker.arm_grasp_clearance_m",
              "out of range (0, 0.5]");
}

TEST(ScenarioSectionsTest, TheScoresWeightsAreTrackerKeys) {
  const Scenario defaults = LoadScenarioFromString(kCan + "tracker: {evaluator: geometric}\n", "d.yaml");
  const core::GraspScoringConfig& d = defaults.tracker.config.scoring;
  EXPECT_DOUBLE_EQ(d.k_translation_per_m, 2.0);  // the paper's release
  EXPECT_DOUBLE_EQ(d.k_rotation_per_rad, 0.1);
  EXPECT_DOUBLE_EQ(d.k_spread, 0.6);
  const Scenario set = LoadScenarioFromString(
      kCan + "tracker: {evaluator: geometric, k_translation_per_m: 1, k_rotation_per_rad: 0.5, k_spread: 1.2}\n", "s.yaml");
  const core::GraspScoringConfig& c = set.tracker.config.scoring;
  EXPECT_DOUBLE_EQ(c.k_translation_per_m, 1.0);
  EXPECT_DOUBLE_EQ(c.k_rotation_per_rad, 0.5);
  EXPECT_DOUBLE_EQ(c.k_spread, 1.2);
  ExpectError(kCan + "tracker: {evaluator: geometric, k_spread: -0.1}\n", "tracker.k_spread", "out of range [0, 100]");
}

TEST(ScenarioSectionsTest, TurntableSeedsDifferAcrossScenarioSeeds) {
  const Scenario a = LoadScenarioFromString(kCan + "seed: 1\nturntable: {}\n", "a.yaml");
  const Scenario b = LoadScenarioFromString(kCan + "seed: 2\nturntable: {}\n", "b.yaml");
  EXPECT_NE(a.turntable->config.seed, b.turntable->config.seed);
  EXPECT_EQ(a.turntable->config.seed, DeriveSeed(1, kTurntableSeedStream));
}

TEST(ScenarioSectionsTest, HandoverScenarioPresentsTheObjectWhileTheRobotWaits) {
  SimOptions options;
  options.duration_s = 6.0;
  const nlohmann::json s = RunSim(LoadScenario(kScenarios + "handover_bottle.yaml"), options);
  // the robot holds still, so nobody lets go and the judge is still waiting
  EXPECT_FALSE(s["human"]["released"].get<bool>());
  EXPECT_EQ(s["judge"]["outcome"], "running");
  EXPECT_EQ(s["judge"]["max_human_contact_force_n"].get<double>(), 0.0);
  // the bottle was carried in front of the gripper, off the table
  const std::vector<double> p = s["objects"][0]["xyz"];
  EXPECT_GT(p[2], 0.1);
}

TEST(ScenarioSectionsTest, TurntableScenarioCarriesTheObjectRoundItsAxis) {
  SimOptions options;
  options.duration_s = 6.0;
  const Scenario scenario = LoadScenario(kScenarios + "turntable_can.yaml");
  const nlohmann::json s = RunSim(scenario, options);
  const double goal = s["turntable"]["goal_angle_rad"];
  EXPECT_NEAR(s["turntable"]["angle_rad"].get<double>(), goal, 1e-6);  // stopped at the goal
  // the can rode along: its chord is 2 r sin(|goal| / 2)
  const double r = scenario.turntable->riders[0].radius_m;
  EXPECT_NEAR(s["objects"][0]["moved_m"].get<double>(), 2.0 * r * std::sin(std::abs(goal) / 2.0), 0.005);
}

// Regression: objects at rest fall asleep after 2 s; a turntable that starts later must still
// carry them (Bullet wakes what a moving kinematic body touches).
TEST(ScenarioSectionsTest, ATurntableStartingAfterTheObjectSleptStillCarriesIt) {
  Scenario scenario = LoadScenario(kScenarios + "turntable_can.yaml");
  scenario.turntable->config.start_time_s = 4.0;
  SimOptions options;
  options.duration_s = 9.0;
  const nlohmann::json s = RunSim(scenario, options);
  const double goal = s["turntable"]["goal_angle_rad"];
  const double r = scenario.turntable->riders[0].radius_m;
  EXPECT_NEAR(s["objects"][0]["moved_m"].get<double>(), 2.0 * r * std::sin(std::abs(goal) / 2.0), 0.005);
}

}  // namespace
}  // namespace vfas::app
