// `vfas run`: one closed-loop episode on the twin (app/episode_runner.h).

#include <cstdint>
#include <cstdio>
#include <iostream>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "app/commands.h"
#include "app/episode_runner.h"
#include "app/live_runner.h"
#include "app/scenario.h"
#include "app/track_runner.h"
#include "hw/live_backend.h"
#include "hw/tum_recording.h"

namespace vfas::app::cli {
namespace {

struct RunArgs {
  std::string scenario_path;
  EpisodeOptions options;
  std::string latency;
  std::string method;
  double duration_s = 0.0;
  std::uint64_t seed = 0;
  std::vector<std::string> settings;  // --set KEY.PATH=YAML_VALUE, in order
  bool no_traces = false;
  CLI::Option* duration_opt = nullptr;
  CLI::Option* seed_opt = nullptr;
};

// "" when `text` is a latency LatencyModel::Parse accepts, else why not (for CLI11).
std::string CheckLatency(const std::string& text) {
  try {
    LatencyModel::Parse(text);
    return "";
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
}

double Number(const nlohmann::json& j, const char* key) {
  return j.contains(key) && j[key].is_number() ? j[key].get<double>() : 0.0;
}

// backend: replay: the scenario's tracker on its recording, with the recorded seeds.
int ReplayScenario(const RunArgs& args, const Scenario& scenario, const EpisodeOptions& options) {
  if (!options.video_path.empty() || !options.record_dir.empty()) {
    std::cerr << "error: " << args.scenario_path << ": backend replay takes neither --video nor --record "
              << "(`vfas track RECORDING --video` draws a recording)\n";
    return kExitBadInput;
  }
  nlohmann::json summary;
  try {
    summary = RunReplayEpisode(scenario, options.json_path);
  } catch (const hw::RecordingError& e) {
    std::cerr << "error: " << args.scenario_path << ": replay.path: " << e.what() << "\n";
    return kExitBadInput;
  } catch (const std::invalid_argument& e) {
    std::cerr << "error: " << args.scenario_path << ": " << e.what() << "\n";
    return kExitBadInput;
  }
  std::printf("%s (replay of %s, %s evaluator): %d of %d frames tracked (mean score %.3f, %.1f ms per step)\n",
              scenario.name.c_str(), summary["recording"].get<std::string>().c_str(),
              summary["evaluator"].get<std::string>().c_str(), summary["frames_valid"].get<int>(),
              summary["frames_stepped"].get<int>(), summary["mean_score"].get<double>(),
              summary["mean_step_ms"].get<double>());
  if (!options.json_path.empty()) std::printf("summary: %s\n", options.json_path.c_str());
  return kExitOk;
}

// backend: live: the closed loop on the devices of the scenario's `live` section.
int LiveScenario(const RunArgs& args, const Scenario& scenario, const EpisodeOptions& options) {
  if (!options.video_path.empty() || !options.record_dir.empty()) {
    std::cerr << "error: " << args.scenario_path << ": backend live takes neither --video nor --record yet\n";
    return kExitBadInput;
  }
  if (options.method && *options.method != EpisodeMethod::kVfas) {
    std::cerr << "error: " << args.scenario_path << ": backend live runs method vfas only\n";
    return kExitBadInput;
  }
  LiveOptions live;
  live.json_path = options.json_path;
  live.duration_s = options.duration_s;
  live.latency = options.latency;
  live.traces = options.traces;
  nlohmann::json summary;
  try {
    summary = RunLiveEpisode(scenario, live);
  } catch (const std::invalid_argument& e) {
    std::cerr << "error: " << args.scenario_path << ": backend live: " << e.what() << "\n";
    return kExitBadInput;
  } catch (const std::runtime_error& e) {
    std::cerr << "error: " << args.scenario_path << ": backend live: " << e.what() << "\n";
    return kExitBadInput;
  }
  const nlohmann::json& safety = summary["safety"];
  std::printf("%s (live: camera %s, robot %s, %s clock%s): %s (state machine %s, watchdog %s)\n", scenario.name.c_str(),
              summary["camera"].get<std::string>().c_str(), summary["robot_port"].get<std::string>().c_str(),
              summary["clock"].get<std::string>().c_str(), safety["dry_run"].get<bool>() ? ", dry run" : "",
              summary["outcome"].get<std::string>().c_str(), summary["state_machine_outcome"].get<std::string>().c_str(),
              summary["watchdog"]["status"].get<std::string>().c_str());
  std::printf("%.2f s, %d tracker iterations; commands sent %lld, suppressed %lld, limited %lld\n",
              Number(summary, "duration_s"), summary["loop"]["iterations"].get<int>(),
              static_cast<long long>(safety["commands_sent"].get<std::int64_t>()),
              static_cast<long long>(safety["commands_suppressed"].get<std::int64_t>()),
              static_cast<long long>(safety["commands_limited"].get<std::int64_t>()));
  if (!options.json_path.empty()) std::printf("summary: %s\n", options.json_path.c_str());
  return kExitOk;
}

int RunEpisodeCommand(RunArgs& args) {
  EpisodeOptions options = args.options;
  if (!args.latency.empty()) options.latency = LatencyModel::Parse(args.latency);
  if (!args.method.empty()) options.method = ParseEpisodeMethod(args.method);
  if (*args.duration_opt) options.duration_s = args.duration_s;
  options.traces = !args.no_traces;
  std::vector<ScenarioOverride> overrides;
  for (const std::string& setting : args.settings) {
    const std::size_t equals = setting.find('=');
    if (equals == std::string::npos || equals == 0) {
      std::cerr << "error: --set " << setting << ": expected KEY.PATH=YAML_VALUE, e.g. --set human.participant=p3\n";
      return kExitBadInput;
    }
    overrides.push_back({setting.substr(0, equals), setting.substr(equals + 1)});
  }
  // the scenario's own seed, so that the seeds derived from it (turntable, human) follow
  if (*args.seed_opt) overrides.push_back({"seed", std::to_string(args.seed)});
  Scenario scenario;
  try {
    scenario = LoadScenario(args.scenario_path, overrides);
  } catch (const ScenarioError& e) {
    std::cerr << "error: " << e.what() << "\n";
    return kExitBadInput;
  }
  if (scenario.backend.kind == BackendKind::kReplay) return ReplayScenario(args, scenario, options);
  if (scenario.backend.kind == BackendKind::kLive) return LiveScenario(args, scenario, options);
  nlohmann::json summary;
  try {
    summary = RunEpisode(scenario, options);
  } catch (const hw::RecordingError& e) {
    std::cerr << "error: --record: " << e.what() << "\n";
    return kExitBadInput;
  } catch (const std::invalid_argument& e) {
    std::cerr << "error: " << args.scenario_path << ": " << e.what() << "\n";
    return kExitBadInput;
  }
  const nlohmann::json& step_ms = summary["loop"]["step_ms"];
  std::printf("%s (%s, %s latency, %s evaluator): %s (judge %s, state machine %s)\n", scenario.name.c_str(),
              summary["method"].get<std::string>().c_str(), summary["latency"].get<std::string>().c_str(),
              summary["evaluator"].get<std::string>().c_str(), summary["outcome"].get<std::string>().c_str(),
              summary["judge_outcome"].get<std::string>().c_str(),
              summary["state_machine_outcome"].get<std::string>().c_str());
  std::printf("%.2f s simulated in %.2f s wall; %d tracker iterations", Number(summary, "simulated_s"),
              Number(summary, "wall_s"), summary["loop"]["iterations"].get<int>());
  if (step_ms.is_object()) {
    std::printf(", Step %.1f ms mean / %.1f ms p95 (%.0f Hz wall), loop %.1f Hz simulated", Number(step_ms, "mean"),
                Number(step_ms, "p95"), Number(summary["loop"], "step_wall_hz"), Number(summary["loop"], "simulated_hz"));
  }
  std::printf("\n");
  if (summary["time_to_success_s"].is_number()) {
    std::printf("time to success: %.2f s\n", summary["time_to_success_s"].get<double>());
  }
  if (!options.video_path.empty()) std::printf("video: %s\n", options.video_path.c_str());
  if (!options.json_path.empty()) std::printf("summary: %s\n", options.json_path.c_str());
  return kExitOk;
}

}  // namespace

Command AddRunCommand(CLI::App& app) {
  auto args = std::make_shared<RunArgs>();
  CLI::App* cmd = app.add_subcommand(
      "run", "run a closed-loop grasp or handover episode on the twin: wrist camera -> VFAS tracker -> state "
             "machine -> goal wrapper -> robot, judged from physics");
  cmd->add_option("scenario", args->scenario_path, "scenario YAML file (with a `judge` naming the target)")->required();
  cmd->add_option("--video", args->options.video_path,
                  "write an MP4: third-person view | wrist RGB with candidates and the tracked grasp | wrist depth | "
                  "score, region scale and speed over time");
  cmd->add_option("--record", args->options.record_dir,
                  "write the frames the tracker steps on, its seeds and the joint states as a recording (TUM RGB-D "
                  "layout, docs/hardware.md); a scenario with `backend: replay` replays it");
  cmd->add_option("--json", args->options.json_path,
                  "write the summary: outcome, times, loop-rate statistics, per-iteration traces");
  args->seed_opt = cmd->add_option("--seed", args->seed,
                                   "random seed: sets the scenario's `seed` (after any --set), which every random "
                                   "choice derives from");
  cmd->add_option("--latency", args->latency,
                  "when the tracker's result applies in simulated time: 'measured' (its wall time; the default "
                  "unless the scenario says otherwise) or 'fixed:50ms' (deterministic runs)")
      ->check(CLI::Validator(
          [](std::string& text) { return CheckLatency(text); }, "measured|fixed:<N>ms|fixed:<S>s", "latency"));
  cmd->add_option("--method", args->method, "vfas (closed loop) or open_loop (the seed proposal executed blind)")
      ->check(CLI::IsMember({"vfas", "open_loop"}));
  args->duration_opt = cmd->add_option("--duration", args->duration_s, "simulated seconds at most (overrides the scenario)")
                           ->check(CLI::PositiveNumber);
  cmd->add_option("--set", args->settings,
                  "KEY.PATH=YAML_VALUE: change a scenario value before it is read, e.g. --set tracker.evaluator=learned "
                  "(repeatable, applied in order)")
      ->expected(1)
      ->multi_option_policy(CLI::MultiOptionPolicy::TakeAll);
  cmd->add_flag("--no-traces", args->no_traces, "leave the per-iteration traces out of the summary");
  return {cmd, [args] { return RunEpisodeCommand(*args); }};
}

}  // namespace vfas::app::cli
