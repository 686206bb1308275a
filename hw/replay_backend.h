#pragma once

/// @file
/// The replay backend: a recording (hw/tum_recording.h) played through core/'s ports. The
/// RgbdSource delivers its frames at the recorded rate or as fast as possible; the robot and
/// gripper ports report the recorded joint states at the playback time and keep, but cannot
/// execute, the commands they are given (the recording already happened).

#include <functional>
#include <optional>
#include <string>

#include "core/robot_ports.h"
#include "hw/tum_recording.h"

namespace vfas::hw {

/// How fast a recording plays.
enum class ReplayRate {
  kRecorded,  ///< frames due at their recorded spacing on the wall clock
  kFast,      ///< every frame, in order, as fast as the caller asks
};

/// "recorded" or "fast".
const char* ReplayRateName(ReplayRate rate);
/// Parses "recorded" or "fast"; throws std::invalid_argument listing them otherwise.
ReplayRate ParseReplayRate(const std::string& name);

/// A monotonic clock and a way to wait on it, s (injectable for tests).
struct ReplayClock {
  std::function<double()> now_s;
  std::function<void(double)> sleep_until_s;
  /// std::chrono::steady_clock and std::this_thread::sleep_until.
  static ReplayClock Steady();
};

/// A recording as a core::RgbdSource.
class ReplaySource final : public core::RgbdSource {
 public:
  /// `reader` must outlive the source. Throws std::invalid_argument when the clock is incomplete.
  ReplaySource(const RecordingReader& reader, ReplayRate rate, ReplayClock clock = ReplayClock::Steady());

  /// kFast: the next frame. kRecorded: the first call starts the playback clock and returns
  /// the first frame; later calls sleep until the next frame is due (its recorded offset from
  /// the first frame), and when the caller is more than a frame late, skip to the newest frame
  /// that is due, as a live camera drops the frames nobody read. nullopt after the last frame.
  /// Throws what RecordingReader::ReadFrame throws.
  std::optional<core::RgbdFrame> Next() override;

  bool finished() const { return next_ >= reader_.num_frames(); }
  /// Index of the frame the next Next() considers.
  int next_index() const { return next_; }
  int frames_delivered() const { return delivered_; }
  /// kRecorded only: frames passed over because the caller was late.
  int frames_skipped() const { return skipped_; }
  /// The recording's clock now: kRecorded, the first frame's timestamp plus the wall time since
  /// playback started (the first frame's timestamp before it started); kFast, the timestamp of
  /// the last frame delivered (the first frame's before any).
  double recording_time_s() const;
  ReplayRate rate() const { return rate_; }

 private:
  const RecordingReader& reader_;
  ReplayRate rate_;
  ReplayClock clock_;
  int next_ = 0;
  int delivered_ = 0;
  int skipped_ = 0;
  bool started_ = false;
  double wall_start_s_ = 0.0;
  double last_timestamp_s_ = 0.0;
};

/// The recorded arm as a core::RobotPort: ReadState() is the recorded joint state at the
/// source's recording_time_s() (RecordingReader::JointStateAt). Commands are checked as the
/// port contract says (size, finite), kept for inspection, and not executed.
class ReplayRobotPort final : public core::RobotPort {
 public:
  /// `reader` and `source` must outlive the port. Throws RecordingError when the recording has
  /// no joint_states.csv.
  ReplayRobotPort(const RecordingReader& reader, const ReplaySource& source);

  int num_joints() const override { return reader_.num_joints(); }
  core::JointState ReadState() const override;
  void CommandJointPositions(const Eigen::VectorXd& q_target) override;
  void CommandJointVelocities(const Eigen::VectorXd& qd_target) override;

  /// The last position or velocity target given (not executed).
  const std::optional<Eigen::VectorXd>& last_position_command() const { return last_position_; }
  const std::optional<Eigen::VectorXd>& last_velocity_command() const { return last_velocity_; }
  int commands_received() const { return commands_; }

 private:
  void Check(const Eigen::VectorXd& command, const char* what) const;

  const RecordingReader& reader_;
  const ReplaySource& source_;
  std::optional<Eigen::VectorXd> last_position_;
  std::optional<Eigen::VectorXd> last_velocity_;
  int commands_ = 0;
};

/// The recorded gripper as a core::GripperPort: the recorded width at the source's
/// recording_time_s() (0 when the recording has none); is_grasped and is_moving are not
/// recorded and read false. Commands are kept, not executed.
class ReplayGripperPort final : public core::GripperPort {
 public:
  /// `reader` and `source` must outlive the port.
  ReplayGripperPort(const RecordingReader& reader, const ReplaySource& source)
      : reader_(reader), source_(source) {}

  void Move(double width_m, double speed_mps) override;
  void Grasp(double speed_mps, double force_n) override;
  core::GripperState ReadState() const override;
  int commands_received() const { return commands_; }

 private:
  const RecordingReader& reader_;
  const ReplaySource& source_;
  int commands_ = 0;
};

}  // namespace vfas::hw
