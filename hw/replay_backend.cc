#include "hw/replay_backend.h"

#include <chrono>
#include <cmath>
#include <stdexcept>
#include <thread>

namespace vfas::hw {

const char* ReplayRateName(ReplayRate rate) {
  switch (rate) {
    case ReplayRate::kRecorded: return "recorded";
    case ReplayRate::kFast: return "fast";
  }
  return "unknown";
}

ReplayRate ParseReplayRate(const std::string& name) {
  if (name == "recorded") return ReplayRate::kRecorded;
  if (name == "fast") return ReplayRate::kFast;
  throw std::invalid_argument("unknown replay rate '" + name + "' (known: recorded, fast)");
}

ReplayClock ReplayClock::Steady() {
  using Clock = std::chrono::steady_clock;
  ReplayClock clock;
  clock.now_s = [] { return std::chrono::duration<double>(Clock::now().time_since_epoch()).count(); };
  clock.sleep_until_s = [](double t_s) {
    std::this_thread::sleep_until(Clock::time_point(
        std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(t_s))));
  };
  return clock;
}

ReplaySource::ReplaySource(const RecordingReader& reader, ReplayRate rate, ReplayClock clock)
    : reader_(reader), rate_(rate), clock_(std::move(clock)) {
  if (!clock_.now_s || !clock_.sleep_until_s) {
    throw std::invalid_argument("ReplaySource: the clock needs both now_s and sleep_until_s");
  }
  last_timestamp_s_ = reader_.frames().front().timestamp_s;
}

std::optional<core::RgbdFrame> ReplaySource::Next() {
  if (finished()) return std::nullopt;
  if (rate_ == ReplayRate::kRecorded) {
    const double t0_s = reader_.frames().front().timestamp_s;
    if (!started_) {
      started_ = true;
      wall_start_s_ = clock_.now_s();
    } else {
      // (wall clock) -> the newest frame that is due; wait for the next one when none is
      const double recording_now_s = t0_s + (clock_.now_s() - wall_start_s_);
      int newest_due = next_;
      while (newest_due + 1 < reader_.num_frames() &&
             reader_.frames()[static_cast<std::size_t>(newest_due + 1)].timestamp_s <= recording_now_s) {
        ++newest_due;
      }
      skipped_ += newest_due - next_;
      next_ = newest_due;
      const double due_s = reader_.frames()[static_cast<std::size_t>(next_)].timestamp_s;
      if (due_s > recording_now_s) clock_.sleep_until_s(wall_start_s_ + (due_s - t0_s));
    }
  }
  core::RgbdFrame frame = reader_.ReadFrame(next_);
  ++next_;
  ++delivered_;
  last_timestamp_s_ = frame.timestamp_s;
  return frame;
}

double ReplaySource::recording_time_s() const {
  if (rate_ == ReplayRate::kRecorded && started_) {
    return reader_.frames().front().timestamp_s + (clock_.now_s() - wall_start_s_);
  }
  return last_timestamp_s_;
}

ReplayRobotPort::ReplayRobotPort(const RecordingReader& reader, const ReplaySource& source)
    : reader_(reader), source_(source) {
  if (reader_.joint_states().empty()) {
    throw RecordingError((reader_.dir() / kJointStatesFile).string() +
                         ": the replay robot needs the recorded joint states (no such file or no rows)");
  }
}

core::JointState ReplayRobotPort::ReadState() const {
  return reader_.JointStateAt(source_.recording_time_s())->state;
}

void ReplayRobotPort::Check(const Eigen::VectorXd& command, const char* what) const {
  if (command.size() != num_joints()) {
    throw std::invalid_argument(std::string("ReplayRobotPort: ") + what + " has " + std::to_string(command.size()) +
                                " values, the recording " + std::to_string(num_joints()) + " joints");
  }
  if (!command.allFinite()) throw std::invalid_argument(std::string("ReplayRobotPort: ") + what + " is not finite");
}

void ReplayRobotPort::CommandJointPositions(const Eigen::VectorXd& q_target) {
  Check(q_target, "position target");
  last_position_ = q_target;
  ++commands_;
}

void ReplayRobotPort::CommandJointVelocities(const Eigen::VectorXd& qd_target) {
  Check(qd_target, "velocity target");
  last_velocity_ = qd_target;
  ++commands_;
}

void ReplayGripperPort::Move(double width_m, double speed_mps) {
  if (!std::isfinite(width_m) || !std::isfinite(speed_mps)) {
    throw std::invalid_argument("ReplayGripperPort: Move arguments must be finite");
  }
  ++commands_;
}

void ReplayGripperPort::Grasp(double speed_mps, double force_n) {
  if (!std::isfinite(speed_mps) || !std::isfinite(force_n)) {
    throw std::invalid_argument("ReplayGripperPort: Grasp arguments must be finite");
  }
  ++commands_;
}

core::GripperState ReplayGripperPort::ReadState() const {
  core::GripperState state;
  if (const auto s = reader_.JointStateAt(source_.recording_time_s())) state.width_m = s->gripper_width_m.value_or(0.0);
  return state;
}

}  // namespace vfas::hw
