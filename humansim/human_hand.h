#pragma once

/// @file
/// A kinematic human hand and arm in the twin's Bullet world, built from capsules, that can
/// hold an object in a grip.
///
/// Hand frame (T_world_hand): origin at the centre of the palm, x from the wrist towards the
/// finger tips, z out of the palm (the palmar side, where a held object sits), y = z × x. In a
/// right hand the thumb is on the -y side; a left hand is the exact mirror image through the
/// hand's x-z plane (thumb on +y).
///
/// Every capsule is a Bullet kinematic rigid body (CF_KINEMATIC_OBJECT, DISABLE_DEACTIVATION) in
/// collision group kGroupHuman, colliding with the robot and objects. Each move sets the bodies'
/// motion states, so Bullet derives their velocities over the next step and the robot and
/// objects feel a moving hand. The capsules are registered as skin-coloured VisualInstances, so
/// the cameras see them.

#include <Eigen/Geometry>
#include <array>
#include <memory>
#include <vector>

#include "twin/object_model.h"
#include "twin/shape.h"
#include "twin/sim_world.h"

class btCollisionShape;
class btDefaultMotionState;
class btRigidBody;
class btTypedConstraint;
class btGeneric6DofSpring2Constraint;

namespace vfas::humansim {

enum class Handedness { kRight, kLeft };

/// "right" or "left".
const char* HandednessName(Handedness handedness);

/// A capsule in the world frame: the segment p0–p1 swept by a sphere of radius_m (for the
/// planner's collision world).
struct WorldCapsule {
  Eigen::Vector3d p0_m = Eigen::Vector3d::Zero();
  Eigen::Vector3d p1_m = Eigen::Vector3d::Zero();
  double radius_m = 0.0;
};

/// Digits of the hand, in the order FingerPosture stores them.
enum Finger : int { kThumb = 0, kIndex = 1, kMiddle = 2, kRing = 3, kLittle = 4 };
inline constexpr int kNumFingers = 5;
/// Capsule segments (phalanges) per digit; the thumb's first is its metacarpal.
inline constexpr int kSegmentsPerFinger = 3;

/// Joint flexions of the five digits. Each digit is a chain of three capsules; joint j bends
/// segment j (and all after it) towards the palmar side (hand +z) by flexion_rad[f][j] relative
/// to the segment before it (j = 0: relative to the digit's rest direction in the palm).
struct FingerPosture {
  std::array<std::array<double, kSegmentsPerFinger>, kNumFingers> flexion_rad{};

  /// A relaxed open hand: slightly bent fingers.
  static FingerPosture Relaxed();
  /// (1 - s) a + s b, joint by joint.
  static FingerPosture Interpolate(const FingerPosture& a, const FingerPosture& b, double s);
};

/// The hand, the arm and how they look. Defaults: an adult.
struct HumanHandConfig {
  Handedness handedness = Handedness::kRight;
  /// Uniform scale of the hand (1: palm 9 cm long × 8 cm wide × 2.5 cm thick, hand 18.5 cm from
  /// the heel of the palm to the tip of the middle finger, finger radii 8–10.5 mm), in [0.5, 2].
  double hand_scale = 1.0;
  /// The shoulder joint, world frame, m: where the upper arm starts.
  Eigen::Vector3d p_world_shoulder_m = Eigen::Vector3d::Zero();
  double upper_arm_length_m = 0.30;   ///< shoulder to elbow, m, > 0
  double forearm_length_m = 0.27;     ///< elbow to wrist, m, > 0
  double upper_arm_radius_m = 0.045;  ///< m, > 0
  double forearm_radius_m = 0.03;     ///< m, > 0
  /// The elbow swivels (about the shoulder–wrist line) to point this way as far as it can,
  /// world frame (normalised; need not be perpendicular to the arm). Default: elbow down.
  Eigen::Vector3d elbow_direction_world = -Eigen::Vector3d::UnitZ();
  twin::Rgba skin_color = {0.87f, 0.67f, 0.54f, 1.0f};
  double friction = 1.0;  ///< of the skin, Bullet friction coefficient
  /// The grip's give: a held object is tied to the hand by a linear spring (its rotation is
  /// held rigidly), as a person's hand and arm yield when the robot's fingers press the object
  /// off-centre (arm endpoint stiffness is of the order of several hundred N/m). Infinity: a
  /// rigid grip. The Franka Hand's fingers are coupled, so on a rigidly held object that sits
  /// a few millimetres off the gripper's centre only one finger ever touches. N/m, > 0.
  double grip_stiffness_npm = 1000.0;
  /// Damping of that spring, N·s/m, >= 0 (about critical for a 0.2 kg object at 1000 N/m).
  double grip_damping_nspm = 30.0;
};

/// How an object sits in the hand.
struct Grip {
  /// Pose of the object's frame in the hand frame.
  Eigen::Isometry3d T_hand_object = Eigen::Isometry3d::Identity();
  /// The fingers wrapped around it.
  FingerPosture posture;
};

/// Bounds of an object's collision parts in a frame F, given the object's pose T_F_object:
/// tight for boxes, spheres, cylinders, capsules and meshes (all vertices). Throws
/// std::invalid_argument naming the object when it has no collision parts.
Eigen::AlignedBox3d CollisionBounds(const twin::ObjectModel& object, const Eigen::Isometry3d& T_F_object);

/// Computes a grip for `object` held with the orientation R_hand_object: the object's collision
/// bounds rest on the palm (`clearance_m` above its surface), centred across it, their end
/// towards the wrist at most 2 cm past the heel of the palm; then each digit takes the joint
/// angles (on a 0.05 rad grid within its joint ranges) with the most total flexion that keep it
/// `clearance_m` clear of the bounds and its joints not past their middle along the palm normal,
/// so the half of the object facing +z (away from the palm, towards the robot) stays free to
/// grasp. Throws std::invalid_argument on a non-rotation, a negative or
/// non-finite clearance, or a bad hand configuration (see HumanHand).
Grip ComputeGrip(const HumanHandConfig& hand, const twin::ObjectModel& object,
                 const Eigen::Matrix3d& R_hand_object, double clearance_m = 0.0015);

/// The capsules of a hand (palm and digits, not the arm) in the hand frame, for a posture.
std::vector<WorldCapsule> HandCapsulesInHandFrame(const HumanHandConfig& hand, const FingerPosture& posture);

/// The wrist point (where the forearm ends) in the hand frame, m.
Eigen::Vector3d WristInHandFrame(const HumanHandConfig& hand);

namespace internal {
/// A capsule of the hand placed in the hand frame (defined in human_hand.cc).
struct CapsulePart;
}  // namespace internal

/// A kinematic hand and arm in a SimWorld. Destroy it before the world; its destructor removes
/// its bodies and their visuals from the world.
class HumanHand final {
 public:
  /// Adds the hand's bodies and visuals to `world`, at rest at T_world_hand with the relaxed
  /// posture. Throws std::invalid_argument, printing the offending value, on a non-finite pose
  /// or shoulder, a hand_scale outside [0.5, 2], non-positive arm lengths or radii, a zero
  /// elbow direction or a negative friction.
  HumanHand(twin::SimWorld& world, const HumanHandConfig& config, const Eigen::Isometry3d& T_world_hand);
  ~HumanHand();
  HumanHand(const HumanHand&) = delete;
  HumanHand& operator=(const HumanHand&) = delete;

  /// Moves the hand (and arm) to T_world_hand for the coming physics step: Bullet gives each
  /// body the velocity that covers the move in one step. Keeps the finger posture.
  void SetPose(const Eigen::Isometry3d& T_world_hand);
  /// The same, with a new finger posture (the digits' bodies move with it).
  void SetPose(const Eigen::Isometry3d& T_world_hand, const FingerPosture& posture);
  /// Places the hand at T_world_hand at rest (no velocity), keeping the posture; a held object
  /// is placed with it.
  void Teleport(const Eigen::Isometry3d& T_world_hand);

  /// Takes `object` into `grip`: places it at T_world_hand · grip.T_hand_object at rest, sets
  /// the posture, ties it to the palm with a Bullet constraint (a btGeneric6DofSpring2Constraint
  /// with rotation locked and translation on the grip spring, or a btFixedConstraint for a rigid
  /// grip: HumanHandConfig::grip_stiffness_npm) and stops collisions between it
  /// and the human's bodies while held. The object must outlive the grip. Throws
  /// std::logic_error when the hand holds something already, std::invalid_argument on a
  /// non-finite grip.
  void Grasp(twin::SimObject& object, const Grip& grip);
  /// What the hand and an object it lets go of do afterwards (Release).
  enum class AfterRelease {
    /// Collide again: at once every body of the hand clear of the object, and each body that
    /// overlaps it (a grip's posture only approximates the object's surface) once that body
    /// has come apart from it (checked at every SetPose or Teleport), so that the solver does
    /// not throw the object out of the opening hand to resolve an overlap the grip made.
    kCollideOnceApart,
    /// Never collide again, until the hand lets go once more: HandoverSim's release takes the
    /// hand out of the object's collision filter, so a withdrawing hand (kinematic, unyielding,
    /// where a person's is soft and feels the object) cannot shove it out of the robot's fingers.
    kPassThrough,
  };
  /// Lets go: removes the constraint; the object and the hand then collide again or not as
  /// `after` says. The object must outlive the bodies' ignoring it. Does nothing when the
  /// hand holds nothing.
  void Release(AfterRelease after = AfterRelease::kCollideOnceApart);
  bool is_holding() const { return held_ != nullptr; }
  /// Bodies of the hand that still ignore the object last released (see Release).
  int num_bodies_ignoring_released() const { return static_cast<int>(ignoring_released_.size()); }
  /// The held object, or nullptr.
  twin::SimObject* held_object() const { return held_; }

  const HumanHandConfig& config() const { return config_; }
  const Eigen::Isometry3d& T_world_hand() const { return T_world_hand_; }
  const FingerPosture& posture() const { return posture_; }
  const Eigen::Vector3d& p_world_shoulder() const { return config_.p_world_shoulder_m; }
  const Eigen::Vector3d& p_world_elbow() const { return p_world_elbow_; }
  /// The wrist point the arm reaches for (WristInHandFrame() in the world), m.
  Eigen::Vector3d p_world_wrist() const;
  /// How far the wrist is beyond the arm's reach, m (0 when the arm reaches it). An arm that
  /// cannot reach points at the wrist, stretched; one too bent for the wrist folds at its limit.
  double arm_overreach_m() const { return overreach_m_; }

  /// Every collision object of the human: palm, the digits' segments (thumb to little finger,
  /// base to tip), forearm, upper arm.
  const std::vector<const btCollisionObject*>& collision_objects() const { return collision_objects_; }
  /// The palm's body (the one the grip constraint holds).
  const btCollisionObject* palm_collider() const;
  /// All capsules (palm, digits, forearm, upper arm) at the current pose, world frame.
  std::vector<WorldCapsule> CapsulesInWorld() const;

 private:
  struct Body;
  void CheckPose(const Eigen::Isometry3d& T_world_hand) const;
  // (hand pose, posture) -> body poses; `teleport` also zeroes the bodies' velocities
  void Place(bool teleport);
  void IgnoreHeld();  // the held object and the hand's bodies stop colliding
  // re-enables collisions with the released object for the bodies apart from it (all: `all`);
  // only with `all` after AfterRelease::kPassThrough
  void CollideWithReleased(bool all);
  // the compliant grip's rest point, shifted so that the held object's weight does not sag it
  // (the person carries the weight; the spring is what yields to the robot)
  void UpdateGripRest();

  twin::SimWorld& world_;
  HumanHandConfig config_;
  Eigen::Isometry3d T_world_hand_;
  FingerPosture posture_;
  Eigen::Vector3d p_world_elbow_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d p_world_arm_end_ = Eigen::Vector3d::Zero();  // where the forearm ends
  double overreach_m_ = 0.0;
  std::vector<internal::CapsulePart> palm_parts_;   // hand frame
  std::vector<internal::CapsulePart> digit_parts_;  // hand frame, at the current posture
  std::vector<std::unique_ptr<btCollisionShape>> shapes_;
  std::vector<std::unique_ptr<Body>> bodies_;  // palm, 15 digit segments, forearm, upper arm
  std::vector<const btCollisionObject*> collision_objects_;
  twin::SimObject* held_ = nullptr;
  twin::SimObject* released_ = nullptr;      // the object let go of while bodies still ignore it
  std::vector<btRigidBody*> ignoring_released_;  // those bodies
  bool collide_with_released_ = true;            // AfterRelease::kCollideOnceApart
  Eigen::Isometry3d T_hand_object_ = Eigen::Isometry3d::Identity();  // of the held object
  std::unique_ptr<btTypedConstraint> grip_constraint_;
  btGeneric6DofSpring2Constraint* grip_spring_ = nullptr;  // grip_constraint_ when compliant
};

}  // namespace vfas::humansim
