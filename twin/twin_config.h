#pragma once

/// @file
/// Configuration of the twin's parts: plain structs with documented defaults and units.
/// app/ fills them from a scenario's YAML; every field has a usable default.

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "twin/renderer.h"
#include "twin/shape.h"

namespace vfas::twin {

/// Physics stepping.
struct PhysicsConfig {
  double time_step_s = 0.001;                             ///< 1 kHz
  Eigen::Vector3d gravity_mps2 = {0.0, 0.0, -9.81};       ///< in the world frame
  int solver_iterations = 30;
};

/// A static table: a box whose top face centre is `top_center_m` (world frame, z up).
struct TableConfig {
  bool enabled = true;
  Eigen::Vector3d size_m = {1.0, 1.2, 0.05};              ///< x, y, thickness
  Eigen::Vector3d top_center_m = {0.55, 0.0, 0.0};
  double friction = 0.6;
  Rgba color = {0.55f, 0.42f, 0.30f, 1.0f};
};

/// One free object in the scene. Exactly one of `model` (a catalogue name, see
/// CatalogObjectNames()) or `mesh_path` (an OBJ/STL file) is set.
struct ObjectConfig {
  std::string name;          ///< instance name, unique in a scenario
  std::string model;         ///< catalogue model: bowl, cracker_box, bottle, can, chips_can, mug, mustard, small_box
  std::string mesh_path;     ///< OBJ or STL mesh, metres after `scale`
  double scale = 1.0;        ///< applied to mesh_path geometry
  /// Convex parts for a mesh object's collision shape (OBJ/STL files, one convex part each, or
  /// one file with several objects/groups). Empty: the mesh is decomposed with HACD.
  std::vector<std::string> collision_paths;
  std::optional<double> mass_kg;       ///< default: the model's mass (meshes: 0.2 kg)
  std::optional<double> friction;      ///< default: the model's friction (meshes: 0.8)
  std::optional<Rgba> color;           ///< default: the model's colour
  /// Pose of the object frame in the world. Catalogue objects have their frame at the centre of
  /// their bottom face, z up, so z = table height puts them on the table.
  Eigen::Isometry3d T_world_object = Eigen::Isometry3d::Identity();
};

/// The robot: a URDF and its initial state.
struct RobotConfig {
  std::string urdf_path;                                  ///< empty: the shipped assets/panda/panda.urdf
  Eigen::Isometry3d T_world_base = Eigen::Isometry3d::Identity();
  /// Initial arm joint positions, rad (7 for the Panda). Default: a ready pose above the table.
  std::vector<double> q_initial = {0.0, -0.785398, 0.0, -2.356194, 0.0, 1.570796, 0.785398};
  double gripper_width_initial_m = 0.08;                  ///< fully open
  /// The gripper's finger joints (prismatic, one per finger); every other movable joint of the
  /// URDF is an arm joint, in the URDF's depth-first order.
  std::vector<std::string> finger_joints = {"panda_finger_joint1", "panda_finger_joint2"};
  /// Arm joint acceleration limits, rad/s^2 (URDF has none); default: FACTS.md §3 for the Panda.
  std::vector<double> acceleration_limits = {15.0, 7.5, 10.0, 12.5, 15.0, 20.0, 20.0};
};

/// The simulated wrist camera, modelled on an Intel RealSense D405.
struct WristCameraConfig {
  int width = 640;
  int height = 480;
  double hfov_deg = 87.0;
  double vfov_deg = 58.0;
  double min_range_m = 0.07;          ///< nearer returns no depth
  double max_range_m = 0.5;           ///< farther returns no depth
  double fps = 30.0;
  std::string frame = "camera_optical_frame";  ///< URDF link of the optical frame (z fwd, x right, y down)
  bool noise = true;                  ///< off: ideal depth
  /// Depth noise: standard deviation sigma(z) = depth_noise_base_m + depth_noise_quadratic_per_m * z^2.
  double depth_noise_base_m = 0.0002;
  double depth_noise_quadratic_per_m = 0.004;
  /// Surfaces whose normal is more than this angle from the view ray lose depth ...
  double grazing_angle_deg = 80.0;
  /// ... with this probability per pixel.
  double grazing_dropout = 0.7;
};

/// A fixed third-person camera for videos.
struct ViewCameraConfig {
  int width = 640;
  int height = 480;
  double hfov_deg = 60.0;
  Eigen::Vector3d eye_m = {1.6, -1.1, 0.9};       ///< world frame
  Eigen::Vector3d target_m = {0.45, 0.0, 0.15};
  Eigen::Vector3d up = {0.0, 0.0, 1.0};
};

/// Rendering back end.
struct RenderConfig {
  EglPlatform platform = EglPlatform::kAuto;
  int device_index = 0;
};

}  // namespace vfas::twin
