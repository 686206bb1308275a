#pragma once

/// @file
/// Simulated study participants: profiles of how a person hands an object to the robot, the
/// eight presets that mirror the paper's handover study (8 people × 4 objects × 3 tries), and
/// the function that turns (profile, object, seed) into a concrete hand, grip and script.

#include <Eigen/Geometry>
#include <cstdint>
#include <string>
#include <vector>

#include "humansim/hand_script.h"
#include "humansim/human_hand.h"
#include "twin/object_model.h"

namespace vfas::humansim {

/// Where the robot waits for the object.
struct HandoverSite {
  /// The robot's TCP while it waits, world frame; its z is the gripper's approach direction, and
  /// the paper's seed grasp sits 15 cm along it.
  Eigen::Isometry3d T_world_tcp = Eigen::Isometry3d::Identity();
  /// Horizontal direction from the gripper towards the person, world frame (its vertical part is
  /// dropped, then it is normalised; the person faces the other way).
  Eigen::Vector3d u_world_human = Eigen::Vector3d::UnitX();
};

/// How one person hands objects over. Every Range is drawn per episode from the episode's seed.
struct ParticipantProfile {
  std::string name;                            ///< e.g. "p1"
  Handedness handedness = Handedness::kRight;  ///< the hand that holds the object
  Range hand_scale = Range::Fixed(1.0);        ///< HumanHandConfig::hand_scale
  // timing
  Range reaction_s{0.3, 0.8};         ///< still at the start pose before the first approach, s
  Range approach_s{1.2, 1.8};         ///< duration of each approach to a presentation (speed), s
  double hesitate_probability = 0.2;  ///< chance an approach stops part way (hesitate), [0, 1]
  // where the object is presented
  Range reach_distance_m{0.13, 0.18};  ///< object centre in front of the TCP, along TCP z, m
  Range reach_height_m{-0.03, 0.03};   ///< its offset up (world z), m
  Range reach_lateral_m{-0.03, 0.03};  ///< its offset to the person's left, m
  Range shoulder_above_m{0.15, 0.30};  ///< shoulder height above the presented object's centre, m
  Range arm_extension{0.75, 0.88};     ///< shoulder–wrist distance at the first presentation over
                                       ///< the arm's length, (0, 1] (before the reach fit, see
                                       ///< MakeHandoverPlan)
  Range tilt_rad{0.0, 0.15};           ///< tilt of each presentation about a random horizontal axis, rad
  Range grip_roll_rad{-0.2, 0.2};      ///< turn of the object about the palm normal in the grip, rad
  // while waiting for the robot
  Range drift_radius_m{0.005, 0.015};  ///< wander: bound of each offset per axis, m
  Range drift_angle_rad{0.02, 0.06};   ///< wander: bound of each rotation component, rad
  double rotate_probability = 0.3;     ///< share of the waiting moves that turn the object, [0, 1]
  Range rotate_angle_rad{0.15, 0.4};   ///< size of each turn (random sign, random axis), rad
  Range patience_s{5.0, 8.0};          ///< waiting at one presentation before re-presenting, s
  int presentations = 3;               ///< presentations before giving up (then back to the start), >= 1
  Range tremor_rms_m{0.0008, 0.0012};  ///< TremorSpec::rms_m
};

/// The eight study participants, "p1" … "p8": different speeds, reach heights and distances,
/// handedness, restlessness and patience.
std::vector<ParticipantProfile> StudyParticipants();
/// The study participant of that name; throws std::invalid_argument listing the names otherwise.
ParticipantProfile StudyParticipant(const std::string& name);
/// The study's objects (paper: bowl, bottle, small box, mustard), catalogue names.
std::vector<std::string> StudyObjects();

/// Everything the simulated human needs for one episode.
struct HandoverPlan {
  std::string participant;  ///< the profile's name
  HumanHandConfig hand;     ///< handedness, hand size, shoulder, elbow direction
  Grip grip;                ///< how the object sits in the hand
  /// The motions, every range drawn to a fixed value (the drifts' per-move draws happen in
  /// ExpandHandScript); its pivot is the held object's centre.
  HandScript script;
  std::uint64_t script_seed = 0;  ///< the seed to expand `script` with

  /// ExpandHandScript(script, script_seed).
  HandTrajectory Trajectory() const { return ExpandHandScript(script, script_seed); }
};

/// Draws a concrete episode for `profile` handing over `object` at `site`: the grip (palm
/// behind the object, facing the gripper; flat objects, lower than 0.6 × their smaller width,
/// and every object when the gripper looks down at about 45° or more, rest upright on an
/// upturned palm; either way the object's narrower horizontal side lies across the gripper's
/// fingers, turned by the drawn grip roll), the presentation poses, the person's shoulder
/// (placed so the arm is extended by arm_extension at the first presentation), and a script of
/// `duration_s`: a pause, the approach, waiting with drift and turns, re-presenting when
/// patience runs out, and giving up after the last presentation. Where the drifts and turns of the expanded script
/// would stretch the arm beyond 95 % of its length, the shoulder is moved towards the hand. Throws
/// std::invalid_argument, naming the field, on an out-of-range profile value, a non-positive duration or a
/// vertical u_world_human.
HandoverPlan MakeHandoverPlan(const ParticipantProfile& profile, const twin::ObjectModel& object,
                              const HandoverSite& site, double duration_s, std::uint64_t seed);

}  // namespace vfas::humansim
