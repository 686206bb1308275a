#include "planner/kinematics.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <random>
#include <sstream>
#include <stdexcept>

#include <kdl/chain.hpp>
#include <kdl/frames.hpp>
#include <kdl/tree.hpp>
#include <kdl_parser/kdl_parser.hpp>
#include <urdf_model/model.h>
#include <urdf_parser/urdf_parser.h>

#ifndef VFAS_SOURCE_DIR
#error "VFAS_SOURCE_DIR (the project's source directory, a string literal) must be defined"
#endif

namespace vfas::planner {

struct Kinematics::Chain {
  KDL::Chain chain;
  // for each KDL segment: the index of its joint in q, or -1 for a fixed one
  std::vector<int> joint_of_segment;
};

namespace {

constexpr char kDefaultUrdfPath[] = VFAS_SOURCE_DIR "/assets/panda/panda.urdf";

Eigen::Isometry3d ToEigen(const KDL::Frame& f) {
  Eigen::Isometry3d T;
  Eigen::Matrix4d& m = T.matrix();
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) m(r, c) = f.M(r, c);
    m(r, 3) = f.p(r);
  }
  m.row(3) << 0.0, 0.0, 0.0, 1.0;
  return T;
}

Eigen::Vector3d ToEigen(const KDL::Vector& v) { return {v.x(), v.y(), v.z()}; }

std::string Describe(const Eigen::Ref<const Eigen::VectorXd>& v) {
  std::ostringstream s;
  s << "[" << v.transpose() << "]";
  return s.str();
}

}  // namespace

Eigen::Matrix<double, 6, 1> PoseError(const Eigen::Isometry3d& T_from, const Eigen::Isometry3d& T_to) {
  Eigen::Matrix<double, 6, 1> e;
  e.head<3>() = T_to.translation() - T_from.translation();
  const Eigen::AngleAxisd aa(T_to.linear() * T_from.linear().transpose());
  e.tail<3>() = aa.angle() * aa.axis();
  return e;
}

void CheckRigid(const Eigen::Isometry3d& T, const char* what) {
  const Eigen::Matrix4d& m = T.matrix();
  const Eigen::Matrix3d R = T.linear();
  const bool ok = m.allFinite() && (R * R.transpose() - Eigen::Matrix3d::Identity()).norm() < 1e-6 &&
                  std::abs(R.determinant() - 1.0) < 1e-6 &&
                  (m.row(3) - Eigen::RowVector4d(0, 0, 0, 1)).norm() == 0.0;
  if (!ok) {
    std::ostringstream s;
    s << what << " must be a finite rigid transform, got\n" << m;
    throw std::invalid_argument(s.str());
  }
}

Kinematics::Kinematics(const KinematicsConfig& config) : chain_(std::make_unique<Chain>()) {
  const std::string path = config.urdf_path.empty() ? kDefaultUrdfPath : config.urdf_path;
  if (!std::filesystem::is_regular_file(path)) {
    throw std::runtime_error("Kinematics: cannot read URDF '" + path + "'");
  }
  const urdf::ModelInterfaceSharedPtr model = urdf::parseURDFFile(path);
  if (!model) throw std::runtime_error("Kinematics: cannot parse URDF '" + path + "'");
  // KDL cannot give the root link an inertia (kdl_parser warns); kinematics needs none
  if (model->root_link_) model->root_link_->inertial.reset();
  KDL::Tree tree;
  if (!kdl_parser::treeFromUrdfModel(*model, tree)) {
    throw std::runtime_error("Kinematics: kdl_parser cannot build a tree from '" + path + "'");
  }
  for (const std::string* link : {&config.base_link, &config.tip_link}) {
    if (!model->getLink(*link)) {
      throw std::invalid_argument("Kinematics: '" + path + "' has no link '" + *link + "'");
    }
  }
  if (!tree.getChain(config.base_link, config.tip_link, chain_->chain)) {
    throw std::invalid_argument("Kinematics: no chain from '" + config.base_link + "' to '" +
                                config.tip_link + "' in '" + path + "'");
  }
  const KDL::Chain& chain = chain_->chain;
  const int n = static_cast<int>(chain.getNrOfJoints());
  if (n < 1 || n > kMaxJoints) {
    throw std::invalid_argument("Kinematics: the chain '" + config.base_link + "' -> '" +
                                config.tip_link + "' has " + std::to_string(n) +
                                " movable joints; 1 to " + std::to_string(kMaxJoints) + " are supported");
  }
  if (static_cast<int>(config.acceleration_limits.size()) != n) {
    throw std::invalid_argument("Kinematics: " + std::to_string(config.acceleration_limits.size()) +
                                " acceleration limits for " + std::to_string(n) + " joints");
  }
  limits_.lower.resize(n);
  limits_.upper.resize(n);
  limits_.velocity.resize(n);
  limits_.acceleration.resize(n);
  link_names_.push_back(config.base_link);
  for (unsigned i = 0; i < chain.getNrOfSegments(); ++i) {
    const KDL::Segment& segment = chain.getSegment(i);
    link_names_.push_back(segment.getName());
    if (segment.getJoint().getType() == KDL::Joint::Fixed) {
      chain_->joint_of_segment.push_back(-1);
      continue;
    }
    const int j = static_cast<int>(joint_names_.size());
    chain_->joint_of_segment.push_back(j);
    const std::string& name = segment.getJoint().getName();
    joint_names_.push_back(name);
    joint_child_links_.push_back(static_cast<int>(i) + 1);
    const urdf::JointConstSharedPtr joint = model->getJoint(name);
    if (!joint || !joint->limits || joint->type == urdf::Joint::CONTINUOUS ||
        !(joint->limits->lower < joint->limits->upper) || !(joint->limits->velocity > 0.0)) {
      throw std::invalid_argument("Kinematics: joint '" + name + "' of '" + path +
                                  "' needs position limits (lower < upper) and a positive velocity limit");
    }
    const double a = config.acceleration_limits[j];
    if (!(std::isfinite(a) && a > 0.0)) {
      throw std::invalid_argument("Kinematics: acceleration limit of '" + name +
                                  "' must be positive and finite, got " + std::to_string(a));
    }
    limits_.lower[j] = joint->limits->lower;
    limits_.upper[j] = joint->limits->upper;
    limits_.velocity[j] = joint->limits->velocity;
    limits_.acceleration[j] = a;
  }
  mid_range_ = 0.5 * (limits_.lower + limits_.upper);
}

Kinematics::~Kinematics() = default;

int Kinematics::LinkIndex(const std::string& link) const {
  const auto it = std::find(link_names_.begin(), link_names_.end(), link);
  if (it == link_names_.end()) {
    throw std::invalid_argument("Kinematics: the chain has no link '" + link + "'");
  }
  return static_cast<int>(it - link_names_.begin());
}

void Kinematics::CheckJoints(const Eigen::Ref<const Eigen::VectorXd>& q, const char* what) const {
  if (q.size() != num_joints() || !q.allFinite()) {
    throw std::invalid_argument(std::string(what) + " must have " + std::to_string(num_joints()) +
                                " finite joint positions, got " + std::to_string(q.size()) + ": " +
                                Describe(q));
  }
}

Eigen::Isometry3d Kinematics::ForwardKinematics(const Eigen::Ref<const Eigen::VectorXd>& q) const {
  CheckJoints(q, "Kinematics::ForwardKinematics: q");
  KDL::Frame f = KDL::Frame::Identity();
  const KDL::Chain& chain = chain_->chain;
  for (unsigned i = 0; i < chain.getNrOfSegments(); ++i) {
    const int j = chain_->joint_of_segment[i];
    f = f * chain.getSegment(i).pose(j < 0 ? 0.0 : q[j]);
  }
  return ToEigen(f);
}

void Kinematics::LinkPoses(const Eigen::Ref<const Eigen::VectorXd>& q,
                           std::vector<Eigen::Isometry3d>* T_base_links) const {
  CheckJoints(q, "Kinematics::LinkPoses: q");
  const KDL::Chain& chain = chain_->chain;
  T_base_links->resize(link_names_.size());
  (*T_base_links)[0] = Eigen::Isometry3d::Identity();
  KDL::Frame f = KDL::Frame::Identity();
  for (unsigned i = 0; i < chain.getNrOfSegments(); ++i) {
    const int j = chain_->joint_of_segment[i];
    f = f * chain.getSegment(i).pose(j < 0 ? 0.0 : q[j]);
    (*T_base_links)[i + 1] = ToEigen(f);
  }
}

Eigen::Isometry3d Kinematics::T_base_link(const Eigen::Ref<const Eigen::VectorXd>& q,
                                          const std::string& link) const {
  const int index = LinkIndex(link);
  CheckJoints(q, "Kinematics::T_base_link: q");
  KDL::Frame f = KDL::Frame::Identity();
  const KDL::Chain& chain = chain_->chain;
  for (int i = 0; i < index; ++i) {
    const int j = chain_->joint_of_segment[i];
    f = f * chain.getSegment(i).pose(j < 0 ? 0.0 : q[j]);
  }
  return ToEigen(f);
}

Jacobian Kinematics::CalcJacobian(const Eigen::Ref<const Eigen::VectorXd>& q) const {
  Eigen::Isometry3d T_base_tip;
  return CalcJacobian(q, &T_base_tip);
}

Jacobian Kinematics::CalcJacobian(const Eigen::Ref<const Eigen::VectorXd>& q,
                                  Eigen::Isometry3d* T_base_tip) const {
  CheckJoints(q, "Kinematics::CalcJacobian: q");
  const KDL::Chain& chain = chain_->chain;
  const int n = num_joints();
  // (q) -> joint axes and origins in the base frame, and the tip pose
  Eigen::Matrix<double, 3, Eigen::Dynamic, 0, 3, kMaxJoints> axes(3, n);
  Eigen::Matrix<double, 3, Eigen::Dynamic, 0, 3, kMaxJoints> origins(3, n);
  Eigen::Matrix<bool, Eigen::Dynamic, 1, 0, kMaxJoints, 1> revolute(n);
  KDL::Frame f = KDL::Frame::Identity();
  for (unsigned i = 0; i < chain.getNrOfSegments(); ++i) {
    const KDL::Segment& segment = chain.getSegment(i);
    const int j = chain_->joint_of_segment[i];
    if (j >= 0) {
      const KDL::Joint& joint = segment.getJoint();
      axes.col(j) = ToEigen(f.M * joint.JointAxis());
      origins.col(j) = ToEigen(f * joint.JointOrigin());
      const KDL::Joint::JointType type = joint.getType();
      revolute[j] = type == KDL::Joint::RotAxis || type == KDL::Joint::RotX ||
                    type == KDL::Joint::RotY || type == KDL::Joint::RotZ;
    }
    f = f * segment.pose(j < 0 ? 0.0 : q[j]);
  }
  *T_base_tip = ToEigen(f);
  const Eigen::Vector3d p_tip = T_base_tip->translation();
  // (axes, origins, tip) -> columns: revolute [z × (p − o); z], prismatic [z; 0]
  Jacobian J(6, n);
  for (int j = 0; j < n; ++j) {
    const Eigen::Vector3d z = axes.col(j);
    if (revolute[j]) {
      J.col(j).head<3>() = z.cross(p_tip - origins.col(j));
      J.col(j).tail<3>() = z;
    } else {
      J.col(j).head<3>() = z;
      J.col(j).tail<3>().setZero();
    }
  }
  return J;
}

double Kinematics::LimitScore(const Eigen::Ref<const Eigen::VectorXd>& q) const {
  CheckJoints(q, "Kinematics::LimitScore: q");
  double score = 1.0;
  for (int j = 0; j < num_joints(); ++j) {
    const double half = 0.5 * (limits_.upper[j] - limits_.lower[j]);
    const double to_limit = std::min(q[j] - limits_.lower[j], limits_.upper[j] - q[j]);
    score = std::min(score, std::max(0.0, to_limit / half));
  }
  return score;
}

bool Kinematics::Refine(const Eigen::Isometry3d& T_goal, const IkOptions& options, JointVector* q) const {
  const int n = num_joints();
  Eigen::Isometry3d T;
  Jacobian J = CalcJacobian(*q, &T);
  Eigen::Matrix<double, 6, 1> e = PoseError(T, T_goal);
  double cost = e.squaredNorm();
  double mu = 1e-4;  // Levenberg–Marquardt damping, squared
  for (int it = 0; it < options.max_iterations; ++it) {
    if (e.head<3>().norm() < options.position_tolerance_m &&
        e.tail<3>().norm() < options.rotation_tolerance_rad) {
      return true;
    }
    // (J, e) -> dq = Jᵀ (J Jᵀ + μ I)⁻¹ e, projected onto the limits
    const Eigen::Matrix<double, 6, 6> A = J * J.transpose() + mu * Eigen::Matrix<double, 6, 6>::Identity();
    const JointVector dq = J.transpose() * A.ldlt().solve(e);
    JointVector candidate = *q + dq;
    for (int j = 0; j < n; ++j) candidate[j] = std::clamp(candidate[j], limits_.lower[j], limits_.upper[j]);
    Eigen::Isometry3d T_candidate;
    const Jacobian J_candidate = CalcJacobian(candidate, &T_candidate);
    const Eigen::Matrix<double, 6, 1> e_candidate = PoseError(T_candidate, T_goal);
    const double cost_candidate = e_candidate.squaredNorm();
    if (cost_candidate < cost) {
      *q = candidate;
      J = J_candidate;
      e = e_candidate;
      cost = cost_candidate;
      mu = std::max(mu * 0.3, 1e-12);
    } else {
      mu *= 10.0;
      if (mu > 1e3) return false;  // stuck at a limit or a local minimum
    }
  }
  return e.head<3>().norm() < options.position_tolerance_m &&
         e.tail<3>().norm() < options.rotation_tolerance_rad;
}

bool Kinematics::SolveIkFrom(const Eigen::Isometry3d& T_base_tip, const IkOptions& options, Eigen::VectorXd* q) const {
  CheckRigid(T_base_tip, "Kinematics::SolveIkFrom: T_base_tip");
  CheckJoints(*q, "Kinematics::SolveIkFrom: q");
  if (options.max_iterations < 1 || !(options.position_tolerance_m > 0.0) || !(options.rotation_tolerance_rad > 0.0)) {
    throw std::invalid_argument(
        "Kinematics::SolveIkFrom: options need max_iterations >= 1 and positive tolerances, got " +
        std::to_string(options.max_iterations) + ", " + std::to_string(options.position_tolerance_m) + ", " +
        std::to_string(options.rotation_tolerance_rad));
  }
  JointVector v = *q;
  for (int j = 0; j < num_joints(); ++j) v[j] = std::clamp(v[j], limits_.lower[j], limits_.upper[j]);
  const bool converged = Refine(T_base_tip, options, &v);
  *q = v;
  return converged;
}

std::vector<IkSolution> Kinematics::SolveIk(const Eigen::Isometry3d& T_base_tip,
                                            std::span<const Eigen::VectorXd> seeds,
                                            const IkOptions& options,
                                            const std::function<bool(const Eigen::VectorXd&)>& accept) const {
  CheckRigid(T_base_tip, "Kinematics::SolveIk: T_base_tip");
  for (const Eigen::VectorXd& seed : seeds) CheckJoints(seed, "Kinematics::SolveIk: seed");
  if (options.num_random_seeds < 0 || options.max_iterations < 1 || options.max_solutions < 1 ||
      !(options.position_tolerance_m > 0.0) || !(options.rotation_tolerance_rad > 0.0)) {
    throw std::invalid_argument(
        "Kinematics::SolveIk: options need num_random_seeds >= 0, max_iterations >= 1, "
        "max_solutions >= 1 and positive tolerances, got " +
        std::to_string(options.num_random_seeds) + ", " + std::to_string(options.max_iterations) + ", " +
        std::to_string(options.max_solutions) + ", " + std::to_string(options.position_tolerance_m) +
        ", " + std::to_string(options.rotation_tolerance_rad));
  }
  const int n = num_joints();
  std::vector<IkSolution> solutions;
  std::mt19937_64 rng(options.seed);
  const int num_seeds = static_cast<int>(seeds.size()) + 1 + options.num_random_seeds;
  for (int s = 0; s < num_seeds && static_cast<int>(solutions.size()) < options.max_solutions; ++s) {
    // the seed: given ones, mid-range, then uniform random
    JointVector q(n);
    if (s < static_cast<int>(seeds.size())) {
      q = seeds[s];
      for (int j = 0; j < n; ++j) q[j] = std::clamp(q[j], limits_.lower[j], limits_.upper[j]);
    } else if (s == static_cast<int>(seeds.size())) {
      q = mid_range_;
    } else {
      for (int j = 0; j < n; ++j) {
        q[j] = std::uniform_real_distribution<double>(limits_.lower[j], limits_.upper[j])(rng);
      }
    }
    if (!Refine(T_base_tip, options, &q)) continue;
    const bool duplicate = std::any_of(solutions.begin(), solutions.end(), [&](const IkSolution& other) {
      return (other.q - Eigen::VectorXd(q)).cwiseAbs().maxCoeff() < 1e-3;
    });
    if (duplicate) continue;
    Eigen::VectorXd solution = q;
    if (accept && !accept(solution)) continue;
    solutions.push_back({std::move(solution), LimitScore(q)});
  }
  std::stable_sort(solutions.begin(), solutions.end(),
                   [](const IkSolution& a, const IkSolution& b) { return a.limit_score > b.limit_score; });
  return solutions;
}

}  // namespace vfas::planner
