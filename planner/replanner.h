#pragma once

/// @file
/// Joint-space replanning with OMPL: RRTConnect from the current configuration to
/// collision-free IK solutions of a Cartesian goal (sampled as OMPL goal states), then
/// shortcut within a bounded time. The paths are straight segments in joint space between
/// waypoints, every one checked with CollisionWorld::IsMotionValid.
///
/// The OMPL pitfalls of FACTS.md §5 are handled here: only EXACT_SOLUTION counts as solved;
/// the planner is cleared and gets a fresh problem definition for every solve; termination is
/// our own condition (wall time or iteration count, evaluated in the planning thread, never
/// solve(t)); the simplifier runs its individual steps under our time bound (never
/// simplify(..., atLeastOnce)); RRTConnect's goal is a GoalStates of IK solutions, which it can
/// sample. The random sampler and the simplifier are seeded from the configuration, so a run
/// bounded by iterations is reproducible.

#include <cstdint>
#include <memory>
#include <span>
#include <string_view>
#include <vector>

#include <Eigen/Geometry>

#include "planner/collision_world.h"
#include "planner/kinematics.h"

namespace vfas::planner {

/// Budgets and search settings of one replan.
struct ReplannerConfig {
  /// Wall-time budget of a whole replan (IK, RRTConnect, shortcutting), s, > 0.
  double max_time_s = 0.02;
  /// Of that, this much is reserved for shortcutting (the search gets the rest), s, >= 0.
  double shortcut_time_s = 0.003;
  /// RRTConnect iterations at most; 0: bounded by time only. Tests use this for reproducible
  /// runs (with a generous max_time_s).
  int max_iterations = 0;
  /// Shortcutting rounds (vertex reduction + shortcuts) at most, >= 0.
  int shortcut_rounds = 4;
  /// RRTConnect's step, rad in the joint space's Euclidean metric; 0: OMPL's default.
  double range_rad = 1.0;
  /// IK goals: options of Kinematics::SolveIk (the current configuration is the first seed;
  /// only collision-free solutions count).
  IkOptions ik = {.num_random_seeds = 16, .max_iterations = 40, .max_solutions = 3};
  /// When the goal itself (back-off 0) has no collision-free solution from ik's seeds, this many
  /// further random seeds are tried before backing off (hard goals: a shelf, a tight pose), >= 0.
  int ik_retry_random_seeds = 48;
  /// When no IK solution of the goal is collision-free, goals backed off this far along the
  /// goal's −z (the approach axis) are tried in turn, m; the first must be 0.
  std::vector<double> goal_backoffs_m = {0.0, 0.02, 0.05, 0.10};
  std::uint64_t seed = 0;  ///< of the sampler and the simplifier; each solve advances it

  /// Throws std::invalid_argument naming every field out of range.
  void Validate() const;
};

/// How a replan ended.
enum class PlanStatus {
  kSolved,         ///< an exact, collision-free path
  kInvalidStart,   ///< the start configuration is in collision (with margin)
  kNoIkSolution,   ///< no collision-free IK solution at any back-off
  kNoPath,         ///< IK goals exist, but no exact solution within the budget
};

/// "solved", "invalid_start", "no_ik_solution", "no_path".
std::string_view to_string(PlanStatus status);

/// What a replan returns.
struct PlanResult {
  PlanStatus status = PlanStatus::kNoPath;
  /// Waypoints from the start (first) to the goal configuration (last), rad; straight
  /// joint-space motions between consecutive ones. Empty unless solved.
  std::vector<Eigen::VectorXd> path;
  double goal_backoff_m = 0.0;  ///< the back-off whose IK solutions were used
  int num_goal_states = 0;      ///< collision-free IK solutions given to RRTConnect
  bool direct = false;          ///< the straight motion to a goal state was free: no search ran
  double ik_time_s = 0.0;
  double search_time_s = 0.0;
  double shortcut_time_s = 0.0;
  double total_time_s = 0.0;
};

/// The replanner. Holds OMPL's space, planner and simplifier, built once. Uses `world` as it
/// is at each call (obstacles may change between calls). One thread at a time.
class Replanner final {
 public:
  /// `world` (and its kinematics) must outlive the replanner. Throws std::invalid_argument on
  /// a bad configuration.
  Replanner(const CollisionWorld& world, const ReplannerConfig& config = {});
  ~Replanner();
  Replanner(const Replanner&) = delete;
  Replanner& operator=(const Replanner&) = delete;

  const ReplannerConfig& config() const { return config_; }

  /// Plans from `q_start` to a collision-free IK solution of T_base_goal (the tool frame's
  /// goal), or of the first back-off of it that has one. Throws std::invalid_argument on a
  /// wrong-size or non-finite start or a non-rigid goal.
  PlanResult PlanToPose(const Eigen::VectorXd& q_start, const Eigen::Isometry3d& T_base_goal,
                        TargetContact contact = TargetContact::kForbidden);

  /// Plans from `q_start` to any of `goals` (those in collision are dropped). Throws as
  /// PlanToPose, and on a goal of the wrong size.
  PlanResult PlanToConfigurations(const Eigen::VectorXd& q_start, std::span<const Eigen::VectorXd> goals,
                                  TargetContact contact = TargetContact::kForbidden);

 private:
  struct Ompl;
  PlanResult Search(const Eigen::VectorXd& q_start, std::span<const Eigen::VectorXd> goals,
                    TargetContact contact, double time_left_s, PlanResult result);

  const CollisionWorld& world_;
  ReplannerConfig config_;
  std::uint64_t solve_count_ = 0;
  std::unique_ptr<Ompl> ompl_;
};

/// Process-wide: turns OMPL's info messages (RRTConnect reports every solve) off, keeping its
/// warnings and errors. For programs (the CLI, benchmarks, tests), not called by the library.
void SilenceOmplInfo();

}  // namespace vfas::planner
