#include "app/campaign.h"

#include <filesystem>
#include <fstream>
#include <sstream>

#include "app/yaml_reader.h"

namespace vfas::app {

namespace {

namespace fs = std::filesystem;
using internal::Interval;
using internal::YamlMap;
using internal::YamlValue;

struct Axis {
  std::string key_path;
  std::vector<std::string> values;  // YAML text of each value
};

}  // namespace

Campaign LoadCampaign(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw ScenarioError("cannot open campaign '" + path + "'");
  std::stringstream text;
  text << in.rdbuf();
  const YAML::Node root = internal::ParseYaml(text.str(), path);
  const YamlValue document(root, path);
  const YamlMap map(document, {"name", "scenarios", "vary", "tries"});
  const fs::path dir = fs::absolute(path).parent_path();

  Campaign campaign;
  campaign.source_path = fs::absolute(path).lexically_normal().string();
  campaign.name = fs::path(path).stem().string();
  if (const auto v = map.Find("name")) campaign.name = v->AsString();
  int tries = 1;
  if (const auto v = map.Find("tries")) tries = static_cast<int>(v->AsInt(Interval::Closed(1, 1000)));

  std::vector<std::string> scenario_paths;
  const YamlValue scenarios = map.Get("scenarios");
  const std::vector<YamlValue> entries = scenarios.AsSequence();
  if (entries.empty()) scenarios.Fail("a campaign needs at least one scenario");
  for (const YamlValue& entry : entries) {
    const fs::path p = fs::path(entry.AsString()).is_absolute() ? fs::path(entry.AsString()) : dir / entry.AsString();
    if (!fs::is_regular_file(p)) entry.Fail("no scenario file " + p.lexically_normal().string());
    scenario_paths.push_back(p.lexically_normal().string());
  }

  std::vector<Axis> axes;
  if (const auto v = map.Find("vary")) {
    const YamlMap vary = YamlMap::WithAnyKeys(*v);
    for (const auto& [key, values] : vary.entries()) {
      Axis axis{key, {}};
      const std::vector<YamlValue> items = values.AsSequence();
      if (items.empty()) values.Fail("give at least one value");
      for (const YamlValue& item : items) {
        YAML::Emitter out;
        out << YAML::Flow << item.node();
        axis.values.push_back(out.c_str());
      }
      axes.push_back(std::move(axis));
    }
  }

  // every combination of the axes, odometer order (the last axis turns fastest)
  for (const std::string& scenario_path : scenario_paths) {
    std::vector<std::size_t> digit(axes.size(), 0);
    while (true) {
      std::vector<ScenarioOverride> overrides;
      std::string label = fs::path(scenario_path).stem().string();
      for (std::size_t a = 0; a < axes.size(); ++a) {
        overrides.push_back({axes[a].key_path, axes[a].values[digit[a]]});
        label += "/" + axes[a].key_path + "=" + axes[a].values[digit[a]];
      }
      for (int t = 0; t < tries; ++t) {
        campaign.episodes.push_back({label + "/try" + std::to_string(t), scenario_path, overrides, t});
      }
      std::size_t a = axes.size();
      while (a > 0 && ++digit[a - 1] == axes[a - 1].values.size()) digit[--a] = 0;
      if (a == 0) break;
    }
  }
  return campaign;
}

Scenario LoadEpisode(const CampaignEpisode& episode) {
  Scenario scenario = LoadScenario(episode.scenario_path, episode.overrides);
  scenario.seed += static_cast<std::uint64_t>(episode.try_index);
  return scenario;
}

}  // namespace vfas::app
