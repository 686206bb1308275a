#include "app/campaign_runner.h"

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iostream>
#include <map>
#include <optional>
#include <regex>
#include <set>
#include <sstream>
#include <stdexcept>
#include <thread>
#include <variant>

#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include "app/yaml_reader.h"

extern char** environ;

namespace vfas::app {

namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using Clock = std::chrono::steady_clock;

constexpr char kManifestFormat[] = "vfas-campaign/1";
constexpr std::size_t kOutputTailBytes = 4000;

double Seconds(Clock::duration d) { return std::chrono::duration<double>(d).count(); }

std::string ReadFile(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error("cannot read '" + path.string() + "'");
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

// Writes through a temporary file and a rename, so a reader never sees half a file.
void WriteFileAtomically(const fs::path& path, const std::string& text) {
  const fs::path temporary = path.string() + ".tmp";
  {
    std::ofstream out(temporary, std::ios::binary);
    out << text;
    if (!out) throw std::runtime_error("cannot write '" + temporary.string() + "'");
  }
  fs::rename(temporary, path);
}

json ReadJsonFile(const fs::path& path) {
  const std::string text = ReadFile(path);
  try {
    return json::parse(text);
  } catch (const json::exception& e) {
    throw std::runtime_error("'" + path.string() + "' is not JSON: " + e.what());
  }
}

std::string Tail(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return "";
  in.seekg(0, std::ios::end);
  const std::streamoff size = in.tellg();
  const std::streamoff start = std::max<std::streamoff>(0, size - static_cast<std::streamoff>(kOutputTailBytes));
  in.seekg(start);
  std::string text(static_cast<std::size_t>(size - start), '\0');
  in.read(text.data(), static_cast<std::streamsize>(text.size()));
  return text;
}

std::string Duration(double s) {
  const long total = static_cast<long>(s + 0.5);
  char text[32];
  if (total >= 3600) {
    std::snprintf(text, sizeof(text), "%ldh%02ldm", total / 3600, (total / 60) % 60);
  } else {
    std::snprintf(text, sizeof(text), "%ldm%02lds", total / 60, total % 60);
  }
  return text;
}

// "0007_turntable_mug__turntable.riders_0_.radius_m=0.06__try2": the index keeps names unique
// and in campaign order; the id is kept readable.
std::string FileStem(std::size_t index, std::size_t episode_count, const std::string& id) {
  const int width = std::max<int>(4, static_cast<int>(std::to_string(episode_count - 1).size()));
  std::string stem = std::to_string(index);
  stem.insert(0, static_cast<std::size_t>(std::max(0, width - static_cast<int>(stem.size()))), '0');
  stem += "_";
  for (const char c : id) {
    if (c == '/') {
      stem += "__";
    } else if (std::isalnum(static_cast<unsigned char>(c)) || c == '.' || c == '=' || c == '-' || c == '+') {
      stem += c;
    } else {
      stem += '_';
    }
  }
  return stem;
}

std::string OwnExecutable() {
  std::error_code error;
  const fs::path self = fs::read_symlink("/proc/self/exe", error);
  if (error) throw std::runtime_error("cannot find this program's path (/proc/self/exe): " + error.message());
  return self.string();
}

std::string ExecutableOr(const std::string& executable) {
  if (executable.empty()) return OwnExecutable();
  if (access(executable.c_str(), X_OK) != 0) {
    throw std::invalid_argument("episode executable '" + executable + "' is not an executable file");
  }
  return fs::absolute(executable).lexically_normal().string();
}

// ---- child processes -------------------------------------------------------------------

struct ProcessSpec {
  std::vector<std::string> argv;
  std::string log_path;  // stdout and stderr
  std::string cwd;       // "" : this process's
  double timeout_s = 0.0;
};

struct ProcessResult {
  std::string start_error;  // "" when it started
  int exit_code = -1;       // -1: killed by a signal or never started
  int signal = 0;
  bool timed_out = false;
  double wall_s = 0.0;
};

// Runs `specs`, at most `jobs` at once (stdin from /dev/null), and calls on_done(i, result) in
// this thread as each ends. A process past its timeout is killed (SIGKILL).
void RunProcesses(const std::vector<ProcessSpec>& specs, int jobs,
                  const std::function<void(std::size_t, const ProcessResult&)>& on_done) {
  struct Running {
    std::size_t spec = 0;
    pid_t pid = 0;
    Clock::time_point start;
  };
  std::vector<Running> running;
  // a failure here (on_done throwing, waitpid failing) leaves no child behind
  struct KillOnUnwind {
    std::vector<Running>& running;
    ~KillOnUnwind() {
      for (const Running& r : running) {
        kill(r.pid, SIGKILL);
        int status = 0;
        while (waitpid(r.pid, &status, 0) < 0 && errno == EINTR) {
        }
      }
    }
  } kill_on_unwind{running};
  std::size_t next = 0;
  while (next < specs.size() || !running.empty()) {
    while (next < specs.size() && static_cast<int>(running.size()) < jobs) {
      const ProcessSpec& spec = specs[next];
      std::vector<char*> argv;
      for (const std::string& arg : spec.argv) argv.push_back(const_cast<char*>(arg.c_str()));
      argv.push_back(nullptr);
      posix_spawn_file_actions_t actions;
      posix_spawn_file_actions_init(&actions);
      posix_spawn_file_actions_addopen(&actions, STDIN_FILENO, "/dev/null", O_RDONLY, 0);
      posix_spawn_file_actions_addopen(&actions, STDOUT_FILENO, spec.log_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
      posix_spawn_file_actions_adddup2(&actions, STDOUT_FILENO, STDERR_FILENO);
      if (!spec.cwd.empty()) posix_spawn_file_actions_addchdir_np(&actions, spec.cwd.c_str());
      pid_t pid = 0;
      const Clock::time_point start = Clock::now();
      const int error = posix_spawnp(&pid, argv[0], &actions, nullptr, argv.data(), environ);
      posix_spawn_file_actions_destroy(&actions);
      if (error != 0) {
        ProcessResult result;
        result.start_error = "cannot start '" + spec.argv[0] + "': " + std::strerror(error);
        on_done(next++, result);
        continue;
      }
      running.push_back({next++, pid, start});
    }
    bool any_ended = false;
    for (auto it = running.begin(); it != running.end();) {
      int status = 0;
      const pid_t ended = waitpid(it->pid, &status, WNOHANG);
      const ProcessSpec& spec = specs[it->spec];
      ProcessResult result;
      result.wall_s = Seconds(Clock::now() - it->start);
      if (ended == 0 && spec.timeout_s > 0.0 && result.wall_s > spec.timeout_s) {
        kill(it->pid, SIGKILL);
        while (waitpid(it->pid, &status, 0) < 0 && errno == EINTR) {
        }
        result.timed_out = true;
      } else if (ended == 0 || (ended < 0 && errno == EINTR)) {
        ++it;
        continue;
      } else if (ended < 0) {
        throw std::runtime_error("waitpid failed for '" + spec.argv[0] + "': " + std::strerror(errno));
      }
      if (!result.timed_out) {
        if (WIFEXITED(status)) result.exit_code = WEXITSTATUS(status);
        if (WIFSIGNALED(status)) result.signal = WTERMSIG(status);
      }
      const std::size_t index = it->spec;
      it = running.erase(it);
      any_ended = true;
      on_done(index, result);
    }
    if (!any_ended && !running.empty()) std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
}

// ---- progress ---------------------------------------------------------------------------

class Progress final {
 public:
  Progress(std::ostream& out, ProgressMode mode, std::size_t total)
      : out_(out), total_(total), start_(Clock::now()) {
    if (mode == ProgressMode::kAuto) {
      mode = &out == &std::cerr && isatty(STDERR_FILENO) ? ProgressMode::kBar : ProgressMode::kLines;
    }
    if (mode == ProgressMode::kBar && total == 0) mode = ProgressMode::kLines;  // messages only
    mode_ = mode;
    if (mode_ == ProgressMode::kBar) Draw();
  }

  // One episode ended (or was taken over from an earlier run).
  void Finished(const EpisodeRecord& r, bool success) {
    ++done_;
    successes_ += success;
    not_run_ += r.status != EpisodeStatus::kFinished;
    if (mode_ == ProgressMode::kNone) return;
    std::string line = r.id + ": " + r.outcome;
    if (r.status != EpisodeStatus::kFinished) line += " (" + r.error + ")";
    if (mode_ == ProgressMode::kLines) {
      out_ << "[" << done_ << "/" << total_ << "] " << line << "  | " << Summary() << "\n" << std::flush;
      return;
    }
    if (r.status != EpisodeStatus::kFinished) Message("episode " + line);
    Draw();
  }

  // A line of its own (above the bar).
  void Message(const std::string& line) {
    if (mode_ == ProgressMode::kNone) return;
    if (mode_ == ProgressMode::kBar) {
      out_ << "\r" << std::string(width_, ' ') << "\r" << line << "\n";
      Draw();
    } else {
      out_ << line << "\n" << std::flush;
    }
  }

  void End() {
    if (mode_ == ProgressMode::kBar) out_ << "\n" << std::flush;
  }

 private:
  std::string Summary() const {
    const double elapsed_s = Seconds(Clock::now() - start_);
    std::string text = "success " + std::to_string(successes_);
    if (done_) {
      char rate[32];
      std::snprintf(rate, sizeof(rate), " (%.1f %%)", 100.0 * successes_ / done_);
      text += rate;
    }
    text += ", not run " + std::to_string(not_run_) + ", " + Duration(elapsed_s) + " elapsed, ETA ";
    text += done_ ? Duration(elapsed_s / done_ * static_cast<double>(total_ - done_)) : std::string("--");
    return text;
  }

  void Draw() {
    constexpr int kBarWidth = 24;
    const int filled = total_ ? static_cast<int>(kBarWidth * done_ / total_) : kBarWidth;
    std::string line = "[" + std::string(filled, '#') + std::string(kBarWidth - filled, '-') + "] " +
                       std::to_string(done_) + "/" + std::to_string(total_) + "  " + Summary();
    const std::size_t width = line.size();
    if (line.size() < width_) line += std::string(width_ - line.size(), ' ');
    width_ = width;
    out_ << "\r" << line << std::flush;
  }

  std::ostream& out_;
  ProgressMode mode_ = ProgressMode::kLines;
  std::size_t total_;
  std::size_t done_ = 0;
  std::size_t successes_ = 0;
  std::size_t not_run_ = 0;
  std::size_t width_ = 0;
  Clock::time_point start_;
};

// ---- episodes ---------------------------------------------------------------------------

fs::path RecordPath(const fs::path& out, const EpisodeRecord& r) { return out / "episodes" / (r.file_stem + ".json"); }
fs::path ResultPath(const fs::path& out, const EpisodeRecord& r) { return out / "episodes" / (r.file_stem + ".result.json"); }
fs::path LogPath(const fs::path& out, const EpisodeRecord& r) { return out / "episodes" / (r.file_stem + ".log"); }

// Fills the outcome of `r` from its process and the JSON it wrote.
void CompleteRecord(EpisodeRecord& r, const ProcessResult& p, const fs::path& json_path, const fs::path& log_path,
                    double timeout_s) {
  r.wall_s = p.wall_s;
  r.exit_code = p.exit_code;
  r.status = EpisodeStatus::kError;
  r.outcome = "error";
  if (!p.start_error.empty()) {
    r.error = p.start_error;
  } else if (p.timed_out) {
    r.status = EpisodeStatus::kTimedOut;
    r.outcome = "wall_timeout";
    r.error = "killed after " + internal::FormatNumber(timeout_s) + " s of wall-clock time (the campaign's timeout_s)";
  } else if (p.signal) {
    r.error = std::string("crashed: signal ") + std::to_string(p.signal) + " (" + strsignal(p.signal) + ")";
  } else if (p.exit_code != 0) {
    r.error = "exited with code " + std::to_string(p.exit_code);
  } else if (!fs::exists(json_path)) {
    r.error = "exited 0 but wrote no JSON";
  } else {
    try {
      r.result = ReadJsonFile(json_path);
      if (ReadEpisodeResult(r.result, r)) {
        r.status = EpisodeStatus::kFinished;
      } else {
        r.error = "its JSON has no outcome (neither \"outcome\" nor \"judge\": {\"outcome\"}; does the scenario have a judge?)";
      }
    } catch (const std::runtime_error& e) {
      r.error = e.what();
    }
  }
  std::error_code ignored;
  fs::remove(json_path, ignored);
  r.output_tail = r.status == EpisodeStatus::kFinished ? "" : Tail(log_path);
}

void WriteRecord(const fs::path& out, const EpisodeRecord& r) {
  WriteFileAtomically(RecordPath(out, r), ToJson(r).dump(2) + "\n");
}

// ---- manifest ---------------------------------------------------------------------------

struct Manifest {
  std::string name;
  std::string source_path;
  int shard_index = 1;
  int shard_count = 1;
  std::string only;
  std::size_t campaign_episodes = 0;
  std::vector<std::string> episodes;  // file stems written
  bool complete = false;
  double wall_s = 0.0;
  int jobs = 1;
};

json ToJson(const Manifest& m) {
  return {{"format", kManifestFormat},
          {"vfas_version", VFAS_VERSION},
          {"name", m.name},
          {"source_path", m.source_path},
          {"campaign_copy", "campaign.yaml"},
          {"shard", {{"index", m.shard_index}, {"count", m.shard_count}}},
          {"only", m.only},
          {"campaign_episodes", m.campaign_episodes},
          {"episodes", m.episodes},
          {"complete", m.complete},
          {"wall_s", m.wall_s},
          {"jobs", m.jobs}};
}

Manifest ReadManifest(const fs::path& dir) {
  const fs::path path = dir / "campaign.json";
  if (!fs::exists(path)) throw std::invalid_argument("'" + dir.string() + "' holds no campaign (no campaign.json)");
  const json j = ReadJsonFile(path);
  try {
    if (j.at("format").get<std::string>() != kManifestFormat) {
      throw std::invalid_argument("format '" + j.at("format").get<std::string>() + "', expected '" + kManifestFormat + "'");
    }
    Manifest m;
    m.name = j.at("name").get<std::string>();
    m.source_path = j.at("source_path").get<std::string>();
    m.shard_index = j.at("shard").at("index").get<int>();
    m.shard_count = j.at("shard").at("count").get<int>();
    m.only = j.at("only").get<std::string>();
    m.campaign_episodes = j.at("campaign_episodes").get<std::size_t>();
    m.episodes = j.at("episodes").get<std::vector<std::string>>();
    m.complete = j.at("complete").get<bool>();
    m.wall_s = j.at("wall_s").get<double>();
    m.jobs = j.at("jobs").get<int>();
    return m;
  } catch (const json::exception& e) {
    throw std::invalid_argument("'" + path.string() + "' is not a campaign manifest: " + e.what());
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument("'" + path.string() + "' is not a campaign manifest: " + e.what());
  }
}

void WriteManifest(const fs::path& out, const Manifest& m) {
  WriteFileAtomically(out / "campaign.json", ToJson(m).dump(2) + "\n");
}

// ---- outputs ----------------------------------------------------------------------------

struct OutputSettings {
  int jobs = 1;
  bool videos = false;
  std::string videos_note;  // why there are none, when videos is false
  std::string executable;
  std::string gnuplot;
};

// Runs gnuplot on the scripts; failures become warnings.
void RunGnuplot(PlotSet& plots, const std::string& gnuplot) {
  std::vector<ProcessSpec> specs;
  for (const std::string& script : plots.scripts) {
    const fs::path path(script);
    specs.push_back({{gnuplot, path.filename().string()},
                     (path.parent_path() / (path.stem().string() + ".log")).string(),
                     path.parent_path().string(),
                     120.0});
  }
  std::set<std::string> failed;
  RunProcesses(specs, 1, [&](std::size_t i, const ProcessResult& r) {
    const std::string name = fs::path(specs[i].argv[1]).stem().string();
    if (!r.start_error.empty()) {
      plots.warnings.push_back(r.start_error + ": install gnuplot-nox (scripts/install-deps.sh) and run `gnuplot " +
                               name + ".gp` in plots/");
    } else if (r.exit_code != 0) {
      plots.warnings.push_back("gnuplot failed on plots/" + name + ".gp (see plots/" + name + ".log)");
    } else {
      return;
    }
    failed.insert(name);
  });
  std::vector<std::string> made;
  for (const std::string& file : plots.files) {
    if (!failed.count(fs::path(file).stem().string())) made.push_back(file);
  }
  plots.files = made;
}

// Reruns the best and worst episodes with --video into out/videos.
std::vector<VideoEntry> RecordVideos(const Campaign& campaign, const std::vector<EpisodeRecord>& records,
                                     const fs::path& out, const OutputSettings& settings, Progress& progress) {
  const VideoPicks picks = PickVideoEpisodes(records, campaign.videos.best, campaign.videos.worst);
  std::vector<VideoEntry> entries;
  std::vector<ProcessSpec> specs;
  std::vector<const EpisodeRecord*> sources;
  fs::create_directories(out / "videos");
  auto add = [&](const std::string& kind, const std::vector<std::size_t>& indices) {
    for (std::size_t n = 0; n < indices.size(); ++n) {
      const EpisodeRecord& r = *std::find_if(records.begin(), records.end(),
                                             [&](const EpisodeRecord& e) { return e.index == indices[n]; });
      const std::string stem = kind + "_" + std::to_string(n + 1) + "_" + r.file_stem;
      entries.push_back({kind, r.index, "videos/" + stem + ".mp4", "", ""});
      specs.push_back({EpisodeCommandLine(campaign, settings.executable, r.scenario_path, r.overrides,
                                          (out / "videos" / (stem + ".json")).string(),
                                          (out / "videos" / (stem + ".mp4")).string()),
                       (out / "videos" / (stem + ".log")).string(), "", campaign.videos.timeout_s});
      sources.push_back(&r);
    }
  };
  add("best", picks.best);
  add("worst", picks.worst);
  if (specs.empty()) return entries;
  progress.Message("recording " + std::to_string(specs.size()) + " video(s) into " + (out / "videos").string());
  RunProcesses(specs, settings.jobs, [&](std::size_t i, const ProcessResult& p) {
    EpisodeRecord rerun = *sources[i];
    const fs::path json_path = fs::path(specs[i].log_path).replace_extension(".json");
    CompleteRecord(rerun, p, json_path, specs[i].log_path, campaign.videos.timeout_s);
    VideoEntry& entry = entries[i];
    entry.outcome = rerun.outcome;
    if (rerun.status != EpisodeStatus::kFinished || !fs::exists(out / entry.path)) {
      entry.problem = "no video: " + (rerun.error.empty() ? std::string("none written") : rerun.error) + " (see " +
                      fs::relative(specs[i].log_path, out).string() + ")";
      if (!fs::exists(out / entry.path)) entry.path.clear();
    } else if (rerun.outcome != sources[i]->outcome) {
      entry.problem = "the rerun's outcome differs from the campaign's (" + sources[i]->outcome + ")";
    }
  });
  return entries;
}

CampaignRunResult WriteOutputs(const Campaign& campaign, const std::vector<EpisodeRecord>& records,
                               const fs::path& out, const OutputSettings& settings, ReportContext context,
                               Progress& progress) {
  WriteFileAtomically(out / "results.csv", FormatResultsCsv(campaign, records));
  WriteFileAtomically(out / "table.md", FormatTableMarkdown(campaign, records));
  WriteFileAtomically(out / "table.csv", FormatTableCsv(campaign, records));
  context.plots = WritePlotScripts(campaign, records, out.string());
  RunGnuplot(context.plots, settings.gnuplot);
  if (campaign.videos.best + campaign.videos.worst == 0) {
    context.videos_note = "None asked for (the campaign has no `videos`).";
  } else if (settings.videos) {
    context.videos = RecordVideos(campaign, records, out, settings, progress);
    if (context.videos.empty()) context.videos_note = "No episode fits the campaign's `videos` (no success or failure to show).";
  } else {
    context.videos_note = settings.videos_note;
  }
  WriteFileAtomically(out / "report.md", FormatReport(campaign, records, context));

  CampaignRunResult result;
  result.episodes = records.size();
  for (const EpisodeRecord& r : records) {
    result.successes += CriterionOutcome(r, campaign.criteria.front()) == "success";
    result.not_run += r.status != EpisodeStatus::kFinished;
  }
  result.report_path = (out / "report.md").string();
  return result;
}

// An out_dir to write into: absent, empty, or (with resume) holding this very campaign.
void CheckFreshOutput(const fs::path& out) {
  if (fs::exists(out / "campaign.json")) {
    throw std::invalid_argument("'" + out.string() +
                                "' already holds a campaign: choose another folder, or give --resume to finish it");
  }
  if (fs::exists(out) && !fs::is_directory(out)) throw std::invalid_argument("'" + out.string() + "' is not a folder");
}

}  // namespace

std::pair<int, int> ParseShard(const std::string& text) {
  const std::size_t slash = text.find('/');
  int k = 0;
  int n = 0;
  const bool ok = slash != std::string::npos && slash > 0 && slash + 1 < text.size() &&
                  text.find_first_not_of("0123456789/") == std::string::npos && text.find('/', slash + 1) == std::string::npos &&
                  slash <= 6 && text.size() - slash - 1 <= 6;
  if (ok) {
    k = std::stoi(text.substr(0, slash));
    n = std::stoi(text.substr(slash + 1));
  }
  if (!ok || n < 1 || n > 100000 || k < 1 || k > n) {
    throw std::invalid_argument("--shard " + text + ": expected K/N with 1 <= K <= N <= 100000, e.g. 2/8");
  }
  return {k, n};
}

std::vector<std::size_t> SelectEpisodes(const Campaign& campaign, int shard_index, int shard_count,
                                        const std::string& only) {
  if (shard_count < 1 || shard_index < 1 || shard_index > shard_count) {
    throw std::invalid_argument("shard " + std::to_string(shard_index) + "/" + std::to_string(shard_count) +
                                ": expected 1 <= K <= N");
  }
  std::optional<std::regex> pattern;
  if (!only.empty()) {
    try {
      pattern.emplace(only, std::regex::ECMAScript);
    } catch (const std::regex_error& e) {
      throw std::invalid_argument("--only '" + only + "': not a regular expression: " + e.what());
    }
  }
  std::vector<std::size_t> selected;
  for (const CampaignEpisode& e : campaign.episodes) {
    if (e.index % static_cast<std::size_t>(shard_count) != static_cast<std::size_t>(shard_index - 1)) continue;
    if (pattern && !std::regex_search(e.id, *pattern)) continue;
    selected.push_back(e.index);
  }
  return selected;
}

std::vector<std::string> EpisodeCommandLine(const Campaign& campaign, const std::string& executable,
                                            const std::string& scenario_path,
                                            const std::vector<ScenarioOverride>& overrides,
                                            const std::string& json_path, const std::string& video_path) {
  std::vector<std::string> argv = {executable, EpisodeCommandName(campaign.command), scenario_path};
  for (const ScenarioOverride& o : overrides) {
    argv.push_back("--set");
    argv.push_back(o.key_path + "=" + o.yaml_value);
  }
  argv.push_back("--json");
  argv.push_back(json_path);
  if (!video_path.empty()) {
    argv.push_back("--video");
    argv.push_back(video_path);
  }
  return argv;
}

std::vector<EpisodeRecord> PlanEpisodes(const Campaign& campaign, const std::string& executable,
                                        const std::string& out_dir) {
  const fs::path out = fs::absolute(out_dir).lexically_normal();
  // one read per scenario and combination of settings (the tries differ in the seed only)
  std::map<std::pair<std::string, std::string>, std::variant<Scenario, std::string>> scenarios;
  std::vector<EpisodeRecord> records;
  for (const CampaignEpisode& e : campaign.episodes) {
    std::string settings;
    for (const ScenarioOverride& o : e.overrides) settings += o.key_path + "=" + o.yaml_value + "\n";
    auto [it, fresh] = scenarios.try_emplace({e.scenario_path, settings}, std::string());
    if (fresh) {
      try {
        it->second = LoadScenario(e.scenario_path, e.overrides);
      } catch (const ScenarioError& error) {
        it->second = std::string(error.what());
      }
    }
    EpisodeRecord r;
    r.index = e.index;
    r.id = e.id;
    r.file_stem = FileStem(e.index, campaign.episodes.size(), e.id);
    r.scenario_path = e.scenario_path;
    r.try_index = e.try_index;
    const std::string json_path = ResultPath(out, r).string();
    if (const Scenario* scenario = std::get_if<Scenario>(&it->second)) {
      r.seed = TrySeed(scenario->seed, e.try_index);
      r.overrides = EpisodeOverrides(e, scenario->seed);
      for (const std::string& key : campaign.vary_keys) r.dimensions[key] = DimensionValue(campaign, e, *scenario, key);
      for (const auto& [name, key] : campaign.report.names) r.dimensions[name] = DimensionValue(campaign, e, *scenario, name);
      for (const std::string& name : kBuiltinDimensions) r.dimensions[name] = DimensionValue(campaign, e, *scenario, name);
    } else {
      r.overrides = e.overrides;
      r.status = EpisodeStatus::kError;
      r.outcome = "error";
      r.error = "invalid scenario: " + std::get<std::string>(it->second);
      for (const auto& [key, value] : e.vary_values) r.dimensions[key] = value;
      for (const auto& [name, key] : campaign.report.names) r.dimensions[name] = e.vary_values.at(key);
      r.dimensions["scenario"] = fs::path(e.scenario_path).stem().string();
      r.dimensions["object"] = "-";
      r.dimensions["object_speed_cmps"] = "-";
    }
    r.argv = EpisodeCommandLine(campaign, executable, r.scenario_path, r.overrides, json_path);
    records.push_back(std::move(r));
  }
  return records;
}

CampaignRunResult RunCampaign(const Campaign& campaign, const CampaignRunOptions& options, std::ostream& out_stream) {
  if (options.jobs < 1 || options.jobs > 256) {
    throw std::invalid_argument("--jobs " + std::to_string(options.jobs) + ": expected 1 to 256");
  }
  if (options.out_dir.empty()) throw std::invalid_argument("no output folder given");
  const auto run_start = Clock::now();
  const std::string executable = ExecutableOr(options.executable);
  const fs::path out = fs::absolute(options.out_dir).lexically_normal();
  const std::vector<std::size_t> selected =
      SelectEpisodes(campaign, options.shard_index, options.shard_count, options.only);
  if (selected.empty() && !options.only.empty()) {
    throw std::invalid_argument("--only '" + options.only + "' matches no episode" +
                                (options.shard_count > 1 ? " of this shard" : "") + " (`--list` shows the ids)");
  }
  std::vector<EpisodeRecord> planned = PlanEpisodes(campaign, executable, out.string());
  CheckPaperCells(campaign, planned);

  Manifest manifest;
  manifest.name = campaign.name;
  manifest.source_path = campaign.source_path;
  manifest.shard_index = options.shard_index;
  manifest.shard_count = options.shard_count;
  manifest.only = options.only;
  manifest.campaign_episodes = campaign.episodes.size();
  manifest.jobs = options.jobs;

  // with --resume: the finished records of the same episodes, run the same way
  std::set<std::size_t> reused;
  if (options.resume && fs::exists(out / "campaign.json")) {
    const Manifest earlier = ReadManifest(out);
    if (ReadFile(out / "campaign.yaml") != campaign.source_text || earlier.shard_index != options.shard_index ||
        earlier.shard_count != options.shard_count || earlier.only != options.only) {
      throw std::invalid_argument("--resume: '" + out.string() +
                                  "' holds another campaign, shard or --only filter; choose another folder");
    }
    for (const std::size_t i : selected) {
      const fs::path path = RecordPath(out, planned[i]);
      if (!fs::exists(path)) continue;
      const EpisodeRecord earlier_record = EpisodeRecordFromJson(ReadJsonFile(path), path.string());
      if (earlier_record.status == EpisodeStatus::kFinished && earlier_record.argv == planned[i].argv) {
        planned[i] = earlier_record;
        reused.insert(i);
      }
    }
    manifest.wall_s = earlier.wall_s;
  } else {
    CheckFreshOutput(out);
  }
  fs::create_directories(out / "episodes");
  WriteFileAtomically(out / "campaign.yaml", campaign.source_text);
  for (const std::size_t i : selected) manifest.episodes.push_back(planned[i].file_stem);
  WriteManifest(out, manifest);

  Progress progress(out_stream, options.progress, selected.size());
  const SuccessCriterion& first = campaign.criteria.front();
  std::vector<ProcessSpec> specs;
  std::vector<std::size_t> spec_episode;
  for (const std::size_t i : selected) {
    EpisodeRecord& r = planned[i];
    if (reused.count(i) || r.status == EpisodeStatus::kError) {
      if (!reused.count(i)) WriteRecord(out, r);  // an invalid scenario: recorded, not run
      progress.Finished(r, CriterionOutcome(r, first) == "success");
      continue;
    }
    specs.push_back({r.argv, LogPath(out, r).string(), "", campaign.timeout_s});
    spec_episode.push_back(i);
  }
  RunProcesses(specs, options.jobs, [&](std::size_t s, const ProcessResult& p) {
    EpisodeRecord& r = planned[spec_episode[s]];
    CompleteRecord(r, p, ResultPath(out, r), LogPath(out, r), campaign.timeout_s);
    WriteRecord(out, r);
    progress.Finished(r, CriterionOutcome(r, first) == "success");
  });

  std::vector<EpisodeRecord> records;
  for (const std::size_t i : selected) records.push_back(planned[i]);
  OutputSettings settings;
  settings.jobs = options.jobs;
  settings.executable = executable;
  settings.gnuplot = options.gnuplot;
  settings.videos = options.videos && options.shard_count == 1;
  settings.videos_note = !options.videos ? "Not recorded (--no-videos)."
                         : options.shard_count > 1
                             ? "Shards record no videos: `vfas campaign-merge` records them once the shards are joined."
                             : "";
  manifest.wall_s += Seconds(Clock::now() - run_start);
  ReportContext context;
  context.shard = options.shard_count > 1 ? std::to_string(options.shard_index) + "/" + std::to_string(options.shard_count) : "";
  context.campaign_episodes = campaign.episodes.size();
  context.wall_s = manifest.wall_s;
  context.jobs = options.jobs;
  const CampaignRunResult result = WriteOutputs(campaign, records, out, settings, context, progress);
  progress.End();
  manifest.complete = true;
  WriteManifest(out, manifest);
  return result;
}

CampaignRunResult MergeCampaign(const CampaignMergeOptions& options, std::ostream& out_stream) {
  if (options.shard_dirs.empty()) throw std::invalid_argument("campaign-merge: give the shard folders to join");
  if (options.jobs < 1 || options.jobs > 256) {
    throw std::invalid_argument("--jobs " + std::to_string(options.jobs) + ": expected 1 to 256");
  }
  const fs::path out = fs::absolute(options.out_dir).lexically_normal();
  CheckFreshOutput(out);

  // the shards: one campaign, each shard once, all of them, each complete
  std::vector<fs::path> dirs;
  std::vector<Manifest> manifests;
  for (const std::string& dir : options.shard_dirs) {
    dirs.push_back(fs::absolute(dir).lexically_normal());
    if (dirs.back() == out) throw std::invalid_argument("campaign-merge: the output folder is one of the shards");
    manifests.push_back(ReadManifest(dirs.back()));
  }
  const std::string text = ReadFile(dirs[0] / "campaign.yaml");
  const Manifest& head = manifests[0];
  std::map<int, fs::path> by_shard;
  double wall_s = 0.0;
  for (std::size_t i = 0; i < dirs.size(); ++i) {
    const Manifest& m = manifests[i];
    const std::string where = "campaign-merge: '" + dirs[i].string() + "'";
    if (ReadFile(dirs[i] / "campaign.yaml") != text || m.source_path != head.source_path) {
      throw std::invalid_argument(where + " ran another campaign file than '" + dirs[0].string() + "'");
    }
    if (m.shard_count != head.shard_count || m.only != head.only) {
      throw std::invalid_argument(where + " is shard " + std::to_string(m.shard_index) + "/" + std::to_string(m.shard_count) +
                               (m.only.empty() ? "" : " of --only '" + m.only + "'") + ", unlike '" + dirs[0].string() + "'");
    }
    if (!m.complete) {
      throw std::invalid_argument(where + " (shard " + std::to_string(m.shard_index) + "/" + std::to_string(m.shard_count) +
                               ") is incomplete: rerun it with --resume");
    }
    if (!by_shard.emplace(m.shard_index, dirs[i]).second) {
      throw std::invalid_argument(where + " and '" + by_shard[m.shard_index].string() + "' are both shard " +
                               std::to_string(m.shard_index) + "/" + std::to_string(m.shard_count));
    }
    wall_s += m.wall_s;
  }
  std::string missing;
  for (int k = 1; k <= head.shard_count; ++k) {
    if (!by_shard.count(k)) missing += (missing.empty() ? "" : ", ") + std::to_string(k) + "/" + std::to_string(head.shard_count);
  }
  if (!missing.empty()) throw std::invalid_argument("campaign-merge: missing shard(s) " + missing);

  const Campaign campaign = LoadCampaignFromString(text, head.source_path);
  if (campaign.episodes.size() != head.campaign_episodes) {
    throw std::invalid_argument("campaign-merge: the campaign now expands to " + std::to_string(campaign.episodes.size()) +
                             " episodes, the shards to " + std::to_string(head.campaign_episodes) +
                             " (did a scenario list change?)");
  }
  std::map<std::size_t, EpisodeRecord> records_by_index;
  std::map<std::size_t, fs::path> source_dir;
  for (std::size_t i = 0; i < dirs.size(); ++i) {
    for (const std::string& stem : manifests[i].episodes) {
      const fs::path path = dirs[i] / "episodes" / (stem + ".json");
      EpisodeRecord r = EpisodeRecordFromJson(ReadJsonFile(path), path.string());
      if (r.index >= campaign.episodes.size() || campaign.episodes[r.index].id != r.id) {
        throw std::invalid_argument("campaign-merge: " + path.string() + " is not episode " + std::to_string(r.index) +
                                 " of the campaign");
      }
      source_dir[r.index] = dirs[i];
      records_by_index.emplace(r.index, std::move(r));
    }
  }
  const std::vector<std::size_t> expected = SelectEpisodes(campaign, 1, 1, head.only);
  for (const std::size_t i : expected) {
    if (!records_by_index.count(i)) {
      throw std::invalid_argument("campaign-merge: no shard holds episode " + campaign.episodes[i].id);
    }
  }
  std::vector<EpisodeRecord> records;
  for (auto& [index, r] : records_by_index) records.push_back(std::move(r));
  if (head.only.empty()) CheckPaperCells(campaign, records);

  fs::create_directories(out / "episodes");
  WriteFileAtomically(out / "campaign.yaml", text);
  Manifest manifest = head;
  manifest.shard_index = 1;
  manifest.shard_count = 1;
  manifest.episodes.clear();
  manifest.complete = false;
  for (const EpisodeRecord& r : records) {
    fs::copy_file(RecordPath(source_dir[r.index], r), RecordPath(out, r), fs::copy_options::overwrite_existing);
    if (fs::exists(LogPath(source_dir[r.index], r))) {
      fs::copy_file(LogPath(source_dir[r.index], r), LogPath(out, r), fs::copy_options::overwrite_existing);
    }
    manifest.episodes.push_back(r.file_stem);
  }
  WriteManifest(out, manifest);

  Progress progress(out_stream, options.progress, 0);
  OutputSettings settings;
  settings.jobs = options.jobs;
  settings.videos = options.videos;
  settings.videos_note = options.videos ? "" : "Not recorded (--no-videos).";
  settings.executable = options.videos ? ExecutableOr(options.executable) : "";
  settings.gnuplot = options.gnuplot;
  ReportContext context;
  context.campaign_episodes = campaign.episodes.size();
  context.wall_s = wall_s;
  context.jobs = head.jobs;
  context.merged_shards = static_cast<int>(dirs.size());
  const CampaignRunResult result = WriteOutputs(campaign, records, out, settings, context, progress);
  progress.End();
  manifest.wall_s = wall_s;
  manifest.complete = true;
  WriteManifest(out, manifest);
  return result;
}

}  // namespace vfas::app
