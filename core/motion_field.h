#pragma once

/// @file
/// The motion field: dense optical flow between consecutive wrist RGB frames, lifted to 3-D
/// with the two depth frames, expressed in the robot base frame (so the camera's own motion
/// between the frames is compensated), averaged robustly over the points near a seed grasp.

#include <cstdint>
#include <memory>

#include <Eigen/Geometry>

#include "core/rgbd_frame.h"

namespace vfas::core {

/// Parameters of the motion field (defaults from FACTS.md §1 where it gives them).
struct MotionFieldConfig {
  enum class Method { kDis, kFarneback };
  Method method = Method::kDis;  ///< OpenCV's dense flow algorithm
  /// OpenCV's DIS presets (used when method is kDis).
  enum class DisPreset { kUltrafast, kFast, kMedium };
  DisPreset dis_preset = DisPreset::kFast;
  double radius_m = 0.04;        ///< ρ: points within this distance of the seed position are averaged
  int max_points = 2000;         ///< subsample the neighbourhood to at most this many points
  /// Trimmed mean: drop this fraction of the lowest and of the highest values per axis.
  double trim_fraction = 0.2;
  int min_points = 20;           ///< fewer usable points than this: the estimate is not valid
  double max_speed_mps = 2.0;    ///< per-point 3-D velocities above this are outliers
  /// The flow is computed on a crop of both images: the neighbourhood's bounding box in the
  /// previous image grown by this margin on each side, pixels. Image motion beyond it is lost.
  int flow_margin_px = 48;
  /// A current-frame depth sample whose four bilinear neighbours span more than this (a depth
  /// edge) is rejected, metres.
  double max_depth_step_m = 0.01;
  /// A flow vector is rejected as a mismatch when the 5 x 5 grey patches at its two ends differ
  /// (mean absolute difference, each patch relative to its own mean) by more than this share of
  /// the first patch's contrast (its mean absolute deviation, taken as at least 5 grey levels).
  /// Dimensionless; on the synthetic tests 0.4 rejects nearly every vector of a failed flow and
  /// keeps 60-95 % of the right ones, with colour noise of 2-5 grey levels.
  double max_patch_mismatch = 0.4;
  /// Of the points whose flow end has depth, fewer than this share passing the patch check
  /// means the flow failed near the centre: the estimate is not valid. Dimensionless.
  double min_tracked_fraction = 0.3;
};

/// The result of one estimate.
struct MotionEstimate {
  bool valid = false;                                 ///< enough usable points
  Eigen::Vector3d v_base_mps = Eigen::Vector3d::Zero();  ///< velocity of the scene near the seed, base frame
  /// Points that went into the average; when not valid, the usable points found before the
  /// estimate gave up (0 when the frames themselves are unusable).
  int num_points = 0;
  double dt_s = 0.0;                                  ///< time between the two frames
};

/// Estimates scene velocity near a point from two RGB-D frames.
class MotionField final {
 public:
  /// @throws std::invalid_argument naming the field when `config` is out of range.
  explicit MotionField(const MotionFieldConfig& config = {});
  ~MotionField();
  MotionField(MotionField&&) noexcept;
  MotionField& operator=(MotionField&&) noexcept;

  /// Velocity of the scene around `p_base_center` between `previous` and `current` (same
  /// intrinsics; each carries its own T_base_camera and timestamp). Pixels without depth in
  /// either frame are skipped, and so are flow vectors whose image patches do not match.
  /// Returns valid = false (never throws) when the frames are unusable: empty, different sizes,
  /// wrong pixel types, smaller than 128 x 128, non-finite poses, non-increasing timestamps;
  /// or too few points near the centre, or too few of them tracked.
  MotionEstimate Estimate(const RgbdFrame& previous, const RgbdFrame& current,
                          const Eigen::Vector3d& p_base_center);

  const MotionFieldConfig& config() const { return config_; }

 private:
  MotionFieldConfig config_;
  // buffers reused between calls (grey images, flow field)
  struct Workspace;
  std::unique_ptr<Workspace> workspace_;
};

}  // namespace vfas::core
