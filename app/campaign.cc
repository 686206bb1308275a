#include "app/campaign.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>
#include <stdexcept>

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

// The YAML text of a node, as a flow scalar or collection ("0.06", "[1, 2]").
std::string YamlText(const YAML::Node& node) {
  YAML::Emitter out;
  out << YAML::Flow << node;
  return out.c_str();
}

std::string Quote(const std::string& text) { return "'" + text + "'"; }

std::string Join(const std::vector<std::string>& items) {
  std::string joined;
  for (const std::string& item : items) joined += (joined.empty() ? "" : ", ") + item;
  return joined;
}

// "FILE:LINE:COLUMN: PATH" of a (non-null) node, for errors found after reading.
std::string Where(const YamlValue& value, const std::string& source_name) {
  const YAML::Mark mark = value.node().Mark();
  std::string where = source_name;
  if (!mark.is_null()) where += ":" + std::to_string(mark.line + 1) + ":" + std::to_string(mark.column + 1);
  return where + ": " + value.path();
}

std::optional<double> ParseNumber(const std::string& text) {
  double x = 0.0;
  const auto [end, error] = std::from_chars(text.data(), text.data() + text.size(), x);
  if (error != std::errc() || end != text.data() + text.size() || !std::isfinite(x)) return std::nullopt;
  return x;
}

std::vector<ScenarioOverride> ReadSettings(const YamlValue& value) {
  std::vector<ScenarioOverride> settings;
  const YamlMap map = YamlMap::WithAnyKeys(value);
  for (const auto& [key, setting] : map.entries()) {
    settings.push_back({key, YamlText(setting.node())});
  }
  return settings;
}

std::vector<SuccessCriterion> ReadCriteria(const YamlValue& value) {
  std::vector<SuccessCriterion> criteria;
  const std::vector<YamlValue> entries = value.AsSequence();
  if (entries.empty()) value.Fail("give at least one criterion, or leave 'criteria' out");
  for (const YamlValue& entry : entries) {
    const YamlMap map(entry, {"name", "success_within_s", "from", "note"});
    SuccessCriterion criterion;
    const YamlValue name = map.Get("name");
    criterion.name = name.AsString();
    if (criterion.name.empty() || criterion.name.find_first_of(",\"\n") != std::string::npos) {
      name.Fail("expected a non-empty name without commas, quotes or line breaks");
    }
    for (const SuccessCriterion& earlier : criteria) {
      if (earlier.name == criterion.name) name.Fail("duplicate criterion " + Quote(criterion.name));
    }
    if (const auto v = map.Find("success_within_s")) {
      criterion.success_within_s = v->AsDouble(Interval::OpenClosed(0.0, 3600.0));
    }
    if (const auto v = map.Find("from")) {
      const std::string from = v->AsString();
      if (from == "start") {
        criterion.from = SuccessCriterion::Clock::kJudgeStart;
      } else if (from == "episode") {
        criterion.from = SuccessCriterion::Clock::kEpisodeStart;
      } else {
        v->Fail("unknown clock " + Quote(from) + " (known: start, episode)");
      }
      if (!criterion.success_within_s) v->Fail("'from' needs 'success_within_s'");
    }
    if (const auto v = map.Find("note")) criterion.note = v->AsString();
    criteria.push_back(std::move(criterion));
  }
  return criteria;
}

// Every dimension a report may name, with the vary key each stands for ("" for built-ins).
std::map<std::string, std::string> Dimensions(const std::vector<std::string>& vary_keys,
                                              const std::map<std::string, std::string>& names) {
  std::map<std::string, std::string> dimensions;
  for (const std::string& key : vary_keys) dimensions[key] = key;
  for (const auto& [name, key] : names) dimensions[name] = key;
  for (const std::string& builtin : kBuiltinDimensions) dimensions[builtin] = "";
  return dimensions;
}

std::vector<std::string> ReadDimensionList(const YamlValue& value,
                                           const std::map<std::string, std::string>& dimensions,
                                           std::set<std::string>& used) {
  std::vector<std::string> list;
  for (const YamlValue& entry : value.AsSequence()) {
    const std::string name = entry.AsString();
    if (!dimensions.count(name)) {
      std::vector<std::string> known;
      for (const auto& [d, key] : dimensions) known.push_back(d);
      entry.Fail("unknown dimension " + Quote(name) + " (known: " + Join(known) + ")");
    }
    if (!used.insert(name).second) entry.Fail("dimension " + Quote(name) + " is named twice in rows and columns");
    list.push_back(name);
  }
  return list;
}

// Fails at `where` unless `key` is one of `vary_keys`, naming them.
void RequireVaryKey(const YamlValue& where, const std::string& key, const std::vector<std::string>& vary_keys) {
  if (std::find(vary_keys.begin(), vary_keys.end(), key) != vary_keys.end()) return;
  where.Fail(Quote(key) + " is not a vary key (vary keys: " + (vary_keys.empty() ? "none" : Join(vary_keys)) + ")");
}

CampaignReport ReadReport(const YamlValue& value, const std::string& source_name,
                          const std::vector<Axis>& axes, const std::vector<std::string>& scenario_stems,
                          const std::vector<SuccessCriterion>& criteria) {
  const YamlMap map(value, {"title", "names", "rows", "columns", "paper", "paper_label", "plot_against"});
  CampaignReport report;
  std::vector<std::string> vary_keys;
  for (const Axis& axis : axes) vary_keys.push_back(axis.key_path);
  if (const auto v = map.Find("title")) report.title = v->AsString();
  if (const auto v = map.Find("paper_label")) report.paper_label = v->AsString();
  if (const auto v = map.Find("names")) {
    const YamlMap names = YamlMap::WithAnyKeys(*v);
    for (const auto& [name, key] : names.entries()) {
      const std::string key_path = key.AsString();
      RequireVaryKey(key, key_path, vary_keys);
      const bool builtin = std::find(kBuiltinDimensions.begin(), kBuiltinDimensions.end(), name) != kBuiltinDimensions.end();
      const bool reserved = name == "criterion" || name == "success_rate";
      if (builtin || reserved || std::find(vary_keys.begin(), vary_keys.end(), name) != vary_keys.end()) {
        key.Fail(Quote(name) + " is already a dimension or a reserved word; choose another name");
      }
      report.names[name] = key_path;
    }
  }
  const std::map<std::string, std::string> dimensions = Dimensions(vary_keys, report.names);
  std::set<std::string> used;
  if (const auto v = map.Find("rows")) report.rows = ReadDimensionList(*v, dimensions, used);
  if (const auto v = map.Find("columns")) report.columns = ReadDimensionList(*v, dimensions, used);
  if (const auto v = map.Find("plot_against")) {
    report.plot_against = v->AsString();
    if (!dimensions.count(report.plot_against)) v->Fail("unknown dimension " + Quote(report.plot_against));
  }
  if (const auto v = map.Find("paper")) {
    for (const YamlValue& entry : v->AsSequence()) {
      PaperCell cell;
      cell.where = Where(entry, source_name);
      cell.criterion = criteria.front().name;
      std::optional<YamlValue> rate;
      std::set<std::string> named_columns;
      const YamlMap fields = YamlMap::WithAnyKeys(entry);
      for (const auto& [key, item] : fields.entries()) {
        if (key == "success_rate") {
          rate = item;
          continue;
        }
        if (key == "criterion") {
          cell.criterion = item.AsString();
          const bool known = std::any_of(criteria.begin(), criteria.end(),
                                         [&](const SuccessCriterion& c) { return c.name == cell.criterion; });
          if (!known) {
            std::vector<std::string> names;
            for (const SuccessCriterion& c : criteria) names.push_back(c.name);
            item.Fail("unknown criterion " + Quote(cell.criterion) + " (criteria: " + Join(names) + ")");
          }
          continue;
        }
        const bool in_table = std::find(report.rows.begin(), report.rows.end(), key) != report.rows.end() ||
                              std::find(report.columns.begin(), report.columns.end(), key) != report.columns.end();
        if (!in_table) {
          item.Fail(Quote(key) + " is not a row or column of the report (rows: " + Join(report.rows) +
                    "; columns: " + Join(report.columns) + "; besides them give success_rate and criterion)");
        }
        std::string text = YamlText(item.node());
        const std::string& vary_key = dimensions.at(key);
        std::vector<std::string> allowed;
        if (!vary_key.empty()) {
          allowed = std::find_if(axes.begin(), axes.end(), [&](const Axis& a) { return a.key_path == vary_key; })->values;
        } else if (key == "scenario") {
          allowed = scenario_stems;
        }
        if (!allowed.empty()) {
          const auto match = std::find_if(allowed.begin(), allowed.end(),
                                          [&](const std::string& a) { return SameYamlValue(a, text); });
          if (match == allowed.end()) item.Fail("no such value of " + key + " (values: " + Join(allowed) + ")");
          text = *match;
        }
        if (std::find(report.columns.begin(), report.columns.end(), key) != report.columns.end()) {
          named_columns.insert(key);
        }
        cell.key.emplace_back(key, text);
      }
      if (!rate) entry.Fail("missing key 'success_rate'");
      cell.success_rate = rate->AsDouble(Interval::Closed(0.0, 1.0));
      if (named_columns.size() != report.columns.size()) {
        entry.Fail("a paper rate names every column dimension (" + Join(report.columns) + ")");
      }
      report.paper.push_back(std::move(cell));
    }
  }
  return report;
}

CampaignVideos ReadVideos(const YamlValue& value) {
  const YamlMap map(value, {"best", "worst", "timeout_s"});
  CampaignVideos videos;
  if (const auto v = map.Find("best")) videos.best = v->AsInt(Interval::Closed(0, 100));
  if (const auto v = map.Find("worst")) videos.worst = v->AsInt(Interval::Closed(0, 100));
  if (const auto v = map.Find("timeout_s")) videos.timeout_s = v->AsDouble(Interval::OpenClosed(0.0, 86400.0));
  return videos;
}

// The object an episode is about: the judge's target, else the human's object, else the first.
std::string EpisodeObject(const Scenario& s) {
  if (s.judge) return s.judge->target;
  if (s.human) return s.human->object;
  return s.objects.empty() ? "-" : s.objects.front().name;
}

}  // namespace

const char* EpisodeCommandName(EpisodeCommand command) {
  return command == EpisodeCommand::kSim ? "sim" : "run";
}

bool SameYamlValue(const std::string& a, const std::string& b) {
  if (a == b) return true;
  const std::optional<double> x = ParseNumber(a);
  const std::optional<double> y = ParseNumber(b);
  return x && y && *x == *y;
}

Campaign LoadCampaign(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw ScenarioError("cannot open campaign '" + path + "'");
  std::stringstream text;
  text << in.rdbuf();
  return LoadCampaignFromString(text.str(), path);
}

Campaign LoadCampaignFromString(const std::string& yaml_text, const std::string& source_path) {
  const std::string& path = source_path;
  const YAML::Node root = internal::ParseYaml(yaml_text, path);
  const YamlValue document(root, path);
  const YamlMap map(document, {"name", "command", "timeout_s", "scenarios", "set", "vary", "tie",
                               "tries", "criteria", "report", "videos"});
  const fs::path dir = fs::absolute(path).parent_path();

  Campaign campaign;
  campaign.source_path = fs::absolute(path).lexically_normal().string();
  campaign.source_text = yaml_text;
  campaign.name = fs::path(path).stem().string();
  if (const auto v = map.Find("name")) campaign.name = v->AsString();
  if (const auto v = map.Find("command")) {
    const std::string command = v->AsString();
    if (command == "run") {
      campaign.command = EpisodeCommand::kRun;
    } else if (command == "sim") {
      campaign.command = EpisodeCommand::kSim;
    } else {
      v->Fail("unknown command " + Quote(command) + " (known: run, sim)");
    }
  }
  if (const auto v = map.Find("timeout_s")) campaign.timeout_s = v->AsDouble(Interval::OpenClosed(0.0, 86400.0));
  int tries = 1;
  if (const auto v = map.Find("tries")) tries = static_cast<int>(v->AsInt(Interval::Closed(1, 1000)));

  std::vector<std::string> scenario_paths;
  std::vector<std::string> scenario_stems;
  const YamlValue scenarios = map.Get("scenarios");
  const std::vector<YamlValue> entries = scenarios.AsSequence();
  if (entries.empty()) scenarios.Fail("a campaign needs at least one scenario");
  for (const YamlValue& entry : entries) {
    const fs::path p = fs::path(entry.AsString()).is_absolute() ? fs::path(entry.AsString()) : dir / entry.AsString();
    if (!fs::is_regular_file(p)) entry.Fail("no scenario file " + p.lexically_normal().string());
    const std::string normal = p.lexically_normal().string();
    if (std::find(scenario_paths.begin(), scenario_paths.end(), normal) != scenario_paths.end()) {
      entry.Fail("scenario " + normal + " is listed twice");
    }
    scenario_paths.push_back(normal);
    scenario_stems.push_back(p.stem().string());
  }

  std::vector<ScenarioOverride> settings;
  if (const auto v = map.Find("set")) settings = ReadSettings(*v);

  std::vector<Axis> axes;
  if (const auto v = map.Find("vary")) {
    const YamlMap vary = YamlMap::WithAnyKeys(*v);
    for (const auto& [key, values] : vary.entries()) {
      Axis axis{key, {}};
      const std::vector<YamlValue> items = values.AsSequence();
      if (items.empty()) values.Fail("give at least one value");
      for (const YamlValue& item : items) {
        const std::string text = YamlText(item.node());
        if (std::find(axis.values.begin(), axis.values.end(), text) != axis.values.end()) {
          item.Fail("value " + text + " is listed twice");
        }
        axis.values.push_back(text);
      }
      campaign.vary_keys.push_back(key);
      axes.push_back(std::move(axis));
    }
  }

  // tie: {KEY: VARY_KEY}: KEY takes VARY_KEY's value in every episode (one ablation switching
  // several settings together, as the paper's "adaptive sampling off")
  std::vector<std::pair<std::string, std::size_t>> ties;  // key path, index into axes
  if (const auto v = map.Find("tie")) {
    const YamlMap tie = YamlMap::WithAnyKeys(*v);
    for (const auto& [key, target] : tie.entries()) {
      const std::string vary_key = target.AsString();
      RequireVaryKey(target, vary_key, campaign.vary_keys);
      const auto axis = std::find_if(axes.begin(), axes.end(), [&](const Axis& a) { return a.key_path == vary_key; });
      const bool varied = std::find(campaign.vary_keys.begin(), campaign.vary_keys.end(), key) != campaign.vary_keys.end();
      const bool set = std::any_of(settings.begin(), settings.end(), [&](const ScenarioOverride& o) { return o.key_path == key; });
      if (varied || set) {
        target.Fail(Quote(key) + " is also " + (varied ? "a vary key" : "in 'set'") + "; a tied key takes only its vary key's value");
      }
      ties.emplace_back(key, static_cast<std::size_t>(axis - axes.begin()));
    }
  }

  campaign.criteria = {SuccessCriterion{}};
  if (const auto v = map.Find("criteria")) campaign.criteria = ReadCriteria(*v);
  if (const auto v = map.Find("report")) {
    campaign.report = ReadReport(*v, path, axes, scenario_stems, campaign.criteria);
  }
  if (campaign.report.title.empty()) campaign.report.title = "Campaign " + campaign.name;
  if (const auto v = map.Find("videos")) campaign.videos = ReadVideos(*v);
  if (campaign.videos.timeout_s == 0.0) campaign.videos.timeout_s = 2.0 * campaign.timeout_s;

  // every combination of the axes, odometer order (the last axis turns fastest)
  for (const std::string& scenario_path : scenario_paths) {
    std::vector<std::size_t> digit(axes.size(), 0);
    while (true) {
      std::vector<ScenarioOverride> overrides = settings;
      std::map<std::string, std::string> vary_values;
      std::string label = fs::path(scenario_path).stem().string();
      for (std::size_t a = 0; a < axes.size(); ++a) {
        overrides.push_back({axes[a].key_path, axes[a].values[digit[a]]});
        vary_values[axes[a].key_path] = axes[a].values[digit[a]];
        label += "/" + axes[a].key_path + "=" + axes[a].values[digit[a]];
      }
      for (const auto& [key, a] : ties) overrides.push_back({key, axes[a].values[digit[a]]});
      for (int t = 0; t < tries; ++t) {
        CampaignEpisode episode;
        episode.index = campaign.episodes.size();
        episode.id = label + "/try" + std::to_string(t);
        episode.scenario_path = scenario_path;
        episode.overrides = overrides;
        episode.vary_values = vary_values;
        episode.try_index = t;
        campaign.episodes.push_back(std::move(episode));
      }
      std::size_t a = axes.size();
      while (a > 0 && ++digit[a - 1] == axes[a - 1].values.size()) digit[--a] = 0;
      if (a == 0) break;
    }
  }
  return campaign;
}

std::uint64_t TrySeed(std::uint64_t scenario_seed, int try_index) {
  return scenario_seed + static_cast<std::uint64_t>(try_index);
}

std::vector<ScenarioOverride> EpisodeOverrides(const CampaignEpisode& episode) {
  return EpisodeOverrides(episode, LoadScenario(episode.scenario_path, episode.overrides).seed);
}

std::vector<ScenarioOverride> EpisodeOverrides(const CampaignEpisode& episode, std::uint64_t scenario_seed) {
  std::vector<ScenarioOverride> overrides = episode.overrides;
  overrides.push_back({"seed", std::to_string(TrySeed(scenario_seed, episode.try_index))});
  return overrides;
}

Scenario LoadEpisode(const CampaignEpisode& episode) {
  return LoadScenario(episode.scenario_path, EpisodeOverrides(episode));
}

std::string DimensionValue(const Campaign& campaign, const CampaignEpisode& episode,
                           const Scenario& scenario, const std::string& name) {
  const auto alias = campaign.report.names.find(name);
  const std::string& key = alias != campaign.report.names.end() ? alias->second : name;
  if (const auto v = episode.vary_values.find(key); v != episode.vary_values.end()) return v->second;
  if (name == "scenario") return fs::path(episode.scenario_path).stem().string();
  if (name == "object") return EpisodeObject(scenario);
  if (name == "object_speed_cmps") {
    double speed_mps = 0.0;
    if (scenario.turntable) {
      const std::string object = EpisodeObject(scenario);
      for (const TurntableRider& rider : scenario.turntable->riders) {
        if (rider.object == object) speed_mps = scenario.turntable->config.angular_speed_radps * rider.radius_m;
      }
    }
    char text[32];
    std::snprintf(text, sizeof(text), "%.1f", 100.0 * speed_mps);
    return text;
  }
  throw std::invalid_argument("unknown dimension '" + name + "'");
}

}  // namespace vfas::app
