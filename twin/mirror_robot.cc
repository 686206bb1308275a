#include "twin/mirror_robot.h"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

namespace vfas::twin {

void MirrorConfig::Validate() const {
  if (!(std::isfinite(limit_tolerance) && limit_tolerance >= 0.0)) {
    throw std::invalid_argument("MirrorConfig: limit_tolerance must be finite and >= 0, got " +
                                std::to_string(limit_tolerance));
  }
}

MirrorRobot::MirrorRobot(SimWorld& world, SimRobot& robot, const MirrorConfig& config)
    : world_(world), robot_(robot), config_(config) {
  config_.Validate();
  gripper_width_m_ = robot_.gripper().ReadState().width_m;
  world_.AddListener(this);
}

MirrorRobot::~MirrorRobot() { world_.RemoveListener(this); }

void MirrorRobot::Follow(const core::JointState& measured, std::optional<double> gripper_width_m) {
  const int n = robot_.num_joints();
  if (measured.q.size() != n) {
    throw std::invalid_argument("MirrorRobot: measured " + std::to_string(measured.q.size()) +
                                " joint positions, the twin's robot has " + std::to_string(n));
  }
  const std::vector<JointLimits> limits = robot_.arm_limits();
  const std::vector<std::string>& names = robot_.arm_joint_names();
  Eigen::VectorXd q = measured.q;
  int clamped = 0;
  for (int i = 0; i < n; ++i) {
    const JointLimits& l = limits[static_cast<std::size_t>(i)];
    if (!std::isfinite(q[i]) || q[i] < l.lower - config_.limit_tolerance || q[i] > l.upper + config_.limit_tolerance) {
      std::ostringstream s;
      s << "MirrorRobot: joint '" << names[static_cast<std::size_t>(i)] << "' measured at " << q[i]
        << " rad, outside its limits [" << l.lower << ", " << l.upper << "] by more than "
        << config_.limit_tolerance;
      throw std::invalid_argument(s.str());
    }
    const double inside = std::clamp(q[i], l.lower, l.upper);
    if (inside != q[i]) ++clamped;
    q[i] = inside;
  }
  double width = gripper_width_m_;
  if (gripper_width_m) {
    const double max_width = robot_.gripper().max_width_m();
    if (!std::isfinite(*gripper_width_m) || *gripper_width_m < -config_.limit_tolerance ||
        *gripper_width_m > max_width + config_.limit_tolerance) {
      std::ostringstream s;
      s << "MirrorRobot: gripper width " << *gripper_width_m << " m is outside [0, " << max_width << "]";
      throw std::invalid_argument(s.str());
    }
    width = std::clamp(*gripper_width_m, 0.0, max_width);
  }
  robot_.ResetState(q, width);
  measured_ = measured;
  q_applied_ = q;
  gripper_width_m_ = width;
  clamped_ = clamped;
}

void MirrorRobot::Follow(const core::RobotPort& robot, const core::GripperPort* gripper) {
  std::optional<double> width;
  if (gripper) width = gripper->ReadState().width_m;
  Follow(robot.ReadState(), width);
}

void MirrorRobot::BeforeStep(double /*t_s*/, double /*dt_s*/) {}

void MirrorRobot::AfterStep(double /*t_s*/) {
  if (q_applied_.size() > 0) robot_.ResetState(q_applied_, gripper_width_m_);
}

}  // namespace vfas::twin
