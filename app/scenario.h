#pragma once

/// @file
/// A scenario: everything `vfas sim` needs to set up and run one episode, loaded from YAML.

#include <cstdint>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "humansim/judge.h"
#include "humansim/turntable.h"
#include "twin/twin_config.h"

namespace vfas::app {

/// A scenario file that cannot be used. what() reads "FILE:LINE:COLUMN: KEY: problem", e.g.
/// "scenarios/x.yaml:12:5: objects[1].pose.xyz: expected a sequence of 3 numbers".
class ScenarioError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// One waypoint of a scripted joint trajectory.
struct JointWaypoint {
  double time_s = 0.0;                 ///< from the start of the episode, strictly increasing
  std::vector<double> q;               ///< arm joint positions, rad (as many as the robot has)
  std::optional<double> gripper_width_m;  ///< commanded at this waypoint's time, when given
};

/// Joint-space script: positions are interpolated between waypoints (minimum-jerk between
/// consecutive waypoints) and sent as position targets at the physics rate.
struct JointTrajectory {
  std::vector<JointWaypoint> waypoints;
};

/// Output produced while running.
struct OutputConfig {
  double video_fps = 30.0;             ///< frame rate of --video and --frames
};

/// An object that stands on the turntable at the start, placed by polar coordinates on the disc.
struct TurntableRider {
  std::string object;         ///< name of an entry of Scenario::objects
  double radius_m = 0.10;     ///< from the disc's axis (the paper: 0.06, 0.10, 0.14)
  double azimuth_rad = 0.0;   ///< around the axis, from world +x
};

/// A turntable in the scene and the objects riding it.
struct TurntableSpec {
  humansim::TurntableConfig config;  ///< its seed is derived from the scenario's
  std::vector<TurntableRider> riders;
};

/// A study participant handing an object to the robot (humansim). The episode is drawn from
/// the participant's profile and a seed derived from the scenario's; the hand takes the object
/// at the start (the object's configured pose is ignored).
struct HumanSpec {
  std::string participant = "p1";   ///< a study preset, humansim::StudyParticipants()
  std::string object;               ///< name of an entry of Scenario::objects
  /// Horizontal direction from the gripper to the person, world frame.
  Eigen::Vector3d u_world_human = Eigen::Vector3d::UnitX();
};

/// Who the judge watches and how.
struct JudgeSpec {
  std::string target;              ///< name of the object the episode is about
  humansim::JudgeConfig config;
};

/// Everything one `vfas sim` episode needs.
struct Scenario {
  std::string source_path;             ///< the YAML file it came from ("" when built in code)
  std::string name;                    ///< default: the file's stem
  std::uint64_t seed = 0;              ///< every random choice derives from it
  double duration_s = 5.0;             ///< episode length, simulated seconds
  twin::PhysicsConfig physics;
  twin::RobotConfig robot;
  twin::TableConfig table;
  std::vector<twin::ObjectConfig> objects;
  twin::WristCameraConfig wrist_camera;
  twin::ViewCameraConfig view_camera;
  twin::RenderConfig render;
  JointTrajectory trajectory;
  std::optional<TurntableSpec> turntable;
  std::optional<HumanSpec> human;
  std::optional<JudgeSpec> judge;
  OutputConfig output;
};

/// A seed for one consumer (`stream`) of a scenario's randomness, derived from the scenario
/// seed so that every consumer is independent and reproducible (SplitMix64).
std::uint64_t DeriveSeed(std::uint64_t scenario_seed, std::uint64_t stream);

/// DeriveSeed streams of the scenario's random consumers (the wrist camera's noise uses the
/// scenario seed itself).
inline constexpr std::uint64_t kTurntableSeedStream = 1;
inline constexpr std::uint64_t kHumanSeedStream = 2;

/// Loads and validates a scenario. Relative paths inside it (robot.urdf, object meshes) are
/// resolved against the YAML file's directory, then against the project's source tree
/// (so "assets/panda/panda.urdf" works from anywhere). Throws ScenarioError on: a missing or
/// unreadable file, malformed YAML, an unknown key, a wrong type, an out-of-range or non-finite
/// value, a missing referenced file, a duplicate object name, an unknown catalogue model.
Scenario LoadScenario(const std::string& path);

/// One change to a scenario before it is read: the value at a dotted key path
/// ("human.participant", "turntable.riders[0].radius_m") replaced by `yaml_value` (YAML text).
/// Map keys that are missing are created; sequence indices must exist.
struct ScenarioOverride {
  std::string key_path;
  std::string yaml_value;
};

/// LoadScenario with overrides applied to the document first (campaigns use this). A bad key
/// path is a ScenarioError naming the file and the path; a bad value is reported like any
/// other value of the file.
Scenario LoadScenario(const std::string& path, const std::vector<ScenarioOverride>& overrides);

/// Same, from YAML text; `source_name` stands in for the file name in errors and relative paths
/// resolve against the current directory, then the source tree.
Scenario LoadScenarioFromString(const std::string& yaml_text, const std::string& source_name);

}  // namespace vfas::app
