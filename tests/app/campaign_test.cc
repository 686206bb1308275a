#include "app/campaign.h"

#include <filesystem>
#include <fstream>
#include <set>

#include <gtest/gtest.h>

#include "tests/support/expect_throw.h"

namespace vfas::app {
namespace {

using vfas::test::ThrowsWithMessage;

const std::string kCampaigns = std::string(VFAS_SOURCE_DIR) + "/scenarios/campaigns/";

TEST(CampaignTest, HandoverStudyExpandsToEightParticipantsTimesFourObjectsTimesThreeTries) {
  const Campaign c = LoadCampaign(kCampaigns + "handover.yaml");
  ASSERT_EQ(c.episodes.size(), 96u);
  std::set<std::string> ids, participants, objects;
  for (const CampaignEpisode& e : c.episodes) ids.insert(e.id);
  EXPECT_EQ(ids.size(), 96u);  // every episode distinct
  // each episode loads, with its participant and its try's seed
  for (std::size_t i = 0; i < c.episodes.size(); i += 5) {
    const Scenario s = LoadEpisode(c.episodes[i]);
    ASSERT_TRUE(s.human);
    participants.insert(s.human->participant);
    objects.insert(s.human->object);
    EXPECT_EQ(s.seed, 1u + static_cast<std::uint64_t>(c.episodes[i].try_index));
  }
  EXPECT_EQ(participants.size(), 8u);
  EXPECT_EQ(objects, (std::set<std::string>{"bowl", "bottle", "mustard", "small_box"}));
  EXPECT_EQ(c.episodes[3].vary_values.at("human.participant"), "p2");
  EXPECT_EQ(c.episodes[3].index, 3u);
}

TEST(CampaignTest, TurntableVariesTheRadiusOfTheRiderAndAdaptiveSampling) {
  const Campaign c = LoadCampaign(kCampaigns + "turntable.yaml");
  ASSERT_EQ(c.episodes.size(), 4u * 3u * 2u * 5u);
  EXPECT_EQ(c.command, EpisodeCommand::kRun);
  EXPECT_EQ(c.report.paper.size(), 6u);
  std::set<double> radii;
  for (const CampaignEpisode& e : c.episodes) {
    if (e.try_index != 0) continue;
    const Scenario s = LoadEpisode(e);
    ASSERT_TRUE(s.turntable);
    // the paper's ablation switches the region resizing and the motion field together
    EXPECT_EQ(s.tracker.config.motion_compensation, s.tracker.config.adaptive_sampling) << e.id;
    EXPECT_EQ(e.vary_values.at("tracker.adaptive_sampling"), s.tracker.config.adaptive_sampling ? "true" : "false");
    const double r = s.turntable->riders[0].radius_m;
    radii.insert(r);
    // the rider stands at that radius from the disc's axis
    const Eigen::Vector3d d = s.objects[0].T_world_object.translation() - s.turntable->config.disc_top_center_m;
    EXPECT_NEAR(d.head<2>().norm(), r, 1e-12);
  }
  EXPECT_EQ(radii, (std::set<double>{0.06, 0.10, 0.14}));
}

TEST(CampaignTest, FastTurntableSetsTheRadiusAndVariesSpeedAndPredictor) {
  const Campaign c = LoadCampaign(kCampaigns + "turntable_fast.yaml");
  ASSERT_EQ(c.episodes.size(), 4u * 2u * 3u * 5u);
  // `set` applies to every episode and is not part of its id
  EXPECT_EQ(c.episodes[0].overrides.front().key_path, "turntable.riders[0].radius_m");
  EXPECT_EQ(c.episodes[0].id.find("radius"), std::string::npos) << c.episodes[0].id;
  std::set<std::string> speeds;
  for (const CampaignEpisode& e : c.episodes) speeds.insert(DimensionValue(c, e, LoadEpisode(e), "object_speed_cmps"));
  EXPECT_EQ(speeds, (std::set<std::string>{"15.0", "25.0"}));
  std::set<PredictorKind> predictors;
  for (const CampaignEpisode& e : c.episodes) predictors.insert(LoadEpisode(e).tracker.predictor);
  EXPECT_EQ(predictors, (std::set<PredictorKind>{PredictorKind::kNone, PredictorKind::kConstantVelocity,
                                                 PredictorKind::kMotionField}));
}

TEST(CampaignTest, StaticRunsTenScenesThreeTimesPerMethod) {
  const Campaign c = LoadCampaign(kCampaigns + "static.yaml");
  ASSERT_EQ(c.episodes.size(), 60u);
  EXPECT_EQ(c.report.columns, (std::vector<std::string>{"method"}));
  std::set<EpisodeMethod> methods;
  for (const CampaignEpisode& e : c.episodes) {
    const Scenario s = LoadEpisode(e);
    EXPECT_EQ(s.objects.size(), 4u) << e.id;
    ASSERT_TRUE(s.judge) << e.id;
    methods.insert(s.method);
  }
  EXPECT_EQ(methods, (std::set<EpisodeMethod>{EpisodeMethod::kOpenLoop, EpisodeMethod::kVfas}));
}

TEST(CampaignTest, HandoverHasThePapersAndHandoverSimsCriteria) {
  const Campaign c = LoadCampaign(kCampaigns + "handover.yaml");
  ASSERT_EQ(c.criteria.size(), 2u);
  EXPECT_EQ(c.criteria[0].name, "paper");
  EXPECT_EQ(c.criteria[0].success_within_s, 20.0);
  EXPECT_EQ(c.criteria[0].from, SuccessCriterion::Clock::kJudgeStart);
  EXPECT_EQ(c.criteria[1].name, "handoversim");
  EXPECT_EQ(c.criteria[1].success_within_s, 13.0);
  EXPECT_EQ(c.criteria[1].from, SuccessCriterion::Clock::kEpisodeStart);
  ASSERT_EQ(c.report.paper.size(), 1u);
  EXPECT_EQ(c.report.paper[0].criterion, "paper");
  EXPECT_DOUBLE_EQ(c.report.paper[0].success_rate, 0.8125);
  EXPECT_TRUE(c.report.paper[0].key.empty());  // the "all" row
  const Scenario s = LoadEpisode(c.episodes.at(0));
  EXPECT_DOUBLE_EQ(s.duration_s, 30.0);
}

// Regression: the try's seed was added after the scenario was read, so the seeds derived from
// it (the turntable's direction and goal, the human's motion) were the same in every try.
TEST(CampaignTest, EveryTryDrawsItsOwnTurntableMotion) {
  const auto path = std::filesystem::temp_directory_path() / ("vfas_campaign_tries_" + std::to_string(::getpid()) + ".yaml");
  std::ofstream(path) << "scenarios: [" << VFAS_SOURCE_DIR << "/scenarios/turntable_mug.yaml]\ntries: 3\n";
  const Campaign c = LoadCampaign(path.string());
  std::set<std::uint64_t> turntable_seeds;
  for (const CampaignEpisode& e : c.episodes) {
    const Scenario s = LoadEpisode(e);
    EXPECT_EQ(s.seed, 1u + static_cast<std::uint64_t>(e.try_index));
    EXPECT_EQ(s.turntable->config.seed, DeriveSeed(s.seed, kTurntableSeedStream));
    turntable_seeds.insert(s.turntable->config.seed);
  }
  EXPECT_EQ(turntable_seeds.size(), 3u);
  std::filesystem::remove(path);
}

/// A folder of campaign files for one test, removed with it.
class CampaignFiles {
 public:
  explicit CampaignFiles(const std::string& name)
      : dir_(std::filesystem::temp_directory_path() / (name + "_" + std::to_string(::getpid()))) {
    std::filesystem::create_directories(dir_);
  }
  ~CampaignFiles() { std::filesystem::remove_all(dir_); }
  /// Writes `text` to the file `name` in the folder; returns its path.
  std::string Write(const std::string& name, const std::string& text) const {
    std::ofstream(dir_ / name) << text;
    return (dir_ / name).string();
  }

 private:
  std::filesystem::path dir_;
};

TEST(CampaignTest, BadOverridesAndFilesAreClearErrors) {
  const CampaignFiles files("vfas_campaign");
  const auto write = [&](const std::string& name, const std::string& text) { return files.Write(name, text); };
  const std::string scenario = std::string(VFAS_SOURCE_DIR) + "/scenarios/handover_bowl.yaml";
  EXPECT_TRUE(ThrowsWithMessage<ScenarioError>(
      [&] { LoadCampaign(write("missing.yaml", "scenarios: [nope.yaml]\n")); },
      {"missing.yaml:1:"}));
  EXPECT_THROW(LoadCampaign(write("tries.yaml", "scenarios: [" + scenario + "]\ntries: 0\n")), ScenarioError);
  EXPECT_THROW(LoadCampaign(write("key.yaml", "scenarios: [" + scenario + "]\nrepeat: 2\n")), ScenarioError);
  const Campaign c = LoadCampaign(write("bad_value.yaml", "scenarios: [" + scenario + "]\nvary:\n  human.participant: [nobody]\n"));
  EXPECT_TRUE(ThrowsWithMessage<ScenarioError>([&] { LoadEpisode(c.episodes.at(0)); }, {"unknown participant"}));
  const Campaign c2 = LoadCampaign(write("bad_path.yaml", "scenarios: [" + scenario + "]\nvary:\n  objects[5].name: [x]\n"));
  EXPECT_TRUE(ThrowsWithMessage<ScenarioError>([&] { LoadEpisode(c2.episodes.at(0)); }, {"objects[5].name"}));
}

TEST(CampaignTest, ATiedKeyTakesItsVaryKeysValueAndBadTiesAreErrors) {
  const CampaignFiles files("vfas_campaign_tie");
  const auto write = [&](const std::string& name, const std::string& text) { return files.Write(name, text); };
  const std::string head = "scenarios: [" + std::string(VFAS_SOURCE_DIR) + "/scenarios/turntable_can.yaml]\n" +
                           "vary: {tracker.adaptive_sampling: [false, true], tracker.num_draws: [16, 32]}\n";
  const Campaign c = LoadCampaign(write("tie.yaml", head + "tie: {tracker.motion_compensation: tracker.adaptive_sampling}\n"));
  ASSERT_EQ(c.episodes.size(), 4u);
  for (const CampaignEpisode& e : c.episodes) {
    EXPECT_EQ(e.id.find("motion_compensation"), std::string::npos) << e.id;  // not a dimension
    EXPECT_EQ(e.vary_values.count("tracker.motion_compensation"), 0u);
    const Scenario s = LoadEpisode(e);
    const bool adaptive = e.vary_values.at("tracker.adaptive_sampling") == "true";
    EXPECT_EQ(s.tracker.config.adaptive_sampling, adaptive) << e.id;
    EXPECT_EQ(s.tracker.config.motion_compensation, adaptive) << e.id;
  }
  const auto error = [&](const std::string& name, const std::string& text) {
    try {
      LoadCampaign(write(name, text));
    } catch (const ScenarioError& e) {
      return std::string(e.what());
    }
    return std::string("no throw");
  };
  std::string e = error("unknown.yaml", head + "tie: {tracker.motion_compensation: tracker.predictor}\n");
  EXPECT_NE(e.find("unknown.yaml:3:"), std::string::npos) << e;
  EXPECT_NE(e.find("'tracker.predictor' is not a vary key"), std::string::npos) << e;
  e = error("varied.yaml", head + "tie: {tracker.num_draws: tracker.adaptive_sampling}\n");
  EXPECT_NE(e.find("'tracker.num_draws' is also a vary key"), std::string::npos) << e;
  e = error("set.yaml", head + "set: {tracker.motion_compensation: true}\ntie: {tracker.motion_compensation: tracker.adaptive_sampling}\n");
  EXPECT_NE(e.find("'tracker.motion_compensation' is also in 'set'"), std::string::npos) << e;
}

}  // namespace
}  // namespace vfas::app
