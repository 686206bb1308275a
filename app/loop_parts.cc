#include "app/loop_parts.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <stdexcept>
#include <string>

#include "app/plan_runner.h"
#include "core/grasp_crop.h"

namespace vfas::app {

using core::GraspPhase;

bool ClosingIn(core::GraspPhase phase, bool grasped) {
  return phase == GraspPhase::kFinalApproach || phase == GraspPhase::kClosing ||
         phase == GraspPhase::kLifting || phase == GraspPhase::kBackOff ||
         (phase == GraspPhase::kDone && grasped);
}

bool TargetMayTouch(core::GraspPhase phase, bool grasped) {
  return phase == GraspPhase::kPreGrasp || ClosingIn(phase, grasped);
}

bool StepsAtControlRate(core::GraspPhase phase) {
  return phase == GraspPhase::kFinalApproach || phase == GraspPhase::kClosing ||
         phase == GraspPhase::kLifting || phase == GraspPhase::kDone;
}

void CheckRunTiming(double duration_s, const LatencyModel& latency) {
  if (!(std::isfinite(duration_s) && duration_s > 0.0)) {
    throw std::invalid_argument("duration must be positive, got " + std::to_string(duration_s));
  }
  if (latency.kind == LatencyModel::Kind::kFixed && !(latency.fixed_s > 0.0)) {
    throw std::invalid_argument("a fixed latency must be positive, got " + std::to_string(latency.fixed_s) + " s");
  }
}

planner::GoalWrapperConfig WrapperConfig(const Scenario& scenario, const LatencyModel& latency) {
  planner::GoalWrapperConfig config = MakeGoalWrapperConfig(scenario);
  if (latency.kind == LatencyModel::Kind::kFixed) {
    constexpr int kDeterministicIterations = 3000;
    if (config.replanner.max_iterations == 0) config.replanner.max_iterations = kDeterministicIterations;
    config.replanner.max_time_s = std::max(config.replanner.max_time_s, 5.0);
    config.replanner.shortcut_time_s = std::max(config.replanner.shortcut_time_s, 1.0);
  }
  return config;
}

namespace {

planner::CollisionWorldConfig NearWorldConfig(const Scenario& scenario) {
  planner::CollisionWorldConfig config = MakeCollisionWorldConfig(scenario);
  config.human_margin_m = std::min(config.human_margin_m, scenario.grasp.final_human_margin_m);
  config.margin_m = std::min(config.margin_m, scenario.grasp.final_scene_margin_m);
  return config;
}

planner::GoalWrapperConfig NearWrapperConfig(const Scenario& scenario, const LatencyModel& latency) {
  planner::GoalWrapperConfig config = WrapperConfig(scenario, latency);
  config.min_speed_scale = 1.0;  // near the object by design: the approach speed limits
  return config;
}

}  // namespace

LoopWrappers::LoopWrappers(const planner::Kinematics& kinematics, const Scenario& scenario, const LatencyModel& latency)
    : far_world_(kinematics, MakeCollisionWorldConfig(scenario)),
      near_world_(kinematics, NearWorldConfig(scenario)),
      far_(far_world_, WrapperConfig(scenario, latency)),
      near_(near_world_, NearWrapperConfig(scenario, latency)) {}

planner::TickResult LoopWrappers::Tick(bool near, const Eigen::Isometry3d& T_base_goal,
                                       const core::JointState& measured, double dt_s,
                                       const planner::TickOptions& options) {
  if (near != near_active_) (near ? near_ : far_).Reset();
  near_active_ = near;
  return (near ? near_ : far_).Tick(T_base_goal, measured, dt_s, options);
}

namespace {

// spec.weight × the largest shortfall of `clearance` (infinite with nothing to keep clear of)
// at the grasp, halfway back and at the pre-grasp (ClearancePenaltySpec)
template <typename Clearance>
core::VfasTracker::CandidatePenalty ClearancePenalty(const ClearancePenaltySpec& spec, double pregrasp_offset_m,
                                                     Clearance clearance) {
  return [spec, pregrasp_offset_m, clearance](const Eigen::Isometry3d& T_base_grasp) {
    if (spec.weight <= 0.0) return 0.0;
    const auto shortfall = [&](double back_m, double needed_m) {
      const double c = clearance(T_base_grasp * Eigen::Translation3d(0.0, 0.0, -back_m), needed_m);
      return std::max(0.0, 1.0 - c / needed_m);
    };
    const double worst = std::max({shortfall(0.0, spec.grasp_clearance_m),
                                   shortfall(0.5 * pregrasp_offset_m, spec.grasp_clearance_m),
                                   shortfall(pregrasp_offset_m, spec.pregrasp_clearance_m)});
    return spec.weight * worst;
  };
}

}  // namespace

core::VfasTracker::CandidatePenalty HumanClearancePenalty(const planner::CollisionWorld& world,
                                                          const ClearancePenaltySpec& spec, double pregrasp_offset_m) {
  return ClearancePenalty(spec, pregrasp_offset_m,
                          [&world](const Eigen::Isometry3d& T, double) { return world.ToolClearanceToHuman(T); });
}

core::VfasTracker::CandidatePenalty ObjectClearancePenalty(const planner::CollisionWorld& world,
                                                           const ClearancePenaltySpec& spec, double pregrasp_offset_m) {
  return ClearancePenalty(
      spec, pregrasp_offset_m,
      [&world](const Eigen::Isometry3d& T, double needed_m) { return world.ToolClearanceToObjects(T, needed_m); });
}

core::VfasTracker::CandidatePenalty SceneClearancePenalty(const planner::CollisionWorld& world,
                                                          const ClearancePenaltySpec& spec, double pregrasp_offset_m) {
  return ClearancePenalty(
      spec, pregrasp_offset_m,
      [&world](const Eigen::Isometry3d& T, double needed_m) { return world.ToolClearanceToStatic(T, needed_m); });
}

core::VfasTracker::CandidatePenalty ArmClearancePenalty(const planner::CollisionWorld& world,
                                                        const ClearancePenaltySpec& spec, double pregrasp_offset_m,
                                                        const ArmReference& reference) {
  planner::IkOptions ik;  // a penalty, not a command: a tenth of a millimetre will do
  ik.max_iterations = 30;
  ik.position_tolerance_m = 1e-4;
  ik.rotation_tolerance_rad = 1e-3;
  return ClearancePenalty(spec, pregrasp_offset_m,
                          [&world, &reference, ik](const Eigen::Isometry3d& T, double needed_m) {
                            if (reference.q.size() == 0) return std::numeric_limits<double>::infinity();
                            Eigen::VectorXd q = reference.q;
                            // not reached from here (far, or past a limit): the planner's to find
                            // a way; counting it as blocked only reshuffled reachable grasps
                            if (!world.kinematics().SolveIkFrom(T, ik, &q)) {
                              return std::numeric_limits<double>::infinity();
                            }
                            return world.ArmClearance(q, needed_m);
                          });
}

core::VfasTracker::CandidatePenalty SumOfPenalties(core::VfasTracker::CandidatePenalty a,
                                                   core::VfasTracker::CandidatePenalty b) {
  return [a = std::move(a), b = std::move(b)](const Eigen::Isometry3d& T) { return a(T) + b(T); };
}

core::VfasTracker::CandidatePenalty LoopCandidatePenalty(const LoopWrappers& wrappers, const TrackerSpec& tracker,
                                                         double pregrasp_offset_m, bool with_human,
                                                         const planner::CollisionWorld& arm_world,
                                                         const ArmReference& arm) {
  const planner::CollisionWorld& near = wrappers.world(true);
  core::VfasTracker::CandidatePenalty penalty =
      SumOfPenalties(SumOfPenalties(ObjectClearancePenalty(near, tracker.object_penalty, pregrasp_offset_m),
                                    SceneClearancePenalty(near, tracker.scene_penalty, pregrasp_offset_m)),
                     ArmClearancePenalty(arm_world, tracker.arm_penalty, pregrasp_offset_m, arm));
  if (!with_human) return penalty;
  return SumOfPenalties(HumanClearancePenalty(wrappers.world(false), tracker.human_penalty, pregrasp_offset_m),
                        std::move(penalty));
}

void ApproachFeedForward::Start(double time_s) {
  shift_m_.setZero();
  time_s_ = time_s;
}

Eigen::Vector3d ApproachFeedForward::Advance(double time_s, const Eigen::Vector3d& velocity_mps, double lead_s) {
  shift_m_ += velocity_mps * std::max(0.0, time_s - time_s_);
  time_s_ = std::max(time_s_, time_s);
  return shift_m_ + velocity_mps * lead_s;
}

void GripperSelfFilter::Apply(const Eigen::Isometry3d& T_base_tcp, double width_m, core::RgbdFrame* frame) {
  constexpr double kMarginM = 0.006;
  const core::PandaHandGeometry h;
  const double half = 0.5 * width_m;
  boxes_.clear();
  for (const double side : {1.0, -1.0}) {
    const double y0 = side * (half - kMarginM), y1 = side * (half + h.finger_thickness_m + kMarginM);
    boxes_.emplace_back(Eigen::Vector3d(-h.finger_half_width_x_m - kMarginM, std::min(y0, y1), h.finger_z_min_m - kMarginM),
                        Eigen::Vector3d(h.finger_half_width_x_m + kMarginM, std::max(y0, y1), h.finger_z_max_m + kMarginM));
  }
  boxes_.emplace_back(Eigen::Vector3d(-h.palm_half_x_m - kMarginM, -h.palm_half_y_m - kMarginM, h.palm_z_max_m - 0.1),
                      Eigen::Vector3d(h.palm_half_x_m + kMarginM, h.palm_half_y_m + kMarginM, h.palm_z_max_m + kMarginM));
  const Eigen::Isometry3d T_tcp_camera = T_base_tcp.inverse() * frame->T_base_camera;
  const Eigen::Matrix3f R = T_tcp_camera.linear().cast<float>();
  const Eigen::Vector3f t = T_tcp_camera.translation().cast<float>();
  const core::CameraIntrinsics& k = frame->intrinsics;
  cv::Mat& depth = frame->depth;
  for (int v = 0; v < depth.rows; ++v) {
    float* row = depth.ptr<float>(v);
    const float y_over_z = static_cast<float>((v - k.cy) / k.fy);
    for (int u = 0; u < depth.cols; ++u) {
      const float z = row[u];
      if (!(z > 0.f)) continue;
      const Eigen::Vector3f p = R * Eigen::Vector3f(static_cast<float>((u - k.cx) / k.fx) * z, y_over_z * z, z) + t;
      for (const Eigen::AlignedBox3d& box : boxes_) {
        if (box.contains(p.cast<double>())) {
          row[u] = 0.f;
          break;
        }
      }
    }
  }
}

double MillisecondsSince(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
}

nlohmann::json Stats(std::vector<double> values) {
  if (values.empty()) return nullptr;
  std::sort(values.begin(), values.end());
  const auto quantile = [&](double q) {
    return values[static_cast<std::size_t>(std::lround(q * static_cast<double>(values.size() - 1)))];
  };
  const double mean = std::accumulate(values.begin(), values.end(), 0.0) / static_cast<double>(values.size());
  return {{"mean", mean}, {"p50", quantile(0.5)}, {"p95", quantile(0.95)}, {"max", values.back()},
          {"count", values.size()}};
}

nlohmann::json TimingsJson(const core::StepTimings& t) {
  return {{"flow", t.flow_ms}, {"backproject", t.backproject_ms}, {"crop", t.crop_ms},
          {"evaluate", t.evaluate_ms}, {"score", t.score_ms}, {"total", t.total_ms}};
}

}  // namespace vfas::app
