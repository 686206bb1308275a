#include "app/campaign.h"

#include <filesystem>
#include <fstream>
#include <set>

#include <gtest/gtest.h>

namespace vfas::app {
namespace {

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
}

TEST(CampaignTest, TurntableVariesTheRadiusOfTheRider) {
  const Campaign c = LoadCampaign(kCampaigns + "turntable.yaml");
  ASSERT_EQ(c.episodes.size(), 4u * 3u * 5u);
  std::set<double> radii;
  for (const CampaignEpisode& e : c.episodes) {
    if (e.try_index != 0) continue;
    const Scenario s = LoadEpisode(e);
    ASSERT_TRUE(s.turntable);
    const double r = s.turntable->riders[0].radius_m;
    radii.insert(r);
    // the rider stands at that radius from the disc's axis
    const Eigen::Vector3d d = s.objects[0].T_world_object.translation() - s.turntable->config.disc_top_center_m;
    EXPECT_NEAR(d.head<2>().norm(), r, 1e-12);
  }
  EXPECT_EQ(radii, (std::set<double>{0.06, 0.10, 0.14}));
}

TEST(CampaignTest, StaticRunsTenScenesThreeTimes) {
  const Campaign c = LoadCampaign(kCampaigns + "static.yaml");
  ASSERT_EQ(c.episodes.size(), 30u);
  for (const CampaignEpisode& e : c.episodes) {
    const Scenario s = LoadEpisode(e);
    EXPECT_EQ(s.objects.size(), 4u) << e.id;
    ASSERT_TRUE(s.judge) << e.id;
  }
}

TEST(CampaignTest, BadOverridesAndFilesAreClearErrors) {
  const auto dir = std::filesystem::temp_directory_path() / ("vfas_campaign_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  auto write = [&](const std::string& name, const std::string& text) {
    std::ofstream(dir / name) << text;
    return (dir / name).string();
  };
  const std::string scenario = std::string(VFAS_SOURCE_DIR) + "/scenarios/handover_bowl.yaml";
  try {
    LoadCampaign(write("missing.yaml", "scenarios: [nope.yaml]\n"));
    FAIL() << "no throw";
  } catch (const ScenarioError& e) {
    EXPECT_NE(std::string(e.what()).find("missing.yaml:1:"), std::string::npos) << e.what();
  }
  EXPECT_THROW(LoadCampaign(write("tries.yaml", "scenarios: [" + scenario + "]\ntries: 0\n")), ScenarioError);
  EXPECT_THROW(LoadCampaign(write("key.yaml", "scenarios: [" + scenario + "]\nrepeat: 2\n")), ScenarioError);
  const Campaign c = LoadCampaign(write("bad_value.yaml", "scenarios: [" + scenario + "]\nvary:\n  human.participant: [nobody]\n"));
  try {
    LoadEpisode(c.episodes.at(0));
    FAIL() << "no throw";
  } catch (const ScenarioError& e) {
    EXPECT_NE(std::string(e.what()).find("unknown participant"), std::string::npos) << e.what();
  }
  const Campaign c2 = LoadCampaign(write("bad_path.yaml", "scenarios: [" + scenario + "]\nvary:\n  objects[5].name: [x]\n"));
  try {
    LoadEpisode(c2.episodes.at(0));
    FAIL() << "no throw";
  } catch (const ScenarioError& e) {
    EXPECT_NE(std::string(e.what()).find("objects[5].name"), std::string::npos) << e.what();
  }
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace vfas::app
