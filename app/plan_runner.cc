#include "app/plan_runner.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <map>
#include <memory>
#include <set>
#include <stdexcept>

#include <spdlog/spdlog.h>

#include "app/summary_json.h"
#include "app/video.h"
#include "humansim/human_hand.h"
#include "planner/kinematics.h"
#include "planner/replanner.h"
#include "twin/sim_camera.h"
#include "twin/twin_scene.h"

namespace vfas::app {

namespace {

Eigen::Isometry3d Interpolate(const Eigen::Isometry3d& T0, const Eigen::Isometry3d& T1, double t) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.translation() = (1.0 - t) * T0.translation() + t * T1.translation();
  T.linear() = Eigen::Quaterniond(T0.linear()).slerp(t, Eigen::Quaterniond(T1.linear())).toRotationMatrix();
  return T;
}

// Index of the last waypoint at or before t (0 before the first) and the fraction towards the next.
template <typename Waypoint>
std::pair<std::size_t, double> Locate(const std::vector<Waypoint>& waypoints, double t_s) {
  std::size_t i = 0;
  while (i + 1 < waypoints.size() && waypoints[i + 1].time_s <= t_s) ++i;
  if (i + 1 == waypoints.size() || t_s <= waypoints[i].time_s) return {i, 0.0};
  return {i, (t_s - waypoints[i].time_s) / (waypoints[i + 1].time_s - waypoints[i].time_s)};
}

std::vector<double> ToStd(const Eigen::VectorXd& v) { return {v.data(), v.data() + v.size()}; }

// What the twin's physics counts as a robot collision (see RunPlan).
class ContactWatch {
 public:
  ContactWatch(const twin::SimWorld& world, const twin::SimRobot& robot,
               std::vector<const btCollisionObject*> statics, std::vector<const btCollisionObject*> human)
      : world_(world), robot_(robot), statics_(statics.begin(), statics.end()), human_(human.begin(), human.end()),
        robot_bodies_(robot.colliders().begin(), robot.colliders().end()),
        fingers_{robot.finger_collider(0), robot.finger_collider(1)} {}

  // (contacts of the last step) -> a description of each new kind of collision ("link: other")
  void Check(double t_s, bool target_contact, nlohmann::json* collisions) {
    for (const btCollisionObject* link : robot_.colliders()) {
      world_.Contacts(link, nullptr, 0.0, &contacts_);
      for (const twin::ContactPoint& c : contacts_) {
        const btCollisionObject* other = c.a == link ? c.b : c.a;
        if (robot_bodies_.count(other)) continue;
        const std::string& link_name = robot_.LinkOfCollider(link);
        const bool is_static = statics_.count(other) > 0;
        const bool is_human = human_.count(other) > 0;
        if (is_static && (link_name == "panda_link0" || link_name == "panda_link1")) continue;
        const bool is_finger = link == fingers_[0] || link == fingers_[1];
        if (!is_static && !is_human && is_finger && target_contact) continue;
        const std::string what = link_name + ": " + (is_static ? "scene" : is_human ? "human" : "object");
        if (seen_.insert(what).second) {
          collisions->push_back({{"time_s", t_s}, {"robot_link", link_name},
                                 {"other", is_static ? "scene" : is_human ? "human" : "object"},
                                 {"distance_m", c.distance_m}});
        }
      }
    }
  }

 private:
  const twin::SimWorld& world_;
  const twin::SimRobot& robot_;
  std::set<const btCollisionObject*> statics_;
  std::set<const btCollisionObject*> human_;
  std::set<const btCollisionObject*> robot_bodies_;
  const btCollisionObject* fingers_[2];
  std::vector<twin::ContactPoint> contacts_;
  std::set<std::string> seen_;
};

}  // namespace

ScriptedGoal GoalAt(const GoalScript& script, double t_s) {
  if (script.waypoints.empty()) throw std::invalid_argument("GoalAt: the goal script has no waypoints");
  const auto [i, f] = Locate(script.waypoints, t_s);
  ScriptedGoal goal;
  const auto& w = script.waypoints;
  goal.T_world_goal = f > 0.0 ? Interpolate(w[i].T_world_goal, w[i + 1].T_world_goal, f) : w[i].T_world_goal;
  goal.target_contact = t_s >= w[i].time_s && w[i].target_contact;
  return goal;
}

Eigen::Isometry3d HandAt(const HumanArmScript& script, double t_s) {
  if (script.waypoints.empty()) throw std::invalid_argument("HandAt: the human arm script has no waypoints");
  const auto [i, f] = Locate(script.waypoints, t_s);
  const auto& w = script.waypoints;
  return f > 0.0 ? Interpolate(w[i].T_world_hand, w[i + 1].T_world_hand, f) : w[i].T_world_hand;
}

planner::KinematicsConfig MakeKinematicsConfig(const Scenario& scenario) {
  planner::KinematicsConfig config;
  config.urdf_path = scenario.robot.urdf_path;
  config.acceleration_limits = scenario.robot.acceleration_limits;
  return config;
}

planner::CollisionWorldConfig MakeCollisionWorldConfig(const Scenario& scenario) {
  planner::CollisionWorldConfig config;
  config.margin_m = scenario.replan.planner.margin_m;
  config.human_margin_m = scenario.replan.planner.human_margin_m;
  config.self_margin_m = scenario.replan.planner.self_margin_m;
  return config;
}

planner::GoalWrapperConfig MakeGoalWrapperConfig(const Scenario& scenario) {
  const PlannerSpec& spec = scenario.replan.planner;
  planner::GoalWrapperConfig config;
  config.max_speed_mps = spec.max_speed_mps;
  config.slowdown_distance_m = spec.slowdown_distance_m;
  config.replanner.max_time_s = spec.replan_time_s;
  config.replanner.shortcut_time_s = std::min(config.replanner.shortcut_time_s, 0.25 * spec.replan_time_s);
  config.replanner.seed = DeriveSeed(scenario.seed, kPlannerSeedStream);
  config.replanner.ik.seed = config.replanner.seed;
  return config;
}

void AddStaticScene(const Scenario& scenario, planner::CollisionWorld* world) {
  const Eigen::Isometry3d T_base_world = scenario.robot.T_world_base.inverse();
  if (scenario.table.enabled) {
    planner::Box table;
    table.T_base_box = T_base_world;
    table.T_base_box.translation() =
        T_base_world * (scenario.table.top_center_m - Eigen::Vector3d(0, 0, 0.5 * scenario.table.size_m.z()));
    table.size_m = scenario.table.size_m;
    world->AddStaticBox(table);
  }
  for (const ObstacleBox& obstacle : scenario.replan.obstacles) {
    world->AddStaticBox({T_base_world * obstacle.T_world_box, obstacle.size_m});
  }
}

nlohmann::json RunPlan(const Scenario& scenario, const PlanOptions& options) {
  if (!scenario.replan.goal) {
    throw std::invalid_argument("scenario '" + scenario.name + "' has no goal: section for vfas plan");
  }
  if (scenario.human) {
    throw std::invalid_argument("vfas plan scripts the human with human_arm:; scenario '" + scenario.name +
                                "' has a human: participant (for vfas sim and vfas run)");
  }
  const GoalScript& goal_script = *scenario.replan.goal;
  const double duration_s = options.duration_s.value_or(scenario.duration_s);
  if (!(std::isfinite(duration_s) && duration_s > 0.0)) {
    throw std::invalid_argument("duration must be positive, got " + std::to_string(duration_s));
  }
  const auto wall_start = std::chrono::steady_clock::now();

  // twin: world, robot, obstacles, the scripted human
  twin::TwinScene scene(scenario.physics, scenario.robot, scenario.table, scenario.objects);
  twin::SimWorld& sim = scene.world();
  twin::SimRobot& robot = scene.robot();
  std::vector<const btCollisionObject*> statics;
  if (sim.table()) statics.push_back(sim.table());
  for (const ObstacleBox& o : scenario.replan.obstacles) {
    statics.push_back(sim.AddStaticBox(o.size_m, o.T_world_box, o.friction, o.color));
  }
  std::unique_ptr<humansim::HumanHand> hand;
  if (scenario.replan.human_arm) {
    humansim::HumanHandConfig config;
    config.p_world_shoulder_m = scenario.replan.human_arm->p_world_shoulder_m;
    hand = std::make_unique<humansim::HumanHand>(sim, config, HandAt(*scenario.replan.human_arm, 0.0));
  }
  ContactWatch watch(sim, robot, statics,
                     hand ? hand->collision_objects() : std::vector<const btCollisionObject*>{});

  // planner: kinematics, the collision world, the wrapper
  const planner::Kinematics kinematics(MakeKinematicsConfig(scenario));
  planner::CollisionWorld world(kinematics, MakeCollisionWorldConfig(scenario));
  AddStaticScene(scenario, &world);
  int target_index = -1;
  for (std::size_t i = 0; i < scenario.objects.size(); ++i) {
    if (scenario.objects[i].name == goal_script.target) target_index = static_cast<int>(i);
  }
  if (target_index >= 0) world.SetTarget(target_index);
  planner::GoalWrapper wrapper(world, MakeGoalWrapperConfig(scenario));
  const Eigen::Isometry3d T_base_world = robot.T_world_base().inverse();
  auto update_world = [&] {
    for (std::size_t i = 0; i < sim.objects().size(); ++i) {
      const twin::SimObject& object = *sim.objects()[i];
      const Eigen::AlignedBox3d bounds = humansim::CollisionBounds(object.model(), Eigen::Isometry3d::Identity());
      planner::Box box;
      box.T_base_box = T_base_world * object.T_world_object() * Eigen::Translation3d(bounds.center());
      box.size_m = bounds.sizes();
      world.SetObject(static_cast<int>(i), box);
    }
    if (hand) {
      std::vector<planner::Capsule> capsules;
      for (const humansim::WorldCapsule& c : hand->CapsulesInWorld()) {
        capsules.push_back({T_base_world * c.p0_m, T_base_world * c.p1_m, c.radius_m});
      }
      world.SetHumanCapsules(capsules);
    }
  };

  // rendering
  std::unique_ptr<twin::SceneRenderer> renderer;
  std::unique_ptr<Mp4Writer> video;
  twin::CameraView view;
  if (!options.video_path.empty()) {
    renderer = std::make_unique<twin::SceneRenderer>(sim, scenario.render);
    view = twin::MakeViewCamera(scenario.view_camera);
    video = std::make_unique<Mp4Writer>(options.video_path, scenario.output.video_fps);
    spdlog::info("rendering with {}", renderer->description());
  }

  // (script, twin) -> wrapper ticks at the control rate, targets interpolated at the physics rate
  const double dt = sim.time_step_s();
  const int steps_per_tick = std::max(1, static_cast<int>(std::lround(1.0 / (scenario.replan.planner.control_rate_hz * dt))));
  const double tick_s = steps_per_tick * dt;
  const auto steps = static_cast<std::int64_t>(std::llround(duration_s / dt));
  const double frame_period_s = 1.0 / scenario.output.video_fps;
  std::int64_t next_frame = 0;
  Eigen::VectorXd q_from = robot.q();
  Eigen::VectorXd q_to = q_from;
  double min_clearance = std::numeric_limits<double>::infinity();
  std::map<std::string, int> status_ticks;
  nlohmann::json replans = nlohmann::json::array();
  nlohmann::json collisions = nlohmann::json::array();
  std::vector<double> replan_times;
  std::optional<double> time_reached;
  bool target_contact = false;
  planner::WrapperStatus status = planner::WrapperStatus::kServo;
  const double last_waypoint_s = goal_script.waypoints.back().time_s;
  twin::RenderOutput view_out;
  for (std::int64_t i = 0; i <= steps; ++i) {
    const double t = sim.time_s();
    if (i % steps_per_tick == 0) {
      update_world();
      const ScriptedGoal goal = GoalAt(goal_script, t);
      target_contact = goal.target_contact;
      const core::JointState measured = robot.ReadState();
      planner::TickOptions tick;
      tick.contact = target_contact ? planner::TargetContact::kBetweenFingers : planner::TargetContact::kForbidden;
      min_clearance = std::min(min_clearance, world.Clearance(measured.q, tick.contact));
      const Eigen::Isometry3d T_base_goal = T_base_world * goal.T_world_goal;
      const planner::TickResult r = wrapper.Tick(T_base_goal, measured, tick_s, tick);
      status = r.status;
      ++status_ticks[std::string(planner::to_string(r.status))];
      if (r.plan) {
        replan_times.push_back(r.plan->total_time_s);
        replans.push_back({{"time_s", t}, {"status", planner::to_string(r.plan->status)},
                           {"total_time_s", r.plan->total_time_s}, {"ik_time_s", r.plan->ik_time_s},
                           {"search_time_s", r.plan->search_time_s}, {"shortcut_time_s", r.plan->shortcut_time_s},
                           {"direct", r.plan->direct}, {"waypoints", r.plan->path.size()},
                           {"goal_backoff_m", r.plan->goal_backoff_m}});
      }
      const Eigen::Matrix<double, 6, 1> error = planner::PoseError(robot.T_base_link("panda_hand_tcp"), T_base_goal);
      const bool at_goal = error.head<3>().norm() <= goal_script.tolerance_m &&
                           error.tail<3>().norm() <= goal_script.tolerance_rad;
      if (at_goal && t >= last_waypoint_s && !time_reached) time_reached = t;
      q_from = q_to;
      q_to = r.q_target;
    }
    if (video && sim.time_s() + 1e-9 >= static_cast<double>(next_frame) * frame_period_s) {
      ++next_frame;
      renderer->Render(view, &view_out);
      video->Write(ComposePanels({{view_out.color, "third person: " + std::string(planner::to_string(status))}}, 480,
                                 sim.time_s()));
    }
    if (i == steps) break;
    const double f = static_cast<double>(i % steps_per_tick + 1) / steps_per_tick;
    robot.CommandJointPositions(q_from + f * (q_to - q_from));
    if (hand) hand->SetPose(HandAt(*scenario.replan.human_arm, sim.time_s() + dt));
    sim.Step();
    watch.Check(sim.time_s(), target_contact, &collisions);
  }
  const double wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start).count();

  // summary
  const ScriptedGoal final_goal = GoalAt(goal_script, sim.time_s());
  const Eigen::Isometry3d T_base_tcp = robot.T_base_link("panda_hand_tcp");
  const Eigen::Matrix<double, 6, 1> error = planner::PoseError(T_base_tcp, T_base_world * final_goal.T_world_goal);
  nlohmann::json summary;
  summary["scenario"] = scenario.name;
  summary["simulated_s"] = sim.time_s();
  summary["wall_s"] = wall_s;
  summary["control_rate_hz"] = 1.0 / tick_s;
  summary["goal_reached"] = error.head<3>().norm() <= goal_script.tolerance_m &&
                            error.tail<3>().norm() <= goal_script.tolerance_rad;
  summary["final_position_error_m"] = error.head<3>().norm();
  summary["final_rotation_error_rad"] = error.tail<3>().norm();
  summary["time_reached_s"] = time_reached ? nlohmann::json(*time_reached) : nlohmann::json();
  summary["min_clearance_m"] = min_clearance;
  summary["num_replans"] = wrapper.num_replans();
  std::vector<double> sorted = replan_times;
  std::sort(sorted.begin(), sorted.end());
  summary["replan_time_median_s"] = sorted.empty() ? nlohmann::json() : nlohmann::json(sorted[sorted.size() / 2]);
  summary["replan_time_max_s"] = sorted.empty() ? nlohmann::json() : nlohmann::json(sorted.back());
  summary["replans"] = replans;
  summary["status_ticks"] = status_ticks;
  summary["collision"] = !collisions.empty();
  summary["collisions"] = collisions;
  summary["final_q"] = ToStd(robot.q());
  if (video) summary["video"] = options.video_path;
  if (!options.json_path.empty()) WriteSummaryJson(options.json_path, summary);
  return summary;
}

}  // namespace vfas::app
