// Figures of the planner (issue #5): the whole-robot collision check against a handover scene
// (goal <= 5 us per configuration), replanning on the scenarios/replan_*.yaml problems (goal:
// median <= 2 ms, p95 <= 20 ms, exact solutions only, IK and shortcutting included), and a
// GoalWrapper tick that needs no replanning (goal <= 0.5 ms). Also FK, Jacobian, IK and
// clearance for reference.

#include <algorithm>
#include <chrono>
#include <cstdint>
#include <random>
#include <string>
#include <vector>

#include <benchmark/benchmark.h>

#include "app/loop_parts.h"
#include "app/plan_runner.h"
#include "app/scenario.h"
#include "humansim/human_hand.h"
#include "planner/collision_world.h"
#include "planner/goal_wrapper.h"
#include "planner/kinematics.h"
#include "planner/replanner.h"
#include "twin/sim_world.h"

namespace {

using namespace vfas;

Eigen::VectorXd Ready() {
  Eigen::VectorXd q(7);
  q << 0.0, -0.785398, 0.0, -2.356194, 0.0, 1.570796, 0.785398;
  return q;
}

const planner::Kinematics& Panda() {
  static const planner::Kinematics kinematics;
  return kinematics;
}

// The handover scene: the table, a person's hand (humansim's 18+ capsules) holding a bottle-sized
// box 20 cm in front of the waiting gripper, the forearm and upper arm reaching back to the
// shoulder across the table.
void AddHandoverScene(planner::CollisionWorld* world) {
  planner::Box table;
  table.T_base_box.translation() = Eigen::Vector3d(0.55, 0.0, -0.025);
  table.size_m = Eigen::Vector3d(1.0, 1.2, 0.05);
  world->AddStaticBox(table);
  const Eigen::Isometry3d T_tcp = Panda().ForwardKinematics(Ready());
  Eigen::Isometry3d T_hand = Eigen::Isometry3d::Identity();
  T_hand.linear() = (Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitX()))
                        .toRotationMatrix();
  T_hand.translation() = T_tcp.translation() + Eigen::Vector3d(0.25, 0.0, -0.15);
  std::vector<planner::Capsule> capsules;
  const humansim::HumanHandConfig config;
  for (const humansim::WorldCapsule& c : humansim::HandCapsulesInHandFrame(config, humansim::FingerPosture::Relaxed())) {
    capsules.push_back({T_hand * c.p0_m, T_hand * c.p1_m, c.radius_m});
  }
  const Eigen::Vector3d wrist = T_hand * humansim::WristInHandFrame(config);
  const Eigen::Vector3d shoulder(0.95, -0.2, 0.45);
  const Eigen::Vector3d elbow = 0.5 * (wrist + shoulder) - Eigen::Vector3d(0, 0, 0.15);
  capsules.push_back({wrist, elbow, config.forearm_radius_m});
  capsules.push_back({elbow, shoulder, config.upper_arm_radius_m});
  world->SetHumanCapsules(capsules);
  planner::Box bottle;
  bottle.T_base_box.translation() = T_hand * Eigen::Vector3d(0.0, 0.0, 0.05);
  bottle.size_m = Eigen::Vector3d(0.07, 0.07, 0.2);
  world->SetObject(0, bottle);
  world->SetTarget(0);
}

std::vector<Eigen::VectorXd> RandomConfigurations(int count, std::uint64_t seed,
                                                  const planner::CollisionWorld* only_valid_in) {
  std::mt19937_64 rng(seed);
  const planner::JointLimits& l = Panda().limits();
  std::vector<Eigen::VectorXd> qs;
  while (static_cast<int>(qs.size()) < count) {
    Eigen::VectorXd q(7);
    for (int j = 0; j < 7; ++j) q[j] = std::uniform_real_distribution<double>(l.lower[j], l.upper[j])(rng);
    if (!only_valid_in || only_valid_in->IsValid(q)) qs.push_back(q);
  }
  return qs;
}

// Whole-robot check of uniform random configurations (most collide with something and exit early).
void BM_CollisionCheck_HandoverScene(benchmark::State& state) {
  planner::CollisionWorld world(Panda());
  AddHandoverScene(&world);
  const std::vector<Eigen::VectorXd> qs = RandomConfigurations(1000, 1, nullptr);
  std::size_t i = 0;
  int valid = 0;
  for (auto _ : state) {
    valid += world.IsValid(qs[i]);
    i = (i + 1) % qs.size();
  }
  state.counters["valid_share"] = static_cast<double>(valid) / static_cast<double>(state.iterations());
  state.counters["us_per_config"] = benchmark::Counter(static_cast<double>(state.iterations()) * 1e-6,
                                                        benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
}
BENCHMARK(BM_CollisionCheck_HandoverScene);

// The same over collision-free configurations only: every pair is tested, the worst case.
void BM_CollisionCheck_HandoverScene_FreeConfigs(benchmark::State& state) {
  planner::CollisionWorld world(Panda());
  AddHandoverScene(&world);
  const std::vector<Eigen::VectorXd> qs = RandomConfigurations(1000, 2, &world);
  std::size_t i = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(world.IsValid(qs[i]));
    i = (i + 1) % qs.size();
  }
  state.counters["us_per_config"] = benchmark::Counter(static_cast<double>(state.iterations()) * 1e-6,
                                                        benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
}
BENCHMARK(BM_CollisionCheck_HandoverScene_FreeConfigs);

void BM_Clearance_HandoverScene_FreeConfigs(benchmark::State& state) {
  planner::CollisionWorld world(Panda());
  AddHandoverScene(&world);
  const std::vector<Eigen::VectorXd> qs = RandomConfigurations(1000, 3, &world);
  std::size_t i = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(world.Clearance(qs[i]));
    i = (i + 1) % qs.size();
  }
}
BENCHMARK(BM_Clearance_HandoverScene_FreeConfigs);

// Times `penalty` on every candidate per iteration (one tracker Step's worth); reports the share
// the penalty applies to.
void ScoreCandidates(benchmark::State& state, const core::VfasTracker::CandidatePenalty& penalty,
                     const std::vector<Eigen::Isometry3d>& candidates) {
  double penalised = 0.0;
  for (auto _ : state) {
    for (const Eigen::Isometry3d& T : candidates) {
      const double p = penalty(T);
      penalised += p > 0.0;
      benchmark::DoNotOptimize(p);
    }
  }
  state.counters["penalised_share"] =
      penalised / (static_cast<double>(candidates.size()) * static_cast<double>(state.iterations()));
}

// One Step's 49 candidates (3 x 16 draws + the seed) around the orientation R and the point p:
// each turned by up to ±0.06 rad about the base x and y axes and moved by up to ±6 cm per axis
// (uniform; deterministic for `seed`).
std::vector<Eigen::Isometry3d> CandidatesAround(const Eigen::Matrix3d& R, const Eigen::Vector3d& p, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-0.06, 0.06);
  std::vector<Eigen::Isometry3d> candidates;
  for (int n = 0; n < 49; ++n) {
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.linear() = (Eigen::AngleAxisd(u(rng), Eigen::Vector3d::UnitX()) * Eigen::AngleAxisd(u(rng), Eigen::Vector3d::UnitY()))
                     .toRotationMatrix() * R;
    T.translation() = p + Eigen::Vector3d(u(rng), u(rng), u(rng));
    candidates.push_back(T);
  }
  return candidates;
}

// The tracker's candidate penalty near a person (app::HumanClearancePenalty: the gripper at
// the grasp, halfway back and at the pre-grasp against the hand and arm, no IK) for one
// Step's candidates at the largest sampling region (3 x 16 draws + the seed = 49), around the
// held bottle.
void BM_HumanClearancePenalty_49Candidates(benchmark::State& state) {
  planner::CollisionWorld world(Panda());
  AddHandoverScene(&world);
  const auto penalty = app::HumanClearancePenalty(world, app::TrackerSpec{}.human_penalty, 0.08);
  const Eigen::Isometry3d T_tcp = Panda().ForwardKinematics(Ready());
  const Eigen::Vector3d p_bottle = T_tcp.translation() + Eigen::Vector3d(0.25, 0.0, -0.10);
  ScoreCandidates(state, penalty, CandidatesAround(T_tcp.linear(), p_bottle, 4));
}
BENCHMARK(BM_HumanClearancePenalty_49Candidates)->Unit(benchmark::kMicrosecond);

// The tracker's candidate penalty near the target's neighbours (app::ObjectClearancePenalty)
// for one Step's 49 candidates around a top-down grasp on a can between three neighbours
// (boxes 2-4 cm from it, as in the tabletop scenes' clutter).
// A can at (0.55, 0, 0.05) between three neighbours, boxes 2-4 cm from it (the tabletop
// scenes' clutter); returns the can's centre.
Eigen::Vector3d AddCanBetweenNeighbours(planner::CollisionWorld* world) {
  const Eigen::Vector3d can(0.55, 0.0, 0.05);
  const Eigen::Vector3d offsets[] = {{0.09, 0.0, 0.0}, {-0.02, 0.10, 0.0}, {-0.03, -0.11, 0.0}};
  for (int k = 0; k < 3; ++k) {
    planner::Box box;
    box.T_base_box = Eigen::Translation3d(can + offsets[k]) * Eigen::AngleAxisd(0.4 * k, Eigen::Vector3d::UnitZ());
    box.size_m = {0.07, 0.07, 0.12};
    world->SetObject(k + 1, box);
  }
  return can;
}

void BM_ObjectClearancePenalty_49Candidates(benchmark::State& state) {
  planner::CollisionWorld world(Panda());
  const Eigen::Vector3d can = AddCanBetweenNeighbours(&world);
  const auto penalty = app::ObjectClearancePenalty(world, app::TrackerSpec{}.object_penalty, 0.08);
  const Eigen::Matrix3d down = Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitX()).toRotationMatrix();
  ScoreCandidates(state, penalty, CandidatesAround(down, can + Eigen::Vector3d(0.0, 0.0, 0.04), 4));
}
BENCHMARK(BM_ObjectClearancePenalty_49Candidates)->Unit(benchmark::kMicrosecond);

// The arm's candidate penalty (app::ArmClearancePenalty: local IK from the arm's joints to
// the grasp, halfway back and the pre-grasp, then the clearance of link0-link6 to the objects
// and boxes) for the same Step's 49 candidates on the can between its neighbours, on a table,
// the arm at the seed's pre-grasp.
void BM_ArmClearancePenalty_49Candidates(benchmark::State& state) {
  planner::CollisionWorld world(Panda());
  const Eigen::Vector3d can = AddCanBetweenNeighbours(&world);
  planner::Box table;
  table.T_base_box = Eigen::Translation3d(0.5, 0.0, -0.02);
  table.size_m = {1.2, 1.6, 0.04};
  world.AddStaticBox(table);
  const Eigen::Matrix3d down = Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitX()).toRotationMatrix();
  const Eigen::Vector3d grasp = can + Eigen::Vector3d(0.0, 0.0, 0.04);
  app::ArmReference reference;
  reference.q = Ready();
  Eigen::Isometry3d T_pregrasp = Eigen::Isometry3d::Identity();
  T_pregrasp.linear() = down;
  T_pregrasp.translation() = grasp + Eigen::Vector3d(0.0, 0.0, 0.08);
  if (!Panda().SolveIkFrom(T_pregrasp, planner::IkOptions{}, &reference.q)) {
    state.SkipWithError("no IK for the pre-grasp from the ready pose");
    return;
  }
  const auto penalty = app::ArmClearancePenalty(world, app::TrackerSpec{}.arm_penalty, 0.08, reference);
  ScoreCandidates(state, penalty, CandidatesAround(down, grasp, 4));
}
BENCHMARK(BM_ArmClearancePenalty_49Candidates)->Unit(benchmark::kMicrosecond);

// The tracker's candidate penalty near the static scene (app::SceneClearancePenalty) for one
// Step's 49 candidates around a rim grasp on a bowl riding a turntable: the table, the disc
// and its base as the episode's planner scene has them.
void BM_SceneClearancePenalty_49Candidates_Turntable(benchmark::State& state) {
  planner::CollisionWorld world(Panda());
  planner::Box table;
  table.T_base_box = Eigen::Translation3d(0.5, 0.0, -0.02);
  table.size_m = {1.2, 1.6, 0.04};
  world.AddStaticBox(table);
  planner::Box disc;
  disc.T_base_box = Eigen::Translation3d(0.55, 0.0, 0.04);
  disc.size_m = {0.4, 0.4, 0.02};
  world.AddStaticBox(disc);
  planner::Box base;
  base.T_base_box = Eigen::Translation3d(0.55, 0.0, 0.015);
  base.size_m = {0.2, 0.2, 0.03};
  world.AddStaticBox(base);
  const auto penalty = app::SceneClearancePenalty(world, app::TrackerSpec{}.scene_penalty, 0.08);
  const Eigen::Vector3d rim(0.44, -0.14, 0.09);  // a bowl's rim 4 cm above the disc
  const Eigen::Matrix3d tilted =  // down, tilted 23° outwards
      (Eigen::AngleAxisd(0.4, Eigen::Vector3d::UnitY()) * Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitX())).toRotationMatrix();
  ScoreCandidates(state, penalty, CandidatesAround(tilted, rim, 5));
}
BENCHMARK(BM_SceneClearancePenalty_49Candidates_Turntable)->Unit(benchmark::kMicrosecond);

void BM_ForwardKinematics(benchmark::State& state) {
  const std::vector<Eigen::VectorXd> qs = RandomConfigurations(1000, 4, nullptr);
  std::size_t i = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(Panda().ForwardKinematics(qs[i]));
    i = (i + 1) % qs.size();
  }
}
BENCHMARK(BM_ForwardKinematics);

void BM_Jacobian(benchmark::State& state) {
  const std::vector<Eigen::VectorXd> qs = RandomConfigurations(1000, 5, nullptr);
  std::size_t i = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(Panda().CalcJacobian(qs[i]));
    i = (i + 1) % qs.size();
  }
}
BENCHMARK(BM_Jacobian);

// IK of random reachable poses, seeded with a nearby configuration (as the replanner seeds it
// with the current one), up to the replanner's number of solutions.
void BM_Ik_NearbySeed(benchmark::State& state) {
  const std::vector<Eigen::VectorXd> qs = RandomConfigurations(200, 6, nullptr);
  const planner::IkOptions options = planner::ReplannerConfig{}.ik;
  std::mt19937_64 rng(7);
  std::size_t i = 0;
  for (auto _ : state) {
    state.PauseTiming();
    const Eigen::Isometry3d T = Panda().ForwardKinematics(qs[i]);
    Eigen::VectorXd seed = qs[i];
    for (int j = 0; j < 7; ++j) seed[j] += std::uniform_real_distribution<double>(-0.3, 0.3)(rng);
    state.ResumeTiming();
    benchmark::DoNotOptimize(Panda().SolveIk(T, std::span(&seed, 1), options));
    i = (i + 1) % qs.size();
  }
}
BENCHMARK(BM_Ik_NearbySeed)->Unit(benchmark::kMicrosecond);

// ---- replanning on the scenarios ----

// One scenario's replanning problems: starts and goals along its goal script, in a planner
// world built as `vfas plan` builds it (the human at a moment it is in the way: for the
// crossing, while its hand sweeps in, before it blocks the goal itself).
struct ReplanProblems {
  app::Scenario scenario;
  std::unique_ptr<planner::CollisionWorld> world;
  std::vector<Eigen::VectorXd> starts;
  std::vector<Eigen::Isometry3d> goals;
  std::vector<planner::TargetContact> contacts;
};

ReplanProblems LoadProblems(const std::string& name, double human_time_s) {
  ReplanProblems p;
  p.scenario = app::LoadScenario(std::string(VFAS_SOURCE_DIR) + "/scenarios/" + name + ".yaml");
  p.world = std::make_unique<planner::CollisionWorld>(Panda(), app::MakeCollisionWorldConfig(p.scenario));
  app::AddStaticScene(p.scenario, p.world.get());
  const Eigen::Isometry3d T_base_world = p.scenario.robot.T_world_base.inverse();
  for (std::size_t i = 0; i < p.scenario.objects.size(); ++i) {
    const twin::ObjectModel model = twin::MakeObjectModel(p.scenario.objects[i]);
    const Eigen::AlignedBox3d bounds = humansim::CollisionBounds(model, Eigen::Isometry3d::Identity());
    planner::Box box;
    box.T_base_box = T_base_world * p.scenario.objects[i].T_world_object * Eigen::Translation3d(bounds.center());
    box.size_m = bounds.sizes();
    p.world->SetObject(static_cast<int>(i), box);
    if (p.scenario.replan.goal && p.scenario.objects[i].name == p.scenario.replan.goal->target) {
      p.world->SetTarget(static_cast<int>(i));
    }
  }
  if (p.scenario.replan.human_arm) {
    twin::SimWorld sim(p.scenario.physics);
    humansim::HumanHandConfig config;
    config.p_world_shoulder_m = p.scenario.replan.human_arm->p_world_shoulder_m;
    const humansim::HumanHand hand(sim, config, app::HandAt(*p.scenario.replan.human_arm, human_time_s));
    std::vector<planner::Capsule> capsules;
    for (const humansim::WorldCapsule& c : hand.CapsulesInWorld()) {
      capsules.push_back({T_base_world * c.p0_m, T_base_world * c.p1_m, c.radius_m});
    }
    p.world->SetHumanCapsules(capsules);
  }
  // (goal script) -> problems: from the initial pose to the first goal, then from each goal's
  // IK solution to the next distinct goal
  Eigen::VectorXd start = Eigen::Map<const Eigen::VectorXd>(p.scenario.robot.q_initial.data(), 7);
  const app::GoalScript& script = *p.scenario.replan.goal;
  std::vector<Eigen::Isometry3d> distinct;
  std::vector<bool> contact;
  for (const app::GoalWaypoint& w : script.waypoints) {
    const Eigen::Isometry3d T = T_base_world * w.T_world_goal;
    if (!distinct.empty() && distinct.back().isApprox(T, 1e-9)) continue;
    distinct.push_back(T);
    contact.push_back(w.target_contact);
  }
  for (std::size_t i = 0; i < distinct.size(); ++i) {
    const planner::TargetContact c = contact[i] ? planner::TargetContact::kBetweenFingers : planner::TargetContact::kForbidden;
    p.starts.push_back(start);
    p.goals.push_back(distinct[i]);
    p.contacts.push_back(c);
    const std::vector<planner::IkSolution> next = Panda().SolveIk(distinct[i], std::span(&start, 1));
    for (const planner::IkSolution& s : next) {
      if (p.world->IsValid(s.q, c)) {
        start = s.q;
        break;
      }
    }
  }
  return p;
}

void ReplanBenchmark(benchmark::State& state, const std::string& name, double human_time_s) {
  planner::SilenceOmplInfo();
  ReplanProblems p = LoadProblems(name, human_time_s);
  planner::ReplannerConfig config = app::MakeGoalWrapperConfig(p.scenario).replanner;
  planner::Replanner replanner(*p.world, config);
  std::vector<double> times;
  int failures = 0, searched = 0, no_ik = 0, no_path = 0;
  std::size_t i = 0;
  for (auto _ : state) {
    const planner::PlanResult r = replanner.PlanToPose(p.starts[i], p.goals[i], p.contacts[i]);
    times.push_back(r.total_time_s);
    failures += r.status != planner::PlanStatus::kSolved;
    no_ik += r.status == planner::PlanStatus::kNoIkSolution;
    no_path += r.status == planner::PlanStatus::kNoPath;
    searched += !r.direct;
    i = (i + 1) % p.goals.size();
  }
  std::sort(times.begin(), times.end());
  state.counters["median_ms"] = 1e3 * times[times.size() / 2];
  state.counters["p95_ms"] = 1e3 * times[std::min(times.size() - 1, times.size() * 95 / 100)];
  state.counters["max_ms"] = 1e3 * times.back();
  state.counters["failures"] = failures;
  state.counters["no_ik"] = no_ik;
  state.counters["no_path"] = no_path;
  state.counters["searched_share"] = static_cast<double>(searched) / static_cast<double>(times.size());
  state.counters["problems"] = static_cast<double>(p.goals.size());
}

void BM_Replan_HumanCrossing(benchmark::State& state) { ReplanBenchmark(state, "replan_human_crossing", 0.45); }
void BM_Replan_GoalBehindObstacle(benchmark::State& state) { ReplanBenchmark(state, "replan_goal_behind_obstacle", 0.0); }
void BM_Replan_JointLimits(benchmark::State& state) { ReplanBenchmark(state, "replan_joint_limits", 0.0); }
void BM_Replan_Shelf(benchmark::State& state) { ReplanBenchmark(state, "replan_shelf", 0.0); }
BENCHMARK(BM_Replan_HumanCrossing)->Unit(benchmark::kMillisecond)->Iterations(200);
BENCHMARK(BM_Replan_GoalBehindObstacle)->Unit(benchmark::kMillisecond)->Iterations(200);
BENCHMARK(BM_Replan_JointLimits)->Unit(benchmark::kMillisecond)->Iterations(200);
BENCHMARK(BM_Replan_Shelf)->Unit(benchmark::kMillisecond)->Iterations(200);

// A servo tick in the handover scene (rollout, clearance, resolved rates, checks), the goal
// drifting slowly in free space so no tick replans.
void BM_GoalWrapperTick_NoReplan(benchmark::State& state) {
  planner::SilenceOmplInfo();
  planner::CollisionWorld world(Panda());
  AddHandoverScene(&world);
  planner::GoalWrapper wrapper(world);
  const Eigen::Isometry3d start = Panda().ForwardKinematics(Ready());
  core::JointState measured;
  measured.q = Ready();
  measured.qd = Eigen::VectorXd::Zero(7);
  int tick = 0;
  for (auto _ : state) {
    Eigen::Isometry3d goal = start;
    const double t = 0.01 * (tick++ % 600);
    goal.translation() += Eigen::Vector3d(0.05 * std::sin(t), 0.12 * std::sin(0.7 * t), -0.05 * (1 - std::cos(t)));
    const planner::TickResult r = wrapper.Tick(goal, measured, 0.01);
    measured.q = r.q_target;
  }
  state.counters["replans"] = wrapper.num_replans();
}
BENCHMARK(BM_GoalWrapperTick_NoReplan)->Unit(benchmark::kMicrosecond);

}  // namespace

BENCHMARK_MAIN();
