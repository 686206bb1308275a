#pragma once

/// @file
/// `vfas sim`: runs a scenario open loop on the twin (the robot follows its scripted joint
/// trajectory) and writes what was asked for: a video, image frames, a JSON summary.

#include <cstdint>
#include <optional>
#include <string>

#include <nlohmann/json.hpp>

#include "app/scenario.h"

namespace vfas::app {

/// What `vfas sim` writes besides running.
struct SimOptions {
  std::string video_path;    ///< MP4: third-person view | wrist RGB | wrist depth; empty: none
  std::string frames_dir;    ///< PNG frames (view, wrist RGB, wrist depth in mm as 16-bit); empty: none
  std::string json_path;     ///< summary; empty: none
  std::optional<double> duration_s;  ///< overrides the scenario's
  std::optional<std::uint64_t> seed;  ///< overrides the scenario's
};

/// Runs the scenario and returns its summary (also written to options.json_path when set):
/// scenario, seed, simulated and wall time, real-time factor, final joint state, TCP pose,
/// gripper state, final object poses, frame counts and the renderer used.
/// Throws std::invalid_argument for configuration the twin rejects, std::runtime_error for
/// I/O failures.
nlohmann::json RunSim(const Scenario& scenario, const SimOptions& options);

}  // namespace vfas::app
