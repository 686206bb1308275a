// `vfas campaign` and `vfas campaign-merge`: a campaign's episodes as child processes, its
// tables, plots and videos; and the join of the shards of a campaign run with --shard.

#include <cstdio>
#include <filesystem>
#include <iostream>
#include <memory>
#include <stdexcept>
#include <string>
#include <tuple>
#include <vector>

#include "app/campaign.h"
#include "app/campaign_runner.h"
#include "app/commands.h"

namespace vfas::app::cli {
namespace {

ProgressMode ParseProgress(const std::string& text) {
  if (text == "auto") return ProgressMode::kAuto;
  if (text == "bar") return ProgressMode::kBar;
  if (text == "lines") return ProgressMode::kLines;
  if (text == "none") return ProgressMode::kNone;
  throw std::invalid_argument("--progress " + text + ": expected auto, bar, lines or none");
}

void PrintSummary(const std::string& name, const std::string& criterion, const CampaignRunResult& result) {
  std::printf("campaign %s: %zu episodes, %zu successes (%s) under criterion '%s', %zu did not run to an outcome\n",
              name.c_str(), result.episodes, result.successes,
              result.episodes ? (std::to_string(100 * result.successes / result.episodes) + " %").c_str() : "-",
              criterion.c_str(), result.not_run);
  std::printf("report: %s\n", result.report_path.c_str());
  if (result.not_run) {
    std::fprintf(stderr, "error: %zu episode(s) did not run to an outcome; the report lists them with their commands\n",
                 result.not_run);
  }
}

struct CampaignArgs {
  std::string campaign_path;
  CampaignRunOptions options;
  std::string shard;
  std::string progress = "auto";
  bool no_videos = false;
  bool list = false;
};

int RunCampaignCommand(CampaignArgs& args) {
  Campaign campaign;
  try {
    campaign = LoadCampaign(args.campaign_path);
    if (!args.shard.empty()) std::tie(args.options.shard_index, args.options.shard_count) = ParseShard(args.shard);
    args.options.progress = ParseProgress(args.progress);
    args.options.videos = !args.no_videos;
    if (args.list) {
      const std::vector<std::size_t> selected =
          SelectEpisodes(campaign, args.options.shard_index, args.options.shard_count, args.options.only);
      if (selected.empty() && !args.options.only.empty()) {
        throw std::invalid_argument("--only '" + args.options.only + "' matches no episode" +
                                    (args.options.shard_count > 1 ? " of this shard" : ""));
      }
      const std::vector<EpisodeRecord> planned = PlanEpisodes(
          campaign, std::filesystem::read_symlink("/proc/self/exe").string(),
          args.options.out_dir.empty() ? "." : args.options.out_dir);
      for (const std::size_t i : selected) {
        const EpisodeRecord& r = planned[i];
        std::printf("%zu %s seed %llu%s\n  %s\n", r.index, r.id.c_str(), static_cast<unsigned long long>(r.seed),
                    r.status == EpisodeStatus::kError ? (" INVALID: " + r.error).c_str() : "",
                    ShellCommand(r.argv).c_str());
      }
      return kExitOk;
    }
    if (args.options.out_dir.empty()) throw std::invalid_argument("--out DIR is required (where the results go)");
    const CampaignRunResult result = RunCampaign(campaign, args.options, std::cerr);
    PrintSummary(campaign.name, campaign.criteria.front().name, result);
    return result.not_run ? kExitRuntime : kExitOk;
  } catch (const ScenarioError& e) {
    std::cerr << "error: " << e.what() << "\n";
    return kExitBadInput;
  } catch (const std::invalid_argument& e) {
    std::cerr << "error: " << e.what() << "\n";
    return kExitBadInput;
  }
}

struct MergeArgs {
  CampaignMergeOptions options;
  std::string progress = "auto";
  bool no_videos = false;
};

int RunMergeCommand(MergeArgs& args) {
  try {
    args.options.progress = ParseProgress(args.progress);
    args.options.videos = !args.no_videos;
    const CampaignRunResult result = MergeCampaign(args.options, std::cerr);
    PrintSummary(args.options.out_dir, "the first", result);
    return result.not_run ? kExitRuntime : kExitOk;
  } catch (const ScenarioError& e) {
    std::cerr << "error: " << e.what() << "\n";
    return kExitBadInput;
  } catch (const std::invalid_argument& e) {
    std::cerr << "error: " << e.what() << "\n";
    return kExitBadInput;
  }
}

}  // namespace

Command AddCampaignCommand(CLI::App& app) {
  auto args = std::make_shared<CampaignArgs>();
  CLI::App* cmd = app.add_subcommand(
      "campaign", "run a campaign's episodes (each a child `vfas run|sim`) and write its tables, plots and videos");
  cmd->add_option("campaign", args->campaign_path, "campaign YAML file (scenarios/campaigns/*.yaml)")->required();
  cmd->add_option("--out", args->options.out_dir, "output folder (docs/campaigns.md lists what goes in it)");
  cmd->add_option("-j,--jobs", args->options.jobs, "episodes run at once (default 1)")->check(CLI::Range(1, 256));
  cmd->add_option("--shard", args->shard,
                  "K/N: run only the episodes with index % N == K-1 into a shard folder (join with campaign-merge)");
  cmd->add_option("--only", args->options.only, "run only the episodes whose id matches this regular expression");
  cmd->add_flag("--resume", args->options.resume,
                "keep the finished episodes already in --out (same campaign, shard and --only) and run the rest");
  cmd->add_flag("--no-videos", args->no_videos, "record none of the campaign's best and worst videos");
  cmd->add_flag("--list", args->list, "print the episodes, their seeds and commands, and run nothing");
  cmd->add_option("--progress", args->progress, "auto (a bar on a terminal, else a line per episode), bar, lines, none");
  return {cmd, [args] { return RunCampaignCommand(*args); }};
}

Command AddCampaignMergeCommand(CLI::App& app) {
  auto args = std::make_shared<MergeArgs>();
  CLI::App* cmd = app.add_subcommand(
      "campaign-merge", "join the shard folders of a campaign run with --shard into one, with the same tables as a single run");
  cmd->add_option("out", args->options.out_dir, "output folder (must not hold a campaign yet)")->required();
  cmd->add_option("shards", args->options.shard_dirs, "the shard folders, all N of them")->required();
  cmd->add_option("-j,--jobs", args->options.jobs, "video episodes run at once (default 1)")->check(CLI::Range(1, 256));
  cmd->add_flag("--no-videos", args->no_videos, "record none of the campaign's best and worst videos");
  cmd->add_option("--progress", args->progress, "auto, bar, lines, none");
  return {cmd, [args] { return RunMergeCommand(*args); }};
}

}  // namespace vfas::app::cli
