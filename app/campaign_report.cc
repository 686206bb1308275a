#include "app/campaign_report.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>
#include <set>
#include <sstream>
#include <stdexcept>
#include <tuple>

#include "app/yaml_reader.h"

namespace vfas::app {

namespace {

namespace fs = std::filesystem;
using nlohmann::json;

// Outcomes in the order tables list them; others follow, sorted.
const std::vector<std::string> kOutcomeOrder = {"success", "human_contact", "dropped", "scene_collision",
                                                "timeout", "undecided", "error", "wall_timeout"};

std::string Format(const char* format, double x) {
  char text[64];
  std::snprintf(text, sizeof(text), format, x);
  return text;
}

// 81.25, 95 (a percentage without trailing zeros, at most two decimals)
std::string Percent(double rate) {
  std::string text = Format("%.2f", 100.0 * rate);
  while (text.back() == '0') text.pop_back();
  if (text.back() == '.') text.pop_back();
  return text;
}

std::optional<double> OptionalNumber(const json& object, const char* key) {
  const auto it = object.find(key);
  if (it == object.end() || it->is_null()) return std::nullopt;
  if (!it->is_number()) throw std::runtime_error(std::string("'") + key + "' is not a number");
  return it->get<double>();
}

json OptionalJson(const std::optional<double>& x) { return x ? json(*x) : json(); }

std::string CsvField(const std::string& text) {
  if (text.find_first_of(",\"\n\r") == std::string::npos) return text;
  std::string quoted = "\"";
  for (const char c : text) quoted += c == '"' ? std::string("\"\"") : std::string(1, c);
  return quoted + "\"";
}

std::string CsvLine(const std::vector<std::string>& fields) {
  std::string line;
  for (std::size_t i = 0; i < fields.size(); ++i) line += (i ? "," : "") + CsvField(fields[i]);
  return line + "\n";
}

std::string OptionalCsv(const std::optional<double>& x, const char* format = "%.3f") {
  return x ? Format(format, *x) : "";
}

// Markdown cells must not contain '|' or line breaks.
std::string MdCell(std::string text) {
  for (char& c : text) {
    if (c == '\n' || c == '\r') c = ' ';
  }
  std::string escaped;
  for (const char c : text) escaped += c == '|' ? std::string("\\|") : std::string(1, c);
  return escaped;
}

std::string MdRow(const std::vector<std::string>& cells) {
  std::string row = "|";
  for (const std::string& cell : cells) row += " " + MdCell(cell) + " |";
  return row + "\n";
}

std::string MdRule(std::size_t columns) {
  std::string rule = "|";
  for (std::size_t i = 0; i < columns; ++i) rule += "---|";
  return rule + "\n";
}

using Key = std::vector<std::string>;

Key KeyOf(const EpisodeRecord& r, const std::vector<std::string>& dimensions) {
  Key key;
  for (const std::string& d : dimensions) {
    const auto it = r.dimensions.find(d);
    key.push_back(it == r.dimensions.end() ? "-" : it->second);
  }
  return key;
}

std::string KeyLabel(const std::vector<std::string>& dimensions, const Key& key) {
  if (dimensions.empty()) return "all";
  std::string label;
  for (std::size_t i = 0; i < dimensions.size(); ++i) {
    label += (i ? ", " : "") + dimensions[i] + "=" + key[i];
  }
  return label;
}

// Distinct keys in the order the records (index order) first show them.
std::vector<Key> DistinctKeys(const std::vector<EpisodeRecord>& records, const std::vector<std::string>& dimensions) {
  std::vector<Key> keys;
  std::set<Key> seen;
  for (const EpisodeRecord& r : records) {
    Key key = KeyOf(r, dimensions);
    if (seen.insert(key).second) keys.push_back(std::move(key));
  }
  return keys;
}

struct Stats {
  int episodes = 0;
  int successes = 0;
  std::map<std::string, int> outcomes;
  double time_to_grasp_sum_s = 0.0;
  int time_to_grasp_count = 0;
  double time_to_success_sum_s = 0.0;
  int time_to_success_count = 0;

  void Add(const EpisodeRecord& r, const std::string& outcome) {
    ++episodes;
    ++outcomes[outcome];
    if (outcome != "success") return;
    ++successes;
    if (r.time_to_grasp_s) {
      time_to_grasp_sum_s += *r.time_to_grasp_s;
      ++time_to_grasp_count;
    }
    if (r.time_to_success_s) {
      time_to_success_sum_s += *r.time_to_success_s;
      ++time_to_success_count;
    }
  }
  std::optional<double> rate() const {
    return episodes ? std::optional<double>(static_cast<double>(successes) / episodes) : std::nullopt;
  }
  std::optional<double> mean_time_to_grasp_s() const {
    return time_to_grasp_count ? std::optional<double>(time_to_grasp_sum_s / time_to_grasp_count) : std::nullopt;
  }
  std::optional<double> mean_time_to_success_s() const {
    return time_to_success_count ? std::optional<double>(time_to_success_sum_s / time_to_success_count) : std::nullopt;
  }
};

// One criterion's table: stats per (column, row) and per column.
struct Table {
  const SuccessCriterion* criterion = nullptr;
  std::vector<Key> rows;
  std::vector<Key> columns;
  std::map<std::pair<Key, Key>, Stats> cells;  // (column, row)
  std::map<Key, Stats> totals;                 // column
};

Table MakeTable(const Campaign& campaign, const SuccessCriterion& criterion, const std::vector<EpisodeRecord>& records) {
  Table table;
  table.criterion = &criterion;
  table.rows = DistinctKeys(records, campaign.report.rows);
  table.columns = DistinctKeys(records, campaign.report.columns);
  for (const EpisodeRecord& r : records) {
    const std::string outcome = CriterionOutcome(r, criterion);
    const Key column = KeyOf(r, campaign.report.columns);
    table.cells[{column, KeyOf(r, campaign.report.rows)}].Add(r, outcome);
    table.totals[column].Add(r, outcome);
  }
  return table;
}

// The paper's rate for a column and a row (nullopt: the column's total row).
std::optional<double> PaperRate(const Campaign& campaign, const SuccessCriterion& criterion, const Key& column,
                                const std::optional<Key>& row) {
  const CampaignReport& report = campaign.report;
  for (const PaperCell& cell : report.paper) {
    if (cell.criterion != criterion.name) continue;
    bool match = true;
    bool names_a_row = false;
    for (const auto& [dimension, value] : cell.key) {
      const auto c = std::find(report.columns.begin(), report.columns.end(), dimension);
      if (c != report.columns.end()) {
        match = match && SameYamlValue(column[static_cast<std::size_t>(c - report.columns.begin())], value);
        continue;
      }
      names_a_row = true;
      const auto rr = std::find(report.rows.begin(), report.rows.end(), dimension);
      match = match && row && SameYamlValue((*row)[static_cast<std::size_t>(rr - report.rows.begin())], value);
    }
    if (match && names_a_row == row.has_value()) return cell.success_rate;
  }
  return std::nullopt;
}

bool HasPaper(const Campaign& campaign, const SuccessCriterion& criterion) {
  return std::any_of(campaign.report.paper.begin(), campaign.report.paper.end(),
                     [&](const PaperCell& c) { return c.criterion == criterion.name; });
}

std::string RateCell(const Stats& s) {
  if (!s.episodes) return "—";
  return Format("%.1f %%", 100.0 * *s.rate()) + " (" + std::to_string(s.successes) + "/" +
         std::to_string(s.episodes) + ")";
}

std::string PaperCellText(const std::optional<double>& rate) { return rate ? Percent(*rate) + " %" : "—"; }

std::string CriterionDescription(const SuccessCriterion& c) {
  if (!c.success_within_s) return "the judge's outcome";
  return "success decided within " + internal::FormatNumber(*c.success_within_s) + " s of " +
         (c.from == SuccessCriterion::Clock::kJudgeStart ? "the judge's start (the tracking start)"
                                                         : "the episode's start");
}


// Every outcome the records have under any criterion, in table order.
std::vector<std::string> OutcomeKinds(const Campaign& campaign, const std::vector<EpisodeRecord>& records) {
  std::set<std::string> seen;
  for (const EpisodeRecord& r : records) {
    for (const SuccessCriterion& c : campaign.criteria) seen.insert(CriterionOutcome(r, c));
  }
  std::vector<std::string> kinds;
  for (const std::string& k : kOutcomeOrder) {
    if (seen.erase(k)) kinds.push_back(k);
  }
  kinds.insert(kinds.end(), seen.begin(), seen.end());
  return kinds;
}

// Headings of the row dimensions; one "episodes" column when there are none.
std::vector<std::string> RowHeadings(const CampaignReport& report) {
  return report.rows.empty() ? std::vector<std::string>{"episodes"} : report.rows;
}

void AppendCriterionMarkdown(std::string& md, const Campaign& campaign, const Table& table,
                             const std::vector<std::string>& outcome_kinds) {
  const CampaignReport& report = campaign.report;
  const SuccessCriterion& c = *table.criterion;
  const bool paper = HasPaper(campaign, c);
  md += "## Criterion `" + c.name + "`: " + CriterionDescription(c) + "\n\n";
  if (!c.note.empty()) md += c.note + "\n\n";

  // success rates, ours beside the paper's
  std::vector<std::string> heading = RowHeadings(report);
  for (const Key& column : table.columns) {
    heading.push_back(report.columns.empty() ? "ours" : KeyLabel(report.columns, column));
    if (paper) heading.push_back(report.paper_label);
  }
  md += MdRow(heading) + MdRule(heading.size());
  if (!report.rows.empty()) {
    for (const Key& row : table.rows) {
      std::vector<std::string> cells = row;
      for (const Key& column : table.columns) {
        const auto it = table.cells.find({column, row});
        cells.push_back(it == table.cells.end() ? "—" : RateCell(it->second));
        if (paper) cells.push_back(PaperCellText(PaperRate(campaign, c, column, row)));
      }
      md += MdRow(cells);
    }
  }
  std::vector<std::string> total(RowHeadings(report).size(), "");
  total[0] = "all";
  for (const Key& column : table.columns) {
    total.push_back(RateCell(table.totals.at(column)));
    if (paper) total.push_back(PaperCellText(PaperRate(campaign, c, column, std::nullopt)));
  }
  md += MdRow(total) + "\n";

  // outcome shares and times, per column
  std::vector<std::string> columns_heading = {"outcome"};
  for (const Key& column : table.columns) {
    columns_heading.push_back(report.columns.empty() ? "episodes" : KeyLabel(report.columns, column));
  }
  md += "Outcomes:\n\n" + MdRow(columns_heading) + MdRule(columns_heading.size());
  for (const std::string& kind : outcome_kinds) {
    std::vector<std::string> cells = {kind};
    for (const Key& column : table.columns) {
      const Stats& s = table.totals.at(column);
      const auto it = s.outcomes.find(kind);
      const int n = it == s.outcomes.end() ? 0 : it->second;
      cells.push_back(std::to_string(n) + " (" + Format("%.1f %%", 100.0 * n / s.episodes) + ")");
    }
    md += MdRow(cells);
  }
  columns_heading[0] = "on successful episodes, simulated s";
  md += "\n" + MdRow(columns_heading) + MdRule(columns_heading.size());
  std::vector<std::string> grasp = {"mean time to grasp"};
  std::vector<std::string> success = {"mean time to success"};
  for (const Key& column : table.columns) {
    const Stats& s = table.totals.at(column);
    grasp.push_back(s.mean_time_to_grasp_s() ? Format("%.2f", *s.mean_time_to_grasp_s()) : "—");
    success.push_back(s.mean_time_to_success_s() ? Format("%.2f", *s.mean_time_to_success_s()) : "—");
  }
  md += MdRow(grasp) + MdRow(success) + "\n";
}

// gnuplot string literal (single-quoted: only ' needs doubling)
std::string GnuplotString(const std::string& text) {
  std::string quoted = "'";
  for (const char c : text) quoted += c == '\'' ? std::string("''") : std::string(1, c);
  return quoted + "'";
}

std::optional<double> Number(const std::string& text) {
  char* end = nullptr;
  const double x = std::strtod(text.c_str(), &end);
  if (text.empty() || end != text.c_str() + text.size() || !std::isfinite(x)) return std::nullopt;
  return x;
}

// The lines that make a PNG and an SVG of the plot `plot_command` named `stem`.
std::string GnuplotOutputs(const std::string& stem, const std::string& setup, const std::string& plot_command) {
  return "set terminal svg size 800,500 noenhanced font 'Sans,12' background rgb 'white'\n"
         "set output " + GnuplotString(stem + ".svg") + "\n" + setup + plot_command +
         "set terminal pngcairo size 800,500 noenhanced font 'Sans,11' background rgb 'white'\n"
         "set output " + GnuplotString(stem + ".png") + "\nreplot\nunset output\n";
}

void WriteText(const fs::path& path, const std::string& text) {
  std::ofstream out(path);
  out << text;
  if (!out) throw std::runtime_error("cannot write '" + path.string() + "'");
}

// The dimension to plot the success rate against, or "".
std::string PlotDimension(const Campaign& campaign, const std::vector<EpisodeRecord>& records) {
  if (!campaign.report.plot_against.empty()) return campaign.report.plot_against;
  std::set<std::string> speeds;
  for (const EpisodeRecord& r : records) {
    if (const auto it = r.dimensions.find("object_speed_cmps"); it != r.dimensions.end()) speeds.insert(it->second);
  }
  return speeds.size() >= 2 ? "object_speed_cmps" : "";
}

std::string AxisLabel(const std::string& dimension) {
  if (dimension == "object_speed_cmps") return "object speed (cm/s)";
  return dimension;
}

}  // namespace

const char* EpisodeStatusName(EpisodeStatus status) {
  switch (status) {
    case EpisodeStatus::kPlanned: return "planned";
    case EpisodeStatus::kFinished: return "finished";
    case EpisodeStatus::kError: return "error";
    case EpisodeStatus::kTimedOut: return "timed_out";
  }
  return "error";
}

json ToJson(const EpisodeRecord& r) {
  json overrides = json::array();
  for (const ScenarioOverride& o : r.overrides) overrides.push_back({{"key", o.key_path}, {"value", o.yaml_value}});
  json j;
  j["index"] = r.index;
  j["id"] = r.id;
  j["file_stem"] = r.file_stem;
  j["scenario"] = r.scenario_path;
  j["try"] = r.try_index;
  j["seed"] = r.seed;
  j["overrides"] = overrides;
  j["dimensions"] = r.dimensions;
  j["argv"] = r.argv;
  j["rerun"] = ShellCommand(r.argv);
  j["status"] = EpisodeStatusName(r.status);
  j["outcome"] = r.outcome;
  j["start_time_s"] = OptionalJson(r.start_time_s);
  j["end_time_s"] = OptionalJson(r.end_time_s);
  j["time_to_grasp_s"] = OptionalJson(r.time_to_grasp_s);
  j["time_to_success_s"] = OptionalJson(r.time_to_success_s);
  j["object_was_held"] = r.object_was_held;
  j["error"] = r.error;
  j["output_tail"] = r.output_tail;
  j["exit_code"] = r.exit_code;
  j["wall_s"] = r.wall_s;
  j["result"] = r.result;
  return j;
}

EpisodeRecord EpisodeRecordFromJson(const json& j, const std::string& source) {
  try {
    EpisodeRecord r;
    r.index = j.at("index").get<std::size_t>();
    r.id = j.at("id").get<std::string>();
    r.file_stem = j.at("file_stem").get<std::string>();
    r.scenario_path = j.at("scenario").get<std::string>();
    r.try_index = j.at("try").get<int>();
    r.seed = j.at("seed").get<std::uint64_t>();
    for (const json& o : j.at("overrides")) r.overrides.push_back({o.at("key").get<std::string>(), o.at("value").get<std::string>()});
    r.dimensions = j.at("dimensions").get<std::map<std::string, std::string>>();
    r.argv = j.at("argv").get<std::vector<std::string>>();
    const std::string status = j.at("status").get<std::string>();
    if (status == "planned") {
      r.status = EpisodeStatus::kPlanned;
    } else if (status == "finished") {
      r.status = EpisodeStatus::kFinished;
    } else if (status == "error") {
      r.status = EpisodeStatus::kError;
    } else if (status == "timed_out") {
      r.status = EpisodeStatus::kTimedOut;
    } else {
      throw std::runtime_error("unknown status '" + status + "'");
    }
    r.outcome = j.at("outcome").get<std::string>();
    r.start_time_s = OptionalNumber(j, "start_time_s");
    r.end_time_s = OptionalNumber(j, "end_time_s");
    r.time_to_grasp_s = OptionalNumber(j, "time_to_grasp_s");
    r.time_to_success_s = OptionalNumber(j, "time_to_success_s");
    r.object_was_held = j.at("object_was_held").get<bool>();
    r.error = j.at("error").get<std::string>();
    r.output_tail = j.at("output_tail").get<std::string>();
    r.exit_code = j.at("exit_code").get<int>();
    r.wall_s = j.at("wall_s").get<double>();
    r.result = j.at("result");
    return r;
  } catch (const json::exception& e) {
    throw std::runtime_error(source + ": not an episode record: " + e.what());
  } catch (const std::runtime_error& e) {
    throw std::runtime_error(source + ": not an episode record: " + e.what());
  }
}

std::string ShellCommand(const std::vector<std::string>& argv) {
  std::string command;
  for (const std::string& arg : argv) {
    const bool plain = !arg.empty() && arg.find_first_not_of("ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz"
                                                             "0123456789_./=:,+-@%") == std::string::npos;
    std::string quoted;
    if (plain) {
      quoted = arg;
    } else {
      quoted = "'";
      for (const char c : arg) quoted += c == '\'' ? std::string("'\\''") : std::string(1, c);
      quoted += "'";
    }
    command += (command.empty() ? "" : " ") + quoted;
  }
  return command;
}

bool ReadEpisodeResult(const json& result, EpisodeRecord& record) {
  if (!result.is_object()) return false;
  const json* judge = nullptr;
  if (const auto it = result.find("judge"); it != result.end() && it->is_object()) judge = &*it;
  // a field of the top level (`vfas run`), else of the judge object (`vfas sim`)
  auto field = [&](const char* key) -> const json* {
    if (const auto it = result.find(key); it != result.end()) return &*it;
    if (judge) {
      if (const auto it = judge->find(key); it != judge->end()) return &*it;
    }
    return nullptr;
  };
  const json* outcome = field("outcome");
  if (!outcome || !outcome->is_string()) return false;
  auto number = [&](const char* key) -> std::optional<double> {
    const json* v = field(key);
    return v && v->is_number() ? std::optional<double>(v->get<double>()) : std::nullopt;
  };
  record.outcome = outcome->get<std::string>() == "running" ? "undecided" : outcome->get<std::string>();
  record.start_time_s = number("start_time_s");
  record.end_time_s = number("end_time_s");
  record.time_to_grasp_s = number("time_to_grasp_s");
  record.time_to_success_s = number("time_to_success_s");
  const json* held = field("object_was_held");
  record.object_was_held = held && held->is_boolean() && held->get<bool>();
  return true;
}

std::string CriterionOutcome(const EpisodeRecord& r, const SuccessCriterion& c) {
  if (r.status != EpisodeStatus::kFinished || !c.success_within_s || !r.end_time_s) return r.outcome;
  const double decided_s =
      c.from == SuccessCriterion::Clock::kJudgeStart ? *r.end_time_s - r.start_time_s.value_or(0.0) : *r.end_time_s;
  return decided_s > *c.success_within_s + 1e-9 ? "timeout" : r.outcome;
}

void CheckPaperCells(const Campaign& campaign, const std::vector<EpisodeRecord>& records) {
  const CampaignReport& report = campaign.report;
  const std::vector<Key> rows = DistinctKeys(records, report.rows);
  const std::vector<Key> columns = DistinctKeys(records, report.columns);
  std::map<std::tuple<std::string, Key, std::optional<Key>>, const PaperCell*> taken;
  for (const PaperCell& cell : report.paper) {
    std::vector<std::optional<Key>> row_choices;
    const bool names_a_row = std::any_of(cell.key.begin(), cell.key.end(), [&](const auto& kv) {
      return std::find(report.rows.begin(), report.rows.end(), kv.first) != report.rows.end();
    });
    if (names_a_row) {
      row_choices.assign(rows.begin(), rows.end());
    } else {
      row_choices.push_back(std::nullopt);
    }
    int matches = 0;
    for (const Key& column : columns) {
      for (const std::optional<Key>& row : row_choices) {
        bool match = true;
        for (const auto& [dimension, value] : cell.key) {
          const auto c = std::find(report.columns.begin(), report.columns.end(), dimension);
          if (c != report.columns.end()) {
            match = match && SameYamlValue(column[static_cast<std::size_t>(c - report.columns.begin())], value);
          } else {
            const auto rr = std::find(report.rows.begin(), report.rows.end(), dimension);
            match = match && SameYamlValue((*row)[static_cast<std::size_t>(rr - report.rows.begin())], value);
          }
        }
        if (!match) continue;
        ++matches;
        const auto [it, fresh] = taken.emplace(std::make_tuple(cell.criterion, column, row), &cell);
        if (!fresh) {
          throw ScenarioError(cell.where + ": gives a second paper rate to a cell (the first: " + it->second->where + ")");
        }
      }
    }
    if (matches == 0) {
      std::string named;
      for (const auto& [dimension, value] : cell.key) named += (named.empty() ? "" : ", ") + dimension + "=" + value;
      throw ScenarioError(cell.where + ": matches no cell of the table (" + (named.empty() ? "no dimensions" : named) + ")");
    }
  }
}

std::string FormatTableMarkdown(const Campaign& campaign, const std::vector<EpisodeRecord>& records) {
  std::string md = "# " + campaign.report.title + "\n\n";
  std::set<std::string> scenarios;
  for (const EpisodeRecord& r : records) scenarios.insert(fs::path(r.scenario_path).stem().string());
  md += "Campaign `" + campaign.name + "` (`" + fs::path(campaign.source_path).filename().string() + "`): " +
        std::to_string(records.size()) + " episodes of " + std::to_string(scenarios.size()) +
        (scenarios.size() == 1 ? " scenario" : " scenarios") + ", each run as `vfas " + EpisodeCommandName(campaign.command) +
        "`. Cells: success rate (successes/episodes); episodes that failed to run count as failures (`error`, "
        "`wall_timeout`).\n\n";
  const std::vector<std::string> kinds = OutcomeKinds(campaign, records);
  for (const SuccessCriterion& c : campaign.criteria) AppendCriterionMarkdown(md, campaign, MakeTable(campaign, c, records), kinds);
  return md;
}

std::string FormatTableCsv(const Campaign& campaign, const std::vector<EpisodeRecord>& records) {
  const CampaignReport& report = campaign.report;
  const std::vector<std::string> kinds = OutcomeKinds(campaign, records);
  std::vector<std::string> header = {"criterion"};
  header.insert(header.end(), report.rows.begin(), report.rows.end());
  header.insert(header.end(), report.columns.begin(), report.columns.end());
  for (const char* h : {"episodes", "successes", "success_rate", "paper_success_rate", "mean_time_to_grasp_s",
                        "mean_time_to_success_s"}) {
    header.push_back(h);
  }
  for (const std::string& k : kinds) header.push_back("outcome_" + k);
  std::string csv = CsvLine(header);
  for (const SuccessCriterion& c : campaign.criteria) {
    const Table table = MakeTable(campaign, c, records);
    auto line = [&](const Key& row, const Key& column, const Stats& s, const std::optional<double>& paper) {
      std::vector<std::string> fields = {c.name};
      fields.insert(fields.end(), row.begin(), row.end());
      fields.insert(fields.end(), column.begin(), column.end());
      fields.push_back(std::to_string(s.episodes));
      fields.push_back(std::to_string(s.successes));
      fields.push_back(OptionalCsv(s.rate(), "%.4f"));
      fields.push_back(OptionalCsv(paper, "%.4f"));
      fields.push_back(OptionalCsv(s.mean_time_to_grasp_s()));
      fields.push_back(OptionalCsv(s.mean_time_to_success_s()));
      for (const std::string& k : kinds) {
        const auto it = s.outcomes.find(k);
        fields.push_back(std::to_string(it == s.outcomes.end() ? 0 : it->second));
      }
      csv += CsvLine(fields);
    };
    for (const Key& column : table.columns) {
      if (!report.rows.empty()) {
        for (const Key& row : table.rows) {
          const auto it = table.cells.find({column, row});
          if (it != table.cells.end()) line(row, column, it->second, PaperRate(campaign, c, column, row));
        }
      }
      line(Key(report.rows.size(), "all"), column, table.totals.at(column), PaperRate(campaign, c, column, std::nullopt));
    }
  }
  return csv;
}

std::string FormatResultsCsv(const Campaign& campaign, const std::vector<EpisodeRecord>& records) {
  std::vector<std::string> dimensions = campaign.vary_keys;
  dimensions.insert(dimensions.end(), kBuiltinDimensions.begin() + 1, kBuiltinDimensions.end());
  std::vector<std::string> header = {"index", "id", "scenario", "try", "seed"};
  header.insert(header.end(), dimensions.begin(), dimensions.end());
  header.push_back("status");
  header.push_back("outcome");
  for (const SuccessCriterion& c : campaign.criteria) header.push_back("outcome_" + c.name);
  for (const char* h : {"time_to_grasp_s", "time_to_success_s", "start_time_s", "end_time_s", "exit_code", "wall_s",
                        "record", "command"}) {
    header.push_back(h);
  }
  std::string csv = CsvLine(header);
  for (const EpisodeRecord& r : records) {
    std::vector<std::string> fields = {std::to_string(r.index), r.id, fs::path(r.scenario_path).stem().string(),
                                       std::to_string(r.try_index), std::to_string(r.seed)};
    for (const Key::value_type& value : KeyOf(r, dimensions)) fields.push_back(value);
    fields.push_back(EpisodeStatusName(r.status));
    fields.push_back(r.outcome);
    for (const SuccessCriterion& c : campaign.criteria) fields.push_back(CriterionOutcome(r, c));
    fields.push_back(OptionalCsv(r.time_to_grasp_s));
    fields.push_back(OptionalCsv(r.time_to_success_s));
    fields.push_back(OptionalCsv(r.start_time_s));
    fields.push_back(OptionalCsv(r.end_time_s));
    fields.push_back(std::to_string(r.exit_code));
    fields.push_back(Format("%.2f", r.wall_s));
    fields.push_back("episodes/" + r.file_stem + ".json");
    fields.push_back(ShellCommand(r.argv));
    csv += CsvLine(fields);
  }
  return csv;
}

PlotSet WritePlotScripts(const Campaign& campaign, const std::vector<EpisodeRecord>& records, const std::string& dir) {
  PlotSet plots;
  const CampaignReport& report = campaign.report;
  const fs::path plots_dir = fs::path(dir) / "plots";
  fs::create_directories(plots_dir);
  const std::vector<Key> rows = DistinctKeys(records, report.rows);
  const std::vector<Key> columns = DistinctKeys(records, report.columns);
  auto label = [&](const Key& column) { return KeyLabel(report.columns, column); };
  const std::string style = "set grid\nset key outside right top\nset border 3\nset tics nomirror\n";

  // success rate against a numeric dimension, a line per column (first criterion)
  const std::string x_dim = PlotDimension(campaign, records);
  if (!x_dim.empty()) {
    const SuccessCriterion& criterion = campaign.criteria.front();
    std::map<Key, std::map<double, Stats>> points;
    std::string bad;
    for (const EpisodeRecord& r : records) {
      const std::string value = KeyOf(r, {x_dim})[0];
      const std::optional<double> x = Number(value);
      if (!x) {
        bad = value;
        break;
      }
      points[KeyOf(r, report.columns)][*x].Add(r, CriterionOutcome(r, criterion));
    }
    if (!bad.empty()) {
      plots.warnings.push_back("no success plot: " + x_dim + " has a value that is not a number ('" + bad + "')");
    } else {
      const std::string stem = "success_vs_" + x_dim;
      std::string data = "# " + x_dim + " success_rate_percent successes episodes; one block per column\n";
      std::string paper_data = "# " + x_dim + " paper_success_rate_percent; one block per column\n";
      std::string command = "plot";
      int block = 0;
      int paper_block = 0;
      for (const Key& column : columns) {
        data += "# " + label(column) + "\n";
        for (const auto& [x, s] : points[column]) {
          data += internal::FormatNumber(x) + " " + Format("%.4f", 100.0 * *s.rate()) + " " +
                  std::to_string(s.successes) + " " + std::to_string(s.episodes) + "\n";
        }
        data += "\n\n";
        command += std::string(block ? "," : "") + " " + GnuplotString(stem + ".dat") + " index " +
                   std::to_string(block) + " using 1:2 with linespoints lw 2 pt 7 lc " + std::to_string(block + 1) +
                   " title " + GnuplotString(label(column) + " (ours)");
        ++block;
        // the paper's rates of this column's rows, where the rows have the plotted dimension
        std::vector<std::pair<double, double>> paper;
        const auto x_row = std::find(report.rows.begin(), report.rows.end(), x_dim);
        if (x_row != report.rows.end()) {
          for (const Key& row : rows) {
            const std::optional<double> rate = PaperRate(campaign, criterion, column, row);
            const std::optional<double> x = Number(row[static_cast<std::size_t>(x_row - report.rows.begin())]);
            if (rate && x) paper.emplace_back(*x, *rate);
          }
        }
        if (paper.empty()) continue;
        std::sort(paper.begin(), paper.end());
        paper_data += "# " + label(column) + "\n";
        for (const auto& [x, rate] : paper) paper_data += internal::FormatNumber(x) + " " + Format("%.4f", 100.0 * rate) + "\n";
        paper_data += "\n\n";
        command += ", " + GnuplotString(stem + "_paper.dat") + " index " + std::to_string(paper_block) +
                   " using 1:2 with linespoints dt 2 pt 6 ps 1.5 lc " + std::to_string(block) + " title " +
                   GnuplotString(label(column) + " (" + report.paper_label + ")");
        ++paper_block;
      }
      WriteText(plots_dir / (stem + ".dat"), data);
      if (paper_block) WriteText(plots_dir / (stem + "_paper.dat"), paper_data);
      const std::string setup = style + "set title " + GnuplotString(report.title + ": success (" + criterion.name + ")") +
                                "\nset xlabel " + GnuplotString(AxisLabel(x_dim)) +
                                "\nset ylabel 'success rate (%)'\nset yrange [0:105]\nset offsets graph 0.05, graph 0.05, 0, 0\n";
      WriteText(plots_dir / (stem + ".gp"), GnuplotOutputs(stem, setup, command + "\n"));
      plots.scripts.push_back((plots_dir / (stem + ".gp")).string());
      plots.files.push_back("plots/" + stem + ".png");
      plots.files.push_back("plots/" + stem + ".svg");
    }
  }

  // share of episodes grasped by time t, a step curve per column
  {
    const std::string stem = "time_to_grasp";
    std::string data = "# time_to_grasp_s share_grasped_percent; one block per column (all its episodes)\n";
    std::string command = "plot";
    int block = 0;
    bool any = false;
    // each curve runs on to the latest decision, so that a column that never grasped shows too
    double end_s = 0.0;
    for (const EpisodeRecord& r : records) {
      if (r.end_time_s) end_s = std::max(end_s, *r.end_time_s - r.start_time_s.value_or(0.0));
      if (r.time_to_grasp_s) end_s = std::max(end_s, *r.time_to_grasp_s);
    }
    for (const Key& column : columns) {
      std::vector<double> times;
      int episodes = 0;
      for (const EpisodeRecord& r : records) {
        if (KeyOf(r, report.columns) != column) continue;
        ++episodes;
        if (r.status == EpisodeStatus::kFinished && r.time_to_grasp_s) times.push_back(*r.time_to_grasp_s);
      }
      std::sort(times.begin(), times.end());
      data += "# " + label(column) + ": " + std::to_string(times.size()) + " of " + std::to_string(episodes) + " grasped\n0 0\n";
      for (std::size_t i = 0; i < times.size(); ++i) {
        data += Format("%.4f", times[i]) + " " + Format("%.4f", 100.0 * static_cast<double>(i + 1) / episodes) + "\n";
      }
      data += Format("%.4f", end_s) + " " + Format("%.4f", 100.0 * static_cast<double>(times.size()) / episodes) + "\n\n\n";
      any = any || !times.empty();
      command += std::string(block ? "," : "") + " " + GnuplotString(stem + ".dat") + " index " + std::to_string(block) +
                 " using 1:2 with steps lw 2 lc " + std::to_string(block + 1) + " title " + GnuplotString(label(column));
      ++block;
    }
    if (!any) {
      plots.warnings.push_back("no time-to-grasp plot: no episode grasped its object");
    } else {
      WriteText(plots_dir / (stem + ".dat"), data);
      const std::string setup = style + "set title " + GnuplotString(report.title + ": time to grasp") +
                                "\nset xlabel 'time to grasp from the judge''s start (simulated s)'" +
                                "\nset ylabel 'episodes grasped (%)'\nset yrange [0:105]\nset xrange [0:*]\n";
      WriteText(plots_dir / (stem + ".gp"), GnuplotOutputs(stem, setup, command + "\n"));
      plots.scripts.push_back((plots_dir / (stem + ".gp")).string());
      plots.files.push_back("plots/" + stem + ".png");
      plots.files.push_back("plots/" + stem + ".svg");
    }
  }
  return plots;
}

VideoPicks PickVideoEpisodes(const std::vector<EpisodeRecord>& records, int best, int worst) {
  constexpr double kInf = std::numeric_limits<double>::infinity();
  std::vector<std::tuple<double, std::size_t>> successes;
  std::vector<std::tuple<bool, double, std::size_t>> failures;
  for (const EpisodeRecord& r : records) {
    if (r.status != EpisodeStatus::kFinished) continue;
    if (r.outcome == "success") {
      successes.emplace_back(r.time_to_success_s.value_or(kInf), r.index);
    } else {
      failures.emplace_back(r.object_was_held, r.end_time_s.value_or(kInf), r.index);
    }
  }
  std::sort(successes.begin(), successes.end());
  std::sort(failures.begin(), failures.end());
  VideoPicks picks;
  for (std::size_t i = 0; i < successes.size() && i < static_cast<std::size_t>(best); ++i) {
    picks.best.push_back(std::get<1>(successes[i]));
  }
  for (std::size_t i = 0; i < failures.size() && i < static_cast<std::size_t>(worst); ++i) {
    picks.worst.push_back(std::get<2>(failures[i]));
  }
  return picks;
}

std::string FormatReport(const Campaign& campaign, const std::vector<EpisodeRecord>& records,
                         const ReportContext& context) {
  std::string md = "# " + campaign.report.title + ": report\n\n";
  std::size_t not_run = 0;
  for (const EpisodeRecord& r : records) not_run += r.status != EpisodeStatus::kFinished;
  if (!context.shard.empty()) {
    md += "Shard " + context.shard + " of the campaign: join the shards with `vfas campaign-merge OUT SHARD_DIR...`.\n\n";
  }
  md += "- " + std::to_string(records.size()) + " episodes here, of " + std::to_string(context.campaign_episodes) +
        " in the campaign; " + std::to_string(not_run) + " did not run to an outcome\n";
  if (context.merged_shards) {
    md += "- merged from " + std::to_string(context.merged_shards) + " shards; wall time " +
          Format("%.1f", context.wall_s) + " s summed over them (" + std::to_string(context.jobs) + " job(s) each)\n";
  } else {
    md += "- wall time " + Format("%.1f", context.wall_s) + " s with " + std::to_string(context.jobs) + " job(s)\n";
  }
  md += "- campaign file: `" + campaign.source_path + "` (a copy: [campaign.yaml](campaign.yaml))\n";
  md += "- tables: [table.md](table.md), [table.csv](table.csv); per episode: [results.csv](results.csv) and "
        "`episodes/<episode>.json` (seed, overrides, the command that reruns it, outcome, the episode's own JSON)\n\n";

  md += "## Plots\n\n";
  for (const std::string& file : context.plots.files) {
    if (fs::path(file).extension() == ".png") {
      md += "![" + fs::path(file).stem().string() + "](" + file + ")\n";
    } else {
      md += "[" + fs::path(file).filename().string() + "](" + file + ")\n";
    }
  }
  for (const std::string& w : context.plots.warnings) md += "- " + w + "\n";
  if (context.plots.files.empty() && context.plots.warnings.empty()) md += "none\n";
  md += "\n## Videos\n\n";
  if (!context.videos_note.empty()) md += context.videos_note + "\n\n";
  if (!context.videos.empty()) {
    md += MdRow({"kind", "episode", "outcome", "video", "note"}) + MdRule(5);
    for (const VideoEntry& v : context.videos) {
      const auto r = std::find_if(records.begin(), records.end(), [&](const EpisodeRecord& e) { return e.index == v.index; });
      md += MdRow({v.kind, r == records.end() ? std::to_string(v.index) : r->id, v.outcome,
                   v.path.empty() ? "—" : "[" + fs::path(v.path).filename().string() + "](" + v.path + ")", v.problem});
    }
    md += "\n";
  }
  if (not_run) {
    md += "## Episodes that did not run to an outcome\n\n" + MdRow({"episode", "status", "error", "rerun"}) + MdRule(4);
    for (const EpisodeRecord& r : records) {
      if (r.status == EpisodeStatus::kFinished) continue;
      md += MdRow({"[" + r.id + "](episodes/" + r.file_stem + ".json)", EpisodeStatusName(r.status), r.error,
                   "`" + ShellCommand(r.argv) + "`"});
    }
    md += "\n";
  }
  // the tables, one heading level down
  std::istringstream tables(FormatTableMarkdown(campaign, records));
  md += "## Tables\n\n";
  for (std::string line; std::getline(tables, line);) {
    if (line.rfind("# ", 0) == 0) continue;
    md += (line.rfind("## ", 0) == 0 ? "#" : "") + line + "\n";
  }
  return md;
}

}  // namespace vfas::app
