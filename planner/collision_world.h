#pragma once

/// @file
/// The planner's collision world: the robot as capsules (FACTS.md §3) with a safety margin,
/// the static scene as boxes (table, shelf), movable objects (boxes or capsules, one of which
/// may be the grasp target), and the human's hand and arm as capsules replaced every tick.
/// Answers whether a configuration or a straight joint-space motion is collision-free with
/// margin, and how much clearance a configuration has.
///
/// Everything is in the robot's base frame (the Kinematics' base link), in metres.
///
/// How a query runs: forward kinematics places the robot's capsules; each robot capsule's
/// axis-aligned box (grown by radius and margin) is tested against each obstacle's box; only
/// the pairs that overlap go to a narrow phase: capsule–capsule (robot–human, robot–object,
/// self) in closed form (the distance between two segments), capsule–box by a separating-face
/// test and, when that cannot decide, FCL's GJK (libccd) on fcl::Capsule / fcl::Box shapes.
/// FCL is called on shapes with explicit transforms, never through CollisionObjects, so no
/// stale bounding volume can arise (FACTS.md §5: computeAABB after setTransform); box–octree
/// distance, wrong in FCL 0.7.0, is not used (point clouds are not modelled).

#include <cstdint>
#include <limits>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Geometry>

#include "planner/kinematics.h"

namespace vfas::planner {

/// A capsule: the segment p0–p1 swept by a sphere of radius_m (p0 == p1: a sphere).
struct Capsule {
  Eigen::Vector3d p0_m = Eigen::Vector3d::Zero();
  Eigen::Vector3d p1_m = Eigen::Vector3d::Zero();
  double radius_m = 0.0;
};

/// An oriented box: centred at T_base_box's origin, edges along its axes.
struct Box {
  Eigen::Isometry3d T_base_box = Eigen::Isometry3d::Identity();
  Eigen::Vector3d size_m = Eigen::Vector3d::Zero();  ///< full edge lengths, > 0
};

/// Which part of the robot a capsule models; it decides what the grasp target may touch.
enum class RobotRegion {
  kBody,         ///< links and the camera: nothing may touch them
  kPalm,         ///< FACTS' hand housing capsule; reaches past the finger base
  kFingers,      ///< FACTS' finger envelope; fills the gap between the fingers
  kTargetPalm,   ///< the housing up to the finger base only: replaces kPalm and kFingers for
                 ///< the target while it may enter between the fingers
};

/// One capsule of the robot model, fixed to a link: centre and axis in the link frame.
struct RobotCapsule {
  std::string link;
  Eigen::Vector3d center_m = Eigen::Vector3d::Zero();     ///< link frame
  Eigen::Vector3d axis = Eigen::Vector3d::UnitZ();        ///< link frame, normalised
  double length_m = 0.0;  ///< between the two sphere centres, >= 0
  double radius_m = 0.0;  ///< > 0, before any margin
  RobotRegion region = RobotRegion::kBody;
};

/// The Panda's capsules: FACTS.md §3 (link0 … link7, the hand's housing as kPalm and its
/// finger envelope as kFingers), plus a sphere around the wrist camera (URDF camera_link box,
/// r 0.032 m, which FACTS' model predates) and the kTargetPalm capsule (r 0.025 m, along the
/// hand's y at z 0.0334 m, 0.13 m long: the URDF housing, ending at the finger base z 0.0584 m).
std::vector<RobotCapsule> PandaCapsules();

/// Link pairs of the Panda never checked against each other: parent–child pairs and those
/// whose capsules overlap in every configuration (through a short link between them).
std::vector<std::pair<std::string, std::string>> PandaAllowedSelfPairs();

/// How the robot model is checked.
struct CollisionWorldConfig {
  std::vector<RobotCapsule> robot = PandaCapsules();
  /// Link pairs exempt from self-collision checks (order within a pair does not matter).
  std::vector<std::pair<std::string, std::string>> allowed_self_pairs = PandaAllowedSelfPairs();
  /// Links not checked against static boxes: the base and link1, which stand on or beside the
  /// table and only turn about their own vertical axis (their capsules touch the table the
  /// robot is mounted on in every configuration).
  std::vector<std::string> static_exempt_links = {"panda_link0", "panda_link1"};
  double margin_m = 0.02;        ///< robot vs scene boxes and objects, >= 0
  double human_margin_m = 0.04;  ///< robot vs the human's capsules, >= 0
  double self_margin_m = 0.01;   ///< robot vs itself, >= 0
  /// Straight joint-space motions are checked at configurations no robot surface point moves
  /// more than this between (a bound from the chain's geometry), m, > 0. A motion that passes
  /// keeps at least margin − motion_step_m / 2 from obstacles and self_margin − motion_step_m
  /// from itself at every point between.
  double motion_step_m = 0.01;
};

/// Whether the grasp target may enter between the fingers (final approach and grasp). While
/// it may, the target is checked without margin against every robot capsule but kPalm and
/// kFingers, which are replaced by kTargetPalm; everything else is checked as usual.
enum class TargetContact { kForbidden, kBetweenFingers };

/// The nearest pair found by Clearance().
struct ClearanceReport {
  double distance_m = std::numeric_limits<double>::infinity();  ///< surface distance, 0 when touching or inside
  std::string robot_link;  ///< the robot's link of the pair
  std::string other;       ///< "box 2", "object 5", "human 3" or "self panda_link2"
  /// Unit direction, base frame, in which the robot's capsule moves away from the other: from
  /// the other's point nearest the capsule's centre to that centre (from the other's centre
  /// when the capsule's centre lies inside it); zero when none is found. It still points out of
  /// a pair that touches or overlaps, where the distance is 0 wherever they go.
  Eigen::Vector3d away_base = Eigen::Vector3d::Zero();
  /// The robot's capsule is on a link fixed to the tip (the tool's rigid body): moving the tool
  /// moves it as a whole.
  bool on_tool = false;
};

/// The collision world. Queries are const but reuse scratch buffers (no allocation on the hot
/// path): one instance serves one thread at a time.
class CollisionWorld final {
 public:
  /// `kinematics` must outlive the world. Throws std::invalid_argument on a capsule whose link
  /// the chain lacks, a non-positive radius, a negative length, a zero axis, an allowed pair or
  /// static-exempt link naming no link of the chain, or a negative or non-finite margin or step.
  CollisionWorld(const Kinematics& kinematics, const CollisionWorldConfig& config = {});
  ~CollisionWorld();
  CollisionWorld(const CollisionWorld&) = delete;
  CollisionWorld& operator=(const CollisionWorld&) = delete;

  const CollisionWorldConfig& config() const { return config_; }
  const Kinematics& kinematics() const { return kinematics_; }

  /// Adds a static box (table, shelf board, wall); returns its index. Throws
  /// std::invalid_argument on a non-rigid pose or a size that is not positive and finite.
  int AddStaticBox(const Box& box);
  /// Removes every static box.
  void ClearStaticBoxes();
  int num_static_boxes() const;

  /// Adds or moves the object `id` as a box (or as a capsule). Throws std::invalid_argument
  /// on bad geometry.
  void SetObject(int id, const Box& box);
  void SetObject(int id, const Capsule& capsule);
  /// Removes the object `id` (nothing when there is none).
  void RemoveObject(int id);
  /// The grasp target: the object that may enter between the fingers (TargetContact), or none.
  void SetTarget(std::optional<int> id) { target_id_ = id; }
  std::optional<int> target() const { return target_id_; }

  /// Replaces the human's capsules (hand and arm; from humansim in the twin, perception on the
  /// robot). Throws std::invalid_argument on a non-finite point or a non-positive radius.
  void SetHumanCapsules(std::span<const Capsule> capsules);
  std::span<const Capsule> human_capsules() const;

  /// True when the robot at `q`, its capsules grown by the margins, touches nothing: no scene
  /// box, object or human capsule, and no non-allowed pair of its own links. Throws
  /// std::invalid_argument on a wrong size or a non-finite q.
  bool IsValid(const Eigen::Ref<const Eigen::VectorXd>& q,
               TargetContact contact = TargetContact::kForbidden) const;
  /// True when every configuration of the straight joint-space motion q0 → q1 is valid,
  /// checked at a resolution of config().motion_step_m (both ends included; midpoints first).
  bool IsMotionValid(const Eigen::Ref<const Eigen::VectorXd>& q0,
                     const Eigen::Ref<const Eigen::VectorXd>& q1,
                     TargetContact contact = TargetContact::kForbidden) const;
  /// Surface distance from the robot at `q` (no margins) to the nearest obstacle or
  /// non-allowed robot link, m; 0 when touching or penetrating. Pairs whose bounding boxes
  /// are farther apart than `max_distance_m` are skipped, so the result is min(true
  /// clearance, something >= max_distance_m). Throws as IsValid.
  double Clearance(const Eigen::Ref<const Eigen::VectorXd>& q,
                   TargetContact contact = TargetContact::kForbidden,
                   double max_distance_m = std::numeric_limits<double>::infinity()) const;
  /// The same with the nearest pair.
  ClearanceReport ClearanceWithPair(const Eigen::Ref<const Eigen::VectorXd>& q,
                                    TargetContact contact = TargetContact::kForbidden,
                                    double max_distance_m = std::numeric_limits<double>::infinity()) const;

  /// Surface distance from the arm at `q`, its links before the tool's rigid body (for the
  /// Panda link0 to link6; the static-exempt ones not against static boxes), to the nearest
  /// static box or object, no margin, m; no human and no self pairs. Skips as Clearance above
  /// `max_distance_m`. With the tool's own clearances (ToolClearanceTo*) it tells whether the
  /// arm can be at a grasp at all: a wrist on a neighbour's top blocks the straight way down.
  /// Throws as IsValid.
  double ArmClearance(const Eigen::Ref<const Eigen::VectorXd>& q,
                      double max_distance_m = std::numeric_limits<double>::infinity()) const;

  /// Surface distance from the tool's rigid body, placed with the tool frame (the Kinematics'
  /// tip) at `T_base_tool`, to the nearest human capsule, m; 0 when they overlap, infinity
  /// without a human. The tool's rigid body is every robot capsule on a link fixed to the tip
  /// (beyond the last movable joint: for the Panda link7, the hand's housing, the finger
  /// envelope and the wrist camera; not kTargetPalm), without margin. No inverse kinematics:
  /// it scores grasp candidates (is the gripper at this grasp, or at its pre-grasp, clear of
  /// the hand holding the object?) in microseconds. Throws std::invalid_argument on a
  /// non-rigid or non-finite pose.
  double ToolClearanceToHuman(const Eigen::Isometry3d& T_base_tool) const;
  /// The same to the nearest object (the boxes and capsules set with SetObject; a world that
  /// leaves the grasp target out, as the final approach's does, scores a grasp against the
  /// target's neighbours), m; infinity without objects. Objects whose bounding boxes are
  /// farther than `max_distance_m` are skipped, so the result is min(true clearance, something
  /// >= max_distance_m). Throws as ToolClearanceToHuman.
  double ToolClearanceToObjects(const Eigen::Isometry3d& T_base_tool,
                                double max_distance_m = std::numeric_limits<double>::infinity()) const;
  /// The same to the nearest static box (AddStaticBox: the table, shelves, a turntable's
  /// disc), m; infinity without static boxes. A grasp whose fingers would reach into the disc
  /// under the object is one the final approach cannot arrive at. Throws as
  /// ToolClearanceToHuman.
  double ToolClearanceToStatic(const Eigen::Isometry3d& T_base_tool,
                               double max_distance_m = std::numeric_limits<double>::infinity()) const;

  /// The robot's capsules at `q` (no margin), in config().robot order.
  std::vector<Capsule> RobotCapsulesAt(const Eigen::Ref<const Eigen::VectorXd>& q) const;

  /// For joint j, a bound on how far any robot surface point moves per radian of joint j, m
  /// (the farthest capsule surface beyond the joint from its axis).
  const Eigen::VectorXd& sweep_radius_m() const { return sweep_radius_m_; }
  /// How many configurations IsMotionValid checks for q0 → q1 (both ends included).
  int MotionSteps(const Eigen::Ref<const Eigen::VectorXd>& q0,
                  const Eigen::Ref<const Eigen::VectorXd>& q1) const;

 private:
  struct Scratch;
  struct Scene;
  // (q) -> robot capsules in the base frame with their bounding boxes
  void PlaceRobot(const Eigen::Ref<const Eigen::VectorXd>& q) const;
  bool PlacedIsValid(TargetContact contact) const;
  // arm_only: the links before the tool against the static boxes and objects (ArmClearance)
  ClearanceReport PlacedClearance(TargetContact contact, double max_distance_m, bool want_pair, bool arm_only) const;
  // min(max_distance_m, over the tool's capsules placed at T_base_tool of distance(tool, a, b,
  // best so far), a and b its ends in the base frame); clamped at 0; throws (naming `what`) on
  // a bad pose
  template <typename Distance>
  double ToolClearance(const Eigen::Isometry3d& T_base_tool, const char* what, double max_distance_m,
                       Distance distance) const;
  // ToolClearance to the static boxes (`static_boxes`) or to the objects' boxes and capsules;
  // each box whose bounding box is nearer than the best so far goes to the tool part's own FCL
  // capsule
  double ToolClearanceToBoxes(const Eigen::Isometry3d& T_base_tool, const char* what, double max_distance_m,
                              bool static_boxes) const;

  const Kinematics& kinematics_;
  CollisionWorldConfig config_;
  std::optional<int> target_id_;
  Eigen::VectorXd sweep_radius_m_;
  // a capsule of the tool's rigid body (on a link fixed to the tip), tip frame: its ends, its
  // FCL frame and the robot part whose FCL capsule it is
  struct ToolCapsule {
    Capsule capsule;
    Eigen::Isometry3d T_tip_capsule = Eigen::Isometry3d::Identity();
    int part = 0;
  };
  int tool_first_link_ = 0;  // links from this index on are fixed to the tip
  std::vector<ToolCapsule> tool_capsules_;
  std::unique_ptr<Scene> scene_;
  std::unique_ptr<Scratch> scratch_;
};

/// Squared distance between the segments a0–a1 and b0–b1 (closed form; degenerate segments
/// are points).
double SegmentSegmentDistanceSquared(const Eigen::Vector3d& a0, const Eigen::Vector3d& a1,
                                     const Eigen::Vector3d& b0, const Eigen::Vector3d& b1);

}  // namespace vfas::planner
