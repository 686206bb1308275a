#include "app/track_runner.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <memory>
#include <sstream>
#include <stdexcept>
#include <vector>

#include <spdlog/spdlog.h>

#include "app/episode_runner.h"
#include "app/episode_video.h"
#include "app/summary_json.h"
#include "app/video.h"
#include "hw/replay_backend.h"

namespace vfas::app {
namespace {

nlohmann::json Vector3Json(const Eigen::Vector3d& v) { return {v.x(), v.y(), v.z()}; }

nlohmann::json StepJson(int index, const core::VfasStepResult& r) {
  nlohmann::json j;
  j["index"] = index;
  j["timestamp_s"] = r.timestamp_s;
  j["status"] = std::string(core::ToString(r.status));
  j["pose"] = PoseJson(r.T_base_grasp);
  j["pose_raw"] = PoseJson(r.T_base_grasp_raw);
  j["seed"] = PoseJson(r.T_base_seed);
  j["score"] = r.score;
  j["quality_mean"] = r.quality_mean;
  j["quality_spread"] = r.quality_spread;
  j["region_scale"] = r.region_scale;
  j["num_draws"] = r.num_draws;
  j["velocity_mps"] = r.motion.valid ? Vector3Json(r.motion.v_base_mps) : nlohmann::json();
  j["seed_shift_m"] = Vector3Json(r.seed_shift_m);
  j["num_scene_points"] = r.num_scene_points;
  j["num_crop_points"] = r.num_crop_points;
  const core::StepTimings& t = r.timings;
  j["timings_ms"] = {{"flow", t.flow_ms},         {"backproject", t.backproject_ms}, {"crop", t.crop_ms},
                     {"evaluate", t.evaluate_ms}, {"score", t.score_ms},             {"total", t.total_ms}};
  return j;
}

}  // namespace

void TrackOptions::Validate() const {
  if (recording_dir.empty()) throw std::invalid_argument("track: the recording folder is required");
  if (!T_base_seed.matrix().allFinite()) throw std::invalid_argument("track: the seed pose is not finite");
  if (max_frames < 0) throw std::invalid_argument("track: max_frames must be >= 0, got " + std::to_string(max_frames));
  if (!(std::isfinite(video_max_depth_m) && video_max_depth_m > 0.0)) {
    throw std::invalid_argument("track: video_max_depth_m must be positive");
  }
  if (video_height < 16 || video_height > 4096) {
    throw std::invalid_argument("track: video_height must be in [16, 4096], got " + std::to_string(video_height));
  }
  if (!weights_path.empty() && evaluator != EvaluatorKind::kLearned) {
    throw std::invalid_argument("track: only the learned evaluator takes weights");
  }
  tracker.Validate();
  reader.Validate();
}

Eigen::Isometry3d ParseSeedPose(const std::string& text) {
  const auto fail = [&text]() -> Eigen::Isometry3d {
    throw std::invalid_argument("bad seed pose '" + text +
                                "': expected 7 numbers \"x y z qx qy qz qw\" (metres, a unit quaternion)");
  };
  std::istringstream in(text);
  std::vector<double> v;
  for (std::string token; in >> token;) {
    char* end = nullptr;
    const double x = std::strtod(token.c_str(), &end);
    if (end != token.c_str() + token.size() || !std::isfinite(x)) return fail();
    v.push_back(x);
  }
  if (v.size() != 7) return fail();
  const Eigen::Quaterniond q(v[6], v[3], v[4], v[5]);
  if (std::abs(q.norm() - 1.0) > 1e-3) return fail();
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = q.normalized().toRotationMatrix();
  T.translation() = Eigen::Vector3d(v[0], v[1], v[2]);
  return T;
}

nlohmann::json RunTrack(const TrackOptions& options) {
  options.Validate();
  const auto wall_start = std::chrono::steady_clock::now();
  const hw::RecordingReader reader(options.recording_dir, options.reader);
  std::unique_ptr<core::GraspEvaluator> evaluator = MakeGraspEvaluator(options.evaluator, options.weights_path);
  core::VfasTracker tracker(options.tracker, *evaluator);
  hw::ReplaySource source(reader, options.rate);
  if (options.recorded_seeds && !reader.has_tracker_seeds()) {
    throw hw::RecordingError((reader.dir() / hw::kTrackerSeedsFile).string() +
                             ": no tracker seeds (a `vfas run --record` recording has them; else give a seed pose)");
  }

  // the video runs at the recording's frame rate
  const std::vector<hw::RecordedFrame>& listed = reader.frames();
  const double span_s = listed.back().timestamp_s - listed.front().timestamp_s;
  const double fps = listed.size() > 1 && span_s > 0.0
                         ? std::clamp(static_cast<double>(listed.size() - 1) / span_s, 1.0, 120.0)
                         : 30.0;
  std::unique_ptr<Mp4Writer> video;
  if (!options.video_path.empty()) video = std::make_unique<Mp4Writer>(options.video_path, fps);

  nlohmann::json frames = nlohmann::json::array();
  std::vector<ChartSample> chart;
  Eigen::Isometry3d T_seed = options.T_base_seed;
  std::optional<Eigen::Isometry3d> T_last_goal;  // of the last valid step
  int stepped = 0, valid = 0;
  double total_ms = 0.0, score_sum = 0.0;
  cv::Mat overlay;
  while (options.max_frames == 0 || stepped < options.max_frames) {
    const std::optional<core::RgbdFrame> frame = source.Next();
    if (!frame) break;
    if (options.recorded_seeds) {
      const std::optional<Eigen::Isometry3d> recorded = reader.TrackerSeedAt(frame->timestamp_s);
      if (!recorded) {
        throw hw::RecordingError((reader.dir() / hw::kTrackerSeedsFile).string() + ": no seed for the frame at " +
                                 hw::FormatTimestamp(frame->timestamp_s) + " s");
      }
      T_seed = *recorded;
    }
    // (frame, seed) -> the tracked grasp
    const core::VfasStepResult& r = tracker.Step(*frame, T_seed);
    frames.push_back(StepJson(stepped, r));
    total_ms += r.timings.total_ms;
    if (r.valid()) {
      ++valid;
      score_sum += r.score;
      T_last_goal = r.T_base_grasp;
      if (options.follow) T_seed = r.T_base_grasp;
    }
    chart.push_back({r.timestamp_s - listed.front().timestamp_s, r.score, r.region_scale,
                     r.motion.valid ? r.motion.v_base_mps.norm() : 0.0});
    if (video) {
      overlay = frame->color.clone();
      DrawGraspOverlay(*frame, r.candidates, r.T_base_seed,
                       r.valid() ? std::optional<Eigen::Isometry3d>(r.T_base_grasp) : std::nullopt, &overlay);
      char status[96];
      std::snprintf(status, sizeof(status), "frame %d/%d  %s  S %.2f", stepped + 1, reader.num_frames(),
                    std::string(core::ToString(r.status)).c_str(), r.score);
      const int h = options.video_height;
      video->Write(ComposePanels({{overlay, "wrist RGB, tracked grasp"},
                                  {ColorizeDepth(frame->depth, options.video_max_depth_m), "depth", true},
                                  {DrawStripChart(chart, span_s, h * 4 / 3, h, status), "score / region / speed", true}},
                                 h, chart.back().t_s));
    }
    ++stepped;
  }

  nlohmann::json summary;
  summary["recording"] = std::filesystem::absolute(options.recording_dir).lexically_normal().string();
  const hw::RecordingCamera& camera = reader.camera();
  const core::CameraIntrinsics& k = camera.intrinsics;
  summary["camera"] = {{"width", k.width}, {"height", k.height}, {"fx", k.fx},
                       {"fy", k.fy},       {"cx", k.cx},         {"cy", k.cy},
                       {"depth_scale", camera.depth_scale}};
  const hw::RecordingStats& stats = reader.stats();
  summary["reader"] = {{"rgb_images", stats.rgb_images},
                       {"depth_images", stats.depth_images},
                       {"unpaired_rgb", stats.unpaired_rgb},
                       {"unpaired_depth", stats.unpaired_depth},
                       {"frames_without_pose", stats.frames_without_pose},
                       {"camera_poses", stats.has_poses ? "per frame" : camera.T_base_camera ? "fixed" : "origin"}};
  summary["evaluator"] = EvaluatorName(options.evaluator);
  summary["follow"] = options.follow;
  summary["recorded_seeds"] = options.recorded_seeds;
  summary["rate"] = hw::ReplayRateName(options.rate);
  if (options.rate == hw::ReplayRate::kRecorded) summary["frames_skipped"] = source.frames_skipped();
  summary["tracker_seed"] = options.tracker.seed;
  summary["seed_pose"] = PoseJson(options.T_base_seed);
  summary["frames_available"] = reader.num_frames();
  summary["frames_stepped"] = stepped;
  summary["frames_valid"] = valid;
  summary["mean_score"] = valid > 0 ? score_sum / valid : 0.0;
  summary["mean_step_ms"] = stepped > 0 ? total_ms / stepped : 0.0;
  summary["last_valid_pose"] = T_last_goal ? PoseJson(*T_last_goal) : nlohmann::json();
  summary["wall_s"] = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start).count();
  if (video) {
    summary["video"] = options.video_path;
    summary["video_fps"] = fps;
  }
  summary["frames"] = std::move(frames);
  if (!options.json_path.empty()) WriteSummaryJson(options.json_path, summary);
  return summary;
}

nlohmann::json RunReplayEpisode(const Scenario& scenario, const std::string& json_path) {
  if (scenario.backend.kind != BackendKind::kReplay) {
    throw std::invalid_argument("RunReplayEpisode: the scenario's backend is not replay");
  }
  TrackOptions options;
  options.recording_dir = scenario.backend.replay.path;
  options.evaluator = scenario.tracker.evaluator;
  options.weights_path = scenario.tracker.weights_path;
  options.tracker = EpisodeTrackerConfig(scenario, scenario.seed);
  options.recorded_seeds = true;
  options.rate = scenario.backend.replay.rate;
  nlohmann::json summary = RunTrack(options);
  summary["backend"] = "replay";
  summary["scenario"] = scenario.name;
  summary["seed"] = scenario.seed;
  if (!json_path.empty()) WriteSummaryJson(json_path, summary);
  return summary;
}

}  // namespace vfas::app
