#pragma once

/// @file
/// Recordings of the wrist stream and the robot state in an open layout: the TUM RGB-D
/// benchmark's (rgb/ and depth/ PNGs, rgb.txt and depth.txt) plus the camera in YAML, the
/// camera poses in TUM's trajectory format and the joint states in CSV. docs/hardware.md is
/// the reference; in short, a recording is a folder
///
///   camera.yaml         width, height, fx, fy, cx, cy, depth_scale (PNG units per metre),
///                       optional distortion, optional fixed T_base_camera, optional poses file
///   rgb.txt             "timestamp filename" per colour image, '#' comment lines first
///   depth.txt           the same for the depth images
///   rgb/<t>.png         8-bit colour
///   depth/<t>.png       16-bit depth, depth_m = value / depth_scale, 0 = no data
///   camera_poses.txt    optional: "timestamp tx ty tz qx qy qz qw", T_base_camera per frame
///   joint_states.csv    optional: timestamp_s, q<i>_rad, qd<i>_radps, tau<i>_nm, gripper_width_m
///
/// Timestamps are seconds, written with six decimals (TUM's microseconds). Without poses and
/// without a fixed T_base_camera the camera is static at the base frame's origin.
///
/// What a reader returns is what was written up to the recording's quantisation: depth to
/// 1 / depth_scale metres, timestamps to the microsecond, the pose through its quaternion.
/// QuantizeFrame() applies exactly that to a live frame, so that a live run fed quantised
/// frames and a replay of its recording see bit-identical data.

#include <cstdint>
#include <filesystem>
#include <fstream>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include <Eigen/Geometry>
#include <opencv2/core.hpp>

#include "core/rgbd_frame.h"
#include "core/robot_ports.h"

namespace vfas::hw {

/// A recording that cannot be read or written. what() names the file, and the line (and
/// column, for camera.yaml) where a line is at fault: "rec/rgb.txt:7: expected 'timestamp
/// filename', got 'abc'".
class RecordingError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// File names inside a recording folder.
inline constexpr char kCameraFile[] = "camera.yaml";
inline constexpr char kRgbListFile[] = "rgb.txt";
inline constexpr char kDepthListFile[] = "depth.txt";
inline constexpr char kCameraPosesFile[] = "camera_poses.txt";
inline constexpr char kJointStatesFile[] = "joint_states.csv";
/// vfas's own addition (TUM trajectory format): the seed the tracker was given with each
/// frame. A closed-loop run's seeds come from its state machine; a replay needs them to give
/// the tracker the same input.
inline constexpr char kTrackerSeedsFile[] = "tracker_seeds.txt";

/// camera.yaml: the camera that took rgb/ and depth/ (depth registered to colour).
struct RecordingCamera {
  core::CameraIntrinsics intrinsics;
  /// Depth PNG units per metre: 10000 = 0.1 mm (our recordings, up to 6.5535 m), 1000 = 1 mm
  /// (RealSense's default), 5000 (the TUM benchmark's).
  double depth_scale = 10000.0;
  /// OpenCV / plumb_bob distortion k1, k2, p1, p2[, k3]; empty: none. The reader undistorts
  /// both images to the pinhole `intrinsics` when any coefficient is non-zero.
  std::vector<double> distortion;
  /// A fixed camera pose in the robot base frame, for recordings without per-frame poses.
  std::optional<Eigen::Isometry3d> T_base_camera;
  /// Per-frame poses file, relative to the recording (default camera_poses.txt, used when it
  /// exists); e.g. groundtruth.txt for a TUM benchmark sequence.
  std::string poses_file = kCameraPosesFile;

  /// Throws std::invalid_argument naming the bad field.
  void Validate() const;
};

/// Reads and validates camera.yaml. Unknown keys, wrong types and out-of-range values throw
/// RecordingError "PATH:LINE:COLUMN: KEY: problem".
RecordingCamera ReadRecordingCamera(const std::filesystem::path& camera_yaml);
/// Writes camera.yaml (numbers with 17 significant digits: they read back exactly).
void WriteRecordingCamera(const RecordingCamera& camera, const std::filesystem::path& camera_yaml);

/// A pose in TUM's trajectory form: translation (m) and unit quaternion (x, y, z, w).
struct TumPose {
  Eigen::Vector3d t = Eigen::Vector3d::Zero();
  Eigen::Quaterniond q = Eigen::Quaterniond::Identity();
};
/// T -> (t, q), q with w >= 0.
TumPose EncodePose(const Eigen::Isometry3d& T);
/// (t, q) -> T, q normalised first. @pre q.norm() > 0.
Eigen::Isometry3d DecodePose(const TumPose& pose);

/// T as a recording gives it back: DecodePose(EncodePose(T)) (its 17-digit text reads back exactly).
Eigen::Isometry3d QuantizePose(const Eigen::Isometry3d& T);

/// The timestamp as written in rgb.txt and the file names: six decimals.
std::string FormatTimestamp(double t_s);
/// t_s as it reads back from FormatTimestamp.
double QuantizeTimestamp(double t_s);

/// (depth, m, CV_32FC1) -> depth PNG units (CV_16UC1): round(depth_m * depth_scale); no data
/// (0, negative, non-finite) and depths beyond 65535 / depth_scale become 0. Adds the number
/// of valid depths that did not fit to *out_of_range when given.
cv::Mat DepthToUnits(const cv::Mat& depth_m, double depth_scale, std::int64_t* out_of_range = nullptr);
/// (depth PNG units, CV_16UC1) -> depth, m, CV_32FC1 (units / depth_scale; 0 stays 0).
cv::Mat DepthFromUnits(const cv::Mat& depth_units, double depth_scale);

/// `frame` as a recording at `depth_scale` gives it back: depth through DepthToUnits and
/// DepthFromUnits, the timestamp through QuantizeTimestamp, T_base_camera through EncodePose
/// and DecodePose (colour and intrinsics are lossless). Feed the tracker these in a live run
/// that is to be compared bit for bit with the replay of its recording.
core::RgbdFrame QuantizeFrame(const core::RgbdFrame& frame, double depth_scale);

/// How a RecordingWriter stores the camera.
struct RecordingWriterConfig {
  double depth_scale = 10000.0;  ///< PNG units per metre (0.1 mm)
  /// Set: a static camera, this pose written to camera.yaml and no camera_poses.txt (frames
  /// must carry this pose). Unset: each frame's T_base_camera goes to camera_poses.txt.
  std::optional<Eigen::Isometry3d> fixed_T_base_camera;
  std::vector<double> distortion;  ///< written to camera.yaml; frames are stored as given
  std::string source;              ///< "# file: ..." in the list headers (e.g. the scenario)

  /// Throws std::invalid_argument naming the bad field.
  void Validate() const;
};

/// Writes a recording. Frames must come in increasing timestamp order (after rounding to the
/// microsecond), joint states too; the two streams interleave freely. Every file is flushed
/// after each frame, so a recording cut short by a crash is readable up to its last frame.
class RecordingWriter final {
 public:
  /// Creates `dir` (and rgb/, depth/) and writes camera.yaml. Throws std::invalid_argument for
  /// invalid intrinsics or config, RecordingError when `dir` already holds a recording
  /// (rgb.txt) or cannot be written.
  RecordingWriter(const std::filesystem::path& dir, const core::CameraIntrinsics& intrinsics,
                  const RecordingWriterConfig& config = {});

  /// Appends a frame: rgb/<t>.png, depth/<t>.png, a line in rgb.txt and depth.txt, and its pose
  /// in camera_poses.txt (unless the camera is fixed). Throws std::invalid_argument when the
  /// frame does not match the intrinsics (size, CV_8UC3 colour, CV_32FC1 depth) or the fixed
  /// camera pose, or its timestamp does not increase; RecordingError on I/O failure.
  void WriteFrame(const core::RgbdFrame& frame);

  /// Appends a row to joint_states.csv; the first row fixes the number of joints (its header).
  /// Throws std::invalid_argument for a size that differs from the first row's (q, and qd and
  /// tau when not empty), non-finite values or a timestamp that does not increase.
  void WriteJointState(const core::JointState& state, std::optional<double> gripper_width_m = {});

  /// Appends to tracker_seeds.txt the seed the tracker was given with the frame stamped
  /// `timestamp_s` (a replay feeds the tracker QuantizePose of it). Throws
  /// std::invalid_argument for a non-rigid or non-finite pose or a timestamp that does not
  /// increase; RecordingError on I/O failure.
  void WriteTrackerSeed(double timestamp_s, const Eigen::Isometry3d& T_base_seed);

  const std::filesystem::path& dir() const { return dir_; }
  int frames_written() const { return frames_; }
  int joint_states_written() const { return joint_states_; }
  /// Valid depths that did not fit in 16 bits at depth_scale (written as 0).
  std::int64_t depth_out_of_range() const { return depth_out_of_range_; }

 private:
  std::filesystem::path dir_;
  core::CameraIntrinsics intrinsics_;
  RecordingWriterConfig config_;
  std::ofstream rgb_list_;
  std::ofstream depth_list_;
  std::ofstream poses_;
  std::ofstream joints_;
  std::ofstream seeds_;
  double last_seed_t_s_ = 0.0;
  int num_joints_ = -1;  // fixed by the first joint state
  bool has_qd_ = false;
  bool has_tau_ = false;
  int frames_ = 0;
  int joint_states_ = 0;
  double last_frame_t_s_ = 0.0;
  double last_joint_t_s_ = 0.0;
  std::int64_t depth_out_of_range_ = 0;
};

/// One recorded joint state.
struct RecordedJointState {
  core::JointState state;  ///< qd and tau are zero when the recording has no such columns
  std::optional<double> gripper_width_m;
};

/// How a RecordingReader pairs the streams.
struct RecordingReaderConfig {
  /// Colour and depth images pair when their timestamps differ by at most this, s (TUM's
  /// associate.py: 0.02); each image is used at most once, the closest pairs first.
  double max_association_difference_s = 0.02;
  /// A frame's pose is interpolated between the poses around its timestamp when those are at
  /// most this far apart, s, or taken from the nearest pose within
  /// max_association_difference_s; frames with neither are dropped.
  double max_pose_interpolation_gap_s = 0.5;

  /// Throws std::invalid_argument naming the bad field.
  void Validate() const;
};

/// An associated frame of a recording (its images are read by ReadFrame).
struct RecordedFrame {
  double timestamp_s = 0.0;        ///< the colour image's
  double depth_timestamp_s = 0.0;  ///< the depth image's
  std::filesystem::path rgb_path;
  std::filesystem::path depth_path;
  Eigen::Isometry3d T_base_camera = Eigen::Isometry3d::Identity();
};

/// What a RecordingReader left out, for the user to see.
struct RecordingStats {
  int rgb_images = 0;          ///< lines of rgb.txt
  int depth_images = 0;        ///< lines of depth.txt
  int unpaired_rgb = 0;        ///< colour images without depth within the tolerance
  int unpaired_depth = 0;
  int frames_without_pose = 0; ///< paired frames dropped for want of a pose
  bool has_poses = false;      ///< a poses file was read
};

/// Reads a recording: camera.yaml, rgb.txt and depth.txt (paired by timestamp), the poses
/// (interpolated to the frames) and joint_states.csv. Images are read on demand.
class RecordingReader final {
 public:
  /// Throws RecordingError naming the file (and line) for a missing folder, camera.yaml,
  /// rgb.txt or depth.txt, a malformed line, a listed image that does not exist, a poses file
  /// that camera.yaml names and that is missing, poses together with a fixed T_base_camera,
  /// timestamps that go back, or a recording with no frame left after pairing.
  explicit RecordingReader(const std::filesystem::path& dir, const RecordingReaderConfig& config = {});

  const std::filesystem::path& dir() const { return dir_; }
  const RecordingCamera& camera() const { return camera_; }
  const std::vector<RecordedFrame>& frames() const { return frames_; }
  int num_frames() const { return static_cast<int>(frames_.size()); }
  const RecordingStats& stats() const { return stats_; }
  /// Empty when the recording has no joint_states.csv.
  const std::vector<RecordedJointState>& joint_states() const { return joint_states_; }
  /// Joints per row of joint_states.csv (0 without it).
  int num_joints() const { return num_joints_; }

  /// Frame `index`: colour (RGB) and depth (m) read and checked against camera.yaml's size,
  /// undistorted when it has distortion. Throws std::out_of_range for a bad index and
  /// RecordingError naming the image that cannot be read or has the wrong size or type
  /// (colour: 8-bit, 1, 3 or 4 channels; depth: 16-bit, 1 channel).
  core::RgbdFrame ReadFrame(int index) const;

  /// The joint state at `t_s`, linearly interpolated between the rows around it (the first or
  /// last row outside them); nullopt without joint states. The gripper width is interpolated
  /// when both rows have one, else taken from the nearer row that has one.
  std::optional<RecordedJointState> JointStateAt(double t_s) const;

  /// Whether the recording has tracker_seeds.txt (a closed-loop `vfas run --record`).
  bool has_tracker_seeds() const { return !tracker_seeds_.empty(); }
  /// The tracker seed recorded with the frame stamped `t_s` (the same microsecond), nullopt
  /// when there is none.
  std::optional<Eigen::Isometry3d> TrackerSeedAt(double t_s) const;

 private:
  std::filesystem::path dir_;
  RecordingReaderConfig config_;
  RecordingCamera camera_;
  std::vector<RecordedFrame> frames_;
  RecordingStats stats_;
  std::vector<RecordedJointState> joint_states_;
  std::vector<std::pair<double, TumPose>> tracker_seeds_;  // by timestamp
  int num_joints_ = 0;
  cv::Mat undistort_map_x_;  // empty without distortion
  cv::Mat undistort_map_y_;
};

}  // namespace vfas::hw
