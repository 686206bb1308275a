#include "app/scenario.h"

#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <Eigen/Geometry>
#include <gtest/gtest.h>

#include "tests/support/expect_throw.h"

namespace vfas::app {
namespace {

namespace fs = std::filesystem;
using vfas::test::ThrowsWithMessage;

// The message LoadScenarioFromString(yaml, "s.yaml") throws; a test failure if it throws none.
std::string ErrorOf(const std::string& yaml) {
  try {
    LoadScenarioFromString(yaml, "s.yaml");
  } catch (const ScenarioError& e) {
    return e.what();
  }
  ADD_FAILURE() << "no ScenarioError for:\n" << yaml;
  return "";
}

// Expects loading `yaml` to fail with a message that contains every one of `fragments`.
void ExpectError(const std::string& yaml, const std::vector<std::string>& fragments) {
  const std::string message = ErrorOf(yaml);
  for (const std::string& fragment : fragments) {
    EXPECT_NE(message.find(fragment), std::string::npos)
        << "expected \"" << fragment << "\" in \"" << message << "\"";
  }
}

void WriteFile(const fs::path& path, const std::string& text) {
  std::ofstream out(path);
  out << text;
  ASSERT_TRUE(out.good()) << path;
}

// A fresh directory per test, removed afterwards.
class ScenarioFileTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::path(::testing::TempDir()) /
           (std::string("vfas_scenario_test_") +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  fs::path dir_;
};

const std::vector<double> kReadyPose = {0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785};
// FACTS.md §3.
const std::vector<double> kPandaQMin = {-2.8973, -1.7628, -2.8973, -3.0718,
                                        -2.8973, -0.0175, -2.8973};
const std::vector<double> kPandaQMax = {2.8973, 1.7628, 2.8973, -0.0698, 2.8973, 3.7525, 2.8973};

TEST(ScenarioTest, DefaultScenarioLoads) {
  const Scenario s = LoadScenario(VFAS_SOURCE_DIR "/scenarios/default.yaml");
  EXPECT_EQ(s.source_path,
            (fs::path(VFAS_SOURCE_DIR) / "scenarios/default.yaml").lexically_normal().string());
  EXPECT_EQ(s.name, "default");
  EXPECT_EQ(s.seed, 7u);
  EXPECT_DOUBLE_EQ(s.duration_s, 9.0);
  EXPECT_DOUBLE_EQ(s.physics.time_step_s, 0.001);
  EXPECT_DOUBLE_EQ(s.physics.gravity_mps2.z(), -9.81);
  EXPECT_EQ(s.physics.solver_iterations, 30);

  EXPECT_EQ(s.robot.urdf_path, VFAS_SOURCE_DIR "/assets/panda/panda.urdf");
  EXPECT_TRUE(s.robot.T_world_base.isApprox(Eigen::Isometry3d::Identity()));
  EXPECT_EQ(s.robot.q_initial, kReadyPose);
  EXPECT_DOUBLE_EQ(s.robot.gripper_width_initial_m, 0.08);
  EXPECT_EQ(s.robot.acceleration_limits.size(), 7u);

  EXPECT_TRUE(s.table.enabled);
  EXPECT_DOUBLE_EQ(s.table.top_center_m.x(), 0.55);
  EXPECT_DOUBLE_EQ(s.table.top_center_m.z(), 0.0);
  EXPECT_FLOAT_EQ(s.table.color.a, 1.0f);

  ASSERT_EQ(s.objects.size(), 4u);
  const std::vector<std::string> models = {"mug", "can", "cracker_box", "bowl"};
  for (std::size_t i = 0; i < s.objects.size(); ++i) {
    const twin::ObjectConfig& object = s.objects[i];
    EXPECT_EQ(object.model, models[i]);
    EXPECT_TRUE(object.mesh_path.empty());
    const Eigen::Vector3d p = object.T_world_object.translation();
    EXPECT_GE(p.x(), 0.4) << object.name;
    EXPECT_LE(p.x(), 0.65) << object.name;
    EXPECT_LE(std::abs(p.y()), 0.2) << object.name;
    EXPECT_DOUBLE_EQ(p.z(), 0.0) << object.name;
  }
  EXPECT_TRUE(s.objects[3].color.has_value());

  EXPECT_EQ(s.wrist_camera.width, 640);
  EXPECT_DOUBLE_EQ(s.wrist_camera.hfov_deg, 87.0);
  EXPECT_DOUBLE_EQ(s.wrist_camera.max_range_m, 0.5);
  EXPECT_TRUE(s.wrist_camera.noise);
  EXPECT_EQ(s.view_camera.height, 480);
  EXPECT_EQ(s.render.platform, twin::EglPlatform::kAuto);
  EXPECT_DOUBLE_EQ(s.output.video_fps, 30.0);

  // The script: starts at the ready pose, stays within the Panda's limits, ends in time.
  const std::vector<JointWaypoint>& waypoints = s.trajectory.waypoints;
  ASSERT_GE(waypoints.size(), 3u);
  EXPECT_DOUBLE_EQ(waypoints.front().time_s, 0.0);
  EXPECT_EQ(waypoints.front().q, s.robot.q_initial);
  EXPECT_EQ(waypoints.back().q, s.robot.q_initial);
  EXPECT_GE(waypoints.back().time_s, 7.0);
  EXPECT_LE(waypoints.back().time_s, s.duration_s);
  int gripper_commands = 0;
  for (const JointWaypoint& waypoint : waypoints) {
    ASSERT_EQ(waypoint.q.size(), 7u);
    for (std::size_t j = 0; j < 7; ++j) {
      EXPECT_GE(waypoint.q[j], kPandaQMin[j]) << "t = " << waypoint.time_s << ", joint " << j + 1;
      EXPECT_LE(waypoint.q[j], kPandaQMax[j]) << "t = " << waypoint.time_s << ", joint " << j + 1;
    }
    gripper_commands += waypoint.gripper_width_m.has_value();
  }
  EXPECT_GE(gripper_commands, 3);
}

TEST(ScenarioTest, EmptyMapTakesEveryDefault) {
  const Scenario s = LoadScenarioFromString("{}", "dir/in_memory.yaml");
  const Scenario defaults;
  EXPECT_EQ(s.source_path, "");
  EXPECT_EQ(s.name, "in_memory");
  EXPECT_EQ(s.seed, defaults.seed);
  EXPECT_EQ(s.duration_s, defaults.duration_s);
  EXPECT_EQ(s.physics.time_step_s, defaults.physics.time_step_s);
  EXPECT_EQ(s.physics.gravity_mps2, defaults.physics.gravity_mps2);
  EXPECT_EQ(s.physics.solver_iterations, defaults.physics.solver_iterations);
  EXPECT_EQ(s.robot.urdf_path, VFAS_SOURCE_DIR "/assets/panda/panda.urdf");
  EXPECT_EQ(s.robot.q_initial, defaults.robot.q_initial);
  EXPECT_EQ(s.robot.gripper_width_initial_m, defaults.robot.gripper_width_initial_m);
  EXPECT_EQ(s.robot.finger_joints, defaults.robot.finger_joints);
  EXPECT_EQ(s.robot.acceleration_limits, defaults.robot.acceleration_limits);
  EXPECT_TRUE(s.robot.T_world_base.isApprox(Eigen::Isometry3d::Identity()));
  EXPECT_EQ(s.table.enabled, defaults.table.enabled);
  EXPECT_EQ(s.table.size_m, defaults.table.size_m);
  EXPECT_EQ(s.table.top_center_m, defaults.table.top_center_m);
  EXPECT_EQ(s.table.friction, defaults.table.friction);
  EXPECT_TRUE(s.objects.empty());
  EXPECT_EQ(s.wrist_camera.width, defaults.wrist_camera.width);
  EXPECT_EQ(s.wrist_camera.vfov_deg, defaults.wrist_camera.vfov_deg);
  EXPECT_EQ(s.wrist_camera.min_range_m, defaults.wrist_camera.min_range_m);
  EXPECT_EQ(s.wrist_camera.frame, defaults.wrist_camera.frame);
  EXPECT_EQ(s.wrist_camera.noise, defaults.wrist_camera.noise);
  EXPECT_EQ(s.wrist_camera.depth_noise_base_m, defaults.wrist_camera.depth_noise_base_m);
  EXPECT_EQ(s.wrist_camera.grazing_dropout, defaults.wrist_camera.grazing_dropout);
  EXPECT_EQ(s.view_camera.eye_m, defaults.view_camera.eye_m);
  EXPECT_EQ(s.view_camera.target_m, defaults.view_camera.target_m);
  EXPECT_EQ(s.render.platform, defaults.render.platform);
  EXPECT_EQ(s.render.device_index, defaults.render.device_index);
  EXPECT_TRUE(s.trajectory.waypoints.empty());
  EXPECT_EQ(s.output.video_fps, defaults.output.video_fps);
}

TEST(ScenarioTest, PartialSectionKeepsTheOtherDefaults) {
  const Scenario s = LoadScenarioFromString(
      "physics: {time_step_s: 0.002}\n"
      "wrist_camera: {noise: false, max_range_m: 1.0}\n"
      "objects:\n"
      "  - {name: a, model: mug}\n",
      "s.yaml");
  const Scenario defaults;
  EXPECT_EQ(s.physics.time_step_s, 0.002);
  EXPECT_EQ(s.physics.gravity_mps2, defaults.physics.gravity_mps2);
  EXPECT_EQ(s.physics.solver_iterations, defaults.physics.solver_iterations);
  EXPECT_FALSE(s.wrist_camera.noise);
  EXPECT_EQ(s.wrist_camera.max_range_m, 1.0);
  EXPECT_EQ(s.wrist_camera.min_range_m, defaults.wrist_camera.min_range_m);
  ASSERT_EQ(s.objects.size(), 1u);
  EXPECT_EQ(s.objects[0].scale, 1.0);
  EXPECT_FALSE(s.objects[0].mass_kg.has_value());
  EXPECT_FALSE(s.objects[0].friction.has_value());
  EXPECT_FALSE(s.objects[0].color.has_value());
  EXPECT_TRUE(s.objects[0].T_world_object.isApprox(Eigen::Isometry3d::Identity()));
}

TEST(ScenarioTest, PoseUsesUrdfRollPitchYaw) {
  const Scenario s = LoadScenarioFromString(
      "robot: {base_pose: {xyz: [1, 2, 3], rpy: [0.1, 0.2, 0.3]}}\n"
      "objects:\n"
      "  - {name: a, model: can, pose: {rpy: [0, 0, 1.5707963267948966]}}\n",
      "s.yaml");
  const Eigen::Matrix3d expected = (Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitZ()) *
                                    Eigen::AngleAxisd(0.2, Eigen::Vector3d::UnitY()) *
                                    Eigen::AngleAxisd(0.1, Eigen::Vector3d::UnitX()))
                                       .toRotationMatrix();
  EXPECT_TRUE(s.robot.T_world_base.linear().isApprox(expected));
  EXPECT_TRUE(s.robot.T_world_base.translation().isApprox(Eigen::Vector3d(1, 2, 3)));
  // Yaw of 90 degrees turns the object's x axis onto the world's y axis.
  EXPECT_TRUE((s.objects[0].T_world_object.linear() * Eigen::Vector3d::UnitX())
                  .isApprox(Eigen::Vector3d::UnitY()));
}

TEST(ScenarioTest, ColorTakesRgbOrRgba) {
  const Scenario s = LoadScenarioFromString(
      "table: {color: [0.1, 0.2, 0.3]}\n"
      "objects: [{name: a, model: can, color: [1, 0, 0, 0.5]}]\n",
      "s.yaml");
  EXPECT_FLOAT_EQ(s.table.color.b, 0.3f);
  EXPECT_FLOAT_EQ(s.table.color.a, 1.0f);
  ASSERT_TRUE(s.objects[0].color.has_value());
  EXPECT_FLOAT_EQ(s.objects[0].color->r, 1.0f);
  EXPECT_FLOAT_EQ(s.objects[0].color->a, 0.5f);
}

TEST(ScenarioTest, NumbersInEveryYamlSpelling) {
  const Scenario s = LoadScenarioFromString(
      "seed: 18446744073709551615\n"
      "duration_s: 1e1\n"
      "physics: {time_step_s: +0.0005, solver_iterations: +20}\n"
      "render: {platform: surfaceless, device_index: 2}\n",
      "s.yaml");
  EXPECT_EQ(s.seed, 18446744073709551615u);
  EXPECT_EQ(s.duration_s, 10.0);
  EXPECT_EQ(s.physics.time_step_s, 0.0005);
  EXPECT_EQ(s.physics.solver_iterations, 20);
  EXPECT_EQ(s.render.platform, twin::EglPlatform::kSurfaceless);
  EXPECT_EQ(s.render.device_index, 2);
}

TEST(ScenarioTest, TrajectoryWaypoints) {
  const Scenario s = LoadScenarioFromString(
      "robot: {q_initial: [0, 0], acceleration_limits: [1, 2]}\n"
      "trajectory:\n"
      "  - {time_s: 0, q: [0, 0], gripper_width_m: 0.04}\n"
      "  - {time_s: 0.5, q: [0.1, -0.1]}\n",
      "s.yaml");
  ASSERT_EQ(s.trajectory.waypoints.size(), 2u);
  EXPECT_EQ(s.trajectory.waypoints[0].gripper_width_m, 0.04);
  EXPECT_FALSE(s.trajectory.waypoints[1].gripper_width_m.has_value());
  EXPECT_EQ(s.trajectory.waypoints[1].q, (std::vector<double>{0.1, -0.1}));
}

TEST(ScenarioErrorTest, UnknownTopLevelKey) {
  ExpectError("seed: 1\nnmae: x\n",
              {"s.yaml:2:1: nmae: unknown key (allowed: name, seed, duration_s, physics,"});
}

TEST(ScenarioErrorTest, UnknownNestedKey) {
  ExpectError(
      "objects:\n"
      "  - name: a\n"
      "    model: mug\n"
      "    pos: {xyz: [0, 0, 0]}\n",
      {"s.yaml:4:5: objects[0].pos: unknown key (allowed: name, model, mesh, scale, collision, "
       "mass_kg, friction, color, pose)"});
  ExpectError("physics: {time_step: 0.001}\n", {"s.yaml:1:11: physics.time_step: unknown key"});
}

TEST(ScenarioErrorTest, DuplicateKey) {
  ExpectError("seed: 1\nduration_s: 2\nseed: 3\n",
              {"s.yaml:3:1: seed: duplicate key (first given at line 1)"});
}

TEST(ScenarioErrorTest, WrongType) {
  ExpectError("duration_s: abc\n", {"s.yaml:1:13: duration_s: expected a number, got 'abc'"});
  ExpectError("duration_s: '5'\n", {"s.yaml:1:13: duration_s: expected a number, got the quoted"});
  ExpectError("physics: [1, 2]\n", {"s.yaml:1:10: physics: expected a map, got a sequence"});
  ExpectError("objects: {name: a}\n", {"s.yaml:1:10: objects: expected a sequence, got a map"});
  ExpectError("wrist_camera: {width: 640.5}\n",
              {"s.yaml:1:23: wrist_camera.width: expected an integer, got '640.5'"});
  ExpectError("wrist_camera: {noise: yes}\n",
              {"s.yaml:1:23: wrist_camera.noise: expected true or false, got 'yes'"});
  ExpectError("seed: -1\n", {"s.yaml:1:7: seed: expected a non-negative integer, got '-1'"});
  ExpectError("name:\nseed: 1\n", {"s.yaml:1:1: name: expected a string, got null"});
  ExpectError("table: {size_m: 1.0}\n",
              {"s.yaml:1:17: table.size_m: expected a sequence of 3 numbers, got '1.0'"});
}

TEST(ScenarioErrorTest, NonFiniteNumber) {
  ExpectError("duration_s: .nan\n",
              {"s.yaml:1:13: duration_s: expected a finite number, got '.nan'"});
  ExpectError("physics:\n  gravity_mps2: [0, 0, -.inf]\n",
              {"s.yaml:2:24: physics.gravity_mps2[2]: expected a finite number, got '-.inf'"});
  ExpectError("duration_s: inf\n", {"s.yaml:1:13: duration_s: expected a finite number"});
}

TEST(ScenarioErrorTest, OutOfRange) {
  ExpectError("physics:\n  time_step_s: 0.1\n",
              {"s.yaml:2:16: physics.time_step_s: 0.1 is out of range [0.0001, 0.01]"});
  ExpectError("duration_s: 0\n", {"s.yaml:1:13: duration_s: 0 is out of range (0, 3600]"});
  ExpectError("physics: {solver_iterations: 0}\n",
              {"physics.solver_iterations: 0 is out of range [1, 1000]"});
  ExpectError("wrist_camera: {width: 8}\n", {"wrist_camera.width: 8 is out of range [16, 4096]"});
  ExpectError("wrist_camera: {hfov_deg: 170}\n",
              {"wrist_camera.hfov_deg: 170 is out of range (0, 170)"});
  ExpectError("wrist_camera: {grazing_dropout: 1.5}\n",
              {"wrist_camera.grazing_dropout: 1.5 is out of range [0, 1]"});
  ExpectError("wrist_camera: {depth_noise_base_m: -0.1}\n",
              {"wrist_camera.depth_noise_base_m: -0.1 is out of range [0, inf)"});
  ExpectError("robot: {gripper_width_initial_m: 0.1}\n",
              {"robot.gripper_width_initial_m: 0.1 is out of range [0, 0.08]"});
  ExpectError("table: {color: [0.5, 1.2, 0]}\n",
              {"s.yaml:1:22: table.color[1]: 1.2 is out of range [0, 1]"});
  ExpectError("output: {video_fps: 2000}\n",
              {"output.video_fps: 2000 is out of range (0, 1000]"});
  ExpectError("render: {device_index: -1}\n", {"render.device_index: -1 is out of range [0,"});
}

TEST(ScenarioErrorTest, CrossFieldChecks) {
  ExpectError("wrist_camera: {min_range_m: 0.2, max_range_m: 0.1}\n",
              {"s.yaml:1:47: wrist_camera.max_range_m: max_range_m (0.1) must be greater than "
               "min_range_m (0.2)"});
  ExpectError("view_camera: {eye_m: [1, 1, 1], target_m: [1, 1, 1]}\n",
              {"view_camera.target_m: target_m must differ from eye_m"});
  ExpectError("view_camera: {eye_m: [0, 0, 2], target_m: [0, 0, 0]}\n",
              {"s.yaml:1:14: view_camera: up must be non-zero and not parallel"});
  ExpectError("robot: {q_initial: [0, 0, 0]}\n",
              {"s.yaml:1:20: robot.q_initial: robot.q_initial has 3 joints but "
               "robot.acceleration_limits has 7 values"});
}

TEST(ScenarioErrorTest, WrongSequenceLength) {
  ExpectError(
      "objects:\n"
      "  - name: a\n"
      "    model: mug\n"
      "    pose: {xyz: [0.5, 0.1]}\n",
      {"s.yaml:4:17: objects[0].pose.xyz: expected a sequence of 3 numbers, got 2 elements"});
  ExpectError("table: {color: [1, 0]}\n",
              {"table.color: expected a sequence of 3 or 4 numbers, got 2 elements"});
  ExpectError("robot: {q_initial: []}\n",
              {"robot.q_initial: expected a sequence of at least 1 number, got 0 elements"});
  ExpectError(
      "trajectory:\n"
      "  - {time_s: 0, q: [0, 0, 0, 0, 0, 0]}\n",
      {"s.yaml:2:20: trajectory[0].q: expected 7 joint positions (as many as robot.q_initial), "
       "got 6"});
}

TEST(ScenarioErrorTest, WaypointTimesMustIncrease) {
  ExpectError(
      "trajectory:\n"
      "  - {time_s: 0.0, q: [0, 0, 0, -1, 0, 1, 0]}\n"
      "  - {time_s: 2.0, q: [0, 0, 0, -1, 0, 1, 0]}\n"
      "  - {time_s: 2.0, q: [0, 0, 0, -1, 0, 1, 0]}\n",
      {"s.yaml:4:14: trajectory[2].time_s: 2 is not after the previous waypoint's time (2)"});
  ExpectError("trajectory:\n  - {time_s: -1, q: [0, 0, 0, -1, 0, 1, 0]}\n",
              {"s.yaml:2:14: trajectory[0].time_s: -1 is out of range [0, inf)"});
  ExpectError("trajectory:\n  - {q: [0, 0, 0, -1, 0, 1, 0]}\n",
              {"s.yaml:2:5: trajectory[0]: missing key 'time_s'"});
}

TEST(ScenarioErrorTest, ObjectNamesAreUniqueAndNonEmpty) {
  ExpectError(
      "objects:\n"
      "  - {name: mug1, model: mug}\n"
      "  - {name: mug1, model: can}\n",
      {"s.yaml:3:12: objects[1].name: duplicate object name 'mug1' (also objects[0])"});
  ExpectError("objects:\n  - {name: '', model: mug}\n",
              {"s.yaml:2:12: objects[0].name: expected a non-empty string"});
  ExpectError("objects:\n  - {model: mug}\n", {"s.yaml:2:5: objects[0]: missing key 'name'"});
}

TEST(ScenarioErrorTest, ObjectNeedsExactlyOneOfModelAndMesh) {
  ExpectError("objects:\n  - {name: a, model: mug, mesh: a.obj}\n",
              {"s.yaml:2:5: objects[0]: give either 'model' or 'mesh', not both"});
  ExpectError("objects:\n  - {name: a}\n",
              {"s.yaml:2:5: objects[0]: missing key 'model' or 'mesh'"});
  ExpectError("objects:\n  - {name: a, model: mug, scale: 2}\n",
              {"s.yaml:2:34: objects[0].scale: only mesh objects take this key"});
}

TEST(ScenarioErrorTest, UnknownModel) {
  ExpectError("objects:\n  - {name: a, model: cup}\n",
              {"s.yaml:2:22: objects[0].model: unknown model 'cup' (known: ", "mug"});
}

TEST(ScenarioErrorTest, UnknownRenderPlatform) {
  ExpectError("render: {platform: wayland}\n", {"s.yaml:1:20: render.platform: ", "wayland"});
}

TEST(ScenarioErrorTest, MissingMeshFile) {
  ExpectError("objects:\n  - {name: a, mesh: no/such/mesh.obj}\n",
              {"s.yaml:2:21: objects[0].mesh: cannot find file 'no/such/mesh.obj' (tried '",
               VFAS_SOURCE_DIR "/no/such/mesh.obj'"});
  ExpectError("robot: {urdf: /no/such/robot.urdf}\n",
              {"s.yaml:1:15: robot.urdf: cannot find file '/no/such/robot.urdf'"});
}

TEST(ScenarioErrorTest, MalformedYaml) {
  ExpectError("seed: 1\nphysics: {time_step_s: [0.001, 2\nduration_s: 3\n",
              {"s.yaml:3:", ": malformed YAML: "});
  ExpectError("a: 1\n---\nb: 2\n", {"s.yaml:3:1: expected one YAML document, found 2"});
  ExpectError("", {"s.yaml:1:1: holds no YAML document"});
  ExpectError("- 1\n- 2\n", {"s.yaml:1:1: expected a map, got a sequence"});
}

TEST(ScenarioErrorTest, MissingScenarioFile) {
  try {
    LoadScenario("/no/such/dir/scenario.yaml");
    ADD_FAILURE() << "no ScenarioError";
  } catch (const ScenarioError& e) {
    EXPECT_EQ(std::string(e.what()),
              "cannot open scenario '/no/such/dir/scenario.yaml': No such file or directory");
  }
}

TEST_F(ScenarioFileTest, RelativePathsResolveAgainstTheScenarioDirectory) {
  fs::create_directories(dir_ / "meshes");
  WriteFile(dir_ / "meshes/scan.obj", "v 0 0 0\n");
  WriteFile(dir_ / "meshes/part.obj", "v 0 0 0\n");
  WriteFile(dir_ / "my_scene.yaml",
            "objects:\n"
            "  - name: scan\n"
            "    mesh: meshes/scan.obj\n"
            "    scale: 0.001\n"
            "    collision: [meshes/part.obj]\n"
            "    mass_kg: 0.3\n"
            "    friction: 0.7\n");
  const Scenario s = LoadScenario((dir_ / "my_scene.yaml").string());
  EXPECT_EQ(s.name, "my_scene");
  EXPECT_EQ(s.source_path, fs::absolute(dir_ / "my_scene.yaml").lexically_normal().string());
  ASSERT_EQ(s.objects.size(), 1u);
  const twin::ObjectConfig& scan = s.objects[0];
  EXPECT_EQ(scan.mesh_path, fs::absolute(dir_ / "meshes/scan.obj").lexically_normal().string());
  EXPECT_EQ(scan.collision_paths,
            std::vector<std::string>{
                fs::absolute(dir_ / "meshes/part.obj").lexically_normal().string()});
  EXPECT_EQ(scan.scale, 0.001);
  EXPECT_EQ(scan.mass_kg, 0.3);
  EXPECT_EQ(scan.friction, 0.7);
  EXPECT_TRUE(scan.model.empty());
}

TEST_F(ScenarioFileTest, RelativePathsFallBackToTheSourceTree) {
  WriteFile(dir_ / "s.yaml",
            "objects:\n  - {name: x, mesh: scenarios/default.yaml}\n");  // any existing file
  const Scenario s = LoadScenario((dir_ / "s.yaml").string());
  EXPECT_EQ(s.objects[0].mesh_path, VFAS_SOURCE_DIR "/scenarios/default.yaml");
}

TEST_F(ScenarioFileTest, ErrorsNameTheFileAsGiven) {
  WriteFile(dir_ / "bad.yaml", "seed: 1\nduration_s: -2\n");
  const std::string path = (dir_ / "bad.yaml").string();
  try {
    LoadScenario(path);
    ADD_FAILURE() << "no ScenarioError";
  } catch (const ScenarioError& e) {
    EXPECT_EQ(std::string(e.what()), path + ":2:13: duration_s: -2 is out of range (0, 3600]");
  }
}

TEST_F(ScenarioFileTest, OverridesCreateSectionsTheFileLeavesOut) {
  WriteFile(dir_ / "bare.yaml", "seed: 1\n");
  const std::string path = (dir_ / "bare.yaml").string();
  const Scenario s = LoadScenario(path, {{"tracker.num_draws", "24"}, {"seed", "4"}});
  EXPECT_EQ(s.seed, 4u);
  EXPECT_EQ(s.tracker.config.sampler.nominal_draws, 24);
  // a missing section is created, but its keys are still checked, and a missing list has no index
  EXPECT_TRUE(ThrowsWithMessage<ScenarioError>(
      [&] { LoadScenario(path, {{"tracker.num_drawz", "5"}}); },
      {"tracker.num_drawz: unknown key"}));
  try {
    LoadScenario(path, {{"objects[0].name", "can"}});
    ADD_FAILURE() << "no ScenarioError";
  } catch (const ScenarioError& e) {
    EXPECT_EQ(std::string(e.what()), path + ": override 'objects[0].name': 'objects' has no element 0");
  }
}

}  // namespace
}  // namespace vfas::app
