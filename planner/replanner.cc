#include "planner/replanner.h"

#include <chrono>
#include <cmath>
#include <sstream>
#include <stdexcept>

#include <ompl/base/MotionValidator.h>
#include <ompl/base/PlannerTerminationCondition.h>
#include <ompl/base/ProblemDefinition.h>
#include <ompl/base/SpaceInformation.h>
#include <ompl/base/StateValidityChecker.h>
#include <ompl/base/goals/GoalStates.h>
#include <ompl/base/spaces/RealVectorStateSpace.h>
#include <ompl/base/terminationconditions/IterationTerminationCondition.h>
#include <ompl/geometric/PathGeometric.h>
#include <ompl/geometric/PathSimplifier.h>
#include <ompl/geometric/planners/rrt/RRTConnect.h>
#include <ompl/util/Console.h>

namespace vfas::planner {

namespace ob = ompl::base;
namespace og = ompl::geometric;

namespace {

using Clock = std::chrono::steady_clock;

double SecondsSince(Clock::time_point start) {
  return std::chrono::duration<double>(Clock::now() - start).count();
}

Eigen::Map<const Eigen::VectorXd> View(const ob::State* state, int n) {
  return {state->as<ob::RealVectorStateSpace::StateType>()->values, n};
}

// Which target-contact mode the checks of the running solve use (set per solve).
struct SolveContext {
  TargetContact contact = TargetContact::kForbidden;
};

class ValidityChecker final : public ob::StateValidityChecker {
 public:
  ValidityChecker(const ob::SpaceInformationPtr& si, const CollisionWorld& world, const SolveContext& context)
      : ob::StateValidityChecker(si), world_(world), context_(context),
        n_(static_cast<int>(si->getStateDimension())) {}
  bool isValid(const ob::State* state) const override {
    return world_.IsValid(View(state, n_), context_.contact);
  }

 private:
  const CollisionWorld& world_;
  const SolveContext& context_;
  int n_;
};

// Straight joint-space motions checked at the world's swept-distance resolution.
class SweptMotionValidator final : public ob::MotionValidator {
 public:
  SweptMotionValidator(const ob::SpaceInformationPtr& si, const CollisionWorld& world, const SolveContext& context)
      : ob::MotionValidator(si), world_(world), context_(context),
        n_(static_cast<int>(si->getStateDimension())) {}

  bool checkMotion(const ob::State* s1, const ob::State* s2) const override {
    const bool ok = world_.IsMotionValid(View(s1, n_), View(s2, n_), context_.contact);
    ok ? ++valid_ : ++invalid_;
    return ok;
  }

  bool checkMotion(const ob::State* s1, const ob::State* s2,
                   std::pair<ob::State*, double>& last_valid) const override {
    const auto q1 = View(s1, n_);
    const auto q2 = View(s2, n_);
    const int intervals = world_.MotionSteps(q1, q2) - 1;
    JointVector q(n_);
    for (int i = 1; i <= intervals; ++i) {
      const double t = static_cast<double>(i) / intervals;
      q = q1 + t * (q2 - q1);
      if (!world_.IsValid(q, context_.contact)) {
        last_valid.second = static_cast<double>(i - 1) / intervals;
        if (last_valid.first) si_->getStateSpace()->interpolate(s1, s2, last_valid.second, last_valid.first);
        ++invalid_;
        return false;
      }
    }
    ++valid_;
    return true;
  }

 private:
  const CollisionWorld& world_;
  const SolveContext& context_;
  int n_;
};

// OMPL's uniform sampler with a local seed (OMPL seeds its samplers from a process-wide seed).
class SeededSampler final : public ob::RealVectorStateSampler {
 public:
  SeededSampler(const ob::StateSpace* space, std::uint_fast32_t seed) : ob::RealVectorStateSampler(space) {
    rng_.setLocalSeed(seed);
  }
};

// OMPL's simplifier with a local seed.
class SeededSimplifier final : public og::PathSimplifier {
 public:
  SeededSimplifier(const ob::SpaceInformationPtr& si, std::uint_fast32_t seed) : og::PathSimplifier(si) {
    rng_.setLocalSeed(seed);
  }
};

std::uint_fast32_t Seed32(std::uint64_t seed) {
  return static_cast<std::uint_fast32_t>((seed ^ (seed >> 32)) & 0xffffffffu);
}

}  // namespace

void ReplannerConfig::Validate() const {
  std::ostringstream bad;
  if (!(std::isfinite(max_time_s) && max_time_s > 0.0)) bad << " max_time_s " << max_time_s << " (> 0);";
  if (!(std::isfinite(shortcut_time_s) && shortcut_time_s >= 0.0)) bad << " shortcut_time_s " << shortcut_time_s << " (>= 0);";
  if (max_iterations < 0) bad << " max_iterations " << max_iterations << " (>= 0);";
  if (shortcut_rounds < 0) bad << " shortcut_rounds " << shortcut_rounds << " (>= 0);";
  if (!(std::isfinite(range_rad) && range_rad >= 0.0)) bad << " range_rad " << range_rad << " (>= 0);";
  if (goal_backoffs_m.empty() || goal_backoffs_m.front() != 0.0) bad << " goal_backoffs_m must start with 0;";
  if (ik_retry_random_seeds < 0) bad << " ik_retry_random_seeds " << ik_retry_random_seeds << " (>= 0);";
  for (double b : goal_backoffs_m) {
    if (!(std::isfinite(b) && b >= 0.0)) bad << " goal_backoffs_m entry " << b << " (>= 0);";
  }
  if (!bad.str().empty()) throw std::invalid_argument("ReplannerConfig:" + bad.str());
}

void SilenceOmplInfo() { ompl::msg::setLogLevel(ompl::msg::LOG_WARN); }

std::string_view to_string(PlanStatus status) {
  switch (status) {
    case PlanStatus::kSolved: return "solved";
    case PlanStatus::kInvalidStart: return "invalid_start";
    case PlanStatus::kNoIkSolution: return "no_ik_solution";
    case PlanStatus::kNoPath: return "no_path";
  }
  return "unknown";
}

struct Replanner::Ompl {
  SolveContext context;
  std::shared_ptr<ob::RealVectorStateSpace> space;
  ob::SpaceInformationPtr si;
  std::shared_ptr<og::RRTConnect> planner;
  std::uint64_t sampler_seed = 0;  // read by the sampler allocator at each solve
};

Replanner::Replanner(const CollisionWorld& world, const ReplannerConfig& config)
    : world_(world), config_(config), ompl_(std::make_unique<Ompl>()) {
  config_.Validate();
  const Kinematics& kinematics = world.kinematics();
  const int n = kinematics.num_joints();
  Ompl& o = *ompl_;
  o.space = std::make_shared<ob::RealVectorStateSpace>(n);
  ob::RealVectorBounds bounds(n);
  for (int j = 0; j < n; ++j) {
    bounds.setLow(j, kinematics.limits().lower[j]);
    bounds.setHigh(j, kinematics.limits().upper[j]);
  }
  o.space->setBounds(bounds);
  Ompl* raw = ompl_.get();
  o.space->setStateSamplerAllocator([raw](const ob::StateSpace* space) -> ob::StateSamplerPtr {
    return std::make_shared<SeededSampler>(space, Seed32(raw->sampler_seed));
  });
  o.si = std::make_shared<ob::SpaceInformation>(o.space);
  o.si->setStateValidityChecker(std::make_shared<ValidityChecker>(o.si, world, o.context));
  o.si->setMotionValidator(std::make_shared<SweptMotionValidator>(o.si, world, o.context));
  o.si->setup();
  o.planner = std::make_shared<og::RRTConnect>(o.si);
  if (config_.range_rad > 0.0) o.planner->setRange(config_.range_rad);
  o.planner->setup();
}

Replanner::~Replanner() = default;

PlanResult Replanner::PlanToPose(const Eigen::VectorXd& q_start, const Eigen::Isometry3d& T_base_goal,
                                 TargetContact contact) {
  const auto start = Clock::now();
  const Kinematics& kinematics = world_.kinematics();
  kinematics.CheckJoints(q_start, "Replanner::PlanToPose: q_start");
  CheckRigid(T_base_goal, "Replanner::PlanToPose: T_base_goal");
  PlanResult result;
  if (!world_.IsValid(q_start, contact)) {
    result.status = PlanStatus::kInvalidStart;
    result.total_time_s = SecondsSince(start);
    return result;
  }
  // (goal pose) -> collision-free IK solutions, at the first back-off that has any
  std::vector<Eigen::VectorXd> goals;
  const Eigen::VectorXd seeds[] = {q_start};
  IkOptions ik = config_.ik;
  for (double backoff : config_.goal_backoffs_m) {
    Eigen::Isometry3d T = T_base_goal;
    T.translation() -= backoff * T_base_goal.linear().col(2);
    ik.seed = config_.ik.seed + solve_count_;
    const auto free = [&](const Eigen::VectorXd& q) { return world_.IsValid(q, contact); };
    for (IkSolution& s : kinematics.SolveIk(T, seeds, ik, free)) goals.push_back(std::move(s.q));
    if (goals.empty() && backoff == 0.0 && config_.ik_retry_random_seeds > 0 && SecondsSince(start) < config_.max_time_s) {
      // a hard goal: more random seeds before giving up on the pose itself
      IkOptions retry = ik;
      retry.num_random_seeds = config_.ik_retry_random_seeds;
      retry.seed = ik.seed ^ 0x9e3779b97f4a7c15ULL;
      for (IkSolution& s : kinematics.SolveIk(T, seeds, retry, free)) goals.push_back(std::move(s.q));
    }
    if (!goals.empty()) {
      result.goal_backoff_m = backoff;
      break;
    }
    if (SecondsSince(start) > config_.max_time_s) break;
  }
  result.ik_time_s = SecondsSince(start);
  if (goals.empty()) {
    ++solve_count_;
    result.status = PlanStatus::kNoIkSolution;
    result.total_time_s = result.ik_time_s;
    return result;
  }
  result = Search(q_start, goals, contact, config_.max_time_s - result.ik_time_s, result);
  result.total_time_s = SecondsSince(start);
  return result;
}

PlanResult Replanner::PlanToConfigurations(const Eigen::VectorXd& q_start, std::span<const Eigen::VectorXd> goals,
                                           TargetContact contact) {
  const auto start = Clock::now();
  const Kinematics& kinematics = world_.kinematics();
  kinematics.CheckJoints(q_start, "Replanner::PlanToConfigurations: q_start");
  for (const Eigen::VectorXd& g : goals) kinematics.CheckJoints(g, "Replanner::PlanToConfigurations: goal");
  PlanResult result;
  if (!world_.IsValid(q_start, contact)) {
    result.status = PlanStatus::kInvalidStart;
    result.total_time_s = SecondsSince(start);
    return result;
  }
  std::vector<Eigen::VectorXd> valid;
  for (const Eigen::VectorXd& g : goals) {
    if (world_.IsValid(g, contact)) valid.push_back(g);
  }
  if (valid.empty()) {
    result.status = PlanStatus::kNoIkSolution;
    result.total_time_s = SecondsSince(start);
    return result;
  }
  result = Search(q_start, valid, contact, config_.max_time_s - SecondsSince(start), result);
  result.total_time_s = SecondsSince(start);
  return result;
}

PlanResult Replanner::Search(const Eigen::VectorXd& q_start, std::span<const Eigen::VectorXd> goals,
                             TargetContact contact, double time_left_s, PlanResult result) {
  const auto start = Clock::now();
  Ompl& o = *ompl_;
  const int n = static_cast<int>(q_start.size());
  o.context.contact = contact;
  o.sampler_seed = config_.seed + solve_count_;
  const std::uint64_t simplifier_seed = config_.seed + 0x9E3779B97F4A7C15ull * (solve_count_ + 1);
  ++solve_count_;
  result.num_goal_states = static_cast<int>(goals.size());
  result.status = PlanStatus::kNoPath;

  // a straight motion to a goal state needs no search
  for (const Eigen::VectorXd& g : goals) {
    if (world_.IsMotionValid(q_start, g, contact)) {
      result.path = {q_start, g};
      result.direct = true;
      result.status = PlanStatus::kSolved;
      result.search_time_s = SecondsSince(start);
      return result;
    }
  }
  if (time_left_s <= 0.0) {
    result.search_time_s = SecondsSince(start);
    return result;
  }

  // (start, goal states) -> RRTConnect under our own termination condition
  auto to_state = [&](const Eigen::VectorXd& q, ob::ScopedState<ob::RealVectorStateSpace>* s) {
    for (int j = 0; j < n; ++j) (*s)[j] = q[j];
  };
  auto pdef = std::make_shared<ob::ProblemDefinition>(o.si);
  ob::ScopedState<ob::RealVectorStateSpace> state(o.space);
  to_state(q_start, &state);
  pdef->addStartState(state);
  auto goal_states = std::make_shared<ob::GoalStates>(o.si);
  for (const Eigen::VectorXd& g : goals) {
    to_state(g, &state);
    goal_states->addState(state);
  }
  pdef->setGoal(goal_states);
  o.planner->clear();
  o.planner->setProblemDefinition(pdef);
  const double search_budget_s = std::max(0.0, time_left_s - config_.shortcut_time_s);
  ob::PlannerTerminationCondition ptc = ob::timedPlannerTerminationCondition(search_budget_s);
  if (config_.max_iterations > 0) {
    ptc = ob::plannerOrTerminationCondition(
        ptc, ob::PlannerTerminationCondition(ob::IterationTerminationCondition(config_.max_iterations)));
  }
  const ob::PlannerStatus status = o.planner->solve(ptc);
  result.search_time_s = SecondsSince(start);
  if (status != ob::PlannerStatus::EXACT_SOLUTION) {
    o.planner->clear();
    return result;
  }
  og::PathGeometric path = *pdef->getSolutionPath()->as<og::PathGeometric>();
  o.planner->clear();

  // (path) -> shortcut, each OMPL step short, the whole under shortcut_time_s
  const auto shortcut_start = Clock::now();
  SeededSimplifier simplifier(o.si, Seed32(simplifier_seed));
  for (int round = 0; round < config_.shortcut_rounds; ++round) {
    if (SecondsSince(shortcut_start) >= config_.shortcut_time_s) break;
    const unsigned steps = static_cast<unsigned>(path.getStateCount()) + 2;
    const bool reduced = simplifier.reduceVertices(path, steps, steps);
    if (SecondsSince(shortcut_start) >= config_.shortcut_time_s) break;
    const bool shortened = simplifier.shortcutPath(path, steps, steps);
    if (!reduced && !shortened && path.getStateCount() <= 2) break;
  }
  simplifier.collapseCloseVertices(path, 0, 0);
  result.shortcut_time_s = SecondsSince(shortcut_start);

  result.path.clear();
  for (std::size_t i = 0; i < path.getStateCount(); ++i) result.path.emplace_back(View(path.getState(i), n));
  result.status = PlanStatus::kSolved;
  return result;
}

}  // namespace vfas::planner
