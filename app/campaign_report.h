#pragma once

/// @file
/// What a campaign's episodes produced, and the tables, plots and report made of it. Pure
/// functions of the campaign and its episode records (in index order): a single run and the
/// merge of its shards give byte-identical tables. No wall-clock figure enters a table.

#include <cstddef>
#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "app/campaign.h"

namespace vfas::app {

/// How an episode's process ended, as the campaign runner saw it.
enum class EpisodeStatus {
  kPlanned,   ///< ready to run (PlanEpisodes); never in a written record
  kFinished,  ///< exited 0 and wrote a JSON with an outcome
  kError,     ///< could not start, exited non-zero, crashed, or wrote no usable JSON
  kTimedOut,  ///< ran past the campaign's timeout_s and was killed
};

/// "planned", "finished", "error", "timed_out".
const char* EpisodeStatusName(EpisodeStatus status);

/// One episode of a campaign: what was run, and what came of it (episodes/<file_stem>.json).
struct EpisodeRecord {
  // what was run
  std::size_t index = 0;
  std::string id;
  std::string file_stem;      ///< "0007_turntable_mug__radius_m=0.06__try2"
  std::string scenario_path;  ///< absolute
  int try_index = 0;
  std::uint64_t seed = 0;
  std::vector<ScenarioOverride> overrides;  ///< as passed with --set, the seed last
  std::map<std::string, std::string> dimensions;  ///< every report dimension's value
  std::vector<std::string> argv;  ///< the exact command line (argv[0]: the vfas binary)
  // what came of it
  EpisodeStatus status = EpisodeStatus::kPlanned;
  /// The judge's outcome ("success", "dropped", ...; "undecided" when the episode ended
  /// before the judge decided), or "error" / "wall_timeout" when status is not kFinished.
  std::string outcome = "error";
  std::optional<double> start_time_s;       ///< the judge's start (tracking start), simulated s
  std::optional<double> end_time_s;         ///< world time of the decision, simulated s
  std::optional<double> time_to_grasp_s;    ///< from start_time_s
  std::optional<double> time_to_success_s;  ///< from start_time_s
  bool object_was_held = false;
  std::string error;        ///< why status is not kFinished ("" when it is)
  std::string output_tail;  ///< the end of the episode's stdout and stderr, on error
  int exit_code = -1;       ///< -1 when killed by a signal or never started
  double wall_s = 0.0;      ///< wall-clock time of the process (reports only, never tables)
  nlohmann::json result;    ///< the episode's own JSON (null when it wrote none)
};

nlohmann::json ToJson(const EpisodeRecord& record);
/// Throws std::runtime_error naming `source` when the JSON is not a record.
EpisodeRecord EpisodeRecordFromJson(const nlohmann::json& json, const std::string& source);

/// The shell-quoted command line of a record (what a user pastes to rerun the episode).
std::string ShellCommand(const std::vector<std::string>& argv);

/// Fills the outcome fields of `record` from an episode's JSON: "outcome" and the judge's
/// times at the top level (`vfas run`), else in its "judge" object (`vfas sim`). Returns
/// false (record untouched) when there is no outcome in it.
bool ReadEpisodeResult(const nlohmann::json& result, EpisodeRecord& record);

/// The outcome of `record` under `criterion` ("success", a failure kind, or "timeout" when
/// decided later than criterion.success_within_s).
std::string CriterionOutcome(const EpisodeRecord& record, const SuccessCriterion& criterion);

/// Checks every paper rate of the report against the cells `records` make (all episodes of
/// the campaign): each names a cell or row that exists, and no cell gets two rates. Throws
/// ScenarioError at the rate's place in the campaign file.
void CheckPaperCells(const Campaign& campaign, const std::vector<EpisodeRecord>& records);

/// table.md: per criterion, the success rate of each cell ("85.0 % (17/20)") beside the
/// paper's, a column total, the share of each outcome, and mean times on successes.
std::string FormatTableMarkdown(const Campaign& campaign, const std::vector<EpisodeRecord>& records);
/// table.csv: one line per criterion and cell (totals with "all" in the row dimensions).
std::string FormatTableCsv(const Campaign& campaign, const std::vector<EpisodeRecord>& records);
/// results.csv: one line per episode, with its seed, outcome under each criterion and the
/// command that reruns it.
std::string FormatResultsCsv(const Campaign& campaign, const std::vector<EpisodeRecord>& records);

/// The plots of a campaign, and why any is missing.
struct PlotSet {
  std::vector<std::string> scripts;   ///< gnuplot scripts written (absolute paths), run in their folder
  std::vector<std::string> files;     ///< the images they make, relative to the output folder
  std::vector<std::string> warnings;  ///< e.g. "no episode grasped its object: ..."
};

/// Writes gnuplot data files and scripts into DIR/plots (running gnuplot on them is the
/// runner's job): the success rate against report.plot_against (a line per column of the table,
/// the paper's rates as points) and the share of episodes that grasped by time t (the time to
/// grasp, as a CDF per column), each as PNG and SVG.
PlotSet WritePlotScripts(const Campaign& campaign, const std::vector<EpisodeRecord>& records,
                         const std::string& dir);

/// Episodes chosen for videos: up to `best` successes (shortest time to success first) and up
/// to `worst` judged failures (never held first, then earliest decided), by record index.
struct VideoPicks {
  std::vector<std::size_t> best;
  std::vector<std::size_t> worst;
};
VideoPicks PickVideoEpisodes(const std::vector<EpisodeRecord>& records, int best, int worst);

/// A video made of an episode, for the report.
struct VideoEntry {
  std::string kind;  ///< "best" or "worst"
  std::size_t index = 0;
  std::string path;  ///< relative to the output folder
  std::string outcome;  ///< of the rerun that recorded it
  std::string problem;  ///< "" or why there is no video / why it differs
};

/// What report.md says besides the tables.
struct ReportContext {
  std::string shard;  ///< "" for a whole campaign, else "K/N"
  std::size_t campaign_episodes = 0;  ///< in the whole campaign
  double wall_s = 0.0;  ///< of the run (a merge: summed over its shards)
  int jobs = 1;         ///< of the run (a merge: of its first shard)
  int merged_shards = 0;  ///< a merge: how many shards it joined; 0 for a run
  PlotSet plots;
  std::vector<VideoEntry> videos;
  std::string videos_note;  ///< e.g. why none were made
};

/// report.md: links to everything, the tables, plots, videos and the episodes that failed to run.
std::string FormatReport(const Campaign& campaign, const std::vector<EpisodeRecord>& records,
                         const ReportContext& context);

}  // namespace vfas::app
