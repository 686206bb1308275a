#include "app/joint_script.h"

#include <algorithm>
#include <stdexcept>
#include <string>

namespace vfas::app {

namespace {

Eigen::VectorXd ToVector(const std::vector<double>& q) {
  return Eigen::Map<const Eigen::VectorXd>(q.data(), static_cast<Eigen::Index>(q.size()));
}

// Minimum-jerk time scaling: 0 -> 1 with zero velocity and acceleration at both ends.
double MinimumJerk(double tau) {
  tau = std::clamp(tau, 0.0, 1.0);
  return tau * tau * tau * (10.0 + tau * (-15.0 + 6.0 * tau));
}

}  // namespace

Eigen::VectorXd SampleTrajectory(const JointTrajectory& trajectory, double t_s) {
  const auto& w = trajectory.waypoints;
  if (w.empty()) throw std::invalid_argument("SampleTrajectory: the trajectory has no waypoints");
  if (t_s <= w.front().time_s) return ToVector(w.front().q);
  if (t_s >= w.back().time_s) return ToVector(w.back().q);
  const auto after = std::upper_bound(w.begin(), w.end(), t_s,
                                      [](double t, const JointWaypoint& p) { return t < p.time_s; });
  const JointWaypoint& b = *after;
  const JointWaypoint& a = *(after - 1);
  const double s = MinimumJerk((t_s - a.time_s) / (b.time_s - a.time_s));
  return ToVector(a.q) + s * (ToVector(b.q) - ToVector(a.q));
}

JointScriptPlayer::JointScriptPlayer(twin::SimWorld& world, JointTrajectory trajectory,
                                     core::RobotPort& robot, core::GripperPort& gripper)
    : world_(world), trajectory_(std::move(trajectory)), robot_(robot), gripper_(gripper) {
  for (std::size_t i = 0; i < trajectory_.waypoints.size(); ++i) {
    const auto n = trajectory_.waypoints[i].q.size();
    if (static_cast<int>(n) != robot.num_joints()) {
      throw std::invalid_argument("trajectory waypoint " + std::to_string(i) + " has " +
                                  std::to_string(n) + " joint positions, the robot has " +
                                  std::to_string(robot.num_joints()) + " joints");
    }
  }
  world_.AddListener(this);
}

JointScriptPlayer::~JointScriptPlayer() { world_.RemoveListener(this); }

void JointScriptPlayer::BeforeStep(double t_s, double /*dt_s*/) {
  if (trajectory_.waypoints.empty()) return;
  robot_.CommandJointPositions(SampleTrajectory(trajectory_, t_s));
  auto& w = trajectory_.waypoints;
  while (next_gripper_waypoint_ < w.size() && w[next_gripper_waypoint_].time_s <= t_s) {
    if (const auto width = w[next_gripper_waypoint_].gripper_width_m) {
      gripper_.Move(*width, 0.1);
    }
    ++next_gripper_waypoint_;
  }
}

}  // namespace vfas::app
