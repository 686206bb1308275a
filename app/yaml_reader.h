#pragma once

/// @file
/// Strict, typed reading of yaml-cpp nodes. Every error is an app::ScenarioError that reads
/// "FILE:LINE:COLUMN: KEY.PATH: problem" (line and column 1-based), e.g.
/// "x.yaml:7:12: objects[1].pose.xyz: expected a sequence of 3 numbers, got 2".

#include <cstddef>
#include <cstdint>
#include <limits>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include <yaml-cpp/yaml.h>

namespace vfas::app::internal {

/// A range of real numbers with open or closed ends; an infinite end is always open.
struct Interval {
  double lo = -std::numeric_limits<double>::infinity();
  double hi = std::numeric_limits<double>::infinity();
  bool lo_closed = false;
  bool hi_closed = false;

  /// Every finite number.
  static constexpr Interval All() { return {}; }
  /// [lo, hi].
  static constexpr Interval Closed(double lo, double hi) { return {lo, hi, true, true}; }
  /// (lo, hi].
  static constexpr Interval OpenClosed(double lo, double hi) { return {lo, hi, false, true}; }
  /// (lo, hi).
  static constexpr Interval Open(double lo, double hi) { return {lo, hi, false, false}; }
  /// [lo, inf).
  static constexpr Interval AtLeast(double lo) { return {lo, All().hi, true, false}; }
  /// (lo, inf).
  static constexpr Interval GreaterThan(double lo) { return {lo, All().hi, false, false}; }

  bool Contains(double x) const;
  /// E.g. "(0, 3600]" or "[0, inf)".
  std::string ToString() const;
};

/// The shortest text that reads back as `x`: plain decimals for magnitudes in [1e-5, 1e15)
/// ("0.0001", "3600"), exponent form beyond ("1e-07").
std::string FormatNumber(double x);

/// Parses YAML text. `source_name` names it in errors. Throws ScenarioError at the parser's
/// position on malformed YAML, and when the text holds no document or more than one.
YAML::Node ParseYaml(const std::string& yaml_text, const std::string& source_name);

/// One node, with what an error about it must say: the source's name, the node's position and
/// its key path from the document root. Holds `source_name` by reference: the string must
/// outlive every YamlValue made from it.
class YamlValue final {
 public:
  /// The document root (key path ""), as returned by ParseYaml().
  YamlValue(const YAML::Node& root, const std::string& source_name);
  YamlValue(const YAML::Node& root, std::string&& source_name) = delete;

  const YAML::Node& node() const { return node_; }
  /// E.g. "objects[1].pose.xyz"; "" for the root.
  const std::string& path() const { return path_; }

  /// Throws ScenarioError "FILE:LINE:COLUMN: PATH: problem" at this node.
  [[noreturn]] void Fail(std::string_view problem) const;

  /// A plain scalar that is a finite number in `range`; quoted strings, .nan and .inf are
  /// refused.
  double AsDouble(const Interval& range = Interval::All()) const;
  /// A base-10 integer in `range`.
  int AsInt(const Interval& range) const;
  /// A base-10 integer in [0, 2^64).
  std::uint64_t AsUint64() const;
  /// true or false (also True/TRUE, False/FALSE); not yes/no/on/off.
  bool AsBool() const;
  /// Any scalar (quoted or plain); refuses null, sequences and maps.
  std::string AsString() const;
  /// A sequence; its elements carry the paths "PATH[0]", "PATH[1]", ...
  std::vector<YamlValue> AsSequence() const;
  /// A sequence of `min_size` to `max_size` numbers, each in `range`.
  std::vector<double> AsDoubles(std::size_t min_size, std::size_t max_size,
                                const Interval& range = Interval::All()) const;
  /// A sequence of exactly `size` numbers, each in `range`.
  std::vector<double> AsDoubles(std::size_t size, const Interval& range = Interval::All()) const {
    return AsDoubles(size, size, range);
  }

 private:
  friend class YamlMap;
  YamlValue(const YAML::Node& node, const YAML::Mark& mark, const std::string& source_name,
            std::string path);

  // The node's text when it is a plain (unquoted) scalar; otherwise fails with "expected
  // `what`, got ...".
  const std::string& PlainScalar(std::string_view what) const;
  YamlValue Child(const YAML::Node& node, const YAML::Mark& mark, std::string path) const;

  YAML::Node node_;
  YAML::Mark mark_;  // the node's; for a null map value, its key's (yaml-cpp puts it elsewhere)
  const std::string* source_name_;
  std::string path_;
};

/// A map node whose keys are checked against the allowed set on construction: an unknown key,
/// a duplicate key or a non-string key is an error at that key, and an unknown key's error
/// lists the allowed ones. Values are then looked up by key.
class YamlMap final {
 public:
  /// Throws ScenarioError unless `value` is a map whose keys are distinct members of
  /// `allowed_keys`.
  YamlMap(const YamlValue& value, std::vector<std::string_view> allowed_keys);

  /// A map whose keys are free (still distinct strings), e.g. a campaign's `vary`.
  static YamlMap WithAnyKeys(const YamlValue& value);

  /// The map itself (for errors about a combination of its keys).
  const YamlValue& value() const { return value_; }
  /// Its entries in file order.
  const std::vector<std::pair<std::string, YamlValue>>& entries() const { return entries_; }

  /// The value at `key`, when given. @pre `key` is one of the allowed keys (else
  /// std::logic_error: a bug in the caller).
  std::optional<YamlValue> Find(std::string_view key) const;
  /// The value at `key`; throws ScenarioError "missing key 'KEY'" at the map when absent.
  /// @pre as for Find().
  YamlValue Get(std::string_view key) const;

 private:
  YamlMap(const YamlValue& value, std::vector<std::string_view> allowed_keys, bool any_keys);

  YamlValue value_;
  std::vector<std::string> allowed_keys_;
  bool any_keys_ = false;
  std::vector<std::pair<std::string, YamlValue>> entries_;
};

}  // namespace vfas::app::internal
