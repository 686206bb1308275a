#pragma once

/// @file
/// `vfas campaign` and `vfas campaign-merge`: runs a campaign's episodes, each as a child process
/// of the vfas binary (`vfas run|sim SCENARIO --set KEY=VALUE... --set seed=S --json FILE`), in
/// parallel, and writes the output folder (docs/campaigns.md):
///
/// ```
/// DIR/campaign.json      manifest: campaign, shard K/N, the episodes written, complete or not
/// DIR/campaign.yaml      a copy of the campaign file (campaign-merge reads it)
/// DIR/episodes/<episode>.json, .log   one record per episode (app/campaign_report.h), its output
/// DIR/results.csv        one line per episode
/// DIR/table.md, table.csv  success rates per cell, ours beside the paper's
/// DIR/plots/*.png, *.svg   (gnuplot; the .dat and .gp files beside them)
/// DIR/videos/*.mp4       the best and worst episodes, rerun with --video
/// DIR/report.md          links to all of it
/// ```
///
/// A child that crashes, exits non-zero, writes no outcome or runs past timeout_s is recorded
/// as an error (with the end of its output) and the campaign goes on.

#include <cstddef>
#include <ostream>
#include <string>
#include <utility>
#include <vector>

#include "app/campaign.h"
#include "app/campaign_report.h"

namespace vfas::app {

/// How progress is shown on stderr.
enum class ProgressMode {
  kAuto,   ///< a bar redrawn with \r when stderr is a terminal, else kLines
  kBar,
  kLines,  ///< a line per finished episode
  kNone,
};

/// What a campaign run does besides running its episodes.
struct CampaignRunOptions {
  std::string out_dir;
  int jobs = 1;         ///< episodes at once, [1, 256]
  int shard_index = 1;  ///< K of --shard K/N: this run takes the episodes with index % N == K - 1
  int shard_count = 1;  ///< N
  /// ECMAScript regular expression; only episodes whose id it matches (std::regex_search).
  /// Empty: all.
  std::string only;
  /// Keep the records of finished episodes already in out_dir (same campaign, shard and
  /// filter) and run the rest. Otherwise out_dir must not hold a campaign yet.
  bool resume = false;
  bool videos = true;  ///< record the campaign's `videos` (whole campaigns only: not in shards)
  std::string executable;  ///< the vfas binary episodes run in; empty: this process's own
  std::string gnuplot = "gnuplot";  ///< looked up in PATH
  ProgressMode progress = ProgressMode::kAuto;
};

/// What a run or a merge did.
struct CampaignRunResult {
  std::size_t episodes = 0;   ///< in the output folder
  std::size_t successes = 0;  ///< under the first criterion
  std::size_t not_run = 0;    ///< episodes that did not run to an outcome (errors, timeouts)
  std::string report_path;
};

/// Parses "K/N" (1 <= K <= N <= 100000). Throws std::invalid_argument.
std::pair<int, int> ParseShard(const std::string& text);

/// Indices of the episodes a shard (and filter) takes, ascending. Throws std::invalid_argument
/// on a bad shard or regular expression.
std::vector<std::size_t> SelectEpisodes(const Campaign& campaign, int shard_index, int shard_count,
                                        const std::string& only);

/// The command line of one episode: `EXECUTABLE run|sim SCENARIO --set KEY=VALUE... --json
/// JSON_PATH [--video VIDEO_PATH]`.
std::vector<std::string> EpisodeCommandLine(const Campaign& campaign, const std::string& executable,
                                            const std::string& scenario_path,
                                            const std::vector<ScenarioOverride>& overrides,
                                            const std::string& json_path, const std::string& video_path = "");

/// Records of every episode of the campaign, ready to run: seed, overrides, dimensions and the
/// command that writes its JSON into out_dir/episodes; status kPlanned. An episode whose scenario cannot be read
/// with its overrides gets status kError and the reader's message (it is not run).
std::vector<EpisodeRecord> PlanEpisodes(const Campaign& campaign, const std::string& executable,
                                        const std::string& out_dir);

/// Runs the selected episodes and writes out_dir. Throws std::invalid_argument on bad options or
/// an out_dir that already holds a campaign (without resume, or another one with it),
/// ScenarioError on a report that does not fit the episodes (before any runs),
/// std::runtime_error on I/O failures. Episode failures are recorded, not thrown.
CampaignRunResult RunCampaign(const Campaign& campaign, const CampaignRunOptions& options,
                              std::ostream& progress);

/// What campaign-merge does.
struct CampaignMergeOptions {
  std::string out_dir;                  ///< must not hold a campaign yet
  std::vector<std::string> shard_dirs;  ///< the output folders of shards 1/N ... N/N, any order
  int jobs = 1;                         ///< for the video episodes
  bool videos = true;
  std::string executable;
  std::string gnuplot = "gnuplot";
  ProgressMode progress = ProgressMode::kAuto;
};

/// Joins complete shards of one campaign (same campaign file, shard count and filter; every
/// shard present once) into out_dir, with the same tables as a single run, then records the
/// videos. Throws std::invalid_argument naming the shard folder and the problem (not a shard,
/// another campaign, a shard missing, twice or incomplete), std::runtime_error on I/O failures.
CampaignRunResult MergeCampaign(const CampaignMergeOptions& options, std::ostream& progress);

}  // namespace vfas::app
