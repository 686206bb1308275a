#pragma once

/// @file
/// Kinematics of a serial arm read from its URDF with kdl_parser (orocos-kdl): forward
/// kinematics of the tool frame and of every link of the chain, the geometric Jacobian, and
/// multi-seed inverse kinematics within the joint limits that ranks its solutions by their
/// distance from the limits.
///
/// Every pose is in the chain's base frame (for the Panda panda_link0, the twin's "base"), in
/// metres and radians. The tool frame of the Panda is panda_hand_tcp (core/grasp_types.h:
/// z approach, y closing).

#include <cstdint>
#include <functional>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include <Eigen/Geometry>

namespace vfas::planner {

/// Most movable joints a chain may have (fixed-size buffers in the hot paths).
inline constexpr int kMaxJoints = 16;

/// A joint vector on the stack (no heap allocation), at most kMaxJoints long.
using JointVector = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, kMaxJoints, 1>;
/// A 6 × n Jacobian on the stack: rows (v_x, v_y, v_z, ω_x, ω_y, ω_z).
using Jacobian = Eigen::Matrix<double, 6, Eigen::Dynamic, 0, 6, kMaxJoints>;

/// Limits of the chain's movable joints, one entry per joint (rad, rad/s, rad/s²; metres for
/// prismatic joints).
struct JointLimits {
  Eigen::VectorXd lower;
  Eigen::VectorXd upper;
  Eigen::VectorXd velocity;
  Eigen::VectorXd acceleration;
};

/// Which chain to read and what the URDF does not say.
struct KinematicsConfig {
  std::string urdf_path;                  ///< empty: the shipped assets/panda/panda.urdf
  std::string base_link = "panda_link0";  ///< the chain's root: every pose is in its frame
  std::string tip_link = "panda_hand_tcp";  ///< the tool frame
  /// Joint acceleration limits, rad/s², one per movable joint (URDF has none); default:
  /// FACTS.md §3 for the Panda.
  std::vector<double> acceleration_limits = {15.0, 7.5, 10.0, 12.5, 15.0, 20.0, 20.0};
};

/// How inverse kinematics searches.
struct IkOptions {
  /// Random seeds (uniform within the limits) tried after the given seeds and the mid-range
  /// configuration.
  int num_random_seeds = 12;
  int max_iterations = 60;                 ///< Levenberg–Marquardt iterations per seed
  double position_tolerance_m = 1e-7;      ///< converged below this position error
  double rotation_tolerance_rad = 1e-6;    ///< and below this rotation error
  /// Stop once this many distinct solutions are found (solutions closer than 1e-3 rad in
  /// every joint count as one).
  int max_solutions = 4;
  std::uint64_t seed = 0;  ///< of the random seeds
};

/// One inverse-kinematics solution.
struct IkSolution {
  Eigen::VectorXd q;         ///< joint positions within the limits
  double limit_score = 0.0;  ///< Kinematics::LimitScore(q): 1 at mid-range, 0 at a limit
};

/// Forward and inverse kinematics of the chain base_link → tip_link of a URDF.
///
/// Immutable after construction; every method is const and allocation-free on its hot paths
/// (the IK's result vector aside), so one instance may be shared by several users and threads.
class Kinematics final {
 public:
  /// Reads the URDF with kdl_parser. Throws std::runtime_error naming the file when it cannot
  /// be read or parsed, std::invalid_argument when a link is missing, the chain has no or more
  /// than kMaxJoints movable joints, a joint has no limits, or the acceleration limits do not
  /// match the joints (count, positive and finite).
  explicit Kinematics(const KinematicsConfig& config = {});
  ~Kinematics();
  Kinematics(const Kinematics&) = delete;
  Kinematics& operator=(const Kinematics&) = delete;

  int num_joints() const { return static_cast<int>(joint_names_.size()); }
  const std::vector<std::string>& joint_names() const { return joint_names_; }
  /// The chain's links, base first, tip last (fixed frames included): the index of a link in
  /// LinkPoses().
  const std::vector<std::string>& link_names() const { return link_names_; }
  /// Index of `link` in link_names(); throws std::invalid_argument naming it when absent.
  int LinkIndex(const std::string& link) const;
  /// For each movable joint, the index in link_names() of the link it moves (its child link,
  /// whose frame origin lies on the joint's axis).
  const std::vector<int>& joint_child_links() const { return joint_child_links_; }
  const JointLimits& limits() const { return limits_; }
  /// Centre of the joint ranges, rad.
  const Eigen::VectorXd& mid_range() const { return mid_range_; }

  /// T_base_tip at `q`. Throws std::invalid_argument on a wrong size or a non-finite value.
  Eigen::Isometry3d ForwardKinematics(const Eigen::Ref<const Eigen::VectorXd>& q) const;
  /// T_base_link for every link of link_names() at `q`, into `T_base_links` (resized; its
  /// capacity is reused). Throws as ForwardKinematics.
  void LinkPoses(const Eigen::Ref<const Eigen::VectorXd>& q,
                 std::vector<Eigen::Isometry3d>* T_base_links) const;
  /// T_base_link of one link at `q`. Throws as ForwardKinematics and LinkIndex.
  Eigen::Isometry3d T_base_link(const Eigen::Ref<const Eigen::VectorXd>& q,
                                const std::string& link) const;

  /// Geometric Jacobian of the tip at `q`, base frame: rows (linear velocity of the tip's
  /// origin, m/s; angular velocity, rad/s) per unit joint velocity. Throws as
  /// ForwardKinematics.
  Jacobian CalcJacobian(const Eigen::Ref<const Eigen::VectorXd>& q) const;
  /// The same, with the tip pose at `q` into `T_base_tip` (one pass).
  Jacobian CalcJacobian(const Eigen::Ref<const Eigen::VectorXd>& q,
                        Eigen::Isometry3d* T_base_tip) const;

  /// Inverse kinematics of T_base_tip: Levenberg–Marquardt from each of `seeds` (in order),
  /// then from the mid-range configuration, then from options.num_random_seeds random ones,
  /// projected onto the joint limits at every step. Returns the distinct solutions found
  /// (possibly none) that `accept` (when given) accepts, e.g. collision-free ones, best first:
  /// highest LimitScore; rejected ones do not count towards options.max_solutions. Throws
  /// std::invalid_argument on a non-finite or non-rigid pose, a seed of the wrong size or
  /// non-finite, or bad options.
  std::vector<IkSolution> SolveIk(const Eigen::Isometry3d& T_base_tip,
                                  std::span<const Eigen::VectorXd> seeds,
                                  const IkOptions& options = {},
                                  const std::function<bool(const Eigen::VectorXd&)>& accept = {}) const;

  /// Local inverse kinematics: Levenberg–Marquardt from `*q` alone (no other seeds), projected
  /// onto the joint limits at every step, in place. True when it converged within the options'
  /// tolerances and iterations (num_random_seeds and max_solutions are not used); `*q` is the
  /// last iterate either way. The solution on the branch `*q` is on, the one a servo from
  /// there would reach, in microseconds. Throws as SolveIk.
  bool SolveIkFrom(const Eigen::Isometry3d& T_base_tip, const IkOptions& options, Eigen::VectorXd* q) const;

  /// How far `q` is from the joint limits: the smallest over the joints of the distance to
  /// the nearer limit divided by half the range (1 at mid-range, 0 at a limit).
  double LimitScore(const Eigen::Ref<const Eigen::VectorXd>& q) const;

  /// Throws std::invalid_argument naming `what` unless `q` has num_joints() finite entries.
  void CheckJoints(const Eigen::Ref<const Eigen::VectorXd>& q, const char* what) const;

 private:
  struct Chain;
  // Levenberg–Marquardt from q (in place); true when converged.
  bool Refine(const Eigen::Isometry3d& T_base_tip, const IkOptions& options, JointVector* q) const;

  std::unique_ptr<Chain> chain_;
  std::vector<std::string> joint_names_;
  std::vector<std::string> link_names_;
  std::vector<int> joint_child_links_;
  JointLimits limits_;
  Eigen::VectorXd mid_range_;
};

/// Position and rotation error from `T_from` to `T_to` in the base frame: (p_to − p_from,
/// the rotation vector of R_to R_fromᵀ), m and rad.
Eigen::Matrix<double, 6, 1> PoseError(const Eigen::Isometry3d& T_from, const Eigen::Isometry3d& T_to);

/// Throws std::invalid_argument naming `what` unless `T` is finite with an orthonormal,
/// right-handed rotation (within 1e-6) and a last row (0, 0, 0, 1).
void CheckRigid(const Eigen::Isometry3d& T, const char* what);

}  // namespace vfas::planner
