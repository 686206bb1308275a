#include "app/scenario.h"

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <numbers>
#include <limits>
#include <memory>
#include <sstream>
#include <stdexcept>
#include <system_error>

#include <Eigen/Geometry>

#include "app/yaml_reader.h"
#include "core/learned/learned_evaluator.h"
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
  const YamlMap map(value, {"participant", "object", "toward_human", "grip_stiffness_npm", "grip_damping_nspm",
                            "grip_rigid", "withdraw_collides"});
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
  const auto rigid_key = map.Find("grip_rigid");
  const bool rigid = rigid_key && rigid_key->AsBool();
  const auto stiffness = map.Find("grip_stiffness_npm");
  if (rigid && stiffness) stiffness->Fail("a rigid grip (grip_rigid: true) takes no stiffness");
  if (stiffness) spec.grip_stiffness_npm = stiffness->AsDouble(Interval::OpenClosed(0.0, 1e5));
  if (rigid) spec.grip_stiffness_npm = std::numeric_limits<double>::infinity();
  if (const auto v = map.Find("grip_damping_nspm")) spec.grip_damping_nspm = v->AsDouble(Interval::Closed(0.0, 1e4));
  if (const auto v = map.Find("withdraw_collides")) spec.withdraw_collides = v->AsBool();
  return spec;
}

JudgeSpec ReadJudge(const YamlValue& value, const std::vector<twin::ObjectConfig>& objects) {
  const YamlMap map(value, {"target", "timeout_s", "start_time_s", "hold_s", "held_confirm_s"});
  JudgeSpec spec;
  const YamlValue target = map.Get("target");
  spec.target = ReadNonEmptyString(target);
  FindObject(objects, spec.target, target);
  if (const auto v = map.Find("timeout_s")) spec.config.timeout_s = v->AsDouble(Interval::OpenClosed(0.0, 3600.0));
  if (const auto v = map.Find("start_time_s")) spec.config.start_time_s = v->AsDouble(Interval::AtLeast(0.0));
  if (const auto v = map.Find("hold_s")) spec.config.hold_s = v->AsDouble(Interval::OpenClosed(0.0, 60.0));
  if (const auto v = map.Find("held_confirm_s")) {
    spec.config.held_confirm_s = v->AsDouble(Interval::Closed(0.0, 10.0));
  }
  return spec;
}


// ---- closed-loop episodes (`vfas run`): method, latency, tracker, grasp, seed_proposal ----

constexpr double kRadPerDeg = std::numbers::pi / 180.0;

EpisodeMethod ReadMethod(const YamlValue& value) {
  try {
    return ParseEpisodeMethod(value.AsString());
  } catch (const std::invalid_argument& e) {
    value.Fail(e.what());
  }
}

LatencyModel ReadLatency(const YamlValue& value) {
  try {
    return LatencyModel::Parse(value.AsString());
  } catch (const std::invalid_argument& e) {
    value.Fail(e.what());
  }
}

// Runs `validate` (a config's Validate()) and reports what it throws at `where`.
template <typename Validate>
void ValidateAt(const YamlValue& where, Validate validate) {
  try {
    validate();
  } catch (const std::invalid_argument& e) {
    where.Fail(e.what());
  }
}

TrackerSpec ReadTracker(const YamlValue& value, const SearchDirs& search_dirs) {
  const YamlMap map(value, {"evaluator", "weights", "adaptive_sampling", "motion_compensation",
                            "predictor", "predictor_lead_s", "predictor_acceleration_mps2",
                            "predictor_measurement_m", "predictor_velocity_smoothing_s", "num_draws", "translation_range_m",
                            "pitch_range_deg", "yaw_range_deg", "growth_factor", "max_scale",
                            "good_score", "noise_copies", "noise_stddev_m", "k_translation_per_m",
                            "k_rotation_per_rad", "k_spread", "points_per_crop",
                            "loop_period_s", "max_depth_samples", "motion_radius_m",
                            "filter_min_cutoff_hz", "filter_beta", "human_penalty",
                            "human_grasp_clearance_m", "human_pregrasp_clearance_m", "object_penalty",
                            "object_grasp_clearance_m", "object_pregrasp_clearance_m", "scene_penalty",
                            "scene_grasp_clearance_m", "scene_pregrasp_clearance_m", "arm_penalty",
                            "arm_grasp_clearance_m", "arm_pregrasp_clearance_m"});
  TrackerSpec spec;
  core::VfasTrackerConfig& c = spec.config;
  const auto evaluator = map.Find("evaluator");
  if (evaluator) {
    const std::string name = evaluator->AsString();
    if (name == "geometric") {
      spec.evaluator = EvaluatorKind::kGeometric;
    } else if (name == "learned") {
      spec.evaluator = EvaluatorKind::kLearned;
    } else {
      evaluator->Fail("unknown evaluator " + Quote(name) + " (known: geometric, learned)");
    }
  }
  const auto weights = map.Find("weights");
  if (weights && spec.evaluator != EvaluatorKind::kLearned) {
    weights->Fail("only the learned evaluator takes weights (set evaluator: learned)");
  }
  if (weights) {
    spec.weights_path = ReadExistingFile(*weights, search_dirs);
  } else if (spec.evaluator == EvaluatorKind::kLearned) {
    const std::string shipped = core::learned::DefaultEvaluatorWeightsPath().string();
    std::error_code error;
    if (!fs::is_regular_file(shipped, error)) {
      (evaluator ? *evaluator : value)
          .Fail("the learned evaluator's default weights " + Quote(shipped) +
                " do not exist; give tracker.weights or set tracker.evaluator: geometric");
    }
    spec.weights_path = shipped;
  }
  if (const auto v = map.Find("adaptive_sampling")) c.adaptive_sampling = v->AsBool();
  if (const auto v = map.Find("motion_compensation")) c.motion_compensation = v->AsBool();
  if (const auto v = map.Find("predictor")) {
    const std::string name = v->AsString();
    if (name == "none") {
      spec.predictor = PredictorKind::kNone;
    } else if (name == "constant_velocity") {
      spec.predictor = PredictorKind::kConstantVelocity;
    } else if (name == "kalman") {
      spec.predictor = PredictorKind::kKalman;
    } else if (name == "motion_field") {
      spec.predictor = PredictorKind::kMotionField;
    } else {
      v->Fail("unknown predictor " + Quote(name) + " (known: none, constant_velocity, kalman, motion_field)");
    }
  }
  if (const auto v = map.Find("predictor_lead_s")) spec.predictor_lead_s = v->AsDouble(Interval::Closed(0.0, 1.0));
  if (const auto v = map.Find("predictor_acceleration_mps2")) {
    spec.predictor_acceleration_mps2 = v->AsDouble(Interval::OpenClosed(0.0, 100.0));
  }
  if (const auto v = map.Find("predictor_measurement_m")) {
    spec.predictor_measurement_m = v->AsDouble(Interval::OpenClosed(0.0, 1.0));
  }
  if (const auto v = map.Find("predictor_velocity_smoothing_s")) {
    spec.predictor_velocity_smoothing_s = v->AsDouble(Interval::OpenClosed(0.0, 10.0));
  }
  // `<who>_penalty`, `<who>_grasp_clearance_m`, `<who>_pregrasp_clearance_m`
  const auto read_penalty = [&](const std::string& who, ClearancePenaltySpec* penalty) {
    if (const auto v = map.Find(who + "_penalty")) penalty->weight = v->AsDouble(Interval::Closed(0.0, 10.0));
    if (const auto v = map.Find(who + "_grasp_clearance_m")) {
      penalty->grasp_clearance_m = v->AsDouble(Interval::OpenClosed(0.0, 0.5));
    }
    if (const auto v = map.Find(who + "_pregrasp_clearance_m")) {
      penalty->pregrasp_clearance_m = v->AsDouble(Interval::OpenClosed(0.0, 0.5));
    }
  };
  read_penalty("human", &spec.human_penalty);
  read_penalty("object", &spec.object_penalty);
  read_penalty("scene", &spec.scene_penalty);
  read_penalty("arm", &spec.arm_penalty);
  if (const auto v = map.Find("num_draws")) c.sampler.nominal_draws = v->AsInt(Interval::Closed(1, 1000));
  if (const auto v = map.Find("translation_range_m")) {
    c.sampler.translation_range_m = v->AsDouble(Interval::Closed(0.0, 0.2));
  }
  if (const auto v = map.Find("pitch_range_deg")) {
    c.sampler.pitch_range_rad = v->AsDouble(Interval::Closed(0.0, 90.0)) * kRadPerDeg;
  }
  if (const auto v = map.Find("yaw_range_deg")) {
    c.sampler.yaw_range_rad = v->AsDouble(Interval::Closed(0.0, 180.0)) * kRadPerDeg;
  }
  if (const auto v = map.Find("growth_factor")) c.sampler.growth_factor = v->AsDouble(Interval::Closed(1.0, 10.0));
  if (const auto v = map.Find("max_scale")) c.sampler.max_scale = v->AsDouble(Interval::Closed(1.0, 10.0));
  if (const auto v = map.Find("good_score")) c.sampler.good_score = v->AsDouble(Interval::Closed(-10.0, 1.0));
  if (const auto v = map.Find("noise_copies")) c.scoring.noise_copies = v->AsInt(Interval::Closed(1, 64));
  if (const auto v = map.Find("noise_stddev_m")) c.scoring.noise_stddev_m = v->AsDouble(Interval::Closed(0.0, 0.05));
  if (const auto v = map.Find("k_translation_per_m")) {
    c.scoring.k_translation_per_m = v->AsDouble(Interval::Closed(0.0, 100.0));
  }
  if (const auto v = map.Find("k_rotation_per_rad")) c.scoring.k_rotation_per_rad = v->AsDouble(Interval::Closed(0.0, 100.0));
  if (const auto v = map.Find("k_spread")) c.scoring.k_spread = v->AsDouble(Interval::Closed(0.0, 100.0));
  if (const auto v = map.Find("points_per_crop")) c.crop.points_per_crop = v->AsInt(Interval::Closed(16, 100000));
  if (const auto v = map.Find("loop_period_s")) c.loop_period_s = v->AsDouble(Interval::OpenClosed(0.0, 1.0));
  if (const auto v = map.Find("max_depth_samples")) {
    c.max_depth_samples = v->AsInt(Interval::Closed(1, 10000000));
  }
  if (const auto v = map.Find("motion_radius_m")) c.motion.radius_m = v->AsDouble(Interval::OpenClosed(0.0, 1.0));
  if (const auto v = map.Find("filter_min_cutoff_hz")) {
    const double hz = v->AsDouble(Interval::OpenClosed(0.0, 1000.0));
    c.filter.position.min_cutoff_hz = hz;
    c.filter.rotation.min_cutoff_hz = hz;
  }
  if (const auto v = map.Find("filter_beta")) c.filter.position.beta = v->AsDouble(Interval::AtLeast(0.0));
  ValidateAt(map.value(), [&] { c.Validate(); });
  return spec;
}

GraspSpec ReadGrasp(const YamlValue* value, bool has_human) {
  GraspSpec spec;
  spec.mode = has_human ? GraspMode::kHandover : GraspMode::kStatic;
  std::optional<YamlMap> map;
  if (value) {
    map.emplace(*value, std::vector<std::string_view>{
                            "mode", "settle_s", "final_human_margin_m", "final_scene_margin_m", "handover_seed_distance_m",
                            "handover_init_min_score", "servo_start_min_score", "track_min_score",
                            "lost_track_timeout_s", "max_reacquisitions", "pregrasp_offset_m",
                            "reached_tolerance_m", "reached_tolerance_deg", "reached_min_score",
                            "reached_iterations", "still_max_speed_mps", "still_window_s", "final_tolerance_m",
                            "final_tolerance_deg", "final_track_distance_m", "final_max_offset_m",
                            "final_approach_timeout_s", "close_timeout_s", "drop_confirm_s", "grasp_speed_mps",
                            "grasp_force_n", "max_empty_grasp_retries", "lift_mode", "lift_height_m",
                            "back_off_distance_m", "back_off_timeout_s", "timeout_s", "pregrasp_timeout_s",
                            "grasp_deadline_s", "servo_speed_mps", "approach_speed_mps",
                            "lift_speed_mps", "back_off_speed_mps", "approach_adds_object_speed"});
    if (const auto v = map->Find("mode")) {
      const std::string name = v->AsString();
      if (name == "handover") {
        if (!has_human) v->Fail("mode handover needs a `human` section");
        spec.mode = GraspMode::kHandover;
      } else if (name == "static") {
        spec.mode = GraspMode::kStatic;
      } else {
        v->Fail("unknown mode " + Quote(name) + " (known: handover, static)");
      }
    }
  }
  core::GraspStateMachineConfig& c = spec.config;
  c = spec.mode == GraspMode::kHandover ? core::GraspStateMachineConfig::Handover()
                                        : core::GraspStateMachineConfig();
  if (!map) return spec;
  const auto number = [&](std::string_view key, double* field, const Interval& range) {
    if (const auto v = map->Find(key)) *field = v->AsDouble(range);
  };
  const auto degrees = [&](std::string_view key, double* field_rad) {
    if (const auto v = map->Find(key)) *field_rad = v->AsDouble(Interval::OpenClosed(0.0, 180.0)) * kRadPerDeg;
  };
  const auto count = [&](std::string_view key, int* field, int min) {
    if (const auto v = map->Find(key)) *field = v->AsInt(Interval::Closed(min, 1000));
  };
  const Interval budget = Interval::OpenClosed(0.0, 3600.0);
  const Interval score = Interval::Closed(-10.0, 1.0);
  number("settle_s", &spec.settle_s, Interval::Closed(0.0, 60.0));
  number("final_human_margin_m", &spec.final_human_margin_m, Interval::Closed(0.0, 0.5));
  number("final_scene_margin_m", &spec.final_scene_margin_m, Interval::Closed(0.0, 0.5));
  number("handover_seed_distance_m", &c.handover_seed_distance_m, Interval::OpenClosed(0.0, 1.0));
  number("handover_init_min_score", &c.handover_init_min_score, score);
  number("servo_start_min_score", &c.servo_start_min_score, score);
  number("track_min_score", &c.track_min_score, score);
  number("lost_track_timeout_s", &c.lost_track_timeout_s, budget);
  count("max_reacquisitions", &c.max_reacquisitions, 0);
  number("pregrasp_offset_m", &c.pregrasp_offset_m, Interval::OpenClosed(0.0, 0.5));
  number("reached_tolerance_m", &c.reached_tolerance_m, Interval::OpenClosed(0.0, 0.5));
  degrees("reached_tolerance_deg", &c.reached_tolerance_rad);
  number("reached_min_score", &c.reached_min_score, score);
  count("reached_iterations", &c.reached_iterations, 1);
  number("still_max_speed_mps", &c.still_max_speed_mps, Interval::OpenClosed(0.0, 1.0));
  number("still_window_s", &c.still_window_s, Interval::OpenClosed(0.0, 10.0));
  number("final_tolerance_m", &c.final_tolerance_m, Interval::OpenClosed(0.0, 0.5));
  number("final_track_distance_m", &c.final_track_distance_m, Interval::Closed(0.0, 0.5));
  number("final_max_offset_m", &c.final_max_offset_m, Interval::OpenClosed(0.0, 0.5));
  degrees("final_tolerance_deg", &c.final_tolerance_rad);
  number("final_approach_timeout_s", &c.final_approach_timeout_s, budget);
  number("back_off_timeout_s", &c.back_off_timeout_s, budget);
  number("close_timeout_s", &c.close_timeout_s, budget);
  number("drop_confirm_s", &c.drop_confirm_s, Interval::Closed(0.0, 10.0));
  number("grasp_speed_mps", &c.grasp_speed_mps, Interval::OpenClosed(0.0, 0.2));
  number("grasp_force_n", &c.grasp_force_n, Interval::OpenClosed(0.0, 70.0));
  count("max_empty_grasp_retries", &c.max_empty_grasp_retries, 0);
  if (const auto v = map->Find("lift_mode")) {
    const std::string name = v->AsString();
    if (name == "raise") {
      c.lift_mode = core::GraspStateMachineConfig::LiftMode::kRaise;
    } else if (name == "back_out") {
      c.lift_mode = core::GraspStateMachineConfig::LiftMode::kBackOut;
    } else {
      v->Fail("unknown lift_mode " + Quote(name) + " (known: raise, back_out)");
    }
  }
  number("lift_height_m", &c.lift_height_m, Interval::OpenClosed(0.0, 1.0));
  number("back_off_distance_m", &c.back_off_distance_m, Interval::OpenClosed(0.0, 1.0));
  number("timeout_s", &c.timeout_s, budget);
  number("pregrasp_timeout_s", &c.pregrasp_timeout_s, budget);
  number("grasp_deadline_s", &c.grasp_deadline_s, budget);
  number("servo_speed_mps", &c.servo_speed_mps, Interval::OpenClosed(0.0, 1.7));
  number("approach_speed_mps", &c.approach_speed_mps, Interval::OpenClosed(0.0, 1.7));
  number("lift_speed_mps", &c.lift_speed_mps, Interval::OpenClosed(0.0, 1.7));
  number("back_off_speed_mps", &c.back_off_speed_mps, Interval::OpenClosed(0.0, 1.7));
  if (const auto v = map->Find("approach_adds_object_speed")) c.approach_adds_object_speed = v->AsBool();
  ValidateAt(map->value(), [&] { c.Validate(); });
  return spec;
}

SeedProposalSpec ReadSeedProposal(const YamlValue& value) {
  const YamlMap map(value, {"camera", "depth_noise_base_m", "depth_noise_quadratic_per_m",
                            "min_range_m", "max_range_m", "noise", "time_s", "view_distance_m",
                            "repropose_after_s", "max_reproposals",
                            "calibration_translation_sigma_m", "calibration_rotation_sigma_deg",
                            "grasp_translation_sigma_m", "grasp_rotation_sigma_deg", "num_points",
                            "num_rotations", "depths_m", "max_approach_tilt_deg", "top_down",
                            "thin_wall_max_m", "hand_collision_depth_m", "antipodal_cone_deg", "max_feasibility_checks",
                            "feasibility_weight"});
  SeedProposalSpec spec;
  if (const auto v = map.Find("camera")) spec.camera = ReadViewCamera(*v);
  twin::WristCameraConfig& d = spec.depth;
  if (const auto v = map.Find("noise")) d.noise = v->AsBool();
  if (const auto v = map.Find("depth_noise_base_m")) d.depth_noise_base_m = v->AsDouble(Interval::AtLeast(0.0));
  if (const auto v = map.Find("depth_noise_quadratic_per_m")) {
    d.depth_noise_quadratic_per_m = v->AsDouble(Interval::AtLeast(0.0));
  }
  const auto min_range = map.Find("min_range_m");
  const auto max_range = map.Find("max_range_m");
  if (min_range) d.min_range_m = min_range->AsDouble(Interval::GreaterThan(0.0));
  if (max_range) d.max_range_m = max_range->AsDouble(Interval::GreaterThan(0.0));
  if (d.max_range_m <= d.min_range_m) {
    (max_range ? *max_range : min_range ? *min_range : map.value())
        .Fail("max_range_m (" + FormatNumber(d.max_range_m) + ") must be greater than min_range_m (" +
              FormatNumber(d.min_range_m) + ")");
  }
  if (const auto v = map.Find("time_s")) spec.time_s = v->AsDouble(Interval::Closed(0.0, 3600.0));
  if (const auto v = map.Find("view_distance_m")) spec.view_distance_m = v->AsDouble(Interval::Closed(0.0, 1.0));
  if (const auto v = map.Find("repropose_after_s")) spec.repropose_after_s = v->AsDouble(Interval::Closed(0.0, 3600.0));
  if (const auto v = map.Find("max_reproposals")) spec.max_reproposals = v->AsInt(Interval::Closed(0, 100));
  if (const auto v = map.Find("calibration_translation_sigma_m")) {
    spec.calibration_translation_sigma_m = v->AsDouble(Interval::Closed(0.0, 0.5));
  }
  if (const auto v = map.Find("calibration_rotation_sigma_deg")) {
    spec.calibration_rotation_sigma_deg = v->AsDouble(Interval::Closed(0.0, 90.0));
  }
  if (const auto v = map.Find("grasp_translation_sigma_m")) {
    spec.grasp_translation_sigma_m = v->AsDouble(Interval::Closed(0.0, 0.5));
  }
  if (const auto v = map.Find("grasp_rotation_sigma_deg")) {
    spec.grasp_rotation_sigma_deg = v->AsDouble(Interval::Closed(0.0, 90.0));
  }
  core::SeedProposerConfig& p = spec.proposer;
  if (const auto v = map.Find("num_points")) p.num_points = v->AsInt(Interval::Closed(1, 100000));
  if (const auto v = map.Find("num_rotations")) p.num_rotations = v->AsInt(Interval::Closed(1, 360));
  if (const auto v = map.Find("depths_m")) p.depths_m = v->AsDoubles(1, 16, Interval::Closed(-0.1, 0.1));
  if (const auto v = map.Find("max_approach_tilt_deg")) {
    p.max_approach_tilt_deg = v->AsDouble(Interval::OpenClosed(0.0, 180.0));
  }
  if (const auto v = map.Find("top_down")) p.top_down = v->AsBool();
  if (const auto v = map.Find("thin_wall_max_m")) p.thin_wall_max_m = v->AsDouble(Interval::Closed(0.0, 0.03));
  if (const auto v = map.Find("hand_collision_depth_m")) {
    p.hand_collision_depth_m = v->AsDouble(Interval::Closed(0.0, 0.05));
  }
  if (const auto v = map.Find("antipodal_cone_deg")) p.antipodal_cone_deg = v->AsDouble(Interval::OpenClosed(0.0, 90.0));
  if (const auto v = map.Find("max_feasibility_checks")) {
    p.max_feasibility_checks = v->AsInt(Interval::Closed(1, 100000));
  }
  if (const auto v = map.Find("feasibility_weight")) p.feasibility_weight = v->AsDouble(Interval::Closed(0.0, 1.0));
  ValidateAt(map.value(), [&] { p.Validate(); });
  return spec;
}

// ---- end of the closed-loop block ----

// ---- collision-aware replanning (`vfas plan`) ----

PlannerSpec ReadPlanner(const YamlValue& value) {
  const YamlMap map(value, {"margin_m", "human_margin_m", "self_margin_m", "control_rate_hz",
                            "max_speed_mps", "slowdown_distance_m", "replan_time_s"});
  PlannerSpec spec;
  if (const auto v = map.Find("margin_m")) spec.margin_m = v->AsDouble(Interval::Closed(0.0, 0.2));
  if (const auto v = map.Find("human_margin_m")) spec.human_margin_m = v->AsDouble(Interval::Closed(0.0, 0.5));
  if (const auto v = map.Find("self_margin_m")) spec.self_margin_m = v->AsDouble(Interval::Closed(0.0, 0.1));
  if (const auto v = map.Find("control_rate_hz")) spec.control_rate_hz = v->AsDouble(Interval::Closed(10.0, 1000.0));
  // FACTS.md §3: the Panda's Cartesian speed limit
  if (const auto v = map.Find("max_speed_mps")) spec.max_speed_mps = v->AsDouble(Interval::OpenClosed(0.0, 1.7));
  if (const auto v = map.Find("slowdown_distance_m")) {
    spec.slowdown_distance_m = v->AsDouble(Interval::OpenClosed(0.0, 1.0));
  }
  if (const auto v = map.Find("replan_time_s")) spec.replan_time_s = v->AsDouble(Interval::OpenClosed(0.0, 1.0));
  return spec;
}

std::vector<ObstacleBox> ReadObstacles(const YamlValue& value) {
  std::vector<ObstacleBox> obstacles;
  for (const YamlValue& element : value.AsSequence()) {
    const YamlMap map(element, {"name", "size_m", "pose", "color", "friction"});
    ObstacleBox box;
    const YamlValue name = map.Get("name");
    box.name = ReadNonEmptyString(name);
    for (std::size_t i = 0; i < obstacles.size(); ++i) {
      if (obstacles[i].name == box.name) {
        name.Fail("duplicate obstacle name " + Quote(box.name) + " (also obstacles[" + std::to_string(i) + "])");
      }
    }
    const std::vector<double> size = map.Get("size_m").AsDoubles(3, Interval::OpenClosed(0.0, 10.0));
    box.size_m = {size[0], size[1], size[2]};
    if (const auto v = map.Find("pose")) box.T_world_box = ReadPose(*v);
    if (const auto v = map.Find("color")) box.color = ReadColor(*v);
    if (const auto v = map.Find("friction")) box.friction = v->AsDouble(kFriction);
    obstacles.push_back(box);
  }
  return obstacles;
}

// A `waypoints` sequence: each element's `time_s` (>= 0, strictly increasing) and the rest of
// its keys through `read` (which gets the element's map and the waypoint index).
template <typename Waypoint, typename ReadRest>
std::vector<Waypoint> ReadTimedWaypoints(const YamlValue& value, std::vector<std::string_view> keys,
                                         ReadRest read) {
  keys.push_back("time_s");
  std::vector<Waypoint> waypoints;
  const std::vector<YamlValue> elements = value.AsSequence();
  if (elements.empty()) value.Fail("expected at least one waypoint");
  for (const YamlValue& element : elements) {
    const YamlMap map(element, keys);
    Waypoint waypoint;
    const YamlValue time = map.Get("time_s");
    waypoint.time_s = time.AsDouble(Interval::Closed(0.0, 3600.0));
    if (!waypoints.empty() && waypoint.time_s <= waypoints.back().time_s) {
      time.Fail(FormatNumber(waypoint.time_s) + " is not after the previous waypoint's time (" +
                FormatNumber(waypoints.back().time_s) + "); times must increase");
    }
    read(map, &waypoint);
    waypoints.push_back(waypoint);
  }
  return waypoints;
}

GoalScript ReadGoal(const YamlValue& value, const std::vector<twin::ObjectConfig>& objects) {
  const YamlMap map(value, {"target", "tolerance_m", "tolerance_deg", "waypoints"});
  GoalScript goal;
  if (const auto v = map.Find("target")) {
    goal.target = ReadNonEmptyString(*v);
    FindObject(objects, goal.target, *v);
  }
  if (const auto v = map.Find("tolerance_m")) goal.tolerance_m = v->AsDouble(Interval::OpenClosed(0.0, 0.5));
  if (const auto v = map.Find("tolerance_deg")) {
    goal.tolerance_rad = v->AsDouble(Interval::OpenClosed(0.0, 180.0)) * std::numbers::pi / 180.0;
  }
  goal.waypoints = ReadTimedWaypoints<GoalWaypoint>(
      map.Get("waypoints"), {"pose", "target_contact"}, [&](const YamlMap& w, GoalWaypoint* waypoint) {
        waypoint->T_world_goal = ReadPose(w.Get("pose"));
        if (const auto v = w.Find("target_contact")) {
          waypoint->target_contact = v->AsBool();
          if (waypoint->target_contact && goal.target.empty()) {
            v->Fail("target_contact needs goal.target (the object that may touch the fingers)");
          }
        }
      });
  return goal;
}

HumanArmScript ReadHumanArm(const YamlValue& value) {
  const YamlMap map(value, {"shoulder_m", "waypoints"});
  HumanArmScript arm;
  if (const auto v = map.Find("shoulder_m")) arm.p_world_shoulder_m = ReadVector3(*v);
  arm.waypoints = ReadTimedWaypoints<HandWaypoint>(
      map.Get("waypoints"), {"pose"},
      [](const YamlMap& w, HandWaypoint* waypoint) { waypoint->T_world_hand = ReadPose(w.Get("pose")); });
  return arm;
}

// `planner`, `obstacles`, `goal`, `human_arm` of the document's map into scenario->replan.
void ReadReplanSections(const YamlMap& map, Scenario* scenario) {
  ReplanSpec& spec = scenario->replan;
  if (const auto v = map.Find("planner")) spec.planner = ReadPlanner(*v);
  if (const auto v = map.Find("obstacles")) spec.obstacles = ReadObstacles(*v);
  if (const auto v = map.Find("goal")) spec.goal = ReadGoal(*v, scenario->objects);
  if (const auto v = map.Find("human_arm")) spec.human_arm = ReadHumanArm(*v);
}

// ---- end of the replanning block ----

// ---- backends (`backend`, `replay`, `live`) ----

// The absolute path of a recording folder named by `value` (relative to the scenario's
// directory, then to the source tree); it must hold rgb.txt, depth.txt and camera.yaml.
std::string ReadRecordingDir(const YamlValue& value, const SearchDirs& search_dirs) {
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
    if (!fs::is_directory(candidate, error)) {
      tried.push_back(Quote(candidate.lexically_normal().string()));
      continue;
    }
    for (const char* file : {hw::kRgbListFile, hw::kDepthListFile, hw::kCameraFile}) {
      if (!fs::is_regular_file(candidate / file, error)) {
        value.Fail(Quote(candidate.lexically_normal().string()) + " is not a recording: it has no " + file +
                   " (docs/hardware.md describes the layout)");
      }
    }
    return fs::absolute(candidate).lexically_normal().string();
  }
  value.Fail("cannot find recording folder " + Quote(text) + " (tried " + Join(tried) + ")");
}

ReplaySpec ReadReplay(const YamlValue& value, const SearchDirs& search_dirs) {
  const YamlMap map(value, {"path", "rate"});
  ReplaySpec spec;
  spec.path = ReadRecordingDir(map.Get("path"), search_dirs);
  if (const auto v = map.Find("rate")) {
    try {
      spec.rate = hw::ParseReplayRate(v->AsString());
    } catch (const std::invalid_argument& e) {
      v->Fail(e.what());
    }
  }
  return spec;
}

LiveSpec ReadLive(const YamlValue& value) {
  const YamlMap map(value, {"camera", "robot", "robot_ip", "dry_run", "camera_serial", "width", "height", "fps",
                            "realtime", "gripper", "max_frame_age_s", "max_tracker_stall_s", "limit_fraction",
                            "seed_pose"});
  LiveSpec spec;
  if (const auto v = map.Find("camera")) {
    spec.camera = v->AsString();
    if (spec.camera != "realsense" && spec.camera != "twin") {
      v->Fail("unknown camera " + Quote(spec.camera) + " (known: realsense, twin)");
    }
  }
  if (const auto v = map.Find("robot")) {
    spec.robot = v->AsString();
    if (spec.robot != "franka" && spec.robot != "twin") v->Fail("unknown robot " + Quote(spec.robot) + " (known: franka, twin)");
  }
  if ((spec.camera == "twin") != (spec.robot == "twin")) {
    map.value().Fail("the twin plant is camera and robot together (camera: twin, robot: twin); got camera " +
                     Quote(spec.camera) + ", robot " + Quote(spec.robot));
  }
  if (spec.robot == "franka") {
    spec.franka.robot_ip = ReadNonEmptyString(map.Get("robot_ip"));
  } else if (const auto v = map.Find("robot_ip")) {
    v->Fail("only robot franka takes robot_ip");
  }
  if (const auto v = map.Find("seed_pose")) spec.T_base_seed = ReadPose(*v);
  if (const auto v = map.Find("dry_run")) spec.dry_run = v->AsBool();
  if (const auto v = map.Find("camera_serial")) spec.realsense.serial = ReadNonEmptyString(*v);
  if (const auto v = map.Find("width")) spec.realsense.width = v->AsInt(kImageSize);
  if (const auto v = map.Find("height")) spec.realsense.height = v->AsInt(kImageSize);
  if (const auto v = map.Find("fps")) spec.realsense.fps = v->AsInt(Interval::Closed(1, 300));
  if (const auto v = map.Find("realtime")) spec.franka.realtime = v->AsBool();
  if (const auto v = map.Find("gripper")) spec.franka.gripper = v->AsBool();
  if (const auto v = map.Find("max_frame_age_s")) {
    spec.watchdog.max_frame_age_s = v->AsDouble(Interval::OpenClosed(0.0, 10.0));
  }
  if (const auto v = map.Find("max_tracker_stall_s")) {
    spec.watchdog.max_tracker_stall_s = v->AsDouble(Interval::OpenClosed(0.0, 10.0));
  }
  if (const auto v = map.Find("limit_fraction")) spec.limit_fraction = v->AsDouble(Interval::OpenClosed(0.0, 1.0));
  ValidateAt(map.value(), [&] {
    spec.realsense.Validate();
    if (spec.robot == "franka") spec.franka.Validate();
    spec.watchdog.Validate();
  });
  return spec;
}

// `backend`, `replay` and `live` of the document's map into scenario->backend.
void ReadBackendSections(const YamlMap& map, const SearchDirs& search_dirs, Scenario* scenario) {
  BackendSpec& spec = scenario->backend;
  const auto kind = map.Find("backend");
  if (kind) {
    try {
      spec.kind = ParseBackendKind(kind->AsString());
    } catch (const std::invalid_argument& e) {
      kind->Fail(e.what());
    }
  }
  const auto replay = map.Find("replay");
  const auto live = map.Find("live");
  if (replay && spec.kind != BackendKind::kReplay) replay->Fail("only `backend: replay` takes this section");
  if (live && spec.kind != BackendKind::kLive) live->Fail("only `backend: live` takes this section");
  if (spec.kind == BackendKind::kReplay) {
    if (!replay) kind->Fail("backend replay needs a `replay` section with the recording's `path`");
    spec.replay = ReadReplay(*replay, search_dirs);
  }
  if (spec.kind == BackendKind::kLive) {
    if (!live) kind->Fail("backend live needs a `live` section (with `robot_ip` for the Panda, or `camera: twin` and `robot: twin`)");
    spec.live = ReadLive(*live);
  }
}

// ---- end of the backends block ----

// The whole document; `default_name` is used when it has no `name`.
Scenario ReadScenario(const YamlValue& root, const std::string& default_name,
                      const SearchDirs& search_dirs) {
  const YamlMap map(root, {"name", "seed", "duration_s", "physics", "robot", "table", "objects",
                           "wrist_camera", "view_camera", "render", "trajectory", "turntable",
                           "human", "judge", "output",
                           // closed-loop episodes (`vfas run`)
                           "method", "latency", "tracker", "grasp", "seed_proposal",
                           // collision-aware replanning (`vfas plan`)
                           "planner", "obstacles", "goal", "human_arm",
                           // backends
                           "backend", "replay", "live"});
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
  // closed-loop episodes (`vfas run`)
  if (const auto v = map.Find("method")) scenario.method = ReadMethod(*v);
  if (const auto v = map.Find("latency")) scenario.latency = ReadLatency(*v);
  if (const auto v = map.Find("tracker")) scenario.tracker = ReadTracker(*v, search_dirs);
  const auto grasp = map.Find("grasp");
  scenario.grasp = ReadGrasp(grasp ? &*grasp : nullptr, scenario.human.has_value());
  if (const auto v = map.Find("seed_proposal")) scenario.seed_proposal = ReadSeedProposal(*v);
  ReadReplanSections(map, &scenario);
  ReadBackendSections(map, search_dirs, &scenario);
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
    if (!node[key].IsDefined()) {
      if (index) fail(Quote(key) + " has no element " + std::to_string(*index));
      node[key] = YAML::Node(YAML::NodeType::Map);  // a section the scenario leaves at its defaults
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

// ---- closed-loop episodes (`vfas run`) ----

const char* EpisodeMethodName(EpisodeMethod method) {
  switch (method) {
    case EpisodeMethod::kVfas: return "vfas";
    case EpisodeMethod::kOpenLoop: return "open_loop";
  }
  return "unknown";
}

EpisodeMethod ParseEpisodeMethod(const std::string& name) {
  if (name == "vfas") return EpisodeMethod::kVfas;
  if (name == "open_loop") return EpisodeMethod::kOpenLoop;
  throw std::invalid_argument("unknown method " + Quote(name) + " (known: vfas, open_loop)");
}

LatencyModel LatencyModel::Parse(const std::string& text) {
  const auto fail = [&text]() -> LatencyModel {
    throw std::invalid_argument("bad latency " + Quote(text) +
                                " (expected 'measured', or 'fixed:' and a duration in (0, 10] s with a unit, "
                                "e.g. 'fixed:50ms' or 'fixed:0.05s')");
  };
  if (text == "measured") return {};
  constexpr std::string_view kFixed = "fixed:";
  if (text.rfind(kFixed, 0) != 0) return fail();
  std::string rest = text.substr(kFixed.size());
  double unit_s = 0.0;
  if (rest.size() > 2 && rest.compare(rest.size() - 2, 2, "ms") == 0) {
    unit_s = 1e-3;
    rest.resize(rest.size() - 2);
  } else if (rest.size() > 1 && rest.back() == 's') {
    unit_s = 1.0;
    rest.pop_back();
  } else {
    return fail();
  }
  if (rest.empty() || rest.find_first_not_of("0123456789.") != std::string::npos) return fail();
  char* end = nullptr;
  errno = 0;
  const double value = std::strtod(rest.c_str(), &end);
  if (errno != 0 || end != rest.c_str() + rest.size()) return fail();
  const double seconds = value * unit_s;
  if (!(seconds > 0.0 && seconds <= 10.0)) return fail();
  LatencyModel model;
  model.kind = Kind::kFixed;
  model.fixed_s = seconds;
  return model;
}

std::string LatencyModel::ToString() const {
  if (kind == Kind::kMeasured) return "measured";
  return "fixed:" + FormatNumber(fixed_s * 1e3) + "ms";
}

twin::ViewCameraConfig SeedProposalSpec::DefaultSceneCamera() {
  twin::ViewCameraConfig camera;
  camera.width = 640;
  camera.height = 480;
  camera.hfov_deg = 69.0;  // a RealSense D435's colour field of view
  camera.eye_m = {1.25, -0.55, 0.75};
  camera.target_m = {0.55, 0.0, 0.05};
  camera.up = {0.0, 0.0, 1.0};
  return camera;
}

twin::WristCameraConfig SeedProposalSpec::DefaultSceneDepth() {
  twin::WristCameraConfig depth;
  depth.min_range_m = 0.2;
  depth.max_range_m = 3.0;
  depth.depth_noise_base_m = 0.001;  // σ(1.1 m) ≈ 3.4 mm
  depth.depth_noise_quadratic_per_m = 0.002;
  return depth;
}

// ---- end of the closed-loop block ----

// ---- backends ----

const char* BackendKindName(BackendKind kind) {
  switch (kind) {
    case BackendKind::kTwin: return "twin";
    case BackendKind::kReplay: return "replay";
    case BackendKind::kLive: return "live";
  }
  return "unknown";
}

BackendKind ParseBackendKind(const std::string& name) {
  if (name == "twin") return BackendKind::kTwin;
  if (name == "replay") return BackendKind::kReplay;
  if (name == "live") return BackendKind::kLive;
  throw std::invalid_argument("unknown backend " + Quote(name) + " (known: twin, replay, live)");
}

// ---- end of the backends block ----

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
