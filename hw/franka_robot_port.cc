// Compiled only with libfranka (hw/CMakeLists.txt).
#include "hw/franka_robot_port.h"

#include <algorithm>
#include <array>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <future>
#include <mutex>
#include <stdexcept>
#include <thread>

#include <franka/control_types.h>
#include <franka/duration.h>
#include <franka/exception.h>
#include <franka/gripper.h>
#include <franka/gripper_state.h>
#include <franka/robot.h>
#include <franka/robot_state.h>
#include <spdlog/spdlog.h>

namespace vfas::hw {
namespace {

using Joints = std::array<double, 7>;

double SteadyNowS() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

Eigen::VectorXd ToVector(const Joints& a) { return Eigen::Map<const Eigen::Matrix<double, 7, 1>>(a.data()); }

Joints ToArray(const Eigen::VectorXd& v) {
  Joints a{};
  for (int i = 0; i < 7; ++i) a[static_cast<std::size_t>(i)] = v[i];
  return a;
}

void CheckCommand(const Eigen::VectorXd& v, const char* what) {
  if (v.size() != 7) {
    throw std::invalid_argument(std::string("FrankaRobotPort: ") + what + " has " + std::to_string(v.size()) +
                                " values, the Panda 7 joints");
  }
  if (!v.allFinite()) throw std::invalid_argument(std::string("FrankaRobotPort: ") + what + " is not finite");
}

}  // namespace

// ---- arm ----

struct FrankaRobotPort::Impl {
  explicit Impl(const FrankaConfig& c)
      : config(c), robot(c.robot_ip, c.realtime ? franka::RealtimeConfig::kEnforce : franka::RealtimeConfig::kIgnore) {}

  void Start();
  void Loop();
  void ThrowIfStopped() const;  // @pre mutex held

  FrankaConfig config;
  franka::Robot robot;
  std::thread loop;
  std::atomic<bool> finish{false};
  std::atomic<bool> running{false};
  std::atomic<std::uint64_t> ticks{0};

  mutable std::mutex mutex;  // guards everything below
  core::JointState state;
  std::string error;
  Joints target{};                 // the controller's latest target
  std::uint64_t target_sequence = 0;
  double target_host_s = 0.0;      // when it arrived, steady clock
  double target_period_s = 0.004;  // between the last two targets
};

void FrankaRobotPort::Impl::ThrowIfStopped() const {
  if (!running.load()) {
    throw std::runtime_error("franka: the control loop stopped" + (error.empty() ? std::string() : ": " + error) +
                             "; clear the robot (FrankaRobotPort::Recover) before commanding it again");
  }
}

void FrankaRobotPort::Impl::Loop() {
  // generator state, owned by this thread
  Joints command{}, segment_start{}, segment_end{};
  double t_s = 0.0, segment_t0_s = 0.0, segment_duration_s = 0.004, last_target_t_s = 0.0;
  std::uint64_t seen_sequence = 0;
  bool first = true;
  const auto callback = [&](const franka::RobotState& robot_state, franka::Duration period) -> franka::JointPositions {
    t_s += period.toSec();
    if (first) {
      first = false;
      command = segment_start = segment_end = robot_state.q_d;
      last_target_t_s = t_s;
    }
    // (shared) <-> (loop): publish the state, take a new target; never wait on the controller
    if (std::unique_lock<std::mutex> lock(mutex, std::try_to_lock); lock.owns_lock()) {
      state.q = ToVector(robot_state.q);
      state.qd = ToVector(robot_state.dq);
      state.tau = ToVector(robot_state.tau_J);
      state.timestamp_s = SteadyNowS();
      if (target_sequence != seen_sequence) {
        seen_sequence = target_sequence;
        segment_start = command;
        segment_end = target;
        segment_t0_s = t_s;
        segment_duration_s = std::clamp(target_period_s, 1e-3, config.target_timeout_s);
        last_target_t_s = t_s;
      }
    }
    if (t_s - last_target_t_s > config.target_timeout_s) segment_start = segment_end = command;  // hold
    const double s = std::clamp((t_s - segment_t0_s) / segment_duration_s, 0.0, 1.0);
    for (std::size_t i = 0; i < 7; ++i) command[i] = segment_start[i] + s * (segment_end[i] - segment_start[i]);
    ++ticks;
    const franka::JointPositions out(command);
    return finish.load() ? franka::MotionFinished(out) : out;
  };
  try {
    robot.control(callback, franka::ControllerMode::kJointImpedance, /*limit_rate=*/true, config.cutoff_frequency_hz);
  } catch (const franka::Exception& e) {
    const std::lock_guard<std::mutex> lock(mutex);
    error = e.what();
    spdlog::error("franka: control loop stopped: {}", error);
  }
  running = false;
}

void FrankaRobotPort::Impl::Start() {
  const franka::RobotState initial = robot.readOnce();
  {
    const std::lock_guard<std::mutex> lock(mutex);
    state.q = ToVector(initial.q);
    state.qd = ToVector(initial.dq);
    state.tau = ToVector(initial.tau_J);
    state.timestamp_s = SteadyNowS();
    target = initial.q;
    error.clear();
  }
  finish = false;
  ticks = 0;
  running = true;
  loop = std::thread([this] { Loop(); });
  // the loop is up once it ticked; a reflex or a refused motion ends it at once instead
  const double deadline_s = SteadyNowS() + 2.0;
  while (running.load() && ticks.load() == 0 && SteadyNowS() < deadline_s) {
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  if (!running.load()) {
    loop.join();
    const std::lock_guard<std::mutex> lock(mutex);
    throw std::runtime_error("franka: cannot start the motion: " + error);
  }
}

FrankaRobotPort::FrankaRobotPort(const FrankaConfig& config) {
  config.Validate();
  try {
    impl_ = std::make_unique<Impl>(config);
    impl_->Start();
  } catch (const franka::Exception& e) {
    throw std::runtime_error("franka: " + config.robot_ip + ": " + e.what());
  }
}

FrankaRobotPort::~FrankaRobotPort() {
  if (!impl_) return;
  impl_->finish = true;
  if (impl_->loop.joinable()) impl_->loop.join();
}

core::JointState FrankaRobotPort::ReadState() const {
  const std::lock_guard<std::mutex> lock(impl_->mutex);
  impl_->ThrowIfStopped();
  return impl_->state;
}

void FrankaRobotPort::CommandJointPositions(const Eigen::VectorXd& q_target) {
  CheckCommand(q_target, "position target");
  const double now_s = SteadyNowS();
  const std::lock_guard<std::mutex> lock(impl_->mutex);
  impl_->ThrowIfStopped();
  if (impl_->target_sequence > 0) impl_->target_period_s = now_s - impl_->target_host_s;
  impl_->target_host_s = now_s;
  impl_->target = ToArray(q_target);
  ++impl_->target_sequence;
}

void FrankaRobotPort::CommandJointVelocities(const Eigen::VectorXd& qd_target) {
  CheckCommand(qd_target, "velocity target");
  Eigen::VectorXd q_target;
  {
    const std::lock_guard<std::mutex> lock(impl_->mutex);
    impl_->ThrowIfStopped();
    const double dt_s = impl_->target_sequence > 0
                            ? std::clamp(SteadyNowS() - impl_->target_host_s, 1e-3, impl_->config.target_timeout_s)
                            : 1e-3;
    q_target = ToVector(impl_->target) + qd_target * dt_s;
  }
  CommandJointPositions(q_target);
}

bool FrankaRobotPort::running() const { return impl_->running.load(); }

std::string FrankaRobotPort::error() const {
  const std::lock_guard<std::mutex> lock(impl_->mutex);
  return impl_->error;
}

void FrankaRobotPort::Recover() {
  if (impl_->running.load()) return;
  if (impl_->loop.joinable()) impl_->loop.join();
  try {
    impl_->robot.automaticErrorRecovery();
    impl_->Start();
  } catch (const franka::Exception& e) {
    throw std::runtime_error("franka: recovery failed: " + std::string(e.what()));
  }
}

// ---- hand ----

struct FrankaGripperPort::Impl {
  explicit Impl(const std::string& ip) : gripper(ip) {}

  // Stops a command in progress and collects its outcome (a failure into `failure`).
  // @pre mutex not held
  void Finish();

  franka::Gripper gripper;
  double max_width_m = 0.08;
  mutable std::future<bool> command;
  mutable std::mutex mutex;  // readOnce() may not run twice at once; guards failure
  mutable std::string failure;
};

void FrankaGripperPort::Impl::Finish() {
  if (!command.valid()) return;
  try {
    if (command.wait_for(std::chrono::seconds(0)) != std::future_status::ready) gripper.stop();
    command.get();
  } catch (const franka::Exception& e) {
    const std::lock_guard<std::mutex> lock(mutex);
    failure = e.what();
  }
}

FrankaGripperPort::FrankaGripperPort(const std::string& robot_ip) {
  try {
    impl_ = std::make_unique<Impl>(robot_ip);
    impl_->max_width_m = impl_->gripper.readOnce().max_width;
  } catch (const franka::Exception& e) {
    throw std::runtime_error("franka gripper: " + robot_ip + ": " + e.what());
  }
}

FrankaGripperPort::~FrankaGripperPort() {
  if (!impl_) return;
  impl_->Finish();
  if (!impl_->failure.empty()) spdlog::error("franka gripper: the last command failed: {}", impl_->failure);
}

void FrankaGripperPort::Move(double width_m, double speed_mps) {
  if (!std::isfinite(width_m) || !std::isfinite(speed_mps)) {
    throw std::invalid_argument("FrankaGripperPort: Move arguments must be finite");
  }
  impl_->Finish();
  const double width = std::clamp(width_m, 0.0, impl_->max_width_m);
  const double speed = std::clamp(speed_mps, 1e-3, 0.2);
  Impl* impl = impl_.get();
  impl->command = std::async(std::launch::async, [impl, width, speed] { return impl->gripper.move(width, speed); });
}

void FrankaGripperPort::Grasp(double speed_mps, double force_n) {
  if (!std::isfinite(speed_mps) || !std::isfinite(force_n)) {
    throw std::invalid_argument("FrankaGripperPort: Grasp arguments must be finite");
  }
  impl_->Finish();
  const double speed = std::clamp(speed_mps, 1e-3, 0.2);
  const double force = std::clamp(force_n, 0.0, 70.0);
  Impl* impl = impl_.get();
  // closing to 0 with an outer tolerance of the whole stroke: grasped wherever the object stops it
  impl->command = std::async(std::launch::async, [impl, speed, force] {
    return impl->gripper.grasp(0.0, speed, force, 0.005, impl->max_width_m);
  });
}

core::GripperState FrankaGripperPort::ReadState() const {
  // a finished command's outcome first, so that its failure is reported now
  if (impl_->command.valid() && impl_->command.wait_for(std::chrono::seconds(0)) == std::future_status::ready) {
    impl_->Finish();
  }
  const std::lock_guard<std::mutex> lock(impl_->mutex);
  if (!impl_->failure.empty()) {
    const std::string failure = impl_->failure;
    impl_->failure.clear();
    throw std::runtime_error("franka gripper: the last command failed: " + failure);
  }
  franka::GripperState s;
  try {
    s = impl_->gripper.readOnce();
  } catch (const franka::Exception& e) {
    throw std::runtime_error(std::string("franka gripper: ") + e.what());
  }
  core::GripperState state;
  state.width_m = s.width;
  state.is_moving = impl_->command.valid() &&
                    impl_->command.wait_for(std::chrono::seconds(0)) != std::future_status::ready;
  state.is_grasped = s.is_grasped && s.width > 0.001;
  return state;
}

}  // namespace vfas::hw
