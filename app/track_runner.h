#pragma once

/// @file
/// `vfas track RECORDING --seed-pose "x y z qx qy qz qw"`: the VFAS tracker alone on a
/// recording (hw/tum_recording.h: ours, or any TUM-layout recording with a camera.yaml), frame
/// by frame as fast as possible, the goal fed back as the next seed (the paper's G_s update).
/// Writes the tracked grasp trajectory as JSON and a video: the wrist RGB with the candidates
/// and the tracked grasp drawn | the depth | score, region scale and speed over time.

#include <cstdint>
#include <string>

#include <Eigen/Geometry>
#include <nlohmann/json.hpp>

#include "app/scenario.h"
#include "core/vfas_tracker.h"
#include "hw/replay_backend.h"
#include "hw/tum_recording.h"

namespace vfas::app {

/// What `vfas track` runs and writes.
struct TrackOptions {
  std::string recording_dir;
  /// The first seed, in the recording's base frame (the camera's frame when the recording has
  /// no extrinsics).
  Eigen::Isometry3d T_base_seed = Eigen::Isometry3d::Identity();
  EvaluatorKind evaluator = EvaluatorKind::kLearned;
  /// kLearned: the weights file; empty: the shipped model (core::learned::DefaultEvaluatorWeightsPath).
  std::string weights_path;
  core::VfasTrackerConfig tracker;  ///< defaults: FACTS.md §1
  /// Feed each valid goal back as the next seed; false: every frame around the first seed.
  bool follow = true;
  /// Seed every frame with the one recorded with it (tracker_seeds.txt, which `vfas run
  /// --record` writes): the closed loop's own seeds, so the output compares with the recorded
  /// run's. T_base_seed and follow are then unused; a frame without a seed is an error.
  bool recorded_seeds = false;
  /// kFast: frames as fast as the tracker takes them; kRecorded: at the recording's rate (a
  /// late tracker skips frames, as on a live camera).
  hw::ReplayRate rate = hw::ReplayRate::kFast;
  hw::RecordingReaderConfig reader;
  int max_frames = 0;              ///< 0: all
  std::string video_path;          ///< MP4; empty: none
  std::string json_path;           ///< per-frame trajectory; empty: none
  double video_max_depth_m = 1.0;  ///< far end of the depth panel's colours, m
  int video_height = 360;          ///< panel height, pixels

  /// Throws std::invalid_argument naming the bad field.
  void Validate() const;
};

/// Parses "x y z qx qy qz qw" (metres, a unit quaternion; TUM's order) into a pose. Throws
/// std::invalid_argument quoting the text unless it is exactly 7 finite numbers with a
/// quaternion of norm 1 ± 1e-3 (normalised then).
Eigen::Isometry3d ParseSeedPose(const std::string& text);

/// Runs the tracker over the recording and returns the summary, also written to
/// options.json_path when set: the recording and its camera, what the reader left out, the
/// evaluator, the seed, counts, mean timings, and "frames": per frame the timestamp, status,
/// pose (the goal), raw pose, seed, score, q̄, q_sp, region scale, draws, velocity near the seed
/// (null when not measured), points and timings (ms). Throws hw::RecordingError for a
/// recording that cannot be read, std::invalid_argument for bad options, std::runtime_error
/// for an evaluator that cannot be loaded or output that cannot be written.
nlohmann::json RunTrack(const TrackOptions& options);

/// `vfas run` on a scenario with `backend: replay`: the scenario's tracker (its evaluator, its
/// configuration and the seed a twin run of the scenario derives for it) on the recording
/// `replay.path` at `replay.rate`, each frame seeded with its recorded seed. The recording is
/// one `vfas run --record` wrote: under a fixed latency the output (RunTrack's summary, with
/// "backend": "replay") equals the recorded run's traces. Commands are neither computed nor
/// sent. Throws as RunTrack, and hw::RecordingError when the recording has no tracker seeds.
nlohmann::json RunReplayEpisode(const Scenario& scenario, const std::string& json_path);

}  // namespace vfas::app
