#pragma once

/// @file
/// The evaluator's input (paper §III-B): the scene cloud cropped in each candidate's grasp
/// frame to a box, downsampled by farthest-point sampling to a fixed count, zero-padded, in one
/// contiguous buffer; plus the gripper surface points in the grasp frame.
///
/// All boxes are in the grasp frame of core/grasp_types.h (z approach, y closing axis,
/// x = y × z); the paper's boxes are written with its "x" = our y.

#include <cstdint>
#include <span>
#include <utility>
#include <vector>

#include <Eigen/Geometry>

namespace vfas::core {

/// The Franka Hand in the grasp (TCP) frame, from assets/panda/panda.urdf: finger collision
/// boxes 2 cm (x) × 1 cm (y) × 5 cm (z) ending 0.5 cm past the TCP, the hand body's front face
/// (where the fingers leave it) 4.5 cm behind the TCP.
struct PandaHandGeometry {
  /// Inner faces of the fingers at y = ±this, m (fully open: 0.04, the 80 mm stroke).
  double opening_half_width_m = 0.04;
  double finger_half_width_x_m = 0.01;  ///< fingers span x in ±this, m
  double finger_thickness_m = 0.01;     ///< along y, from the inner face outwards, m
  double finger_z_min_m = -0.045;       ///< finger base (at the palm), m
  double finger_z_max_m = 0.005;        ///< finger tip, m
  double palm_half_x_m = 0.0325;        ///< hand body front face spans x in ±this, m
  double palm_half_y_m = 0.065;         ///< ... and y in ±this, m
  double palm_z_max_m = -0.045;         ///< hand body front face, m
  /// Back of the palm block sampled for the gripper surface points, m (the body continues
  /// to about -0.095; the evaluator treats everything behind palm_z_max_m as hand).
  double palm_z_min_m = -0.065;

  /// Throws std::invalid_argument naming the offending field and value.
  void Validate() const;
};

/// How deep (x, y, z) (grasp frame, m) lies inside the open `hand`: the distance to the nearest
/// side of the finger columns {|x| <= finger_half_width_x, a <= |y| <= a + finger_thickness,
/// z <= finger_z_max} (a finger and the column it sweeps on its way in along +z, a =
/// opening_half_width) or of the palm {|x| <= palm_half_x, |y| <= palm_half_y, z <= palm_z_max},
/// the larger one for a point in both; 0 outside.
double HandCollisionDepth(const PandaHandGeometry& hand, double x, double y, double z);

/// `count` points spread evenly over the surfaces of the two finger boxes and the palm block of
/// `hand` (each box's six faces get points in proportion to their area, placed by a
/// low-discrepancy R2 sequence), in the grasp frame, as x, y, z triples (3 · count floats, m).
/// Deterministic. This is the gripper cloud the learned evaluator consumes with feature 1.
/// @pre count >= 0
std::vector<float> PandaGripperSurfacePoints(int count, const PandaHandGeometry& hand = {});

/// Crop and downsampling parameters. Defaults: FACTS.md §1.
struct GraspCropConfig {
  double box_half_x_m = 0.05;   ///< crop box: |x| <= this, m
  double box_half_y_m = 0.10;   ///< crop box: |y| <= this (closing axis), m
  double box_z_min_m = -0.10;   ///< crop box: box_z_min_m < z < box_z_max_m, m
  double box_z_max_m = 0.03;
  int points_per_crop = 1000;   ///< fixed count after farthest-point sampling
  double closing_half_x_m = 0.0225;  ///< closing region: |x| <= this, m
  double closing_half_y_m = 0.05;    ///< closing region: |y| <= this, m
  double closing_z_min_m = -0.04;    ///< closing region: closing_z_min_m < z < closing_z_max_m, m
  double closing_z_max_m = 0.01;
  /// Bound on the work of one call: when more scene points than this fall inside the union of
  /// the crop boxes, an evenly spaced subset (in input order) of this many is kept before
  /// farthest-point sampling. Raster-ordered clouds thin like a coarser pixel stride.
  int max_union_points = 4000;

  /// Throws std::invalid_argument naming the offending field and value.
  void Validate() const;
};

/// A batch of crops in their grasp frames, stored contiguously, plus the gripper points.
/// Crop c's point i is (x, y, z) at points_grasp[3 · (c · points_per_crop + i)]; its first
/// num_points[c] rows are scene points, the rest are zero padding. Sizes change through
/// Resize(), which does not allocate once the batch has held that many crops.
struct CropBatch {
  int num_crops = 0;
  int points_per_crop = 0;
  std::vector<float> points_grasp;       ///< [num_crops × points_per_crop × 3], m
  std::vector<int> num_points;           ///< real (non-padding) points of each crop
  std::vector<int> num_closing_points;   ///< of those, points inside the closing region
  /// Gripper surface points in the grasp frame, [num_gripper_points() × 3], m; the same for
  /// every crop. Filled by whoever builds the batch (see PandaGripperSurfacePoints).
  std::vector<float> gripper_points_grasp;

  /// Sets the batch size; contents of the point buffer are unspecified until written.
  void Resize(int crops, int points);
  int num_gripper_points() const { return static_cast<int>(gripper_points_grasp.size() / 3); }
  std::span<const float> crop(int c) const {
    return {points_grasp.data() + static_cast<std::size_t>(c) * points_per_crop * 3,
            static_cast<std::size_t>(points_per_crop) * 3};
  }
  std::span<float> mutable_crop(int c) {
    return {points_grasp.data() + static_cast<std::size_t>(c) * points_per_crop * 3,
            static_cast<std::size_t>(points_per_crop) * 3};
  }
};

/// Axis-aligned bounds, in the base frame, of the crop boxes of all `T_base_candidates` (the
/// union of the boxes lies inside). Used to bound the scene before cropping. @pre non-empty.
Eigen::AlignedBox3d CropBoxesBounds(const GraspCropConfig& config,
                                    std::span<const Eigen::Isometry3d> T_base_candidates);

/// What one Crop() saw.
struct CropStats {
  int num_prefiltered = 0;  ///< scene points inside CropBoxesBounds
  int num_union = 0;        ///< of those, points inside at least one crop box
  int num_used = 0;         ///< after the max_union_points bound
};

/// Crops one scene cloud around many candidates. One workspace, reused across calls.
///
/// Per call: (1) the scene is pre-filtered once by CropBoxesBounds; (2) each remaining point is
/// tested against every candidate's box (membership bits); (3) crops holding at most
/// points_per_crop points keep all of them, in input order; (4) for the others one shared
/// farthest-point sampling runs over the union of the boxes, starting from the point nearest
/// the first candidate's origin, and each such crop takes, in that farthest-point order, the
/// first points_per_crop points inside its box. Every point so taken was, when taken, the
/// farthest of the union from all points taken before, hence at least as far from the crop's
/// earlier points: each crop gets an even, farthest-point spread of its box, and the candidates'
/// overlapping boxes share one sampling instead of one each. That sampling skips the k-d tree
/// leaves a newly taken point cannot affect. On the tests' tabletop scene (17 candidates, ~1200
/// points per box) pcl::FarthestPointSampling, run per crop, took 13 ms; this whole call ~2 ms.
class GraspCropper final {
 public:
  /// Throws std::invalid_argument when `config` is invalid.
  explicit GraspCropper(const GraspCropConfig& config = {});

  /// (scene, candidates) -> crops: crop c of `out` holds the points of `p_base_scene` (base
  /// frame; non-finite points are skipped) inside candidate c's box, in candidate c's grasp
  /// frame, downsampled and padded as described above; num_closing_points counts the crop's
  /// points inside the closing region. Leaves out->gripper_points_grasp untouched.
  /// @pre T_base_candidates is non-empty; `out` is not null.
  CropStats Crop(std::span<const Eigen::Vector3f> p_base_scene,
                 std::span<const Eigen::Isometry3d> T_base_candidates, CropBatch* out);

  const GraspCropConfig& config() const { return config_; }

 private:
  // the stages of Crop(), on the workspace
  int PreFilter(std::span<const Eigen::Vector3f> p_base_scene, const Eigen::AlignedBox3d& bounds);
  void MarkMembership(std::span<const Eigen::Isometry3d> T_base_candidates);
  int CollectUnion();  // returns the union's size; sets num_used_
  bool InBox(int union_index, int candidate) const;
  int PickSmallCrops(int num_candidates);  // returns how many crops need sampling
  void PickFarthestPoints(const Eigen::Vector3f& p_base_start, int num_candidates, int remaining);
  void WriteCrops(std::span<const Eigen::Isometry3d> T_base_candidates, CropBatch* out) const;

  GraspCropConfig config_;
  int words_ = 1;     // membership words per point
  int num_used_ = 0;  // union points after the max_union_points bound
  // workspace, sized on first use and reused (structure of arrays)
  std::vector<float> x_, y_, z_;            // pre-filtered points, base frame
  std::vector<std::uint64_t> masks_;        // box membership bits, words_ per point
  std::vector<float> ux_, uy_, uz_;         // union points, base frame
  std::vector<std::uint64_t> umasks_;
  std::vector<int> counts_;                 // points inside each candidate's box
  std::vector<int> taken_;                  // points taken by each crop so far
  std::vector<int> picks_;                  // [candidates × points_per_crop] union indices
  /// Farthest-point sampling over the leaves of a k-d tree of the union points: a leaf whose
  /// bounding box is no nearer to the newly taken point than its points' largest distance to
  /// the points already taken cannot change and is skipped (grasp_crop.cc).
  struct LeafSampler {
    std::vector<int> order;                 // union indices, grouped leaf by leaf
    std::vector<float> x, y, z, min_d2;     // kLeafSlots slots per leaf; padding has min_d2 = -1
    std::vector<int> slot_point;            // union index of each slot (-1: padding)
    std::vector<float> lo_x, lo_y, lo_z;    // per leaf: bounding box
    std::vector<float> hi_x, hi_y, hi_z;
    std::vector<float> leaf_max;            // per leaf: the largest min_d2
    std::vector<float> bound;               // per leaf: squared distance to the taken point
    std::vector<int> leaf_arg;              // per leaf: the first slot holding leaf_max
  };
  LeafSampler fps_;
  std::vector<std::pair<int, int>> leaves_;  // [begin, end) into fps_.order
};

}  // namespace vfas::core
