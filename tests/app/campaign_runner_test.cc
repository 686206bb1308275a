// `vfas campaign` and `vfas campaign-merge`: short `command: sim` campaigns run end to end, each
// episode a child process of the vfas binary (VFAS_CLI).

#include "app/campaign_runner.h"
#include "tests/app/vfas_cli.h"

#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include <sys/wait.h>

#include <gtest/gtest.h>

#include "tests/support/expect_throw.h"

namespace vfas::app {
namespace {

namespace fs = std::filesystem;
using vfas::test::ThrowsWithMessage;

// The ready pose holds a can on a pedestal between its open fingers: close, hold, lift 10 cm.
// The judge decides success at about 1.26 s; with the fingers left open, a timeout at 1.9 s.
constexpr char kGraspScenario[] = R"(name: grasp_can
seed: 3
duration_s: 2.0
table:
  size_m: [0.12, 0.12, 0.05]
  top_center_m: [0.307, 0.0, 0.436]
objects:
  - {name: can, model: can, pose: {xyz: [0.307, 0.0, 0.436]}}
trajectory:
  - {time_s: 0.0, q: [0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785], gripper_width_m: 0.08}
  - {time_s: 0.1, q: [0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785], gripper_width_m: 0.0}
  - {time_s: 0.6, q: [0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785]}
  - {time_s: 1.2, q: [0.0, -0.70, 0.0, -2.05, 0.0, 1.35, 0.785]}
judge:
  target: can
  timeout_s: 1.9
output:
  video_fps: 5.0
)";

// Two episodes: the fingers close (success) or stay open (timeout).
constexpr char kTwoEpisodeCampaign[] = R"(name: grasp_test
command: sim
timeout_s: 120
scenarios: [grasp.yaml]
vary:
  trajectory[1].gripper_width_m: [0.0, 0.08]
criteria:
  - {name: judge}
  - {name: quick, success_within_s: 1.0, note: "Decided within 1 s."}
report:
  title: "Grasp test"
  names: {closing_width_m: "trajectory[1].gripper_width_m"}
  rows: [object]
  columns: [closing_width_m]
  paper:
    - {closing_width_m: 0.0, success_rate: 1.0}
    - {closing_width_m: 0.08, object: can, success_rate: 0.25}
)";

using vfas::test::CliResult;
using vfas::test::RunVfas;

std::string ReadText(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

bool Contains(const std::string& text, const std::string& part) { return text.find(part) != std::string::npos; }

class CampaignRunnerTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("vfas_campaign_runner_" + std::to_string(::getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    Write("grasp.yaml", kGraspScenario);
  }
  void TearDown() override { fs::remove_all(dir_); }

  std::string Write(const std::string& name, const std::string& text) const {
    std::ofstream(dir_ / name) << text;
    return (dir_ / name).string();
  }
  CampaignRunOptions Options(const std::string& out) const {
    CampaignRunOptions options;
    options.out_dir = (dir_ / out).string();
    options.executable = VFAS_CLI;
    options.jobs = 2;
    options.progress = ProgressMode::kNone;
    return options;
  }
  std::vector<EpisodeRecord> Records(const std::string& out) const {
    std::vector<EpisodeRecord> records;
    std::vector<fs::path> paths;
    for (const auto& entry : fs::directory_iterator(dir_ / out / "episodes")) {
      const std::string name = entry.path().filename().string();
      if (name.size() > 5 && name.ends_with(".json") && !name.ends_with(".result.json")) paths.push_back(entry.path());
    }
    std::sort(paths.begin(), paths.end());
    for (const fs::path& p : paths) {
      records.push_back(EpisodeRecordFromJson(nlohmann::json::parse(ReadText(p)), p.string()));
    }
    return records;
  }

  fs::path dir_;
};

TEST_F(CampaignRunnerTest, TwoEpisodeCampaignRunsEndToEndAndWritesItsTables) {
  std::string campaign_text = kTwoEpisodeCampaign;
  campaign_text += "videos: {best: 1, worst: 1}\n";
  const Campaign campaign = LoadCampaign(Write("campaign.yaml", campaign_text));
  ASSERT_EQ(campaign.episodes.size(), 2u);
  CampaignRunOptions options = Options("out");
  options.progress = ProgressMode::kLines;
  std::ostringstream progress;
  const CampaignRunResult result = RunCampaign(campaign, options, progress);
  EXPECT_EQ(result.episodes, 2u);
  EXPECT_EQ(result.successes, 1u);
  EXPECT_EQ(result.not_run, 0u);
  // a line per finished episode, with the count, successes and an ETA
  EXPECT_TRUE(Contains(progress.str(), "[2/2] ")) << progress.str();
  EXPECT_TRUE(Contains(progress.str(), "ETA")) << progress.str();

  const fs::path out = dir_ / "out";
  const std::vector<EpisodeRecord> records = Records("out");
  ASSERT_EQ(records.size(), 2u);
  EXPECT_EQ(records[0].outcome, "success");
  EXPECT_EQ(records[1].outcome, "timeout");
  for (const EpisodeRecord& r : records) {
    EXPECT_EQ(r.status, EpisodeStatus::kFinished) << r.error << r.output_tail;
    EXPECT_EQ(r.seed, 3u);
    EXPECT_EQ(r.dimensions.at("object"), "can");
    ASSERT_GE(r.argv.size(), 3u);
    EXPECT_EQ(r.argv[1], "sim");
    EXPECT_EQ(r.overrides.back().key_path, "seed");
    EXPECT_FALSE(r.result.is_null());
  }
  ASSERT_TRUE(records[0].time_to_success_s);
  EXPECT_NEAR(*records[0].time_to_success_s, 1.26, 0.2);

  // the rerun command of a record reproduces its episode exactly
  std::vector<std::string> argv = records[0].argv;
  argv[argv.size() - 1] = (dir_ / "rerun.json").string();
  std::string command;
  for (std::size_t i = 1; i < argv.size(); ++i) command += ShellCommand({argv[i]}) + " ";
  ASSERT_EQ(RunVfas(command).exit_code, 0);
  const nlohmann::json rerun = nlohmann::json::parse(ReadText(dir_ / "rerun.json"));
  EXPECT_EQ(rerun["judge"], records[0].result["judge"]);

  const std::string table = ReadText(out / "table.md");
  EXPECT_TRUE(Contains(table, "# Grasp test")) << table;
  EXPECT_TRUE(Contains(table, "| object | closing_width_m=0.0 | paper | closing_width_m=0.08 | paper |")) << table;
  EXPECT_TRUE(Contains(table, "| can | 100.0 % (1/1) | — | 0.0 % (0/1) | 25 % |")) << table;
  EXPECT_TRUE(Contains(table, "| all | 100.0 % (1/1) | 100 % | 0.0 % (0/1) | — |")) << table;
  // the second criterion's limit turns the success at 1.26 s into a timeout
  EXPECT_TRUE(Contains(table, "## Criterion `quick`: success decided within 1 s of the judge's start")) << table;
  EXPECT_TRUE(Contains(table, "Decided within 1 s.")) << table;
  EXPECT_TRUE(Contains(table, "| timeout | 1 (100.0 %) | 1 (100.0 %) |")) << table;
  const std::string csv = ReadText(out / "table.csv");
  EXPECT_TRUE(Contains(csv, "criterion,object,closing_width_m,episodes,successes,success_rate,paper_success_rate,"
                            "mean_time_to_grasp_s,mean_time_to_success_s,outcome_success,outcome_timeout\n"))
      << csv;
  EXPECT_TRUE(Contains(csv, "judge,all,0.0,1,1,1.0000,1.0000,")) << csv;
  EXPECT_TRUE(Contains(csv, "quick,can,0.0,1,0,0.0000,,")) << csv;
  const std::string results = ReadText(out / "results.csv");
  EXPECT_EQ(std::count(results.begin(), results.end(), '\n'), 3) << results;
  EXPECT_TRUE(Contains(results, "--set seed=3")) << results;

  const std::string report = ReadText(out / "report.md");
  EXPECT_TRUE(Contains(report, "[table.md](table.md)")) << report;
  EXPECT_TRUE(Contains(report, "## Tables")) << report;
  // plots: made, or the report says why not
  if (fs::exists(out / "plots" / "time_to_grasp.png")) {
    EXPECT_TRUE(fs::exists(out / "plots" / "time_to_grasp.svg"));
    EXPECT_TRUE(Contains(report, "plots/time_to_grasp.png")) << report;
  } else {
    EXPECT_TRUE(Contains(report, "gnuplot")) << report;
  }
  EXPECT_TRUE(fs::exists(out / "plots" / "time_to_grasp.gp"));
  // one success and one failure, each rerun with --video
  EXPECT_TRUE(Contains(report, "videos/best_1_0000_")) << report;
  EXPECT_TRUE(Contains(report, "videos/worst_1_0001_")) << report;
  for (const auto& entry : fs::directory_iterator(out / "videos")) {
    if (entry.path().extension() == ".mp4") {
      EXPECT_GT(fs::file_size(entry.path()), 1000u) << entry.path();
    }
  }
  EXPECT_FALSE(Contains(report, "no video")) << report;
  EXPECT_FALSE(Contains(report, "differs")) << report;

  const nlohmann::json manifest = nlohmann::json::parse(ReadText(out / "campaign.json"));
  EXPECT_TRUE(manifest["complete"].get<bool>());
  EXPECT_EQ(ReadText(out / "campaign.yaml"), campaign_text);
  // a second run into the same folder is refused; --resume takes the finished episodes
  EXPECT_THROW(RunCampaign(campaign, Options("out"), progress), std::invalid_argument);
  CampaignRunOptions resume = Options("out");
  resume.resume = true;
  resume.videos = false;
  const auto before = fs::last_write_time(out / "episodes" / (records[0].file_stem + ".json"));
  EXPECT_EQ(RunCampaign(campaign, resume, progress).successes, 1u);
  EXPECT_EQ(fs::last_write_time(out / "episodes" / (records[0].file_stem + ".json")), before);
  EXPECT_EQ(ReadText(out / "table.md"), table);
}

TEST_F(CampaignRunnerTest, TwoShardsMergedGiveTheSameTableAsOneRun) {
  std::string campaign_text = kTwoEpisodeCampaign;
  campaign_text += "tries: 2\n";
  const std::string campaign = Write("campaign.yaml", campaign_text);
  const fs::path single = dir_ / "single";
  const CliResult one = RunVfas("campaign " + campaign + " --out " + single.string() + " --jobs 2 --progress lines");
  ASSERT_EQ(one.exit_code, 0) << one.output;
  EXPECT_TRUE(Contains(one.output, "campaign grasp_test: 4 episodes, 2 successes")) << one.output;
  for (const std::string shard : {"1", "2"}) {
    const CliResult r = RunVfas("campaign " + campaign + " --out " + (dir_ / ("shard" + shard)).string() + " --shard " +
                                shard + "/2 --progress none");
    ASSERT_EQ(r.exit_code, 0) << r.output;
  }
  // shard K takes the episodes with index % N == K - 1
  EXPECT_EQ(Records("shard1").at(0).index, 0u);
  EXPECT_EQ(Records("shard1").at(1).index, 2u);
  EXPECT_EQ(Records("shard2").at(0).index, 1u);
  EXPECT_TRUE(Contains(ReadText(dir_ / "shard1" / "report.md"), "Shard 1/2")) << ReadText(dir_ / "shard1" / "report.md");

  const std::string shards = (dir_ / "shard2").string() + " " + (dir_ / "shard1").string();
  const CliResult merged = RunVfas("campaign-merge " + (dir_ / "merged").string() + " " + shards);
  ASSERT_EQ(merged.exit_code, 0) << merged.output;
  EXPECT_EQ(ReadText(dir_ / "merged" / "table.md"), ReadText(single / "table.md"));
  EXPECT_EQ(ReadText(dir_ / "merged" / "table.csv"), ReadText(single / "table.csv"));
  EXPECT_EQ(Records("merged").size(), 4u);
  EXPECT_TRUE(Contains(ReadText(dir_ / "merged" / "report.md"), "merged from 2 shards"));

  // a shard missing, given twice, or another campaign: clear errors, exit code 2
  const CliResult missing = RunVfas("campaign-merge " + (dir_ / "m1").string() + " " + (dir_ / "shard1").string());
  EXPECT_EQ(missing.exit_code, 2);
  EXPECT_TRUE(Contains(missing.output, "missing shard(s) 2/2")) << missing.output;
  const CliResult twice = RunVfas("campaign-merge " + (dir_ / "m2").string() + " " + (dir_ / "shard1").string() + " " +
                                  (dir_ / "shard1").string());
  EXPECT_EQ(twice.exit_code, 2);
  EXPECT_TRUE(Contains(twice.output, "both shard 1/2")) << twice.output;
  const CliResult other = RunVfas("campaign-merge " + (dir_ / "m3").string() + " " + (dir_ / "shard1").string() + " " +
                                  single.string());
  EXPECT_EQ(other.exit_code, 2);
  EXPECT_TRUE(Contains(other.output, single.string())) << other.output;
  const CliResult again = RunVfas("campaign-merge " + (dir_ / "merged").string() + " " + shards);
  EXPECT_EQ(again.exit_code, 2);
  EXPECT_TRUE(Contains(again.output, "already holds a campaign")) << again.output;
}

TEST_F(CampaignRunnerTest, CrashingHangingAndInvalidEpisodesAreRecordedNotFatal) {
  // the twin rejects this robot (joint 4 of the Panda cannot be positive): vfas sim exits 2
  Write("twin_rejects.yaml", "duration_s: 0.2\nrobot:\n  q_initial: [0, 0, 0, 0.5, 0, 1.5, 0.7]\njudge: {target: can}\n"
                             "objects:\n  - {name: can, model: can}\n");
  // a scenario that cannot be read: not run at all
  Write("unreadable.yaml", "duration_s: 1.0\nphysics:\n  time_stp_s: 0.001\n");
  // a vfas that crashes or hangs when the episode's name says so
  const std::string wrapper = Write("vfas_wrapper.sh", "#!/bin/sh\ncase \"$*\" in\n  *name=crash*) kill -SEGV $$ ;;\n"
                                                       "  *name=hang*) exec sleep 60 ;;\nesac\nexec " +
                                                           std::string(VFAS_CLI) + " \"$@\"\n");
  fs::permissions(wrapper, fs::perms::owner_all);
  // the limit leaves a loaded machine's episodes (about 1 s each alone) time to finish
  const Campaign campaign = LoadCampaign(Write("campaign.yaml", R"(command: sim
timeout_s: 10
scenarios: [grasp.yaml, twin_rejects.yaml, unreadable.yaml]
vary:
  name: [ok, crash, hang]
report: {rows: [scenario, name]}
)"));
  CampaignRunOptions options = Options("out");
  options.executable = wrapper;
  options.jobs = 4;
  std::ostringstream progress;
  const CampaignRunResult result = RunCampaign(campaign, options, progress);
  EXPECT_EQ(result.episodes, 9u);
  EXPECT_EQ(result.successes, 1u);
  EXPECT_EQ(result.not_run, 8u);
  const std::vector<EpisodeRecord> r = Records("out");
  ASSERT_EQ(r.size(), 9u);
  EXPECT_EQ(r[0].outcome, "success");
  EXPECT_EQ(r[1].status, EpisodeStatus::kError);
  EXPECT_TRUE(Contains(r[1].error, "signal 11")) << r[1].error;
  EXPECT_EQ(r[2].status, EpisodeStatus::kTimedOut);
  EXPECT_EQ(r[2].outcome, "wall_timeout");
  EXPECT_LT(r[2].wall_s, 30.0);
  EXPECT_TRUE(Contains(r[3].error, "exited with code 2")) << r[3].error;
  EXPECT_TRUE(Contains(r[3].output_tail, "panda_joint4")) << r[3].output_tail;
  for (std::size_t i = 6; i < 9; ++i) {
    EXPECT_EQ(r[i].status, EpisodeStatus::kError);
    EXPECT_TRUE(Contains(r[i].error, "unreadable.yaml:3:")) << r[i].error;
    EXPECT_TRUE(Contains(r[i].error, "time_stp_s")) << r[i].error;
    EXPECT_FALSE(fs::exists(dir_ / "out" / "episodes" / (r[i].file_stem + ".log")));  // never started
  }
  const std::string table = ReadText(dir_ / "out" / "table.md");
  EXPECT_TRUE(Contains(table, "| grasp | ok | 100.0 % (1/1) |")) << table;
  EXPECT_TRUE(Contains(table, "| error | 6 (66.7 %) |")) << table;
  EXPECT_TRUE(Contains(table, "| wall_timeout | 2 (22.2 %) |")) << table;
  const std::string report = ReadText(dir_ / "out" / "report.md");
  EXPECT_TRUE(Contains(report, "## Episodes that did not run to an outcome")) << report;
  EXPECT_TRUE(Contains(report, "signal 11")) << report;
}

TEST_F(CampaignRunnerTest, MalformedCampaignKeysAreErrorsAtTheirLine) {
  auto error_of = [&](const std::string& text) -> std::string {
    try {
      LoadCampaign(Write("bad.yaml", "scenarios: [grasp.yaml]\nvary:\n  human.participant: [p1, p2]\n" + text));
    } catch (const ScenarioError& e) {
      return e.what();
    }
    return "no error";
  };
  const std::string bad = (dir_ / "bad.yaml").string();
  EXPECT_TRUE(Contains(error_of("command: simulate\n"), bad + ":4:10: command: unknown command 'simulate'")) << error_of("command: simulate\n");
  EXPECT_TRUE(Contains(error_of("timeout_s: 0\n"), bad + ":4:12: timeout_s:")) << error_of("timeout_s: 0\n");
  EXPECT_TRUE(Contains(error_of("criteria:\n  - {name: a, success_within_s: 5, from: later}\n"), ":5:42: criteria[0].from: unknown clock 'later'"))
      << error_of("criteria:\n  - {name: a, success_within_s: 5, from: later}\n");
  EXPECT_TRUE(Contains(error_of("criteria:\n  - {name: a}\n  - {name: a}\n"), ":6:12: criteria[1].name: duplicate criterion"));
  const std::string rows = error_of("report:\n  rows: [participant]\n");
  EXPECT_TRUE(Contains(rows, bad + ":5:10: report.rows[0]: unknown dimension 'participant'")) << rows;
  EXPECT_TRUE(Contains(rows, "human.participant")) << rows;  // lists the known ones
  EXPECT_TRUE(Contains(error_of("report:\n  rowz: [object]\n"), ":5:3: report.rowz: unknown key")) << error_of("report:\n  rowz: [object]\n");
  const std::string value = error_of("report:\n  columns: [human.participant]\n  paper:\n    - {human.participant: p9, success_rate: 0.5}\n");
  EXPECT_TRUE(Contains(value, ":7:27: report.paper[0].human.participant: no such value")) << value;
  const std::string rate = error_of("report:\n  paper:\n    - {success_rate: 1.5}\n");
  EXPECT_TRUE(Contains(rate, ":6:22: report.paper[0].success_rate:")) << rate;
  const std::string columns = error_of("report:\n  columns: [human.participant]\n  paper:\n    - {success_rate: 0.5}\n");
  EXPECT_TRUE(Contains(columns, ":7:7: report.paper[0]: a paper rate names every column dimension")) << columns;
  EXPECT_TRUE(Contains(error_of("videos: {best: -1}\n"), ":4:16: videos.best:")) << error_of("videos: {best: -1}\n");
  EXPECT_TRUE(Contains(error_of("vary2: {}\n"), ":4:1: vary2: unknown key")) << error_of("vary2: {}\n");

  // a paper rate for a cell no episode has: found before anything runs, at its line
  const Campaign campaign = LoadCampaign(Write("cells.yaml", "command: sim\nscenarios: [grasp.yaml]\nreport:\n"
                                                             "  rows: [object]\n  paper:\n"
                                                             "    - {object: spoon, success_rate: 0.5}\n"));
  std::ostringstream progress;
  EXPECT_TRUE(ThrowsWithMessage<ScenarioError>(
      [&] { RunCampaign(campaign, Options("out"), progress); },
      {"cells.yaml:6:7: report.paper[0]: matches no cell of the table (object=spoon)"}));
  EXPECT_FALSE(fs::exists(dir_ / "out" / "campaign.json"));
  CampaignRunOptions nothing = Options("out");
  nothing.only = "spoon";
  EXPECT_THROW(RunCampaign(campaign, nothing, progress), std::invalid_argument);
  nothing.only = "[";
  EXPECT_THROW(RunCampaign(campaign, nothing, progress), std::invalid_argument);

  EXPECT_EQ(ParseShard("3/8"), std::make_pair(3, 8));
  for (const char* shard : {"0/2", "3/2", "a/b", "2", "1/2/3", "/2"}) EXPECT_THROW(ParseShard(shard), std::invalid_argument) << shard;
  const CliResult cli = RunVfas("campaign " + (dir_ / "bad.yaml").string() + " --out " + (dir_ / "x").string());
  EXPECT_EQ(cli.exit_code, 2);
  EXPECT_TRUE(Contains(cli.output, "bad.yaml:4:")) << cli.output;
}

TEST_F(CampaignRunnerTest, SimSetsScenarioValuesFromTheCommandLine) {
  const fs::path json = dir_ / "set.json";
  const CliResult r = RunVfas("sim " + (dir_ / "grasp.yaml").string() + " --set 'trajectory[1].gripper_width_m=0.08' " +
                              "--set seed=11 --json " + json.string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const nlohmann::json summary = nlohmann::json::parse(ReadText(json));
  EXPECT_EQ(summary["seed"].get<int>(), 11);
  EXPECT_EQ(summary["judge"]["outcome"].get<std::string>(), "timeout");  // the fingers stayed open
  const CliResult no_equals = RunVfas("sim " + (dir_ / "grasp.yaml").string() + " --set seed");
  EXPECT_EQ(no_equals.exit_code, 2);
  EXPECT_TRUE(Contains(no_equals.output, "expected KEY.PATH=YAML_VALUE")) << no_equals.output;
  const CliResult bad_key = RunVfas("sim " + (dir_ / "grasp.yaml").string() + " --set judge.timout_s=3");
  EXPECT_EQ(bad_key.exit_code, 2);
  EXPECT_TRUE(Contains(bad_key.output, "judge.timout_s: unknown key")) << bad_key.output;
}

TEST(CampaignCriteriaTest, ALimitTurnsLateDecisionsIntoTimeouts) {
  EpisodeRecord r;
  r.status = EpisodeStatus::kFinished;
  r.outcome = "success";
  r.start_time_s = 4.0;
  r.end_time_s = 15.0;
  SuccessCriterion judge;
  EXPECT_EQ(CriterionOutcome(r, judge), "success");
  SuccessCriterion paper{"paper", 20.0, SuccessCriterion::Clock::kJudgeStart, ""};
  EXPECT_EQ(CriterionOutcome(r, paper), "success");  // 11 s after the tracking start
  SuccessCriterion handoversim{"handoversim", 13.0, SuccessCriterion::Clock::kEpisodeStart, ""};
  EXPECT_EQ(CriterionOutcome(r, handoversim), "timeout");  // 15 s after the episode's start
  r.outcome = "dropped";
  EXPECT_EQ(CriterionOutcome(r, handoversim), "timeout");  // HandoverSim would have stopped at 13 s
  r.end_time_s = 9.0;
  EXPECT_EQ(CriterionOutcome(r, handoversim), "dropped");
  r.status = EpisodeStatus::kError;
  r.outcome = "error";
  EXPECT_EQ(CriterionOutcome(r, paper), "error");
}

}  // namespace
}  // namespace vfas::app
