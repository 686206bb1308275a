#pragma once

/// @file
/// A robot arm with a parallel gripper in the twin: a URDF loaded with urdfdom into a Bullet
/// btMultiBody (reduced coordinates, fixed base), joint-level PD control within the joint's
/// position, velocity, acceleration and effort limits, and a force-limited gripper.

#include <memory>
#include <string>
#include <unordered_map>
#include <vector>

#include <Eigen/Geometry>

#include "core/robot_ports.h"
#include "twin/sim_world.h"
#include "twin/twin_config.h"

class btMultiBody;
class btMultiBodyGearConstraint;
class btMultiBodyJointMotor;
class btMultiBodyJointLimitConstraint;
class btMultiBodyLinkCollider;

namespace vfas::twin {

/// Limits of one movable joint (SI units: rad or m, per second...).
struct JointLimits {
  double lower = 0.0;
  double upper = 0.0;
  double velocity = 0.0;
  double acceleration = 0.0;
  double effort = 0.0;  ///< N·m or N
};

class SimRobot;

/// The robot's gripper as a core::GripperPort.
class SimGripper final : public core::GripperPort {
 public:
  void Move(double width_m, double speed_mps) override;
  /// Closes at `speed_mps` (the fingers' relative speed) pushing with at most `force_n`; once
  /// both fingers are blocked by something other than the robot it presses with exactly
  /// `force_n` (each pad's normal force on a held object), as a Franka Hand's grasp does.
  void Grasp(double speed_mps, double force_n) override;
  core::GripperState ReadState() const override;

  /// Width limits, m.
  double max_width_m() const;
  static constexpr double kMaxForceN = 70.0;
  static constexpr double kMaxSpeedMps = 0.2;

 private:
  friend class SimRobot;
  explicit SimGripper(SimRobot* robot) : robot_(robot) {}
  enum class Mode { kMove, kGrasp };
  SimRobot* robot_;
  Mode mode_ = Mode::kMove;
  double target_width_m_ = 0.08;
  double speed_mps_ = 0.1;
  double force_n_ = 0.0;
  double stalled_s_ = 0.0;  // how long the fingers have been stopped while grasping
  double filtered_speed_mps_ = 0.0;  // sum of the fingers' speeds, low-passed
  // the grasp has stopped on something once: from then on it holds while the fingers touch,
  // moving or not (an object turning in the fingers), as a Franka Hand's is_grasped stays true
  // while the width is within the grasp command's epsilon band
  bool latched_ = false;
  // both fingers are blocked (SimRobot::FingersBlocked, updated every step while grasping):
  // they press with force_n_ instead of closing at speed_mps_
  bool squeezing_ = false;
};

/// The arm + gripper in the twin. Implements core::RobotPort for the arm joints.
class SimRobot final : public core::RobotPort, public PhysicsListener {
 public:
  /// Loads `config.urdf_path` (empty: the shipped Panda) into `world` at config.T_world_base.
  /// Throws std::runtime_error naming the file when the URDF cannot be read or parsed, and
  /// std::invalid_argument when the configuration does not fit it (wrong q_initial size, a
  /// finger joint that does not exist, q_initial outside the limits, ...).
  SimRobot(SimWorld& world, const RobotConfig& config);
  ~SimRobot() override;
  SimRobot(const SimRobot&) = delete;
  SimRobot& operator=(const SimRobot&) = delete;

  // core::RobotPort
  int num_joints() const override { return static_cast<int>(arm_.size()); }
  core::JointState ReadState() const override;
  void CommandJointPositions(const Eigen::VectorXd& q_target) override;
  void CommandJointVelocities(const Eigen::VectorXd& qd_target) override;

  SimGripper& gripper() { return gripper_; }
  const SimGripper& gripper() const { return gripper_; }

  /// Teleports the arm to `q` and the fingers to `gripper_width_m`, at rest, holding there.
  void ResetState(const Eigen::VectorXd& q, double gripper_width_m);

  /// Pose of any URDF link (including massless frames such as the TCP or the camera's
  /// optical frame) in the world, at the current state. Throws std::invalid_argument naming
  /// the link when the URDF has none of that name.
  Eigen::Isometry3d T_world_link(const std::string& link) const;
  /// The same in the robot's base frame.
  Eigen::Isometry3d T_base_link(const std::string& link) const;
  const Eigen::Isometry3d& T_world_base() const { return T_world_base_; }
  bool HasLink(const std::string& link) const { return frames_.count(link) > 0; }

  const std::vector<std::string>& arm_joint_names() const { return arm_names_; }
  std::vector<JointLimits> arm_limits() const;
  /// Joint positions of the arm, rad.
  Eigen::VectorXd q() const;

  /// The collision objects of the robot (one per link with collision geometry).
  const std::vector<const btCollisionObject*>& colliders() const { return colliders_; }
  /// The finger colliders (left, right).
  const btCollisionObject* finger_collider(int i) const { return finger_colliders_[i]; }
  /// The link a collider belongs to.
  const std::string& LinkOfCollider(const btCollisionObject* collider) const;

  // PhysicsListener
  void BeforeStep(double t_s, double dt_s) override;
  void AfterStep(double t_s) override;

 private:
  friend class SimGripper;
  struct Joint;
  struct Frame {
    int body = -1;  // Bullet link index, -1 = base
    Eigen::Isometry3d T_body_frame = Eigen::Isometry3d::Identity();  // frame in the body's COM frame
  };

  void Load(const RobotConfig& config);
  void UpdateKinematics() const;
  Eigen::Isometry3d T_world_body(int body) const;
  void SetFingerTargets(double width_m);
  /// Distance between the fingers (the sum of their joint positions), m.
  double FingerWidth() const;
  /// Whether finger `finger` (0 or 1) touches a body that is not part of the robot.
  bool FingerTouchesSomethingElse(int finger) const;
  /// Both fingers touch something other than the robot and neither moves faster than the
  /// grasp's closing speed: the grasp presses instead of closing.
  bool FingersBlocked() const;

  SimWorld& world_;
  Eigen::Isometry3d T_world_base_;
  btMultiBody* multibody_ = nullptr;  // owned through multibody_owner_
  std::unique_ptr<btMultiBody> multibody_owner_;
  std::vector<std::unique_ptr<Joint>> joints_;  // every movable joint
  std::vector<std::unique_ptr<btMultiBodyGearConstraint>> gears_;  // URDF mimic couplings
  std::vector<Joint*> arm_;
  std::vector<Joint*> fingers_;
  std::vector<std::string> arm_names_;
  std::unordered_map<std::string, Frame> frames_;
  // link (COM) poses, index body + 1, recomputed when a step or reset made them stale
  mutable std::vector<Eigen::Isometry3d> T_world_bodies_;
  mutable bool kinematics_stale_ = true;
  std::vector<std::unique_ptr<btMultiBodyLinkCollider>> collider_owners_;
  std::vector<const btCollisionObject*> colliders_;
  std::unordered_map<const btCollisionObject*, std::string> collider_links_;
  const btCollisionObject* finger_colliders_[2] = {nullptr, nullptr};
  SimGripper gripper_{this};
};

}  // namespace vfas::twin
