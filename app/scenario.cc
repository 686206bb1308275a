#include "app/scenario.h"

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <filesystem>
#include <numbers>
#include <limits>
#include <memory>
#include <sstream>
#include <stdexcept>
#include <system_error>

#include <Eigen/Geometry>

#include "app/yaml_reader.h"
#include "humansim/participant.h"
#include "twin/object_model.h"
#include "twin/renderer.h"

#ifndef VFAS_SOURCE_DIR
#error "VFAS_SOURCE_DIR (the project's source directory, a string literal) must be defined"
#endif

namespace vfas::app {
namespace {

namespace fs = std::filesystem;
using internal::FormatNumber;
using internal::Interval;
using internal::YamlMap;
using internal::YamlValue;

// Ranges of the schema; docs/scenario.md lists them.
constexpr Interval kDuration = Interval::OpenClosed(0.0, 3600.0);
constexpr Interval kTimeStep = Interval::Closed(1e-4, 0.01);
constexpr Interval kSolverIterations = Interval::Closed(1, 1000);
constexpr Interval kGripperWidth = Interval::Closed(0.0, 0.08);  // the Panda hand's stroke
constexpr Interval kFriction = Interval::Closed(0.0, 10.0);
constexpr Interval kMass = Interval::OpenClosed(0.0, 100.0);
constexpr Interval kImageSize = Interval::Closed(16, 4096);
constexpr Interval kFieldOfView = Interval::Open(0.0, 170.0);
constexpr Interval kFrameRate = Interval::OpenClosed(0.0, 1000.0);
constexpr Interval kColorComponent = Interval::Closed(0.0, 1.0);
constexpr std::size_t kUnbounded = std::numeric_limits<std::size_t>::max();

constexpr char kDefaultUrdfPath[] = VFAS_SOURCE_DIR "/assets/panda/panda.urdf";

// Where relative paths in a scenario are looked up, in order.
using SearchDirs = std::vector<fs::path>;

std::string Quote(const std::string& text) {
  std::string quoted(1, '\'');
  quoted += text;
  quoted += '\'';
  return quoted;
}

std::string Join(const std::vector<std::string>& items) {
  std::string joined;
  for (const std::string& item : items) joined += (joined.empty() ? "" : ", ") + item;
  return joined;
}

Eigen::Vector3d ReadVector3(const YamlValue& value) {
  const std::vector<double> v = value.AsDoubles(3);
  return {v[0], v[1], v[2]};
}

std::string ReadNonEmptyString(const YamlValue& value) {
  std::string text = value.AsString();
  if (text.empty()) value.Fail("expected a non-empty string");
  return text;
}

// The absolute path of an existing regular file named by `value`.
std::string ReadExistingFile(const YamlValue& value, const SearchDirs& search_dirs) {
  const std::string text = ReadNonEmptyString(value);
  const fs::path path(text);
  std::vector<fs::path> candidates;
  if (path.is_absolute()) {
    candidates.push_back(path);
  } else {
    for (const fs::path& dir : search_dirs) candidates.push_back(dir / path);
  }
  std::vector<std::string> tried;
  for (const fs::path& candidate : candidates) {
    std::error_code error;
    if (fs::is_regular_file(candidate, error)) {
      return fs::absolute(candidate).lexically_normal().string();
    }
    tried.push_back(Quote(candidate.lexically_normal().string()));
  }
  value.Fail("cannot find file " + Quote(text) + " (tried " + Join(tried) + ")");
}

// {xyz: [x, y, z], rpy: [roll, pitch, yaw]}: metres and radians, R = Rz(yaw) Ry(pitch) Rx(roll).
Eigen::Isometry3d ReadPose(const YamlValue& value) {
  const YamlMap map(value, {"xyz", "rpy"});
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  if (const auto xyz = map.Find("xyz")) pose.translation() = ReadVector3(*xyz);
  if (const auto rpy = map.Find("rpy")) {
    const Eigen::Vector3d a = ReadVector3(*rpy);
    pose.linear() = (Eigen::AngleAxisd(a.z(), Eigen::Vector3d::UnitZ()) *
                     Eigen::AngleAxisd(a.y(), Eigen::Vector3d::UnitY()) *
                     Eigen::AngleAxisd(a.x(), Eigen::Vector3d::UnitX()))
                        .toRotationMatrix();
  }
  return pose;
}

// [r, g, b] or [r, g, b, a], each in [0, 1]; alpha defaults to 1.
twin::Rgba ReadColor(const YamlValue& value) {
  const std::vector<double> c = value.AsDoubles(3, 4, kColorComponent);
  return {static_cast<float>(c[0]), static_cast<float>(c[1]), static_cast<float>(c[2]),
          c.size() == 4 ? static_cast<float>(c[3]) : 1.0f};
}

twin::PhysicsConfig ReadPhysics(const YamlValue& value) {
  const YamlMap map(value, {"time_step_s", "gravity_mps2", "solver_iterations"});
  twin::PhysicsConfig config;
  if (const auto v = map.Find("time_step_s")) config.time_step_s = v->AsDouble(kTimeStep);
  if (const auto v = map.Find("gravity_mps2")) config.gravity_mps2 = ReadVector3(*v);
  if (const auto v = map.Find("solver_iterations")) {
    config.solver_iterations = v->AsInt(kSolverIterations);
  }
  return config;
}

twin::RobotConfig DefaultRobot() {
  twin::RobotConfig config;
  config.urdf_path = kDefaultUrdfPath;
  return config;
}

twin::RobotConfig ReadRobot(const YamlValue& value, const SearchDirs& search_dirs) {
  const YamlMap map(value, {"urdf", "base_pose", "q_initial", "gripper_width_initial_m",
                            "finger_joints", "acceleration_limits"});
  twin::RobotConfig config = DefaultRobot();
  if (const auto v = map.Find("urdf")) config.urdf_path = ReadExistingFile(*v, search_dirs);
  if (const auto v = map.Find("base_pose")) config.T_world_base = ReadPose(*v);
  const auto q_initial = map.Find("q_initial");
  if (q_initial) config.q_initial = q_initial->AsDoubles(1, kUnbounded);
  if (const auto v = map.Find("gripper_width_initial_m")) {
    config.gripper_width_initial_m = v->AsDouble(kGripperWidth);
  }
  if (const auto v = map.Find("finger_joints")) {
    config.finger_joints.clear();
    for (const YamlValue& joint : v->AsSequence()) {
      config.finger_joints.push_back(ReadNonEmptyString(joint));
    }
  }
  const auto acceleration_limits = map.Find("acceleration_limits");
  if (acceleration_limits) {
    config.acceleration_limits =
        acceleration_limits->AsDoubles(1, kUnbounded, Interval::GreaterThan(0.0));
  }
  if (config.acceleration_limits.size() != config.q_initial.size()) {
    (acceleration_limits ? *acceleration_limits : q_initial ? *q_initial : map.value())
        .Fail("robot.q_initial has " + std::to_string(config.q_initial.size()) +
              " joints but robot.acceleration_limits has " +
              std::to_string(config.acceleration_limits.size()) +
              " values (the Panda's 7 unless given); give one limit per joint");
  }
  return config;
}

twin::TableConfig ReadTable(const YamlValue& value) {
  const YamlMap map(value, {"enabled", "size_m", "top_center_m", "friction", "color"});
  twin::TableConfig config;
  if (const auto v = map.Find("enabled")) config.enabled = v->AsBool();
  if (const auto v = map.Find("size_m")) {
    const std::vector<double> size = v->AsDoubles(3, Interval::GreaterThan(0.0));
    config.size_m = {size[0], size[1], size[2]};
  }
  if (const auto v = map.Find("top_center_m")) config.top_center_m = ReadVector3(*v);
  if (const auto v = map.Find("friction")) config.friction = v->AsDouble(kFriction);
  if (const auto v = map.Find("color")) config.color = ReadColor(*v);
  return config;
}

// One entry of `objects`; `earlier` are the entries before it (their names must differ).
twin::ObjectConfig ReadObject(const YamlValue& value, const SearchDirs& search_dirs,
                              const std::vector<std::string>& catalog,
                              const std::vector<twin::ObjectConfig>& earlier) {
  const YamlMap map(value, {"name", "model", "mesh", "scale", "collision", "mass_kg", "friction",
                            "color", "pose"});
  twin::ObjectConfig config;
  const YamlValue name = map.Get("name");
  config.name = ReadNonEmptyString(name);
  for (std::size_t i = 0; i < earlier.size(); ++i) {
    if (earlier[i].name == config.name) {
      name.Fail("duplicate object name " + Quote(config.name) + " (also objects[" +
                std::to_string(i) + "])");
    }
  }

  const auto model = map.Find("model");
  const auto mesh = map.Find("mesh");
  if (model && mesh) map.value().Fail("give either 'model' or 'mesh', not both");
  if (!model && !mesh) map.value().Fail("missing key 'model' or 'mesh' (give exactly one)");
  if (model) {
    config.model = model->AsString();
    if (std::find(catalog.begin(), catalog.end(), config.model) == catalog.end()) {
      model->Fail("unknown model " + Quote(config.model) + " (known: " + Join(catalog) + ")");
    }
    for (const char* mesh_only : {"scale", "collision"}) {
      if (const auto v = map.Find(mesh_only)) v->Fail("only mesh objects take this key");
    }
  } else {
    config.mesh_path = ReadExistingFile(*mesh, search_dirs);
    if (const auto v = map.Find("scale")) config.scale = v->AsDouble(Interval::GreaterThan(0.0));
    if (const auto v = map.Find("collision")) {
      for (const YamlValue& part : v->AsSequence()) {
        config.collision_paths.push_back(ReadExistingFile(part, search_dirs));
      }
    }
  }
  if (const auto v = map.Find("mass_kg")) config.mass_kg = v->AsDouble(kMass);
  if (const auto v = map.Find("friction")) config.friction = v->AsDouble(kFriction);
  if (const auto v = map.Find("color")) config.color = ReadColor(*v);
  if (const auto v = map.Find("pose")) config.T_world_object = ReadPose(*v);
  return config;
}

std::vector<twin::ObjectConfig> ReadObjects(const YamlValue& value,
                                            const SearchDirs& search_dirs) {
  const std::vector<std::string> catalog = twin::CatalogObjectNames();
  std::vector<twin::ObjectConfig> objects;
  for (const YamlValue& element : value.AsSequence()) {
    objects.push_back(ReadObject(element, search_dirs, catalog, objects));
  }
  return objects;
}

twin::WristCameraConfig ReadWristCamera(const YamlValue& value) {
  const YamlMap map(value, {"width", "height", "hfov_deg", "vfov_deg", "min_range_m",
                            "max_range_m", "fps", "frame", "noise", "depth_noise_base_m",
                            "depth_noise_quadratic_per_m", "grazing_angle_deg",
                            "grazing_dropout"});
  twin::WristCameraConfig config;
  if (const auto v = map.Find("width")) config.width = v->AsInt(kImageSize);
  if (const auto v = map.Find("height")) config.height = v->AsInt(kImageSize);
  if (const auto v = map.Find("hfov_deg")) config.hfov_deg = v->AsDouble(kFieldOfView);
  if (const auto v = map.Find("vfov_deg")) config.vfov_deg = v->AsDouble(kFieldOfView);
  const auto min_range = map.Find("min_range_m");
  const auto max_range = map.Find("max_range_m");
  if (min_range) config.min_range_m = min_range->AsDouble(Interval::GreaterThan(0.0));
  if (max_range) config.max_range_m = max_range->AsDouble(Interval::GreaterThan(0.0));
  if (config.max_range_m <= config.min_range_m) {
    (max_range ? *max_range : min_range ? *min_range : map.value())
        .Fail("max_range_m (" + FormatNumber(config.max_range_m) +
              ") must be greater than min_range_m (" + FormatNumber(config.min_range_m) + ")");
  }
  if (const auto v = map.Find("fps")) config.fps = v->AsDouble(kFrameRate);
  if (const auto v = map.Find("frame")) config.frame = ReadNonEmptyString(*v);
  if (const auto v = map.Find("noise")) config.noise = v->AsBool();
  if (const auto v = map.Find("depth_noise_base_m")) {
    config.depth_noise_base_m = v->AsDouble(Interval::AtLeast(0.0));
  }
  if (const auto v = map.Find("depth_noise_quadratic_per_m")) {
    config.depth_noise_quadratic_per_m = v->AsDouble(Interval::AtLeast(0.0));
  }
  if (const auto v = map.Find("grazing_angle_deg")) {
    config.grazing_angle_deg = v->AsDouble(Interval::Closed(0.0, 90.0));
  }
  if (const auto v = map.Find("grazing_dropout")) {
    config.grazing_dropout = v->AsDouble(Interval::Closed(0.0, 1.0));
  }
  return config;
}

twin::ViewCameraConfig ReadViewCamera(const YamlValue& value) {
  const YamlMap map(value, {"width", "height", "hfov_deg", "eye_m", "target_m", "up"});
  twin::ViewCameraConfig config;
  if (const auto v = map.Find("width")) config.width = v->AsInt(kImageSize);
  if (const auto v = map.Find("height")) config.height = v->AsInt(kImageSize);
  if (const auto v = map.Find("hfov_deg")) config.hfov_deg = v->AsDouble(kFieldOfView);
  const auto eye = map.Find("eye_m");
  const auto target = map.Find("target_m");
  const auto up = map.Find("up");
  if (eye) config.eye_m = ReadVector3(*eye);
  if (target) config.target_m = ReadVector3(*target);
  if (up) config.up = ReadVector3(*up);
  const Eigen::Vector3d forward = config.target_m - config.eye_m;
  if (forward.norm() < 1e-6) {
    (target ? *target : eye ? *eye : map.value()).Fail("target_m must differ from eye_m");
  }
  if (config.up.cross(forward.normalized()).norm() < 1e-6) {
    (up ? *up : map.value()).Fail("up must be non-zero and not parallel to target_m - eye_m");
  }
  return config;
}

twin::RenderConfig ReadRender(const YamlValue& value) {
  const YamlMap map(value, {"platform", "device_index"});
  twin::RenderConfig config;
  if (const auto v = map.Find("platform")) {
    try {
      config.platform = twin::ParseEglPlatform(v->AsString());
    } catch (const std::invalid_argument& e) {
      v->Fail(e.what());
    }
  }
  if (const auto v = map.Find("device_index")) {
    config.device_index = v->AsInt(Interval::AtLeast(0.0));
  }
  return config;
}

// `num_joints`: the length of robot.q_initial, which every waypoint's q must match.
JointTrajectory ReadTrajectory(const YamlValue& value, std::size_t num_joints) {
  JointTrajectory trajectory;
  for (const YamlValue& element : value.AsSequence()) {
    const YamlMap map(element, {"time_s", "q", "gripper_width_m"});
    JointWaypoint waypoint;
    const YamlValue time = map.Get("time_s");
    waypoint.time_s = time.AsDouble(Interval::AtLeast(0.0));
    if (!trajectory.waypoints.empty() && waypoint.time_s <= trajectory.waypoints.back().time_s) {
      time.Fail(FormatNumber(waypoint.time_s) + " is not after the previous waypoint's time (" +
                FormatNumber(trajectory.waypoints.back().time_s) + "); times must increase");
    }
    const YamlValue q = map.Get("q");
    if (q.node().IsSequence() && q.node().size() != num_joints) {
      q.Fail("expected " + std::to_string(num_joints) +
             " joint positions (as many as robot.q_initial), got " +
             std::to_string(q.node().size()));
    }
    waypoint.q = q.AsDoubles(num_joints);
    if (const auto v = map.Find("gripper_width_m")) {
      waypoint.gripper_width_m = v->AsDouble(kGripperWidth);
    }
    trajectory.waypoints.push_back(std::move(waypoint));
  }
  return trajectory;
}

OutputConfig ReadOutput(const YamlValue& value) {
  const YamlMap map(value, {"video_fps"});
  OutputConfig config;
  if (const auto v = map.Find("video_fps")) config.video_fps = v->AsDouble(kFrameRate);
  return config;
}

humansim::TurntableDirection ReadDirection(const YamlValue& value) {
  const std::string text = value.AsString();
  if (text == "random") return humansim::TurntableDirection::kRandom;
  if (text == "ccw") return humansim::TurntableDirection::kCounterClockwise;
  if (text == "cw") return humansim::TurntableDirection::kClockwise;
  value.Fail("unknown direction " + Quote(text) + " (known: random, ccw, cw)");
}

// Index of the object called `name`, or a failure at `where`.
std::size_t FindObject(const std::vector<twin::ObjectConfig>& objects, const std::string& name,
                       const YamlValue& where) {
  for (std::size_t i = 0; i < objects.size(); ++i) {
    if (objects[i].name == name) return i;
  }
  std::vector<std::string> names;
  for (const auto& o : objects) names.push_back(o.name);
  where.Fail("no object named " + Quote(name) + " (objects: " + (names.empty() ? "none" : Join(names)) + ")");
}

// `turntable`; places each rider on the disc (its object keeps its configured orientation).
TurntableSpec ReadTurntable(const YamlValue& value, std::vector<twin::ObjectConfig>& objects) {
  const YamlMap map(value, {"disc_top_center_m", "disc_radius_m", "disc_height_m", "base_radius_m",
                            "base_height_m", "friction", "angular_speed_radps",
                            "angular_acceleration_radps2", "start_time_s", "direction", "goal_deg",
                            "riders"});
  TurntableSpec spec;
  humansim::TurntableConfig& c = spec.config;
  if (const auto v = map.Find("disc_top_center_m")) c.disc_top_center_m = ReadVector3(*v);
  if (const auto v = map.Find("disc_radius_m")) c.disc_radius_m = v->AsDouble(Interval::OpenClosed(0.0, 2.0));
  if (const auto v = map.Find("disc_height_m")) c.disc_height_m = v->AsDouble(Interval::OpenClosed(0.0, 0.5));
  if (const auto v = map.Find("base_radius_m")) c.base_radius_m = v->AsDouble(Interval::Closed(0.0, 2.0));
  if (const auto v = map.Find("base_height_m")) c.base_height_m = v->AsDouble(Interval::Closed(0.0, 2.0));
  if (const auto v = map.Find("friction")) c.friction = v->AsDouble(kFriction);
  if (const auto v = map.Find("angular_speed_radps")) c.angular_speed_radps = v->AsDouble(Interval::OpenClosed(0.0, 20.0));
  if (const auto v = map.Find("angular_acceleration_radps2")) {
    c.angular_acceleration_radps2 = v->AsDouble(Interval::OpenClosed(0.0, 1000.0));
  }
  if (const auto v = map.Find("start_time_s")) c.start_time_s = v->AsDouble(Interval::AtLeast(0.0));
  if (const auto v = map.Find("direction")) c.direction = ReadDirection(*v);
  if (const auto v = map.Find("goal_deg")) {
    const std::vector<double> goal = v->AsDoubles(2, Interval::OpenClosed(0.0, 3600.0));
    if (goal[0] > goal[1]) v->Fail("goal_deg is [min, max]: min must not exceed max");
    c.goal_min_deg = goal[0];
    c.goal_max_deg = goal[1];
  }
  if (const auto v = map.Find("riders")) {
    for (const YamlValue& element : v->AsSequence()) {
      const YamlMap rider_map(element, {"object", "radius_m", "azimuth_deg"});
      TurntableRider rider;
      const YamlValue object_name = rider_map.Get("object");
      rider.object = ReadNonEmptyString(object_name);
      twin::ObjectConfig& object = objects[FindObject(objects, rider.object, object_name)];
      if (const auto r = rider_map.Find("radius_m")) rider.radius_m = r->AsDouble(Interval::Closed(0.0, 2.0));
      if (const auto a = rider_map.Find("azimuth_deg")) rider.azimuth_rad = a->AsDouble(Interval::Closed(-360.0, 360.0)) * std::numbers::pi / 180.0;
      if (rider.radius_m > c.disc_radius_m) {
        rider_map.value().Fail("radius_m " + internal::FormatNumber(rider.radius_m) +
                               " is off the disc (disc_radius_m " + internal::FormatNumber(c.disc_radius_m) + ")");
      }
      object.T_world_object.translation() =
          c.disc_top_center_m + rider.radius_m * Eigen::Vector3d(std::cos(rider.azimuth_rad),
                                                                 std::sin(rider.azimuth_rad), 0.0);
      spec.riders.push_back(rider);
    }
  }
  return spec;
}

HumanSpec ReadHuman(const YamlValue& value, const std::vector<twin::ObjectConfig>& objects) {
  const YamlMap map(value, {"participant", "object", "toward_human"});
  HumanSpec spec;
  if (const auto v = map.Find("participant")) {
    spec.participant = v->AsString();
    std::vector<std::string> names;
    for (const auto& p : humansim::StudyParticipants()) names.push_back(p.name);
    if (std::find(names.begin(), names.end(), spec.participant) == names.end()) {
      v->Fail("unknown participant " + Quote(spec.participant) + " (known: " + Join(names) + ")");
    }
  }
  const YamlValue object = map.Get("object");
  spec.object = ReadNonEmptyString(object);
  FindObject(objects, spec.object, object);
  if (const auto v = map.Find("toward_human")) {
    spec.u_world_human = ReadVector3(*v);
    if (Eigen::Vector2d(spec.u_world_human.x(), spec.u_world_human.y()).norm() < 1e-6) {
      v->Fail("toward_human needs a horizontal component");
    }
  }
  return spec;
}

JudgeSpec ReadJudge(const YamlValue& value, const std::vector<twin::ObjectConfig>& objects) {
  const YamlMap map(value, {"target", "timeout_s", "start_time_s", "hold_s"});
  JudgeSpec spec;
  const YamlValue target = map.Get("target");
  spec.target = ReadNonEmptyString(target);
  FindObject(objects, spec.target, target);
  if (const auto v = map.Find("timeout_s")) spec.config.timeout_s = v->AsDouble(Interval::OpenClosed(0.0, 3600.0));
  if (const auto v = map.Find("start_time_s")) spec.config.start_time_s = v->AsDouble(Interval::AtLeast(0.0));
  if (const auto v = map.Find("hold_s")) spec.config.hold_s = v->AsDouble(Interval::OpenClosed(0.0, 60.0));
  return spec;
}

// The whole document; `default_name` is used when it has no `name`.
Scenario ReadScenario(const YamlValue& root, const std::string& default_name,
                      const SearchDirs& search_dirs) {
  const YamlMap map(root, {"name", "seed", "duration_s", "physics", "robot", "table", "objects",
                           "wrist_camera", "view_camera", "render", "trajectory", "turntable",
                           "human", "judge", "output"});
  Scenario scenario;
  scenario.name = default_name;
  scenario.robot = DefaultRobot();
  if (const auto v = map.Find("name")) scenario.name = ReadNonEmptyString(*v);
  if (const auto v = map.Find("seed")) scenario.seed = v->AsUint64();
  if (const auto v = map.Find("duration_s")) scenario.duration_s = v->AsDouble(kDuration);
  if (const auto v = map.Find("physics")) scenario.physics = ReadPhysics(*v);
  if (const auto v = map.Find("robot")) scenario.robot = ReadRobot(*v, search_dirs);
  if (const auto v = map.Find("table")) scenario.table = ReadTable(*v);
  if (const auto v = map.Find("objects")) scenario.objects = ReadObjects(*v, search_dirs);
  if (const auto v = map.Find("wrist_camera")) scenario.wrist_camera = ReadWristCamera(*v);
  if (const auto v = map.Find("view_camera")) scenario.view_camera = ReadViewCamera(*v);
  if (const auto v = map.Find("render")) scenario.render = ReadRender(*v);
  if (const auto v = map.Find("trajectory")) {
    scenario.trajectory = ReadTrajectory(*v, scenario.robot.q_initial.size());
  }
  if (const auto v = map.Find("turntable")) {
    scenario.turntable = ReadTurntable(*v, scenario.objects);
    scenario.turntable->config.seed = DeriveSeed(scenario.seed, kTurntableSeedStream);
  }
  if (const auto v = map.Find("human")) scenario.human = ReadHuman(*v, scenario.objects);
  if (const auto v = map.Find("judge")) scenario.judge = ReadJudge(*v, scenario.objects);
  if (const auto v = map.Find("output")) scenario.output = ReadOutput(*v);
  return scenario;
}

// Replaces the node at `o.key_path` under `root`.
void ApplyOverride(YAML::Node root, const ScenarioOverride& o, const std::string& source_name) {
  auto fail = [&](const std::string& problem) {
    throw ScenarioError(source_name + ": override " + Quote(o.key_path) + ": " + problem);
  };
  // (path text) -> steps: a map key, optionally followed by [index]
  std::vector<std::pair<std::string, std::optional<std::size_t>>> steps;
  std::stringstream path(o.key_path);
  for (std::string part; std::getline(path, part, '.');) {
    std::optional<std::size_t> index;
    if (const auto open = part.find('['); open != std::string::npos) {
      if (part.back() != ']') fail("malformed index in " + Quote(part));
      const std::string digits = part.substr(open + 1, part.size() - open - 2);
      if (digits.empty() || digits.find_first_not_of("0123456789") != std::string::npos) {
        fail("malformed index in " + Quote(part));
      }
      index = std::stoul(digits);
      part = part.substr(0, open);
    }
    if (part.empty()) fail("empty key");
    steps.emplace_back(part, index);
  }
  if (steps.empty()) fail("empty key path");
  YAML::Node value;
  try {
    value = YAML::Load(o.yaml_value);
  } catch (const YAML::Exception& e) {
    fail("malformed value " + Quote(o.yaml_value) + ": " + e.msg);
  }
  // walk with references into the document, creating missing map keys
  YAML::Node node = root;
  for (std::size_t i = 0; i < steps.size(); ++i) {
    const auto& [key, index] = steps[i];
    const bool last = i + 1 == steps.size();
    if (!node.IsMap() && !node.IsNull()) fail(Quote(key) + " is not inside a map");
    if (last && !index) {
      node[key] = value;
      return;
    }
    YAML::Node child = node[key];
    if (index) {
      if (!child.IsSequence() || *index >= child.size()) fail(Quote(key) + " has no element " + std::to_string(*index));
      if (last) {
        child[*index] = value;
        return;
      }
      node.reset(child[*index]);
    } else {
      node.reset(child);
    }
  }
}

Scenario ParseScenario(const std::string& yaml_text, const std::string& source_name,
                       const fs::path& base_dir, const std::vector<ScenarioOverride>& overrides = {}) {
  const YAML::Node root = internal::ParseYaml(yaml_text, source_name);
  for (const ScenarioOverride& o : overrides) ApplyOverride(root, o, source_name);
  return ReadScenario(YamlValue(root, source_name), fs::path(source_name).stem().string(),
                      {base_dir, fs::path(VFAS_SOURCE_DIR)});
}

[[noreturn]] void ThrowFileError(const char* what, const std::string& path, int error) {
  throw ScenarioError(std::string(what) + " scenario " + Quote(path) + ": " +
                      std::generic_category().message(error));
}

std::string ReadScenarioFile(const std::string& path) {
  const std::unique_ptr<std::FILE, int (*)(std::FILE*)> file(std::fopen(path.c_str(), "rb"),
                                                             &std::fclose);
  if (!file) ThrowFileError("cannot open", path, errno);
  std::string text;
  char buffer[1 << 16];
  std::size_t count = 0;
  while ((count = std::fread(buffer, 1, sizeof(buffer), file.get())) > 0) {
    text.append(buffer, count);
  }
  if (std::ferror(file.get())) ThrowFileError("cannot read", path, errno);
  return text;
}

}  // namespace

std::uint64_t DeriveSeed(std::uint64_t scenario_seed, std::uint64_t stream) {
  std::uint64_t z = scenario_seed + 0x9E3779B97F4A7C15ull * (stream + 1);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

Scenario LoadScenario(const std::string& path) { return LoadScenario(path, {}); }

Scenario LoadScenario(const std::string& path, const std::vector<ScenarioOverride>& overrides) {
  const std::string text = ReadScenarioFile(path);
  const fs::path absolute = fs::absolute(path).lexically_normal();
  Scenario scenario = ParseScenario(text, path, absolute.parent_path(), overrides);
  scenario.source_path = absolute.string();
  return scenario;
}

Scenario LoadScenarioFromString(const std::string& yaml_text, const std::string& source_name) {
  return ParseScenario(yaml_text, source_name, fs::current_path());
}

}  // namespace vfas::app
