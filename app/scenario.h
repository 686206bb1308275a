#pragma once

/// @file
/// A scenario: everything `vfas sim` needs to set up and run one episode, loaded from YAML.

#include <cstdint>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "core/grasp_state_machine.h"
#include "core/seed_proposer.h"
#include "core/vfas_tracker.h"
#include "humansim/human_hand.h"
#include "humansim/human_sim.h"
#include "humansim/judge.h"
#include "humansim/turntable.h"
#include "hw/live_backend.h"
#include "hw/replay_backend.h"
#include "hw/safety.h"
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
  /// How the hand yields to the robot's fingers (humansim::HumanHandConfig): spring stiffness
  /// (infinity: rigid, `grip_rigid: true` in YAML) and damping of the grip.
  double grip_stiffness_npm = humansim::HumanHandConfig{}.grip_stiffness_npm;
  double grip_damping_nspm = humansim::HumanHandConfig{}.grip_damping_nspm;
  /// Whether the hand, withdrawing after it lets go, collides with the object
  /// (humansim::WithdrawConfig::collides_with_object; HandoverSim's release: no).
  bool withdraw_collides = humansim::WithdrawConfig{}.collides_with_object;
};

/// Who the judge watches and how.
struct JudgeSpec {
  std::string target;              ///< name of the object the episode is about
  humansim::JudgeConfig config;
};


// ---- closed-loop episodes (`vfas run`): method, latency, tracker, grasp, seed_proposal ----

/// How `vfas run` drives the robot.
enum class EpisodeMethod {
  kVfas,      ///< closed loop: wrist camera -> VFAS tracker -> state machine -> GoalWrapper
  kOpenLoop,  ///< the proposed seed executed blind: pre-grasp, approach, close, lift
};

/// "vfas" or "open_loop".
const char* EpisodeMethodName(EpisodeMethod method);
/// Parses "vfas" or "open_loop"; throws std::invalid_argument listing the names otherwise.
EpisodeMethod ParseEpisodeMethod(const std::string& name);

/// When a tracker iteration's result applies, in simulated time, after its frame was taken.
struct LatencyModel {
  enum class Kind {
    kMeasured,  ///< the measured wall time of VfasTracker::Step
    kFixed,     ///< fixed_s, whatever Step took (deterministic runs)
  };
  Kind kind = Kind::kMeasured;
  double fixed_s = 0.05;  ///< kFixed only, s

  /// Parses "measured", "fixed:50ms" or "fixed:0.05s" (a positive number with a unit, at most
  /// 10 s). Throws std::invalid_argument quoting the text and the accepted forms.
  static LatencyModel Parse(const std::string& text);
  /// "measured" or "fixed:50ms".
  std::string ToString() const;
};

/// The grasp evaluator of the tracker and of the seed proposer.
enum class EvaluatorKind {
  kGeometric,  ///< core::GeometricEvaluator
  kLearned,    ///< the learned PointNet++ evaluator (core/learned/), from a weights file
};

/// A motion predictor on the tracked grasp, fed forward into the tracker's seed and the
/// controller's goal (core/grasp_predictor.h).
enum class PredictorKind {
  kNone,              ///< the paper: only the motion field's shift of the seed
  kConstantVelocity,  ///< finite-difference velocity of the tracked grasp
  kKalman,            ///< constant-velocity Kalman filter on the tracked grasp's position
  kMotionField,       ///< the motion field's measured velocity near the grasp, low-pass filtered
};

/// `tracker:`: the VFAS tracker, its evaluator and the motion predictor.
/// A tracker candidate penalty for the gripper's clearance (ClearancePenalty, app/loop_parts.h):
/// what the evaluator cannot see in a crop is whether the gripper, at the grasp and on its way
/// in, stays clear of the hand that holds the object, or of the target's neighbours.
struct ClearancePenaltySpec {
  double weight = 1.0;                 ///< score subtracted at zero clearance (0: off)
  double grasp_clearance_m = 0.01;     ///< needed at the grasp and halfway to the pre-grasp, m
  double pregrasp_clearance_m = 0.04;  ///< needed at the pre-grasp, m
};

struct TrackerSpec {
  /// The paper's method scores with the learned network; the geometric evaluator is the
  /// training-free baseline.
  EvaluatorKind evaluator = EvaluatorKind::kLearned;
  /// kLearned: absolute path of the weights file; empty: the shipped model
  /// (core::learned::DefaultEvaluatorWeightsPath(), assets/models/vfas_evaluator_small.pt).
  std::string weights_path;
  /// The tracker (its seed is derived from the scenario's at run time).
  core::VfasTrackerConfig config;
  PredictorKind predictor = PredictorKind::kNone;
  /// The predictor's look-ahead added to the result's age (latency) for the goal, s.
  double predictor_lead_s = 0.05;
  /// Kalman: white-acceleration noise density, m/s^2 (how fast the object may change speed).
  double predictor_acceleration_mps2 = 1.0;
  /// Kalman: measurement noise of the tracked position, m.
  double predictor_measurement_m = 0.005;
  /// Motion field: time constant of the measured velocity's low-pass filter, s.
  double predictor_velocity_smoothing_s = 0.1;
  /// Applied when the scene has a human (handovers); the pre-grasp needs the planner's human
  /// margin.
  ClearancePenaltySpec human_penalty{1.0, 0.01, 0.04};
  /// Against the objects other than the target (clutter); the pre-grasp needs the planner's
  /// scene margin, the grasp a little more than the final approach's 5 mm.
  ClearancePenaltySpec object_penalty{1.0, 0.01, 0.02};
  /// Against the static scene (table, shelves, a turntable's disc), as object_penalty.
  ClearancePenaltySpec scene_penalty{1.0, 0.01, 0.02};
  /// The arm's links before the tool (ArmClearancePenalty) against the static scene and the
  /// objects, on the arm's branch from where it is: a wrist on a neighbour's top.
  ClearancePenaltySpec arm_penalty{1.0, 0.01, 0.02};
};

/// Whether an episode starts as a handover or from a seed proposal.
enum class GraspMode {
  kHandover,  ///< GraspStateMachine::StartHandover: seed 15 cm ahead until a grasp scores
  kStatic,    ///< GraspStateMachine::StartFromSeed with the seed proposal (tabletop, turntable)
};

/// `grasp:`: the grasp state machine and the end of the episode around it (the goal wrapper's
/// rate and margins are the `planner:` section's).
struct GraspSpec {
  /// Default: kHandover when the scenario has a `human`, else kStatic.
  GraspMode mode = GraspMode::kStatic;
  /// GraspStateMachineConfig::Handover() for handovers, the defaults otherwise, then the
  /// section's overrides.
  core::GraspStateMachineConfig config;
  /// After the state machine finishes, the episode runs this much longer for the judge to
  /// decide (it decides success at the end of its hold), s.
  double settle_s = 1.5;
  /// The planner's robot–human margin from the final approach on (planner.human_margin_m
  /// before): in a handover the fingers must reach an object the human's fingers hold; the
  /// planner's finger envelope already keeps about a centimetre from the real fingers, m.
  double final_human_margin_m = 0.0;
  /// The planner's margin to the scene (table, obstacles, the other objects) from the final
  /// approach on (planner.margin_m before): in clutter the arm reaches between neighbours, m.
  double final_scene_margin_m = 0.005;
};

/// `seed_proposal:`: the external scene camera, its calibration error and the global grasp
/// planner that proposes the seed (core/seed_proposer.h).
struct SeedProposalSpec {
  /// The scene camera's true pose and intrinsics (as a view camera: eye, target, up, fov).
  twin::ViewCameraConfig camera = DefaultSceneCamera();
  /// Its depth model (range and noise; a RealSense D435-class camera about a metre away).
  twin::WristCameraConfig depth = DefaultSceneDepth();
  /// World time the scene is captured and the seed proposed, s (the robot holds until then).
  double time_s = 0.0;
  /// Method vfas: while the state machine tracks before servoing, the robot closes in on the
  /// tracked seed to this distance back along its approach, m (the wrist camera then sees the
  /// object well inside its range); 0: the robot holds while tracking.
  double view_distance_m = 0.2;
  /// Method vfas: when the state machine has tracked nothing (no estimate above
  /// grasp.track_min_score) for this long while tracking (the object knocked over or carried
  /// off after an empty grasp), the scene camera looks again and the attempt restarts from the
  /// new proposal, at most max_reproposals times, s; 0: never.
  double repropose_after_s = 2.0;
  int max_reproposals = 2;
  /// Calibration error of the camera's extrinsics, drawn once per episode: a translation
  /// N(0, σ²) per axis, m, and a rotation about a uniformly random axis through the camera's
  /// target point by an angle N(0, σ²), deg (defaults: ~1 cm and ~3°, a good hand-eye
  /// calibration).
  double calibration_translation_sigma_m = 0.006;
  double calibration_rotation_sigma_deg = 3.0;
  /// Extra error of the proposed grasp itself (a learned planner's own scatter), the same form
  /// about the grasp's origin; 0 by default.
  double grasp_translation_sigma_m = 0.0;
  double grasp_rotation_sigma_deg = 0.0;
  /// The proposer (its seed is derived from the scenario's at run time).
  core::SeedProposerConfig proposer;

  /// Above and in front of the default table, looking at its middle.
  static twin::ViewCameraConfig DefaultSceneCamera();
  static twin::WristCameraConfig DefaultSceneDepth();
};

// ---- end of the closed-loop block ----

/// Everything one `vfas sim` episode needs.
// ---- collision-aware replanning (`vfas plan`): planner, obstacles, goal, human_arm ----

/// `planner:`: the collision world and the goal wrapper of planner/ (GoalWrapper).
struct PlannerSpec {
  double margin_m = 0.02;             ///< robot vs scene boxes and objects, m
  double human_margin_m = 0.04;       ///< robot vs the human's capsules, m
  double self_margin_m = 0.01;        ///< robot vs itself, m
  double control_rate_hz = 100.0;     ///< GoalWrapper ticks per second (targets interpolated between)
  double max_speed_mps = 0.25;        ///< tool speed cap, m/s
  double slowdown_distance_m = 0.05;  ///< slows from this clearance beyond the margin, m
  double replan_time_s = 0.02;        ///< wall-time budget of one replan (IK, search, shortcut), s
};

/// A static box in the scene (shelf board, wall, post), world frame: in the twin and in the
/// planner's collision world.
struct ObstacleBox {
  std::string name;
  Eigen::Vector3d size_m = Eigen::Vector3d::Constant(0.1);  ///< full edge lengths
  Eigen::Isometry3d T_world_box = Eigen::Isometry3d::Identity();  ///< the box's centre and axes
  twin::Rgba color = {0.6f, 0.6f, 0.65f, 1.0f};
  double friction = 0.6;
};

/// One waypoint of a scripted tool goal.
struct GoalWaypoint {
  double time_s = 0.0;  ///< strictly increasing along the script
  Eigen::Isometry3d T_world_goal = Eigen::Isometry3d::Identity();  ///< panda_hand_tcp goal, world
  /// From this waypoint's time on (until the next waypoint), the target may enter between the
  /// fingers (final approach and grasp).
  bool target_contact = false;
};

/// `goal:`: the tool goal over time (position interpolated linearly, rotation by slerp; before
/// the first waypoint its pose, after the last the last's), as the grasp state machine would
/// give it.
struct GoalScript {
  std::string target;  ///< an entry of `objects` that may touch the fingers; "" for none
  double tolerance_m = 0.01;     ///< reached: the TCP this close to the final goal ...
  double tolerance_rad = 0.0873; ///< ... and this close in rotation (5 degrees)
  std::vector<GoalWaypoint> waypoints;
};

/// One waypoint of a scripted human hand.
struct HandWaypoint {
  double time_s = 0.0;
  Eigen::Isometry3d T_world_hand = Eigen::Isometry3d::Identity();  ///< humansim's hand frame
};

/// `human_arm:`: a human hand and arm (humansim::HumanHand, relaxed) moved along waypoints,
/// e.g. crossing between the gripper and the object.
struct HumanArmScript {
  Eigen::Vector3d p_world_shoulder_m = {0.9, -0.4, 0.45};
  std::vector<HandWaypoint> waypoints;
};

/// What `vfas plan` adds to a scenario.
struct ReplanSpec {
  PlannerSpec planner;
  std::vector<ObstacleBox> obstacles;
  std::optional<GoalScript> goal;
  std::optional<HumanArmScript> human_arm;
};

// ---- end of the replanning block ----

// ---- backends (`backend`, `replay`, `live`): where frames and the robot come from (hw/) ----

/// Where an episode's wrist frames and robot come from (docs/hardware.md).
enum class BackendKind {
  kTwin,    ///< the simulated wrist camera and robot (twin/)
  kReplay,  ///< a recording (hw/tum_recording.h): its frames and joint states; commands are not executed
  kLive,    ///< the RealSense camera and the Panda (hw/live_backend.h), commands through hw::SafeRobotPort
};

/// "twin", "replay" or "live".
const char* BackendKindName(BackendKind kind);
/// Parses "twin", "replay" or "live"; throws std::invalid_argument listing them otherwise.
BackendKind ParseBackendKind(const std::string& name);

/// `replay:`: a recording fed to the same core.
struct ReplaySpec {
  std::string path;  ///< absolute path of the recording folder (rgb.txt, depth.txt, camera.yaml)
  hw::ReplayRate rate = hw::ReplayRate::kRecorded;  ///< at the recorded rate, or as fast as possible
};

/// `live:`: the real camera and robot, and the safety layer in front of the robot.
struct LiveSpec {
  /// "realsense" (hw::RealSenseSource) or "twin" (the twin as the plant, app/live_runner.h;
  /// with robot "twin" only).
  std::string camera = "realsense";
  std::string robot = "franka";      ///< "franka" (hw::FrankaRobotPort) or "twin"
  /// The seed grasp a static run starts tracking from, robot base frame (the loop has no scene
  /// camera to propose one); handovers start from the paper's handover init.
  std::optional<Eigen::Isometry3d> T_base_seed;
  hw::RealSenseConfig realsense;     ///< serial, stream size and rate
  hw::FrankaConfig franka;           ///< robot_ip (required with robot franka), realtime, gripper
  /// Run everything, send no command (hw::SafeRobotPort / SafeGripperPort). On by default:
  /// the robot moves only with `dry_run: false`.
  bool dry_run = true;
  hw::WatchdogConfig watchdog;       ///< stale frames (200 ms) and tracker stalls (500 ms) stop the robot
  double limit_fraction = 0.9;       ///< hw::SafetyConfig::limit_fraction of FACTS.md §3's limits
};

/// `backend` and its section.
struct BackendSpec {
  BackendKind kind = BackendKind::kTwin;
  ReplaySpec replay;  ///< kReplay only
  LiveSpec live;      ///< kLive only
};

// ---- end of the backends block ----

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
  // closed-loop episodes (`vfas run`)
  EpisodeMethod method = EpisodeMethod::kVfas;
  LatencyModel latency;
  TrackerSpec tracker;
  GraspSpec grasp;
  SeedProposalSpec seed_proposal;
  // collision-aware replanning (`vfas plan`)
  ReplanSpec replan;
  // backends (`backend`, `replay`, `live`)
  BackendSpec backend;
};

/// A seed for one consumer (`stream`) of a scenario's randomness, derived from the scenario
/// seed so that every consumer is independent and reproducible (SplitMix64).
std::uint64_t DeriveSeed(std::uint64_t scenario_seed, std::uint64_t stream);

/// DeriveSeed streams of the scenario's random consumers (the wrist camera's noise uses the
/// scenario seed itself).
inline constexpr std::uint64_t kTurntableSeedStream = 1;
inline constexpr std::uint64_t kHumanSeedStream = 2;
/// Streams of `vfas run`: the tracker, the seed proposer, the calibration and grasp errors.
inline constexpr std::uint64_t kTrackerSeedStream = 3;
inline constexpr std::uint64_t kProposerSeedStream = 4;
inline constexpr std::uint64_t kCalibrationSeedStream = 5;
/// Stream of `vfas plan`'s replanner (sampler and simplifier).
inline constexpr std::uint64_t kPlannerSeedStream = 6;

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
