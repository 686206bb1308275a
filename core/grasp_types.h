#pragma once

/// @file
/// Grasp conventions shared by all of core/.
///
/// The grasp frame is the Panda's TCP frame (panda_hand_tcp): origin between the finger tips'
/// pads, z the approach direction (out of the palm, towards the object), y the closing axis
/// (the fingers move along ±y), x = y × z (across the fingers' width). A grasp pose is
/// T_base_grasp: the grasp frame in the robot base frame. The paper's boxes are written in this
/// frame: its "x" (closing axis) is our y.

#include <Eigen/Geometry>

namespace vfas::core {

/// The best grasp the tracker currently has, as the state machine consumes it.
struct GraspEstimate {
  bool valid = false;                          ///< false: no estimate this tick (dropped frame, ...)
  Eigen::Isometry3d T_base_grasp = Eigen::Isometry3d::Identity();
  double score = 0.0;                          ///< S of the VFAS score, higher is better
  double timestamp_s = 0.0;
  /// Whether v_base_mps was measured this tick (the motion field found enough points).
  bool velocity_valid = false;
  Eigen::Vector3d v_base_mps = Eigen::Vector3d::Zero();  ///< the scene's velocity near the grasp, base frame
};

}  // namespace vfas::core
