#pragma once

/// @file
/// Grasp labels from physics, ACRONYM-style, in the twin's own Bullet physics.
///
/// Each grasp is labelled in a fresh world without gravity (the object's weight, when asked
/// for, is a load of step 5) that holds only a free object and the Franka Hand
/// (assets/panda/panda_hand.urdf: the hand, its two fingers and the wrist camera of panda.urdf,
/// as a fixed-base multibody whose base frame is the world frame):
///
///  1. place: the object so that the hand's TCP (panda_hand_tcp) is at the grasp pose, the
///     fingers fully open (80 mm);
///  2. reject: when the open hand already intersects the object (any hand collider, the camera
///     included, deeper than collision_tolerance_m into it) the grasp is kCollision and nothing
///     is simulated: the hand could not have got there;
///  3. pre-close: the fingers are moved in (a teleport, no dynamics) to preclose_clearance_m
///     short of where the first of them would touch the object when swept along its closing
///     direction, which skips the empty part of the stroke;
///  4. close: SimGripper::Grasp(grasp_speed_mps, grasp_force_n), the twin's force-limited grasp,
///     stepped until the gripper reports it has stopped, or for close_timeout_s (an object
///     squeezed in free fall can keep the fingers jittering above the stall speed); kMissed
///     unless both fingers then touch the object (within contact_distance_m) at an opening of
///     at least 1 mm;
///  5. shake: the hand "moves" while the object is held, expressed in the hand's frame as the
///     inertial loads a held object feels: six phases of one period T = shake_period_s each,
///     linear accelerations a(t) = A cos(2π t / T), A = shake_linear_mps2, along the grasp's z
///     (approach, the pull-out direction), x and y, then angular accelerations
///     α(t) = B cos(2π t / T), B = shake_angular_radps2, about the grasp's x, y and z through the
///     TCP (each phase starts and ends at rest where it began). Per step the object gets the
///     force −m a − m α × r (r: TCP to centre of mass) and the torque −I α (centrifugal and
///     Coriolis terms of the small angular speeds are neglected). With the defaults (A = 20 m/s²,
///     B = 80 rad/s², T = 0.1 s) a linear phase moves the hand 2AT²/(4π²) = 1.0 cm and back, an
///     angular phase turns it 2.3° and back; peak loads are 2 g along each axis, and 8 m/s²
///     (0.8 g) on a centre of mass 10 cm from the TCP when turning;
///     From the end of the close the object also carries its weight (gravity_mps2 along its own
///     −z as placed, i.e. upright, the way a lifted or handed-over object hangs), under the shake
///     and then held still for settle_s and hang_s;
///  6. judge: after each phase, the settle and the hang, both fingers must still touch the
///     object (within contact_distance_m) and the object must not have moved more than
///     max_slip_m in the hand since the close: else kSlipped (at the first phase that failed:
///     0..5 the shake, 6 the settle, 7 the hang); kSuccess when neither happened.
///
/// Labels are deterministic: a fresh world per grasp, so a label depends only on the object, the
/// grasp and the configuration, never on which grasps were labelled before or on which thread.

#include <cstdint>
#include <limits>
#include <memory>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Geometry>

#include "twin/object_model.h"

namespace vfas::twin {

/// What physics said about one grasp.
enum class GraspOutcome : std::uint8_t {
  kSuccess = 0,    ///< held through the whole shake
  kSlipped = 1,    ///< closed on the object, lost a finger contact while shaken
  kMissed = 2,     ///< the fingers closed without holding the object between them
  kCollision = 3,  ///< rejected: the open hand already intersects the object
};

/// "success", "slipped", "missed", "collision".
std::string_view to_string(GraspOutcome outcome);

/// Parameters of the labeller. Physics defaults: the twin's (PhysicsConfig: 1 kHz, 30 solver
/// iterations); gripper defaults: the grasp state machine's force (core GraspStateMachineConfig
/// grasp_force_n, 40 N) and its static-mode speed (0.1 m/s; handovers close at 0.2: the close
/// starts 3 mm from the object, so the speed only sets how hard the pads land).
struct GraspLabelerConfig {
  std::string hand_urdf_path;            ///< empty: the shipped assets/panda/panda_hand.urdf
  double time_step_s = 0.001;            ///< physics step, s
  int solver_iterations = 30;
  double collision_tolerance_m = 0.0005; ///< open hand this deep into the object: kCollision, m
  double preclose_clearance_m = 0.003;   ///< fingers pre-closed to this short of contact, m
  double grasp_speed_mps = 0.1;          ///< SimGripper::Grasp speed, m/s (≤ 0.2)
  double grasp_force_n = 40.0;           ///< SimGripper::Grasp force, N (≤ 70)
  double close_timeout_s = 0.3;          ///< the close is judged after at most this, s
  double shake_linear_mps2 = 20.0;       ///< A, m/s²
  double shake_angular_radps2 = 80.0;    ///< B, rad/s²
  double shake_period_s = 0.1;           ///< T of every shake phase, s
  double settle_s = 0.05;                ///< held still after the last phase, s
  double contact_distance_m = 0.001;     ///< a finger within this of the object touches it, m
  /// The object's weight from the close on, m/s², towards its own −z as placed: the way an
  /// upright object hangs once lifted or let go by a person (0: weightless, what the shipped
  /// weights were trained on; `vfas dataset --label-gravity 9.81`). The shake's loads add to it.
  double gravity_mps2 = 0.0;
  double hang_s = 0.0;  ///< held still (under gravity_mps2) after the settle, s
  /// The object moved this far in the hand (its origin in the TCP frame, from the end of the
  /// close) by the end of any phase: kSlipped, m (+infinity: only a lost finger contact
  /// counts). Bullet's friction creeps under a sustained load: a mustard bottle pinched on its
  /// shoulder slides down the taper with both fingers still touching it, and falls out of the
  /// twin's gripper half a second after a person lets go (tests/twin/grasp_labeler_test.cc).
  double max_slip_m = std::numeric_limits<double>::infinity();

  /// Throws std::invalid_argument naming the offending field and value.
  void Validate() const;
};

/// The label of one grasp.
struct GraspLabel {
  GraspOutcome outcome = GraspOutcome::kCollision;
  bool success() const { return outcome == GraspOutcome::kSuccess; }
  double preclosed_width_m = 0.0;  ///< finger opening the close started from, m
  double closed_width_m = 0.0;     ///< finger opening when the close stopped, m (0 if not closed)
  int shake_phase_lost = -1;       ///< kSlipped: the phase that failed (0..5 shake, 6 settle, 7 hang)
  double simulated_s = 0.0;        ///< physics time simulated for this label, s
};

/// Labels grasps on one object.
class GraspLabeler final {
 public:
  /// Loads the hand once to check it. Throws std::invalid_argument when `config` is invalid or
  /// the object has no collision parts or no positive mass, std::runtime_error when the hand
  /// URDF cannot be read.
  GraspLabeler(ObjectModel object, const GraspLabelerConfig& config = {});

  /// Labels the grasp `T_object_grasp` (the TCP frame in the object frame, core/grasp_types.h).
  /// Thread-safe (const; every call builds its own world). Throws std::invalid_argument when the
  /// pose is not finite.
  GraspLabel Label(const Eigen::Isometry3d& T_object_grasp) const;

  /// Label() of every grasp, on `jobs` threads (each its own worlds); element i is grasp i's
  /// label, identical for any `jobs`. @pre jobs >= 1
  std::vector<GraspLabel> LabelAll(std::span<const Eigen::Isometry3d> T_object_grasps, int jobs) const;

  const ObjectModel& object() const { return object_; }
  const GraspLabelerConfig& config() const { return config_; }
  /// The hand URDF actually loaded.
  const std::string& hand_urdf_path() const { return hand_urdf_path_; }

 private:
  ObjectModel object_;
  GraspLabelerConfig config_;
  std::string hand_urdf_path_;
};

class SimObject;
class SimRobot;
class SimWorld;

/// Step 2 of the labelling alone, for screening many candidates fast: one world holding the
/// open hand and the object, the object moved to each queried grasp (contact queries keep no
/// state, so answers do not depend on earlier queries). Not thread-safe: one per thread.
class HandCollisionChecker final {
 public:
  /// Builds the world for `labeler`'s object, hand and collision tolerance.
  explicit HandCollisionChecker(const GraspLabeler& labeler);
  ~HandCollisionChecker();
  HandCollisionChecker(const HandCollisionChecker&) = delete;
  HandCollisionChecker& operator=(const HandCollisionChecker&) = delete;

  /// How deep (m, >= 0) the open hand at `T_object_grasp` is in the object; 0 when clear.
  double Penetration(const Eigen::Isometry3d& T_object_grasp);
  /// Whether Label() would reject the grasp as kCollision.
  bool InCollision(const Eigen::Isometry3d& T_object_grasp) {
    return Penetration(T_object_grasp) > tolerance_m_;
  }

 private:
  double tolerance_m_;
  std::unique_ptr<SimWorld> world_;
  std::unique_ptr<SimRobot> hand_;
  SimObject* object_ = nullptr;
  Eigen::Isometry3d T_world_tcp_ = Eigen::Isometry3d::Identity();
};

/// The shipped hand-only URDF, assets/panda/panda_hand.urdf.
std::string DefaultHandUrdfPath();

}  // namespace vfas::twin
