#pragma once

/// @file
/// Campaign definitions: a grid of episodes (scenarios × varied settings × tries) written once,
/// not as copies of scenario files, and the tables to make of them. `vfas campaign` runs them
/// (app/campaign_runner.h); this file reads and expands them. docs/campaigns.md is the reference.
///
/// ```yaml
/// name: handover
/// command: run                   # episodes run as `vfas run` (or `vfas sim`)
/// timeout_s: 900                 # wall-clock limit of one episode
/// scenarios: [../handover_bowl.yaml, ../handover_bottle.yaml]   # relative to this file
/// set: {duration_s: 25.0}        # applied to every episode
/// vary:                          # every combination of these, applied to every scenario
///   human.participant: [p1, p2, p3]
/// tie: {KEY: VARY_KEY}           # optional: KEY takes VARY_KEY's value in every episode, e.g.
///                                #   {tracker.motion_compensation: tracker.adaptive_sampling}
/// tries: 3                       # try k runs with the scenario's seed + k
/// criteria:                      # one table each; default: the judge's outcome as is
///   - {name: paper, success_within_s: 20, from: start}
///   - {name: handoversim, success_within_s: 13, from: episode}
/// report:
///   names: {participant: human.participant}   # short names for vary keys
///   rows: [object]
///   columns: []
///   paper:                                    # the published rates to print beside ours
///     - {criterion: paper, success_rate: 0.8125}
/// videos: {best: 2, worst: 2}
/// ```

#include <cstddef>
#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "app/scenario.h"

namespace vfas::app {

/// One episode of a campaign.
struct CampaignEpisode {
  std::size_t index = 0;                    ///< position in Campaign::episodes
  std::string id;                           ///< "handover_bowl/human.participant=p3/try2"
  std::string scenario_path;                ///< absolute
  /// The campaign's `set` settings, then the `vary` settings of this episode.
  std::vector<ScenarioOverride> overrides;
  /// The `vary` value of this episode for each vary key (YAML text, as in the campaign file).
  std::map<std::string, std::string> vary_values;
  int try_index = 0;                        ///< 0-based; the seed is the scenario's + try_index
};

/// The `vfas` subcommand an episode runs as.
enum class EpisodeCommand {
  kRun,  ///< `vfas run`: the closed loop
  kSim,  ///< `vfas sim`: the scenario's scripted trajectory (physics and judge only)
};

/// "run" or "sim".
const char* EpisodeCommandName(EpisodeCommand command);

/// When an episode counts as a success in a table. Each criterion gets its own table.
struct SuccessCriterion {
  /// Where the time limit counts from.
  enum class Clock {
    kJudgeStart,    ///< the judge's start time (the tracking start; the paper's handover rule)
    kEpisodeStart,  ///< t = 0 of the episode (HandoverSim's 13 s)
  };
  std::string name = "judge";
  /// Unset: the judge's outcome as is. Set: an episode whose outcome was decided (or that
  /// ended undecided) later than this after `from` is a "timeout" under this criterion, s.
  std::optional<double> success_within_s;
  Clock from = Clock::kJudgeStart;
  std::string note;  ///< printed under the criterion's table
};

/// A published success rate, printed beside ours in the table of `criterion`.
struct PaperCell {
  /// Table dimensions and their values (YAML text). All of the report's column dimensions;
  /// of its row dimensions none (the rate of the column's "all" row) or some (every row whose
  /// values match).
  std::vector<std::pair<std::string, std::string>> key;
  std::string criterion;      ///< the criterion's name
  double success_rate = 0.0;  ///< [0, 1]
  std::string where;          ///< "FILE:LINE:COLUMN: report.paper[i]", for errors found later
};

/// The tables of a campaign.
struct CampaignReport {
  std::string title;  ///< default: "Campaign NAME"
  /// Short names for vary keys (name -> vary key path), usable wherever a dimension is named.
  std::map<std::string, std::string> names;
  /// Dimensions of the table's rows and columns: vary key paths, names, or the built-in
  /// dimensions (kBuiltinDimensions). Empty: one row (or column) of every episode.
  std::vector<std::string> rows;
  std::vector<std::string> columns;
  std::vector<PaperCell> paper;
  std::string paper_label = "paper";  ///< heading of the published rates' columns
  /// A numeric dimension to plot the success rate against ("" none). Default:
  /// object_speed_cmps when the episodes' objects move at more than one speed.
  std::string plot_against;
};

/// Dimensions every episode has, besides its vary keys: the scenario file's stem, the object
/// the episode is about (the judge's target, else the human's object, else the first object),
/// and that object's speed on a turntable at full speed (0 off one), cm/s with one decimal.
inline const std::vector<std::string> kBuiltinDimensions = {"scenario", "object", "object_speed_cmps"};

/// Episodes to record as videos after the campaign: rerun with --video.
struct CampaignVideos {
  int best = 0;   ///< the successes with the shortest time to success
  int worst = 0;  ///< the failures that never held the object, then the earliest decided
  double timeout_s = 0.0;  ///< wall-clock limit of one video episode; 0: twice the campaign's
};

/// A campaign, expanded.
struct Campaign {
  std::string name;
  std::string source_path;  ///< absolute
  std::string source_text;  ///< the file's text (copied into every output folder)
  EpisodeCommand command = EpisodeCommand::kRun;
  double timeout_s = 900.0;  ///< wall-clock limit of one episode, s
  std::vector<std::string> vary_keys;  ///< in file order
  std::vector<SuccessCriterion> criteria;  ///< at least one
  CampaignReport report;
  CampaignVideos videos;
  std::vector<CampaignEpisode> episodes;  ///< scenario-major, then vary combinations, then tries
};

/// Reads and expands a campaign file. Throws ScenarioError (FILE:LINE:COLUMN: key: problem) on a
/// malformed file, an unknown key, a missing scenario file, an empty `vary` list, tries < 1, a
/// report naming an unknown dimension, or a paper rate naming unknown values or out of [0, 1].
/// The scenarios themselves are read by LoadEpisode.
Campaign LoadCampaign(const std::string& path);

/// Same, from the text of a campaign file that lived at `source_path` (its scenario paths
/// resolve against that file's folder); campaign-merge reads the copy a run kept this way.
Campaign LoadCampaignFromString(const std::string& yaml_text, const std::string& source_path);

/// The seed of try `try_index` of a scenario whose own seed (after the episode's overrides) is
/// `scenario_seed`: scenario_seed + try_index.
std::uint64_t TrySeed(std::uint64_t scenario_seed, int try_index);

/// The overrides that make an episode out of its scenario file: the episode's overrides, then
/// `seed` = TrySeed(the file's seed after them, try_index), so that every seed derived from the
/// scenario's (turntable, human) follows the try. Reads the scenario file; throws ScenarioError.
std::vector<ScenarioOverride> EpisodeOverrides(const CampaignEpisode& episode);
/// Same, given the scenario's seed after the episode's overrides (reads nothing).
std::vector<ScenarioOverride> EpisodeOverrides(const CampaignEpisode& episode, std::uint64_t scenario_seed);

/// The scenario of one episode: its file with EpisodeOverrides applied.
Scenario LoadEpisode(const CampaignEpisode& episode);

/// The value of dimension `name` (a vary key, a report name or a built-in dimension) for an
/// episode whose scenario is `scenario`. Throws std::invalid_argument for an unknown name.
std::string DimensionValue(const Campaign& campaign, const CampaignEpisode& episode,
                           const Scenario& scenario, const std::string& name);

/// Whether two YAML scalar texts mean the same value ("0.1" and "0.10" do).
bool SameYamlValue(const std::string& a, const std::string& b);

}  // namespace vfas::app
