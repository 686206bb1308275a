#include "core/grasp_state_machine.h"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>
#include <string>

namespace vfas::core {
namespace {

// A rotation part further than this from orthonormal (Frobenius norm of RᵀR − I) is not a
// rotation; loose enough for poses that went through single precision.
constexpr double kRotationTolerance = 1e-5;

bool IsRigid(const Eigen::Isometry3d& T) {
  if (!T.matrix().allFinite()) return false;
  const Eigen::Matrix3d R = T.linear();
  return (R.transpose() * R - Eigen::Matrix3d::Identity()).norm() < kRotationTolerance &&
         R.determinant() > 0.0 &&
         T.matrix().row(3).isApprox(Eigen::RowVector4d(0, 0, 0, 1));
}

std::string Describe(const Eigen::Isometry3d& T) {
  std::ostringstream s;
  s << "[" << T.matrix().format(Eigen::IOFormat(Eigen::StreamPrecision, 0, ", ", "; ")) << "]";
  return s.str();
}

void CheckPose(const char* where, const char* name, const Eigen::Isometry3d& T) {
  if (!IsRigid(T)) {
    throw std::invalid_argument(std::string(where) + ": " + name +
                                " must be a finite rigid transform, got " + Describe(T));
  }
}

void CheckTime(const char* where, double time_s) {
  if (!std::isfinite(time_s)) {
    throw std::invalid_argument(std::string(where) + ": time_s must be finite, got " +
                                std::to_string(time_s));
  }
}

// True when `T_base_tcp` is within (tolerance_m, tolerance_rad) of `T_base_goal`.
bool IsWithin(const Eigen::Isometry3d& T_base_tcp, const Eigen::Isometry3d& T_base_goal,
              double tolerance_m, double tolerance_rad) {
  const double distance_m = (T_base_goal.translation() - T_base_tcp.translation()).norm();
  const Eigen::AngleAxisd error(T_base_tcp.linear().transpose() * T_base_goal.linear());
  return distance_m <= tolerance_m && std::abs(error.angle()) <= tolerance_rad;
}

}  // namespace

std::string_view to_string(GraspPhase phase) {
  switch (phase) {
    case GraspPhase::kHandoverInit: return "handover_init";
    case GraspPhase::kTracking: return "tracking";
    case GraspPhase::kPreGrasp: return "pre_grasp";
    case GraspPhase::kFinalApproach: return "final_approach";
    case GraspPhase::kClosing: return "closing";
    case GraspPhase::kLifting: return "lifting";
    case GraspPhase::kBackOff: return "back_off";
    case GraspPhase::kDone: return "done";
  }
  return "unknown";
}

std::string_view to_string(GraspOutcome outcome) {
  switch (outcome) {
    case GraspOutcome::kRunning: return "running";
    case GraspOutcome::kSuccess: return "success";
    case GraspOutcome::kTimeout: return "timeout";
    case GraspOutcome::kPreGraspTimeout: return "pre_grasp_timeout";
    case GraspOutcome::kGraspDeadline: return "grasp_deadline";
    case GraspOutcome::kLostTrack: return "lost_track";
    case GraspOutcome::kApproachTimeout: return "approach_timeout";
    case GraspOutcome::kCloseTimeout: return "close_timeout";
    case GraspOutcome::kEmptyGrasp: return "empty_grasp";
    case GraspOutcome::kDropped: return "dropped";
  }
  return "unknown";
}

GraspStateMachineConfig GraspStateMachineConfig::Handover() {
  GraspStateMachineConfig config;
  config.grasp_deadline_s = 20.0;
  config.lift_mode = LiftMode::kBackOut;
  config.grasp_speed_mps = kHandoverGraspSpeedMps;
  config.final_max_offset_m = kHandoverFinalMaxOffsetM;
  return config;
}

void GraspStateMachineConfig::Validate() const {
  std::ostringstream errors;
  auto check = [&errors](bool ok, const char* name, double value, const char* rule) {
    if (!ok) errors << "\n  " << name << " = " << value << " (must be " << rule << ")";
  };
  auto positive = [&check](const char* name, double value) {
    check(std::isfinite(value) && value > 0.0, name, value, "finite and > 0");
  };
  auto budget = [&check](const char* name, double value) {
    check(value > 0.0, name, value, "> 0, or +inf to disable");  // false for NaN
  };
  auto score = [&check](const char* name, double value) {
    check(std::isfinite(value) && value < 1.0, name, value, "finite and < 1");
  };
  auto count = [&check](const char* name, int value, int min) {
    check(value >= min, name, value, min == 0 ? ">= 0" : ">= 1");
  };

  positive("handover_seed_distance_m", handover_seed_distance_m);
  score("handover_init_min_score", handover_init_min_score);
  score("servo_start_min_score", servo_start_min_score);
  score("track_min_score", track_min_score);
  positive("lost_track_timeout_s", lost_track_timeout_s);
  count("max_reacquisitions", max_reacquisitions, 0);
  positive("pregrasp_offset_m", pregrasp_offset_m);
  positive("reached_tolerance_m", reached_tolerance_m);
  positive("reached_tolerance_rad", reached_tolerance_rad);
  score("reached_min_score", reached_min_score);
  count("reached_iterations", reached_iterations, 1);
  check(!std::isnan(still_max_speed_mps) && still_max_speed_mps > 0.0, "still_max_speed_mps",
        still_max_speed_mps, "> 0 (+inf: no wait)");
  positive("still_window_s", still_window_s);
  positive("final_tolerance_m", final_tolerance_m);
  check(std::isfinite(final_track_distance_m) && final_track_distance_m >= 0.0,
        "final_track_distance_m", final_track_distance_m, "finite and >= 0");
  check(final_max_offset_m > 0.0, "final_max_offset_m", final_max_offset_m, "> 0, or +inf to disable");
  positive("final_tolerance_rad", final_tolerance_rad);
  budget("final_approach_timeout_s", final_approach_timeout_s);
  budget("back_off_timeout_s", back_off_timeout_s);
  positive("gripper_open_width_m", gripper_open_width_m);
  positive("gripper_open_speed_mps", gripper_open_speed_mps);
  positive("grasp_speed_mps", grasp_speed_mps);
  positive("grasp_force_n", grasp_force_n);
  budget("close_timeout_s", close_timeout_s);
  check(std::isfinite(drop_confirm_s) && drop_confirm_s >= 0.0, "drop_confirm_s", drop_confirm_s, ">= 0");
  check(std::isfinite(empty_grasp_max_width_m) && empty_grasp_max_width_m >= 0.0 &&
            empty_grasp_max_width_m < gripper_open_width_m,
        "empty_grasp_max_width_m", empty_grasp_max_width_m, ">= 0 and < gripper_open_width_m");
  count("max_empty_grasp_retries", max_empty_grasp_retries, 0);
  if (lift_mode != LiftMode::kRetreatPose) {
    positive("lift_height_m", lift_height_m);
  } else if (!IsRigid(T_base_retreat)) {
    errors << "\n  T_base_retreat = " << Describe(T_base_retreat)
           << " (must be a finite rigid transform)";
  }
  if (back_off_mode == BackOffMode::kAlongApproach) {
    positive("back_off_distance_m", back_off_distance_m);
  } else if (!IsRigid(T_base_home)) {
    errors << "\n  T_base_home = " << Describe(T_base_home)
           << " (must be a finite rigid transform)";
  }
  budget("timeout_s", timeout_s);
  budget("pregrasp_timeout_s", pregrasp_timeout_s);
  budget("grasp_deadline_s", grasp_deadline_s);
  positive("servo_speed_mps", servo_speed_mps);
  positive("approach_speed_mps", approach_speed_mps);
  positive("lift_speed_mps", lift_speed_mps);
  positive("back_off_speed_mps", back_off_speed_mps);

  const std::string message = errors.str();
  if (!message.empty()) {
    throw std::invalid_argument("GraspStateMachineConfig: invalid values:" + message);
  }
}

GraspStateMachine::GraspStateMachine(const GraspStateMachineConfig& config,
                                     GripperPort* gripper)
    : config_(config), gripper_(gripper) {
  config_.Validate();
  if (gripper_ == nullptr) {
    throw std::invalid_argument("GraspStateMachine: gripper must not be null");
  }
}

void GraspStateMachine::StartHandover(double time_s, const Eigen::Isometry3d& T_base_tcp) {
  CheckTime("GraspStateMachine::StartHandover", time_s);
  CheckPose("GraspStateMachine::StartHandover", "T_base_tcp", T_base_tcp);
  Start(time_s);
  T_base_seed_ =
      T_base_tcp * Eigen::Translation3d(0.0, 0.0, config_.handover_seed_distance_m);
  EnterPhase(GraspPhase::kHandoverInit, time_s);
}

void GraspStateMachine::StartFromSeed(double time_s, const Eigen::Isometry3d& T_base_seed) {
  CheckTime("GraspStateMachine::StartFromSeed", time_s);
  CheckPose("GraspStateMachine::StartFromSeed", "T_base_seed", T_base_seed);
  Start(time_s);
  T_base_seed_ = T_base_seed;
  EnterPhase(GraspPhase::kTracking, time_s);
}

void GraspStateMachine::Start(double time_s) {
  started_ = true;
  outcome_ = GraspOutcome::kRunning;
  last_time_s_ = time_s;
  start_time_s_ = time_s;
  tracking_start_time_s_ = time_s;  // a handover moves it to the end of handover init
  last_tracked_time_s_ = time_s;
  reached_count_ = 0;
  num_reacquisitions_ = 0;
  num_failed_closes_ = 0;
  num_final_aborts_ = 0;
  object_speed_mps_ = 0.0;
  gripper_->Move(config_.gripper_open_width_m, config_.gripper_open_speed_mps);
}

GraspCommand GraspStateMachine::Step(double time_s, const GraspEstimate& estimate,
                                     const Eigen::Isometry3d& T_base_tcp,
                                     const GripperState& gripper_state) {
  constexpr const char* kWhere = "GraspStateMachine::Step";
  if (!started_) {
    throw std::logic_error("GraspStateMachine::Step: call StartHandover or StartFromSeed first");
  }
  CheckTime(kWhere, time_s);
  if (time_s < last_time_s_) {
    throw std::invalid_argument("GraspStateMachine::Step: time_s went back from " +
                                std::to_string(last_time_s_) + " to " +
                                std::to_string(time_s));
  }
  CheckPose(kWhere, "T_base_tcp", T_base_tcp);
  if (estimate.valid) {
    CheckPose(kWhere, "estimate.T_base_grasp", estimate.T_base_grasp);
    if (!std::isfinite(estimate.score)) {
      throw std::invalid_argument("GraspStateMachine::Step: estimate.score must be finite, got " +
                                  std::to_string(estimate.score));
    }
    if (estimate.velocity_valid && !estimate.v_base_mps.allFinite()) {
      throw std::invalid_argument("GraspStateMachine::Step: estimate.v_base_mps must be finite");
    }
  }
  if (!std::isfinite(gripper_state.width_m)) {
    throw std::invalid_argument(
        "GraspStateMachine::Step: gripper_state.width_m must be finite, got " +
        std::to_string(gripper_state.width_m));
  }
  last_time_s_ = time_s;
  if (estimate.valid && estimate.velocity_valid) object_speed_mps_ = estimate.v_base_mps.norm();
  if (phase_ == GraspPhase::kDone) return MakeCommand(T_base_tcp);

  // time budgets
  const double in_phase_s = time_s - phase_start_time_s_;
  const bool before_grasped = phase_ != GraspPhase::kHandoverInit &&
                              phase_ != GraspPhase::kLifting;
  if (time_s - start_time_s_ > config_.timeout_s) {
    Finish(GraspOutcome::kTimeout, time_s);
  } else if (before_grasped && time_s - tracking_start_time_s_ > config_.grasp_deadline_s) {
    Finish(GraspOutcome::kGraspDeadline, time_s);
  } else if (phase_ == GraspPhase::kPreGrasp && in_phase_s > config_.pregrasp_timeout_s) {
    Finish(GraspOutcome::kPreGraspTimeout, time_s);
  }
  if (phase_ == GraspPhase::kDone) return MakeCommand(T_base_tcp);

  // (phase, inputs) -> next phase
  switch (phase_) {
    case GraspPhase::kHandoverInit:
      if (estimate.valid && estimate.score > config_.handover_init_min_score) {
        T_base_seed_ = estimate.T_base_grasp;
        tracking_start_time_s_ = time_s;
        EnterPhase(GraspPhase::kTracking, time_s);
      }
      break;
    case GraspPhase::kTracking:
      if (IsTracked(estimate)) {
        T_base_seed_ = estimate.T_base_grasp;
        last_tracked_time_s_ = time_s;
      }
      if (estimate.valid && estimate.score > config_.servo_start_min_score) {
        EnterPreGrasp(time_s, estimate.T_base_grasp);
      }
      break;
    case GraspPhase::kPreGrasp:
      StepPreGrasp(time_s, estimate, T_base_tcp);
      break;
    case GraspPhase::kFinalApproach:
      if (config_.final_track_distance_m > 0.0 && IsTracked(estimate) &&
          (T_base_tcp.translation() - T_base_goal_.translation()).norm() >
              config_.final_track_distance_m) {
        const Eigen::Vector3d offset =
            estimate.T_base_grasp.linear().transpose() * (T_base_tcp.translation() - estimate.T_base_grasp.translation());
        if (offset.head<2>().norm() > config_.final_max_offset_m) {
          // the object outran the approach: back to the pre-grasp, the hand clear of it
          ++num_final_aborts_;
          EnterPreGrasp(time_s, estimate.T_base_grasp);
          break;
        }
        T_base_seed_ = estimate.T_base_grasp;
        T_base_goal_ = estimate.T_base_grasp;
      }
      if (IsWithin(T_base_tcp, T_base_goal_, config_.final_tolerance_m,
                   config_.final_tolerance_rad)) {
        gripper_->Grasp(config_.grasp_speed_mps, config_.grasp_force_n);
        EnterPhase(GraspPhase::kClosing, time_s);
      } else if (in_phase_s > config_.final_approach_timeout_s) {
        Finish(GraspOutcome::kApproachTimeout, time_s);
      }
      break;
    case GraspPhase::kClosing:
      StepClosing(time_s, T_base_tcp, gripper_state);
      break;
    case GraspPhase::kLifting:
      if (gripper_state.is_grasped) {
        not_grasped_since_s_.reset();
      } else if (!not_grasped_since_s_) {
        not_grasped_since_s_ = time_s;
      }
      if (not_grasped_since_s_ && time_s - *not_grasped_since_s_ >= config_.drop_confirm_s) {
        Finish(GraspOutcome::kDropped, time_s);
      } else if (IsWithin(T_base_tcp, T_base_goal_, config_.reached_tolerance_m,
                          config_.reached_tolerance_rad)) {
        Finish(GraspOutcome::kSuccess, time_s);
      }
      break;
    case GraspPhase::kBackOff:
      if (IsTracked(estimate)) T_base_seed_ = estimate.T_base_grasp;
      if (IsWithin(T_base_tcp, T_base_goal_, config_.reached_tolerance_m, config_.reached_tolerance_rad) ||
          in_phase_s > config_.back_off_timeout_s) {
        last_tracked_time_s_ = time_s;  // tracking starts afresh
        EnterPhase(GraspPhase::kTracking, time_s);
      }
      break;
    case GraspPhase::kDone:
      break;
  }
  return MakeCommand(T_base_tcp);
}

void GraspStateMachine::StepPreGrasp(double time_s, const GraspEstimate& estimate,
                                     const Eigen::Isometry3d& T_base_tcp) {
  // a tracked estimate moves the seed and the goal; otherwise the last good goal stays
  if (IsTracked(estimate)) {
    T_base_seed_ = estimate.T_base_grasp;
    T_base_goal_ = PreGraspOf(T_base_seed_);
    last_tracked_time_s_ = time_s;
    pregrasp_track_.emplace_back(time_s, estimate.T_base_grasp.translation());
    while (pregrasp_track_.size() > 1 && pregrasp_track_[1].first <= time_s - config_.still_window_s) {
      pregrasp_track_.pop_front();
    }
  } else if (time_s - last_tracked_time_s_ > config_.lost_track_timeout_s) {
    if (num_reacquisitions_ >= config_.max_reacquisitions) {
      Finish(GraspOutcome::kLostTrack, time_s);
    } else {
      ++num_reacquisitions_;
      EnterBackOff(time_s, T_base_tcp);
    }
    return;
  }

  // consecutive ticks within tolerance of the pre-grasp, with a confident grasp
  const bool within =
      estimate.valid && estimate.score > config_.reached_min_score &&
      IsWithin(T_base_tcp, PreGraspOf(estimate.T_base_grasp), config_.reached_tolerance_m,
               config_.reached_tolerance_rad) &&
      IsStill(time_s);
  reached_count_ = within ? reached_count_ + 1 : 0;
  if (reached_count_ >= config_.reached_iterations) {
    // the camera loses the object past the finger tips: freeze the goal at this grasp
    T_base_seed_ = estimate.T_base_grasp;
    T_base_goal_ = estimate.T_base_grasp;
    EnterPhase(GraspPhase::kFinalApproach, time_s);
  }
}

bool GraspStateMachine::IsStill(double time_s) const {
  if (std::isinf(config_.still_max_speed_mps)) return true;
  if (pregrasp_track_.empty()) return false;
  const auto& [t0, p0] = pregrasp_track_.front();
  const double span_s = time_s - t0;
  if (span_s < config_.still_window_s - 1e-9) return false;  // not watched for a window yet
  return (pregrasp_track_.back().second - p0).norm() <= config_.still_max_speed_mps * span_s;
}

void GraspStateMachine::StepClosing(double time_s, const Eigen::Isometry3d& T_base_tcp,
                                    const GripperState& gripper_state) {
  if (gripper_state.is_grasped) {
    if (config_.lift_mode == GraspStateMachineConfig::LiftMode::kRaise) {
      T_base_goal_ = Eigen::Translation3d(0.0, 0.0, config_.lift_height_m) * T_base_tcp;
    } else if (config_.lift_mode == GraspStateMachineConfig::LiftMode::kBackOut) {
      T_base_goal_ = T_base_tcp * Eigen::Translation3d(0.0, 0.0, -config_.lift_height_m);
    } else {
      T_base_goal_ = config_.T_base_retreat;
    }
    EnterPhase(GraspPhase::kLifting, time_s);
  } else {
    // nothing in the hand, or neither holding nor empty in time: open, and retry from a safe
    // pose while retries are left
    const bool empty = !gripper_state.is_moving && gripper_state.width_m <= config_.empty_grasp_max_width_m;
    if (!empty && time_s - phase_start_time_s_ <= config_.close_timeout_s) return;
    gripper_->Move(config_.gripper_open_width_m, config_.gripper_open_speed_mps);
    ++num_failed_closes_;
    if (num_failed_closes_ > config_.max_empty_grasp_retries) {
      Finish(empty ? GraspOutcome::kEmptyGrasp : GraspOutcome::kCloseTimeout, time_s);
    } else {
      EnterBackOff(time_s, T_base_tcp);
    }
  }
}

void GraspStateMachine::EnterPhase(GraspPhase phase, double time_s) {
  phase_ = phase;
  not_grasped_since_s_.reset();
  pregrasp_track_.clear();
  phase_start_time_s_ = time_s;
}

void GraspStateMachine::EnterPreGrasp(double time_s, const Eigen::Isometry3d& T_base_grasp) {
  T_base_seed_ = T_base_grasp;
  T_base_goal_ = PreGraspOf(T_base_seed_);
  last_tracked_time_s_ = time_s;
  reached_count_ = 0;
  EnterPhase(GraspPhase::kPreGrasp, time_s);
}

void GraspStateMachine::EnterBackOff(double time_s, const Eigen::Isometry3d& T_base_tcp) {
  if (config_.back_off_mode == GraspStateMachineConfig::BackOffMode::kAlongApproach) {
    T_base_goal_ = T_base_tcp * Eigen::Translation3d(0.0, 0.0, -config_.back_off_distance_m);
  } else {
    T_base_goal_ = config_.T_base_home;
  }
  EnterPhase(GraspPhase::kBackOff, time_s);
}

void GraspStateMachine::Finish(GraspOutcome outcome, double time_s) {
  outcome_ = outcome;
  EnterPhase(GraspPhase::kDone, time_s);
}

bool GraspStateMachine::IsTracked(const GraspEstimate& estimate) const {
  return estimate.valid && estimate.score > config_.track_min_score;
}

Eigen::Isometry3d GraspStateMachine::PreGraspOf(const Eigen::Isometry3d& T_base_grasp) const {
  return T_base_grasp * Eigen::Translation3d(0.0, 0.0, -config_.pregrasp_offset_m);
}

GraspCommand GraspStateMachine::MakeCommand(const Eigen::Isometry3d& T_base_tcp) const {
  GraspCommand command;
  command.phase = phase_;
  command.outcome = outcome_;
  command.T_base_seed = T_base_seed_;
  command.hold = false;
  command.T_base_goal = T_base_goal_;
  switch (phase_) {
    case GraspPhase::kPreGrasp:
      command.max_speed_mps = config_.servo_speed_mps;
      break;
    case GraspPhase::kFinalApproach:
    case GraspPhase::kClosing:
      command.max_speed_mps = config_.approach_speed_mps;
      if (config_.approach_adds_object_speed) {
        command.max_speed_mps = std::min(std::max(config_.servo_speed_mps, config_.approach_speed_mps),
                                         config_.approach_speed_mps + object_speed_mps_);
      }
      break;
    case GraspPhase::kLifting:
      command.max_speed_mps = config_.lift_speed_mps;
      break;
    case GraspPhase::kBackOff:
      command.max_speed_mps = config_.back_off_speed_mps;
      break;
    case GraspPhase::kHandoverInit:
    case GraspPhase::kTracking:
    case GraspPhase::kDone:
      command.hold = true;
      command.T_base_goal = T_base_tcp;
      command.max_speed_mps = 0.0;
      break;
  }
  return command;
}

}  // namespace vfas::core
