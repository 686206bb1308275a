#include "app/episode_runner.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <map>
#include <numbers>
#include <numeric>
#include <stdexcept>
#include <unordered_set>
#include <vector>

#include <spdlog/spdlog.h>

#include "app/episode_video.h"
#include "app/loop_parts.h"
#include "app/plan_runner.h"
#include "app/seed_proposal.h"
#include "app/summary_json.h"
#include "core/grasp_crop.h"
#include "core/geometric_evaluator.h"
#include "core/grasp_predictor.h"
#include "core/grasp_state_machine.h"
#include "core/learned/learned_evaluator.h"
#include "core/vfas_tracker.h"
#include "humansim/human_hand.h"
#include "humansim/participant.h"
#include "hw/tum_recording.h"
#include "planner/collision_world.h"
#include "planner/goal_wrapper.h"
#include "planner/kinematics.h"
#include "twin/sim_camera.h"

namespace vfas::app {

// ---------------------------------------------------------------------------------------------
// EpisodeScene

namespace {

std::unique_ptr<humansim::HumanSim> MakeHuman(const Scenario& scenario, twin::SimWorld& world,
                                              const twin::SimRobot& robot, double duration_s,
                                              std::uint64_t seed) {
  if (!scenario.human) return nullptr;
  twin::SimObject& object = *world.FindObject(scenario.human->object);
  humansim::HandoverSite site;
  site.T_world_tcp = robot.T_world_link("panda_hand_tcp");
  site.u_world_human = scenario.human->u_world_human;
  const humansim::HandoverPlan plan =
      humansim::MakeHandoverPlan(humansim::StudyParticipant(scenario.human->participant), object.model(), site,
                                 duration_s, DeriveSeed(seed, kHumanSeedStream));
  humansim::HumanSimConfig config;
  config.hand = plan.hand;
  config.hand.grip_stiffness_npm = scenario.human->grip_stiffness_npm;
  config.hand.grip_damping_nspm = scenario.human->grip_damping_nspm;
  config.withdraw.collides_with_object = scenario.human->withdraw_collides;
  return std::make_unique<humansim::HumanSim>(world, robot, object, config, plan.grip, plan.Trajectory());
}

}  // namespace

EpisodeScene::EpisodeScene(const Scenario& scenario, double duration_s, std::uint64_t seed)
    : scene_(scenario.physics, scenario.robot, scenario.table, scenario.objects) {
  twin::SimWorld& world = scene_.world();
  std::vector<const btCollisionObject*> supports;
  if (world.table()) supports.push_back(world.table());
  for (const ObstacleBox& o : scenario.replan.obstacles) {
    supports.push_back(world.AddStaticBox(o.size_m, o.T_world_box, o.friction, o.color));
  }
  if (scenario.turntable) {
    turntable_ = std::make_unique<humansim::Turntable>(world, scenario.turntable->config);
  }
  human_ = MakeHuman(scenario, world, scene_.robot(), duration_s, seed);
  if (scenario.judge) {
    if (turntable_) {
      supports.push_back(turntable_->disc());
      if (turntable_->base()) supports.push_back(turntable_->base());
    }
    target_ = world.FindObject(scenario.judge->target);
    judge_ = std::make_unique<humansim::EpisodeJudge>(
        world, scene_.robot(), *target_, supports,
        human_ ? human_->hand().collision_objects() : std::vector<const btCollisionObject*>{},
        scenario.judge->config);
  }
}

void EpisodeScene::Step() {
  if (judge_ && human_) judge_->SetHumanGripping(human_->gripping());
  scene_.world().Step();
}

nlohmann::json PoseJson(const Eigen::Isometry3d& T) {
  const Eigen::Quaterniond q(T.rotation());
  const Eigen::Vector3d p = T.translation();
  return {{"xyz", {p.x(), p.y(), p.z()}}, {"quat_xyzw", {q.x(), q.y(), q.z(), q.w()}}};
}

nlohmann::json JudgeJson(const humansim::JudgeResult& r) {
  nlohmann::json j = {{"outcome", r.outcome_name},
                      {"start_time_s", r.start_time_s},
                      {"end_time_s", r.end_time_s},
                      {"total_time_s", r.total_time_s},
                      {"object_was_held", r.object_was_held}};
  j["time_to_grasp_s"] = r.time_to_grasp_s ? nlohmann::json(*r.time_to_grasp_s) : nlohmann::json();
  j["time_to_success_s"] = r.time_to_success_s ? nlohmann::json(*r.time_to_success_s) : nlohmann::json();
  if (!r.failure_detail.empty()) {
    const Eigen::Vector3d& p = r.failure_point_world_m;
    j["failure"] = {{"detail", r.failure_detail},
                    {"robot_link", r.failure_robot_link},
                    {"other_body", r.failure_other_body},
                    {"point_world_m", {p.x(), p.y(), p.z()}},
                    {"force_n", r.failure_force_n}};
  }
  j["max_human_contact_force_n"] = r.max_human_contact_force_n;
  return j;
}

std::unique_ptr<core::GraspEvaluator> MakeGraspEvaluator(EvaluatorKind kind, const std::string& weights_path) {
  switch (kind) {
    case EvaluatorKind::kGeometric: return std::make_unique<core::GeometricEvaluator>();
    case EvaluatorKind::kLearned:
      return std::make_unique<core::learned::LearnedEvaluator>(
          weights_path.empty() ? core::learned::DefaultEvaluatorWeightsPath() : std::filesystem::path(weights_path));
  }
  throw std::logic_error("MakeGraspEvaluator: unknown evaluator kind");
}

const char* EvaluatorName(EvaluatorKind kind) {
  return kind == EvaluatorKind::kGeometric ? "geometric" : "learned";
}

core::VfasTrackerConfig EpisodeTrackerConfig(const Scenario& scenario, std::uint64_t seed) {
  core::VfasTrackerConfig config = scenario.tracker.config;
  config.seed = DeriveSeed(seed, kTrackerSeedStream);
  return config;
}

// ---------------------------------------------------------------------------------------------
// RunEpisode

namespace {

using Clock = std::chrono::steady_clock;
using core::GraspPhase;

// The video's own wrist camera noise (streams below 1000 are the scenario loader's, scenario.h).
constexpr std::uint64_t kVideoWristSeedStream = 1000;

std::vector<double> ToStd(const Eigen::VectorXd& v) { return {v.data(), v.data() + v.size()}; }

const char* PredictorName(PredictorKind kind) {
  switch (kind) {
    case PredictorKind::kNone: return "none";
    case PredictorKind::kConstantVelocity: return "constant_velocity";
    case PredictorKind::kKalman: return "kalman";
    case PredictorKind::kMotionField: return "motion_field";
  }
  return "unknown";
}

core::GraspPredictorConfig PredictorConfig(const TrackerSpec& spec) {
  core::GraspPredictorConfig config;
  switch (spec.predictor) {
    case PredictorKind::kNone: config.kind = core::GraspPredictorConfig::Kind::kNone; break;
    case PredictorKind::kConstantVelocity: config.kind = core::GraspPredictorConfig::Kind::kConstantVelocity; break;
    case PredictorKind::kKalman: config.kind = core::GraspPredictorConfig::Kind::kKalman; break;
    case PredictorKind::kMotionField: config.kind = core::GraspPredictorConfig::Kind::kMotionField; break;
  }
  config.acceleration_sigma_mps2 = spec.predictor_acceleration_mps2;
  config.measurement_sigma_m = spec.predictor_measurement_m;
  config.velocity_smoothing_s = spec.predictor_velocity_smoothing_s;
  return config;
}

/// The planner's view of the twin: the table, the obstacles and the turntable as static boxes, every free object
/// as a box around its collision parts (the judge's target marked as the grasp target), the
/// human's capsules; all in the robot's base frame, refreshed by Update().
class PlannerScene final {
 public:
  /// `target_is_obstacle` false: the target is left out (the final approach's world, where the
  /// grasp evaluator's collision term vouches for the fingers and the palm around it).
  PlannerScene(const Scenario& scenario, EpisodeScene& scene, planner::CollisionWorld* world, bool target_is_obstacle)
      : scene_(scene), world_(world), T_base_world_(scene.robot().T_world_base().inverse()) {
    AddStaticScene(scenario, world_);  // the table and the obstacles
    if (scenario.turntable) {
      // the disc and its base as boxes around the cylinders (a turning disc keeps its box)
      const humansim::TurntableConfig& c = scenario.turntable->config;
      planner::Box disc;
      disc.T_base_box = T_base_world_ * Eigen::Translation3d(c.disc_top_center_m - Eigen::Vector3d(0.0, 0.0, 0.5 * c.disc_height_m));
      disc.size_m = {2.0 * c.disc_radius_m, 2.0 * c.disc_radius_m, c.disc_height_m};
      world_->AddStaticBox(disc);
      if (c.base_height_m > 0.0 && c.base_radius_m > 0.0) {
        planner::Box base;
        base.T_base_box = T_base_world_ * Eigen::Translation3d(c.disc_top_center_m -
                                                               Eigen::Vector3d(0.0, 0.0, c.disc_height_m + 0.5 * c.base_height_m));
        base.size_m = {2.0 * c.base_radius_m, 2.0 * c.base_radius_m, c.base_height_m};
        world_->AddStaticBox(base);
      }
    }
    const auto& objects = scene.world().objects();
    for (std::size_t i = 0; i < objects.size(); ++i) {
      bounds_object_.push_back(humansim::CollisionBounds(objects[i]->model(), Eigen::Isometry3d::Identity()));
      if (objects[i].get() == scene.target()) {
        if (target_is_obstacle) {
          world_->SetTarget(static_cast<int>(i));
        } else {
          skipped_ = static_cast<int>(i);
        }
      }
    }
    Update();
  }

  /// Moves the objects and replaces the human's capsules.
  void Update() {
    const auto& objects = scene_.world().objects();
    for (std::size_t i = 0; i < objects.size(); ++i) {
      if (static_cast<int>(i) == skipped_) continue;
      const Eigen::AlignedBox3d& b = bounds_object_[i];
      planner::Box box;
      box.T_base_box = T_base_world_ * objects[i]->T_world_object() * Eigen::Translation3d(b.center());
      box.size_m = b.sizes().cwiseMax(1e-3);
      world_->SetObject(static_cast<int>(i), box);
    }
    if (const humansim::HumanSim* human = scene_.human()) {
      capsules_.clear();
      for (const humansim::WorldCapsule& c : human->hand().CapsulesInWorld()) {
        capsules_.push_back({T_base_world_ * c.p0_m, T_base_world_ * c.p1_m, c.radius_m});
      }
      world_->SetHumanCapsules(capsules_);
    }
  }

 private:
  EpisodeScene& scene_;
  planner::CollisionWorld* world_;
  Eigen::Isometry3d T_base_world_;
  std::vector<Eigen::AlignedBox3d> bounds_object_;  // object frame
  int skipped_ = -1;                                // the target, when it is no obstacle
  std::vector<planner::Capsule> capsules_;
};

/// Counts robot–human contacts: onsets of any contact between a robot collider and a human body.
class HumanContactCounter final {
 public:
  HumanContactCounter(const twin::SimWorld& world, const twin::SimRobot& robot, const humansim::HumanSim* human)
      : world_(world), human_(human), robot_(robot.colliders().begin(), robot.colliders().end()) {}

  /// Checks the last physics step's contacts.
  void Check(double dt_s) {
    if (!human_) return;
    bool touching = false;
    for (const btCollisionObject* body : human_->hand().collision_objects()) {
      world_.Contacts(body, nullptr, kContactDistanceM, &contacts_);
      for (const twin::ContactPoint& c : contacts_) {
        if (robot_.count(c.a == body ? c.b : c.a)) touching = true;
      }
      if (touching) break;
    }
    if (touching && !touching_) ++onsets_;
    if (touching) contact_s_ += dt_s;
    touching_ = touching;
  }
  int onsets() const { return onsets_; }
  double contact_s() const { return contact_s_; }

 private:
  static constexpr double kContactDistanceM = 0.001;  // the judge's default
  const twin::SimWorld& world_;
  const humansim::HumanSim* human_;
  std::unordered_set<const btCollisionObject*> robot_;
  std::vector<twin::ContactPoint> contacts_;
  bool touching_ = false;
  int onsets_ = 0;
  double contact_s_ = 0.0;
};

/// A tracker iteration between its frame and the time its result applies.
struct PendingResult {
  core::VfasStepResult result;
  core::RgbdFrame frame;
  std::int64_t apply_step = 0;
  double latency_s = 0.0;
  double capture_time_s = 0.0;
  Eigen::Isometry3d T_base_target = Eigen::Isometry3d::Identity();  // the judged object, true pose at capture
};

nlohmann::json ProposalJson(const SeedProposalResult& r) {
  const core::SeedProposal& p = r.proposal;
  nlohmann::json j = {{"time_s", r.time_s},
                      {"found", p.found},
                      {"mask_pixels", r.mask_pixels},
                      {"target_pixels", p.num_target_pixels},
                      {"normals", p.num_normals},
                      {"sampled", p.num_sampled},
                      {"antipodal", p.num_antipodal},
                      {"scene_points", p.num_scene_points},
                      {"feasibility_checks", p.num_feasibility_checks},
                      {"calibration_error_m", r.calibration_error_m},
                      {"calibration_error_deg", r.calibration_error_rad * 180.0 / std::numbers::pi},
                      {"camera_true", PoseJson(r.T_base_camera_true)},
                      {"camera_believed", PoseJson(r.T_base_camera_believed)},
                      {"timings_ms", {{"render", r.render_ms}, {"sample", p.sample_ms}, {"evaluate", p.evaluate_ms},
                                      {"feasibility", p.feasibility_ms}, {"total", p.total_ms}}}};
  if (p.found) {
    j["best"] = {{"pose", PoseJson(p.best.T_base_grasp)}, {"quality", p.best.quality},
                 {"feasibility", p.best.feasibility}, {"rank", p.best.rank}};
    j["seed"] = PoseJson(r.T_base_seed);
  }
  return j;
}

/// The planner's IK feasibility of a grasp: the smallest distance from the joint limits of the
/// best collision-free IK solutions of the grasp, its pre-grasp and (view_distance_m > 0) the
/// pose the robot views it from; nullopt when one of them has none. Collision-free as the loop
/// checks it there (TargetMayTouch, ClosingIn): the pre-grasp in the `far` world, the target
/// allowed between the fingers (a bowl's or a mug's bounding box reaches the open fingers 8 cm
/// above its rim); the grasp in the `near` world of the final approach (the target left out,
/// the scene's margin final_scene_margin_m: a bowl's rim grasp brings the fingertips within
/// 2 cm of the turntable's disc); the viewing pose in `far`, clear of the target.
core::GraspFeasibility MakeFeasibility(const planner::Kinematics& kinematics, const planner::CollisionWorld& far,
                                       const planner::CollisionWorld& near, const Eigen::VectorXd& q_now,
                                       double pregrasp_offset_m, double view_distance_m) {
  return [&kinematics, &far, &near, q_now, pregrasp_offset_m,
          view_distance_m](const Eigen::Isometry3d& T_base_grasp) -> std::optional<double> {
    planner::IkOptions options;
    options.num_random_seeds = 4;
    options.max_solutions = 3;
    const auto best_valid = [&](const planner::CollisionWorld& world, const Eigen::Isometry3d& T,
                                planner::TargetContact contact,
                                std::span<const Eigen::VectorXd> seeds) -> std::optional<planner::IkSolution> {
      for (const planner::IkSolution& s : kinematics.SolveIk(T, seeds, options)) {  // best first
        if (world.IsValid(s.q, contact)) return s;
      }
      return std::nullopt;
    };
    const Eigen::VectorXd seeds[] = {q_now};
    const auto pre = best_valid(far, T_base_grasp * Eigen::Translation3d(0.0, 0.0, -pregrasp_offset_m),
                                planner::TargetContact::kBetweenFingers, seeds);
    if (!pre) return std::nullopt;
    const Eigen::VectorXd grasp_seeds[] = {pre->q, q_now};
    const auto grasp = best_valid(near, T_base_grasp, planner::TargetContact::kBetweenFingers, grasp_seeds);
    if (!grasp) return std::nullopt;
    double score = std::min(pre->limit_score, grasp->limit_score);
    if (view_distance_m > 0.0) {
      const auto view = best_valid(far, T_base_grasp * Eigen::Translation3d(0.0, 0.0, -view_distance_m),
                                   planner::TargetContact::kForbidden, seeds);
      if (!view) return std::nullopt;
      score = std::min(score, view->limit_score);
    }
    return score;
  };
}

}  // namespace

nlohmann::json RunEpisode(const Scenario& scenario, const EpisodeOptions& options) {
  const EpisodeMethod method = options.method.value_or(scenario.method);
  const LatencyModel latency = options.latency.value_or(scenario.latency);
  const std::uint64_t seed = options.seed.value_or(scenario.seed);
  const double duration_s = options.duration_s.value_or(scenario.duration_s);
  CheckRunTiming(duration_s, latency);
  if (!scenario.judge) {
    throw std::invalid_argument("`vfas run` needs a `judge` section naming the object to grasp (judge.target)");
  }
  const GraspSpec& grasp = scenario.grasp;
  if (grasp.mode == GraspMode::kHandover && !scenario.human) {
    throw std::invalid_argument("grasp.mode handover needs a `human` section");
  }
  const bool handover_init = grasp.mode == GraspMode::kHandover && method == EpisodeMethod::kVfas;
  // static scenes: the robot closes in on the tracked seed while tracking (seed_proposal.view_distance_m)
  const bool closes_in_to_view =
      !handover_init && method == EpisodeMethod::kVfas && scenario.seed_proposal.view_distance_m > 0.0;
  bool view_unreachable = false;

  const Clock::time_point wall_start = Clock::now();
  EpisodeScene scene(scenario, scenario.duration_s, seed);  // the human's script: the scenario's length
  twin::SimWorld& world = scene.world();
  twin::SimRobot& robot = scene.robot();
  twin::SimObject& target = *scene.target();
  humansim::EpisodeJudge& judge = *scene.judge();
  twin::SceneRenderer renderer(world, scenario.render);
  twin::SimWristCamera wrist(renderer, world, robot, scenario.wrist_camera, seed);
  spdlog::info("rendering with {}", renderer.description());
  std::optional<hw::RecordingWriter> recorder;
  hw::RecordingWriterConfig recorder_config;
  if (!options.record_dir.empty()) {
    recorder_config.source = scenario.name;
    recorder.emplace(options.record_dir, wrist.intrinsics(), recorder_config);
  }

  // (tracker, evaluator, state machine, predictor)
  std::unique_ptr<core::GraspEvaluator> evaluator =
      MakeGraspEvaluator(scenario.tracker.evaluator, scenario.tracker.weights_path);
  core::VfasTracker tracker(EpisodeTrackerConfig(scenario, seed), *evaluator);
  core::GraspStateMachine machine(grasp.config, &robot.gripper());
  core::GraspPredictor predictor(PredictorConfig(scenario.tracker));
  const bool predicting = scenario.tracker.predictor != PredictorKind::kNone;

  // (planner) kinematics, collision world, goal wrapper
  // (from the final approach on, a second world and wrapper: the final human margin, no
  // slowdown, and the target no obstacle)
  const planner::Kinematics kinematics(MakeKinematicsConfig(scenario));
  LoopWrappers wrappers(kinematics, scenario, latency);
  planner::CollisionWorld& collision = wrappers.world(false);
  planner::CollisionWorld& collision_near = wrappers.world(true);
  PlannerScene planner_scene(scenario, scene, &collision, true);
  PlannerScene planner_scene_near(scenario, scene, &collision_near, false);
  HumanContactCounter contacts(world, robot, scene.human());
  GripperSelfFilter self_filter;
  // candidates whose gripper would pass through the hand holding the object, reach into one of
  // the target's neighbours (the near world leaves the target out) or into the table or the
  // turntable's disc, or whose arm on its branch from here would rest on a neighbour, lose
  ArmReference arm_reference;
  tracker.SetCandidatePenalty(LoopCandidatePenalty(wrappers, scenario.tracker, grasp.config.pregrasp_offset_m,
                                                   scene.human() != nullptr, collision_near, arm_reference));

  std::unique_ptr<EpisodeVideo> video;
  std::unique_ptr<twin::SimWristCamera> video_wrist;  // its own noise: the video never changes the run
  twin::CameraView view;
  if (!options.video_path.empty()) {
    video = std::make_unique<EpisodeVideo>(options.video_path, scenario.output.video_fps, scenario.wrist_camera.max_range_m);
    video_wrist = std::make_unique<twin::SimWristCamera>(renderer, world, robot, scenario.wrist_camera,
                                                         DeriveSeed(seed, kVideoWristSeedStream));
    view = twin::MakeViewCamera(scenario.view_camera);
  }

  // timing in whole physics steps
  const double dt = world.time_step_s();
  const auto steps_of = [dt](double s) { return static_cast<std::int64_t>(std::ceil(s / dt - 1e-9)); };
  const std::int64_t control_every =
      std::max<std::int64_t>(1, std::llround(1.0 / (scenario.replan.planner.control_rate_hz * dt)));
  const double control_dt = static_cast<double>(control_every) * dt;
  const double frame_period_s = 1.0 / scenario.wrist_camera.fps;
  const std::int64_t end_step = std::llround(duration_s / dt);
  // the first frame due at or after t
  const auto frame_index_at = [&](double t) { return static_cast<std::int64_t>(std::ceil(t / frame_period_s - 1e-9)); };
  // the latest frame due at t (the camera streams; a busy tracker drops what came meanwhile)
  const auto latest_frame_index = [&](double t) { return static_cast<std::int64_t>(std::floor(t / frame_period_s + 1e-9)); };

  // episode state
  bool started = false;
  // the state machine's phase, "waiting" before it starts
  const auto phase_name = [&] { return started ? std::string(core::to_string(machine.phase())) : std::string("waiting"); };
  std::optional<SeedProposalResult> proposal;
  std::optional<double> proposal_failed_at;
  core::GraspCommand command;
  command.hold = true;
  command.T_base_goal = robot.T_base_link("panda_hand_tcp");
  std::optional<PendingResult> pending;
  std::optional<core::RgbdFrame> shown_frame;         // the last frame the tracker stepped on
  std::optional<core::VfasStepResult> shown_result;   // its result
  std::int64_t next_frame_index = 0;
  std::int64_t frames_skipped = 0;
  double last_apply_time_s = 0.0;
  ApproachFeedForward approach_feed_forward;
  GraspPhase last_phase = GraspPhase::kDone;
  std::optional<double> tracking_start_s, machine_end_s;
  std::map<std::string, double> phase_s;
  std::vector<double> step_ms, apply_times, control_ms;
  std::map<std::string, int> wrapper_status;
  planner::WrapperStatus last_wrapper_status = planner::WrapperStatus::kHolding;
  constexpr std::size_t kMaxStopsReported = 20;  // and plans
  nlohmann::json plans = nlohmann::json::array();
  nlohmann::json stops = nlohmann::json::array();
  nlohmann::json traces = nlohmann::json::array();
  std::int64_t next_video_frame = 0;
  const double video_period_s = 1.0 / scenario.output.video_fps;
  twin::RenderOutput view_out;
  int iterations = 0;

  const auto tcp = [&robot] { return robot.T_base_link("panda_hand_tcp"); };
  const Eigen::Isometry3d T_base_world = robot.T_world_base().inverse();  // the base is fixed
  const auto start_machine = [&](double t) {
    if (handover_init) {
      machine.StartHandover(t, tcp());
    } else {
      machine.StartFromSeed(t, proposal->T_base_seed);
    }
    started = true;
    last_phase = machine.phase();
    if (machine.phase() == GraspPhase::kTracking) tracking_start_s = t;
  };
  // after every state machine step: phase changes, the judge's start, the predictor's freeze
  const auto after_machine_step = [&](double t) {
    const GraspPhase phase = machine.phase();
    if (phase != last_phase) {
      if (last_phase == GraspPhase::kHandoverInit && phase == GraspPhase::kTracking) {
        tracking_start_s = t;
        judge.SetStartTime(t);  // the paper's handover window counts from tracking start
      }
      if (phase == GraspPhase::kFinalApproach) approach_feed_forward.Start(t);
      if (phase == GraspPhase::kBackOff || phase == GraspPhase::kTracking) predictor.Reset();
      spdlog::info("t = {:.3f} s: {} -> {}", t, core::to_string(last_phase), core::to_string(phase));
      last_phase = phase;
    }
    if (machine.outcome() != core::GraspOutcome::kRunning && !machine_end_s) machine_end_s = t;
  };
  // the predictor's feed-forward of the goal at control tick t
  const auto advance_goal_shift = [&](double t) -> Eigen::Vector3d {
    if (!predicting) return Eigen::Vector3d::Zero();
    const double lead = scenario.tracker.predictor_lead_s;
    switch (machine.phase()) {
      case GraspPhase::kPreGrasp: return predictor.Velocity(t) * (t - last_apply_time_s + lead);
      case GraspPhase::kFinalApproach:
      case GraspPhase::kClosing: return approach_feed_forward.Advance(t, predictor.Velocity(t), lead);
      default: return Eigen::Vector3d::Zero();
    }
  };

  // the scene camera's proposal at the world's time now; `attempt` > 0: a re-proposal
  const auto propose = [&](int attempt) {
    planner_scene.Update();  // both worlds as the scene is now
    planner_scene_near.Update();
    const std::uint64_t proposer_seed = attempt == 0 ? DeriveSeed(seed, kProposerSeedStream)
                                                     : DeriveSeed(DeriveSeed(seed, kProposerSeedStream), attempt);
    return ProposeSeed(scenario.seed_proposal, world, robot.T_world_base(), renderer, target, scenario.render,
                       *evaluator,
                       MakeFeasibility(kinematics, collision, collision_near, robot.q(), grasp.config.pregrasp_offset_m,
                                       closes_in_to_view ? scenario.seed_proposal.view_distance_m : 0.0),
                       proposer_seed, DeriveSeed(seed, kCalibrationSeedStream), attempt);
  };
  // a static attempt that has tracked nothing for repropose_after_s restarts from a new proposal
  const bool reproposes = !handover_init && method == EpisodeMethod::kVfas &&
                          scenario.seed_proposal.repropose_after_s > 0.0;
  nlohmann::json reproposals = nlohmann::json::array();
  double last_look_s = 0.0;  // a look that found nothing waits as long again before the next
  std::optional<double> pregrasp_unreachable_since;  // the wrapper's goal at the pre-grasp: no IK since
  const auto maybe_repropose = [&](double t) {
    if (!reproposes || static_cast<int>(reproposals.size()) >= scenario.seed_proposal.max_reproposals) return;
    const double wait_s = scenario.seed_proposal.repropose_after_s;
    const bool lost = machine.phase() == GraspPhase::kTracking &&
                      t - std::max(machine.last_tracked_time_s(), last_look_s) >= wait_s;
    const bool unreachable = machine.phase() == GraspPhase::kPreGrasp && pregrasp_unreachable_since &&
                             t - std::max(*pregrasp_unreachable_since, last_look_s) >= wait_s;
    if (!lost && !unreachable) return;
    const char* why = lost ? "nothing tracked" : "the pre-grasp unreachable";
    const SeedProposalResult again = propose(static_cast<int>(reproposals.size()) + 1);
    nlohmann::json look = ProposalJson(again);
    look["reason"] = lost ? "nothing_tracked" : "pregrasp_unreachable";
    reproposals.push_back(std::move(look));
    last_look_s = t;
    if (!again.proposal.found) {
      spdlog::info("t = {:.3f} s: {}; the new proposal found no grasp either", t, why);
      return;
    }
    spdlog::info("t = {:.3f} s: {} for {:.1f} s: restarting from a new proposal", t, why, wait_s);
    machine.StartFromSeed(t, again.T_base_seed);
    tracker.Reset();
    predictor.Reset();
    pending.reset();  // stepped around the old seed
    view_unreachable = false;
    pregrasp_unreachable_since.reset();
    next_frame_index = frame_index_at(t);
  };

  if (handover_init) start_machine(world.time_s());
  const core::GripperPort& gripper = robot.gripper();
  Eigen::VectorXd q_from = robot.q(), q_to = q_from;  // the last two ticks' joint targets

  while (true) {
    const std::int64_t step = world.step_count();
    const double t = world.time_s();

    // the seed proposal (static scenes and the open-loop baseline), once its time has come
    if (!started && !proposal_failed_at && t + 1e-9 >= scenario.seed_proposal.time_s) {
      proposal = propose(0);
      if (proposal->proposal.found) {
        start_machine(t);
        next_frame_index = frame_index_at(t);
      } else {
        proposal_failed_at = t;
        spdlog::warn("the seed proposer found no grasp on '{}'", target.name());
      }
    }

    if (started && method == EpisodeMethod::kVfas) {
      maybe_repropose(t);
      // (pending result, now due) -> predictor -> state machine
      if (pending && step >= pending->apply_step) {
        core::GraspEstimate estimate = pending->result.estimate();
        if (predicting && estimate.valid && estimate.score > grasp.config.track_min_score) {
          predictor.Update(estimate.T_base_grasp, estimate.timestamp_s,
                           estimate.velocity_valid ? std::optional(estimate.v_base_mps) : std::nullopt);
          estimate.T_base_grasp.translation() += predictor.Displacement(t);
        }
        const GraspPhase before = machine.phase();
        const Eigen::Vector3d seed_before = machine.seed().translation();
        command = machine.Step(t, estimate, tcp(), gripper.ReadState());
        // a tracked final approach moved the grasp: the feed-forward restarts from it
        if (before == GraspPhase::kFinalApproach && machine.phase() == before &&
            machine.seed().translation() != seed_before) {
          approach_feed_forward.Start(t);
        }
        last_apply_time_s = t;
        apply_times.push_back(t);
        after_machine_step(t);
        const core::VfasStepResult& r = pending->result;
        const Eigen::Vector3d v = r.motion.valid ? r.motion.v_base_mps : predictor.Velocity(t);
        if (video) video->AddSample({pending->capture_time_s, r.score, r.region_scale, v.norm()});
        if (options.traces) {
          nlohmann::json trace = {{"t_capture_s", pending->capture_time_s},
                                  {"t_apply_s", t},
                                  {"latency_s", pending->latency_s},
                                  {"status", std::string(core::ToString(r.status))},
                                  {"phase_before", std::string(core::to_string(before))},
                                  {"phase", std::string(core::to_string(machine.phase()))},
                                  {"score", r.score},
                                  {"q_mean", r.quality_mean},
                                  {"q_spread", r.quality_spread},
                                  {"region_scale", r.region_scale},
                                  {"num_draws", r.num_draws},
                                  {"num_scene_points", r.num_scene_points},
                                  {"seed", PoseJson(r.T_base_seed)},
                                  {"best", PoseJson(r.T_base_grasp)},
                                  {"tcp", PoseJson(tcp())},
                                  {"target_at_capture", PoseJson(pending->T_base_target)},
                                  {"goal", PoseJson(command.T_base_goal)},
                                  {"wrapper", std::string(planner::to_string(last_wrapper_status))},
                                  {"timings_ms", TimingsJson(r.timings)}};
          trace["velocity_mps"] = r.motion.valid ? nlohmann::json({r.motion.v_base_mps.x(), r.motion.v_base_mps.y(),
                                                                   r.motion.v_base_mps.z()})
                                                 : nlohmann::json();
          traces.push_back(std::move(trace));
        }
        shown_frame = std::move(pending->frame);
        shown_result = std::move(pending->result);
        pending.reset();
        next_frame_index = std::max(next_frame_index, frame_index_at(t));
      }
      // (frame due, tracker free) -> Step around the seed; the result applies after the latency
      if (!pending && machine.phase() != GraspPhase::kDone &&
          t + 1e-9 >= static_cast<double>(next_frame_index) * frame_period_s) {
        const std::int64_t index = latest_frame_index(t);
        frames_skipped += std::max<std::int64_t>(0, index - next_frame_index);
        next_frame_index = index + 1;
        PendingResult p;
        p.frame = wrist.Capture();
        self_filter.Apply(tcp(), gripper.ReadState().width_m, &p.frame);
        p.capture_time_s = t;
        p.T_base_target = T_base_world * target.T_world_object();
        Eigen::Isometry3d T_base_seed = machine.seed();
        if (predicting && machine.phase() != GraspPhase::kHandoverInit) {
          T_base_seed.translation() += predictor.Velocity(t) * (t - last_apply_time_s);
        }
        if (recorder) {
          // the tracker steps on what the recording gives back, so that its replay is identical
          recorder->WriteFrame(p.frame);
          recorder->WriteTrackerSeed(p.frame.timestamp_s, T_base_seed);
          p.frame = hw::QuantizeFrame(p.frame, recorder_config.depth_scale);
          T_base_seed = hw::QuantizePose(T_base_seed);
        }
        arm_reference.q = robot.q();
        const Clock::time_point step_start = Clock::now();
        p.result = tracker.Step(p.frame, T_base_seed);
        const double wall_ms = MillisecondsSince(step_start);
        step_ms.push_back(wall_ms);
        p.latency_s = latency.kind == LatencyModel::Kind::kFixed ? latency.fixed_s : 1e-3 * wall_ms;
        p.apply_step = step + std::max<std::int64_t>(1, steps_of(p.latency_s));
        pending = std::move(p);
        ++iterations;
      }
    } else if (started && method == EpisodeMethod::kOpenLoop && !StepsAtControlRate(machine.phase()) &&
               t + 1e-9 >= static_cast<double>(next_frame_index) * frame_period_s) {
      // the seed, blind, at the camera's rate
      next_frame_index = latest_frame_index(t) + 1;
      core::GraspEstimate estimate;
      estimate.valid = true;
      estimate.T_base_grasp = proposal->T_base_seed;
      estimate.score = 1.0;
      estimate.timestamp_s = t;
      command = machine.Step(t, estimate, tcp(), gripper.ReadState());
      after_machine_step(t);
      ++iterations;
    }

    // control tick: (goal) -> GoalWrapper -> joint targets
    if (step % control_every == 0) {
      if (recorder) recorder->WriteJointState(robot.ReadState(), gripper.ReadState().width_m);
      if (started && StepsAtControlRate(machine.phase())) {
        command = machine.Step(t, core::GraspEstimate{}, tcp(), gripper.ReadState());
        after_machine_step(t);
      }
      const core::GripperState g = gripper.ReadState();
      // (command) -> goal; static scenes close in on the tracked seed while the state machine
      // tracks (it holds there)
      bool hold = !started || command.hold;
      bool viewing = false;
      double max_speed_mps = command.max_speed_mps;
      Eigen::Isometry3d T_base_goal = command.T_base_goal;
      if (started && closes_in_to_view && !view_unreachable && machine.phase() == GraspPhase::kTracking) {
        hold = false;
        max_speed_mps = grasp.config.servo_speed_mps;
        T_base_goal = machine.seed() * Eigen::Translation3d(0.0, 0.0, -scenario.seed_proposal.view_distance_m);
        viewing = true;
      }
      planner::TickOptions tick;
      tick.hold = hold;
      if (hold) {
        T_base_goal = tcp();
      } else {
        tick.max_speed_mps = max_speed_mps;
        tick.detour_speed_mps = grasp.config.servo_speed_mps;  // a detour's way, away from its goal
        T_base_goal.translation() += advance_goal_shift(t);
      }
      tick.contact = started && TargetMayTouch(machine.phase(), g.is_grasped) ? planner::TargetContact::kBetweenFingers
                                                                              : planner::TargetContact::kForbidden;
      // (contact mode) -> the wrapper: a switch restarts the other from the measured state
      const bool near = started && ClosingIn(machine.phase(), g.is_grasped);
      planner_scene.Update();  // both, near or not: the tracker's candidate penalties read them
      planner_scene_near.Update();
      const Clock::time_point tick_start = Clock::now();
      const planner::TickResult result =
          wrappers.Tick(near, T_base_goal, robot.ReadState(), control_dt, tick);
      control_ms.push_back(MillisecondsSince(tick_start));
      ++wrapper_status[std::string(planner::to_string(result.status))];
      // a stop for safety (or an unreachable goal): what is nearest, for the summary
      const bool stopped = result.status == planner::WrapperStatus::kStoppedForSafety ||
                           result.status == planner::WrapperStatus::kUnreachable;
      // (status) -> when, in which phase, and what is nearest the robot now
      const auto event = [&](std::string_view status) {
        const planner::ClearanceReport nearest =
            (near ? collision_near : collision).ClearanceWithPair(robot.q(), tick.contact);
        return nlohmann::json{{"t_s", t},
                              {"status", std::string(status)},
                              {"phase", phase_name()},
                              {"nearest_robot_link", nearest.robot_link},
                              {"nearest_other", nearest.other},
                              {"clearance_m", nearest.distance_m}};
      };
      if (stopped && result.status != last_wrapper_status && stops.size() < kMaxStopsReported) {
        stops.push_back(event(planner::to_string(result.status)));
      }
      if (result.plan && plans.size() < kMaxStopsReported) {
        // each search the wrapper ran, and the pair that blocked the straight way
        const planner::PlanResult& plan = *result.plan;
        double path_rad = 0.0;
        for (std::size_t i = 1; i < plan.path.size(); ++i) path_rad += (plan.path[i] - plan.path[i - 1]).norm();
        nlohmann::json entry = event(planner::to_string(plan.status));
        entry["direct"] = plan.direct;
        entry["waypoints"] = plan.path.size();
        entry["path_rad"] = path_rad;
        entry["goal_backoff_m"] = plan.goal_backoff_m;
        entry["total_time_s"] = plan.total_time_s;
        plans.push_back(std::move(entry));
      }
      last_wrapper_status = result.status;
      if (started && machine.phase() == GraspPhase::kPreGrasp && result.status == planner::WrapperStatus::kUnreachable) {
        if (!pregrasp_unreachable_since) pregrasp_unreachable_since = t;
      } else {
        pregrasp_unreachable_since.reset();
      }
      // a viewing pose the robot cannot reach: it tracks from where it is (holding)
      if (viewing && result.status == planner::WrapperStatus::kUnreachable) {
        view_unreachable = true;
        spdlog::info("t = {:.3f} s: the viewing pose is unreachable; tracking from here", t);
      }
      q_from = q_to;
      q_to = result.q_target;
    }

    // video frame
    if (video && t + 1e-9 >= static_cast<double>(next_video_frame) * video_period_s) {
      ++next_video_frame;
      renderer.Render(view, &view_out);
      const bool fresh = shown_frame && t - shown_frame->timestamp_s <= 0.2;
      const core::RgbdFrame wrist_frame = fresh ? *shown_frame : video_wrist->Capture();
      std::span<const core::TrackerCandidate> candidates;
      std::optional<Eigen::Isometry3d> T_tracked;
      if (fresh && shown_result) {
        candidates = shown_result->candidates;
        if (shown_result->valid()) T_tracked = shown_result->T_base_grasp;
      }
      std::optional<Eigen::Isometry3d> T_seed;
      if (started) T_seed = machine.seed();
      std::string status = std::string(EpisodeMethodName(method)) + "  " + phase_name();
      if (judge.done()) status += "  judge: " + judge.result().outcome_name;
      video->Write(t, view_out.color, wrist_frame, candidates, T_seed, T_tracked, status);
    }

    // end of the episode
    if (judge.done() || step >= end_step || proposal_failed_at ||
        (machine_end_s && t >= *machine_end_s + grasp.settle_s)) {
      break;
    }

    // (physics) one step towards the tick's targets, interpolated; phase time and contacts
    const double f = static_cast<double>(step % control_every + 1) / static_cast<double>(control_every);
    robot.CommandJointPositions(q_from + f * (q_to - q_from));
    phase_s[phase_name()] += dt;
    scene.Step();
    contacts.Check(dt);
  }
  const double wall_s = std::chrono::duration<double>(Clock::now() - wall_start).count();

  // (judge, state machine) -> outcome
  const humansim::JudgeResult& verdict = judge.result();
  const std::string machine_outcome =
      started ? std::string(core::to_string(machine.outcome())) : std::string(proposal_failed_at ? "no_seed" : "not_started");
  std::string outcome;
  if (judge.done()) {
    outcome = verdict.outcome_name;
  } else if (proposal_failed_at) {
    outcome = "no_seed";
  } else if (started && machine.outcome() != core::GraspOutcome::kRunning && machine.outcome() != core::GraspOutcome::kSuccess) {
    outcome = machine_outcome;
  } else if (started && machine.outcome() == core::GraspOutcome::kSuccess) {
    outcome = "not_held";  // the state machine lifted, but the judge saw no hold
  } else {
    outcome = "timeout";
  }

  nlohmann::json summary;
  summary["scenario"] = scenario.name;
  summary["seed"] = seed;
  summary["method"] = EpisodeMethodName(method);
  summary["mode"] = grasp.mode == GraspMode::kHandover ? "handover" : "static";
  summary["latency"] = latency.ToString();
  summary["evaluator"] = EvaluatorName(scenario.tracker.evaluator);
  summary["predictor"] = PredictorName(scenario.tracker.predictor);
  summary["adaptive_sampling"] = scenario.tracker.config.adaptive_sampling;
  summary["motion_compensation"] = scenario.tracker.config.motion_compensation;
  summary["outcome"] = outcome;
  summary["judge_outcome"] = verdict.outcome_name;
  summary["state_machine_outcome"] = machine_outcome;
  summary["state_machine"] = {{"reacquisitions", machine.num_reacquisitions()},
                              {"final_approach_aborts", machine.num_final_aborts()}};
  summary["judge"] = JudgeJson(verdict);
  summary["time_to_grasp_s"] = verdict.time_to_grasp_s ? nlohmann::json(*verdict.time_to_grasp_s) : nlohmann::json();
  summary["time_to_success_s"] = verdict.time_to_success_s ? nlohmann::json(*verdict.time_to_success_s) : nlohmann::json();
  summary["tracking_start_s"] = tracking_start_s ? nlohmann::json(*tracking_start_s) : nlohmann::json();
  summary["state_machine_end_s"] = machine_end_s ? nlohmann::json(*machine_end_s) : nlohmann::json();
  summary["phases_s"] = phase_s;
  summary["simulated_s"] = world.time_s();
  summary["steps"] = world.step_count();
  summary["wall_s"] = wall_s;
  summary["real_time_factor"] = wall_s > 0.0 ? world.time_s() / wall_s : 0.0;

  std::vector<double> periods;
  for (std::size_t i = 1; i < apply_times.size(); ++i) periods.push_back(apply_times[i] - apply_times[i - 1]);
  nlohmann::json loop = {{"iterations", iterations}, {"frames_skipped", frames_skipped}};
  loop["step_ms"] = Stats(step_ms);
  loop["step_wall_hz"] = step_ms.empty() ? 0.0 : 1e3 * static_cast<double>(step_ms.size()) /
                                                      std::accumulate(step_ms.begin(), step_ms.end(), 0.0);
  loop["period_s"] = Stats(periods);
  loop["simulated_hz"] = periods.empty() ? 0.0 : static_cast<double>(periods.size()) /
                                                     std::accumulate(periods.begin(), periods.end(), 0.0);
  summary["loop"] = loop;
  summary["control"] = {{"rate_hz", 1.0 / control_dt},
                        {"margin_m", collision.config().margin_m},
                        {"human_margin_m", collision.config().human_margin_m}, {"ticks", control_ms.size()}, {"tick_ms", Stats(control_ms)},
                        {"final_human_margin_m", collision_near.config().human_margin_m},
                        {"status_ticks", wrapper_status}, {"stops", stops}, {"replans", wrappers.num_replans()},
                        {"plans", plans}};
  summary["robot_human_contacts"] = contacts.onsets();
  summary["robot_human_contact_s"] = contacts.contact_s();
  summary["seed_proposal"] = proposal ? ProposalJson(*proposal) : nlohmann::json();
  summary["reproposals"] = reproposals;

  const core::JointState state = robot.ReadState();
  summary["robot"] = {{"joints", robot.arm_joint_names()}, {"q", ToStd(state.q)}, {"tcp", PoseJson(tcp())}};
  const core::GripperState g = gripper.ReadState();
  summary["gripper"] = {{"width_m", g.width_m}, {"is_grasped", g.is_grasped}};
  nlohmann::json objects = nlohmann::json::array();
  for (const auto& o : world.objects()) {
    nlohmann::json j = PoseJson(o->T_world_object());
    j["name"] = o->name();
    objects.push_back(j);
  }
  summary["objects"] = objects;
  summary["target"] = target.name();
  if (const humansim::HumanSim* human = scene.human()) {
    summary["human"] = {{"participant", scenario.human->participant},
                        {"released", human->released()},
                        {"release_time_s", human->release_time_s() ? nlohmann::json(*human->release_time_s()) : nlohmann::json()}};
  }
  if (const humansim::Turntable* turntable = scene.turntable()) {
    summary["turntable"] = {{"angle_rad", turntable->angle_rad()}, {"goal_angle_rad", turntable->goal_angle_rad()}};
  }
  summary["renderer"] = renderer.description();
  if (video) summary["video"] = options.video_path;
  if (options.traces) summary["traces"] = std::move(traces);
  if (!options.json_path.empty()) WriteSummaryJson(options.json_path, summary);
  return summary;
}

}  // namespace vfas::app
