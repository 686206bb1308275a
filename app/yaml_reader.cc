#include "app/yaml_reader.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <stdexcept>
#include <system_error>

#include "app/scenario.h"

namespace vfas::app::internal {
namespace {

std::string Quote(std::string_view text) {
  std::string quoted(1, '\'');
  quoted.append(text);
  quoted += '\'';
  return quoted;
}

// What a node holds, for "expected X, got <this>".
std::string Describe(const YAML::Node& node) {
  switch (node.Type()) {
    case YAML::NodeType::Scalar:
      return node.Tag() == "!" ? "the quoted string " + Quote(node.Scalar()) : Quote(node.Scalar());
    case YAML::NodeType::Sequence:
      return "a sequence";
    case YAML::NodeType::Map:
      return "a map";
    case YAML::NodeType::Null:
      return "null";
    case YAML::NodeType::Undefined:
      break;
  }
  return "nothing";
}

[[noreturn]] void Throw(const std::string& source_name, const YAML::Mark& mark,
                        std::string_view path, std::string_view problem) {
  std::string message = source_name;
  if (!mark.is_null()) {
    message += ":" + std::to_string(mark.line + 1) + ":" + std::to_string(mark.column + 1);
  }
  message += ": ";
  if (!path.empty()) {
    message += path;
    message += ": ";
  }
  message += problem;
  throw ScenarioError(message);
}

// The YAML 1.2 spellings of infinity and not-a-number, which yaml-cpp reads as numbers.
bool IsYamlNonFinite(std::string_view text) {
  if (!text.empty() && (text.front() == '+' || text.front() == '-')) text.remove_prefix(1);
  for (std::string_view spelling : {".inf", ".Inf", ".INF", ".nan", ".NaN", ".NAN"}) {
    if (text == spelling) return true;
  }
  return false;
}

// "3 numbers", "3 or 4 numbers", "at least 1 number", "2 to 8 numbers".
std::string CountText(std::size_t min_size, std::size_t max_size) {
  const std::string noun = max_size == 1 ? " number" : " numbers";
  if (min_size == max_size) return std::to_string(min_size) + noun;
  if (max_size == std::numeric_limits<std::size_t>::max()) {
    return "at least " + std::to_string(min_size) + (min_size == 1 ? " number" : " numbers");
  }
  if (max_size == min_size + 1) {
    return std::to_string(min_size) + " or " + std::to_string(max_size) + noun;
  }
  return std::to_string(min_size) + " to " + std::to_string(max_size) + noun;
}

std::string JoinKey(const std::string& parent_path, const std::string& key) {
  return parent_path.empty() ? key : parent_path + "." + key;
}

// Parses all of `text` as a base-10 integer with an optional sign.
template <typename Integer>
std::from_chars_result ParseInteger(std::string_view text, Integer* value) {
  if (text.size() > 1 && text.front() == '+') text.remove_prefix(1);
  std::from_chars_result result = std::from_chars(text.data(), text.data() + text.size(), *value);
  if (result.ec == std::errc() && result.ptr != text.data() + text.size()) {
    result.ec = std::errc::invalid_argument;
  }
  return result;
}

}  // namespace

bool Interval::Contains(double x) const {
  const bool above_lo = lo_closed ? x >= lo : x > lo;
  const bool below_hi = hi_closed ? x <= hi : x < hi;
  return above_lo && below_hi;
}

std::string Interval::ToString() const {
  std::string text(1, lo_closed ? '[' : '(');
  text += FormatNumber(lo) + ", " + FormatNumber(hi);
  text += hi_closed ? ']' : ')';
  return text;
}

std::string FormatNumber(double x) {
  // Plain decimals where they stay short (0.0001 rather than 1e-04), exponents beyond.
  const double magnitude = std::abs(x);
  const bool plain = magnitude == 0.0 || (magnitude >= 1e-5 && magnitude < 1e15);
  char buffer[64];
  const std::to_chars_result result =
      plain ? std::to_chars(buffer, buffer + sizeof(buffer), x, std::chars_format::fixed)
            : std::to_chars(buffer, buffer + sizeof(buffer), x);
  return std::string(buffer, result.ptr);
}

YAML::Node ParseYaml(const std::string& yaml_text, const std::string& source_name) {
  std::vector<YAML::Node> documents;
  try {
    documents = YAML::LoadAll(yaml_text);
  } catch (const YAML::Exception& e) {
    Throw(source_name, e.mark, "", "malformed YAML: " + e.msg);
  }
  if (documents.empty()) Throw(source_name, YAML::Mark(), "", "holds no YAML document");
  if (documents.size() > 1) {
    Throw(source_name, documents[1].Mark(), "",
          "expected one YAML document, found " + std::to_string(documents.size()));
  }
  return documents.front();
}

YamlValue::YamlValue(const YAML::Node& root, const std::string& source_name)
    : YamlValue(root, root.Mark(), source_name, "") {}

YamlValue::YamlValue(const YAML::Node& node, const YAML::Mark& mark,
                     const std::string& source_name, std::string path)
    : node_(node), mark_(mark), source_name_(&source_name), path_(std::move(path)) {}

YamlValue YamlValue::Child(const YAML::Node& node, const YAML::Mark& mark,
                           std::string path) const {
  return YamlValue(node, mark, *source_name_, std::move(path));
}

void YamlValue::Fail(std::string_view problem) const {
  Throw(*source_name_, mark_, path_, problem);
}

const std::string& YamlValue::PlainScalar(std::string_view what) const {
  if (!node_.IsScalar() || node_.Tag() == "!") {
    Fail("expected " + std::string(what) + ", got " + Describe(node_));
  }
  return node_.Scalar();
}

double YamlValue::AsDouble(const Interval& range) const {
  const std::string& text = PlainScalar("a number");
  if (IsYamlNonFinite(text)) Fail("expected a finite number, got " + Quote(text));
  std::string_view digits = text;
  if (digits.size() > 1 && digits.front() == '+') digits.remove_prefix(1);
  double value = 0.0;
  const std::from_chars_result result =
      std::from_chars(digits.data(), digits.data() + digits.size(), value);
  if (result.ec == std::errc::result_out_of_range) {
    Fail(Quote(text) + " is beyond the range of a double");
  }
  if (result.ec != std::errc() || result.ptr != digits.data() + digits.size()) {
    Fail("expected a number, got " + Quote(text));
  }
  if (!std::isfinite(value)) Fail("expected a finite number, got " + Quote(text));
  if (!range.Contains(value)) Fail(FormatNumber(value) + " is out of range " + range.ToString());
  return value;
}

int YamlValue::AsInt(const Interval& range) const {
  const std::string& text = PlainScalar("an integer");
  Interval int_range = range;
  if (int_range.lo < std::numeric_limits<int>::min()) {
    int_range.lo = std::numeric_limits<int>::min();
    int_range.lo_closed = true;
  }
  if (int_range.hi > std::numeric_limits<int>::max()) {
    int_range.hi = std::numeric_limits<int>::max();
    int_range.hi_closed = true;
  }
  long long value = 0;
  const std::from_chars_result result = ParseInteger(text, &value);
  if (result.ec == std::errc::result_out_of_range) {
    Fail(Quote(text) + " is out of range " + int_range.ToString());
  }
  if (result.ec != std::errc()) Fail("expected an integer, got " + Quote(text));
  if (!int_range.Contains(static_cast<double>(value))) {
    Fail(text + " is out of range " + int_range.ToString());
  }
  return static_cast<int>(value);
}

std::uint64_t YamlValue::AsUint64() const {
  const std::string& text = PlainScalar("a non-negative integer");
  std::uint64_t value = 0;
  const std::from_chars_result result = ParseInteger(text, &value);
  if (result.ec == std::errc::result_out_of_range) {
    Fail(Quote(text) + " is out of range [0, " +
         std::to_string(std::numeric_limits<std::uint64_t>::max()) + "]");
  }
  if (result.ec != std::errc()) Fail("expected a non-negative integer, got " + Quote(text));
  return value;
}

bool YamlValue::AsBool() const {
  const std::string& text = PlainScalar("true or false");
  if (text == "true" || text == "True" || text == "TRUE") return true;
  if (text == "false" || text == "False" || text == "FALSE") return false;
  Fail("expected true or false, got " + Quote(text));
}

std::string YamlValue::AsString() const {
  if (!node_.IsScalar()) Fail("expected a string, got " + Describe(node_));
  return node_.Scalar();
}

std::vector<YamlValue> YamlValue::AsSequence() const {
  if (!node_.IsSequence()) Fail("expected a sequence, got " + Describe(node_));
  std::vector<YamlValue> elements;
  elements.reserve(node_.size());
  for (const YAML::Node& element : node_) {
    elements.push_back(
        Child(element, element.Mark(), path_ + "[" + std::to_string(elements.size()) + "]"));
  }
  return elements;
}

std::vector<double> YamlValue::AsDoubles(std::size_t min_size, std::size_t max_size,
                                         const Interval& range) const {
  const std::string expected = "expected a sequence of " + CountText(min_size, max_size);
  if (!node_.IsSequence()) Fail(expected + ", got " + Describe(node_));
  if (node_.size() < min_size || node_.size() > max_size) {
    Fail(expected + ", got " + std::to_string(node_.size()) +
         (node_.size() == 1 ? " element" : " elements"));
  }
  std::vector<double> values;
  values.reserve(node_.size());
  for (const YamlValue& element : AsSequence()) values.push_back(element.AsDouble(range));
  return values;
}

YamlMap::YamlMap(const YamlValue& value, std::vector<std::string_view> allowed_keys)
    : YamlMap(value, std::move(allowed_keys), false) {}

YamlMap YamlMap::WithAnyKeys(const YamlValue& value) { return YamlMap(value, {}, true); }

YamlMap::YamlMap(const YamlValue& value, std::vector<std::string_view> allowed_keys, bool any_keys)
    : value_(value), allowed_keys_(allowed_keys.begin(), allowed_keys.end()), any_keys_(any_keys) {
  const YAML::Node& node = value.node();
  if (!node.IsMap()) value.Fail("expected a map, got " + Describe(node));
  std::vector<YAML::Mark> key_marks;  // parallel to entries_
  for (const auto& entry : node) {
    const YAML::Node& key = entry.first;
    const YAML::Node& child = entry.second;
    if (!key.IsScalar()) {
      Throw(*value.source_name_, key.Mark(), value.path(),
            "expected a string key, got " + Describe(key));
    }
    const std::string& name = key.Scalar();
    const std::string path = JoinKey(value.path(), name);
    if (!any_keys_ && std::find(allowed_keys_.begin(), allowed_keys_.end(), name) == allowed_keys_.end()) {
      std::string allowed;
      for (const std::string& allowed_key : allowed_keys_) {
        allowed += (allowed.empty() ? "" : ", ") + allowed_key;
      }
      Throw(*value.source_name_, key.Mark(), path, "unknown key (allowed: " + allowed + ")");
    }
    for (std::size_t i = 0; i < entries_.size(); ++i) {
      if (entries_[i].first == name) {
        Throw(*value.source_name_, key.Mark(), path,
              "duplicate key (first given at line " + std::to_string(key_marks[i].line + 1) +
                  ")");
      }
    }
    key_marks.push_back(key.Mark());
    entries_.emplace_back(name, value.Child(child, child.IsNull() ? key.Mark() : child.Mark(), path));
  }
}

std::optional<YamlValue> YamlMap::Find(std::string_view key) const {
  if (std::find(allowed_keys_.begin(), allowed_keys_.end(), key) == allowed_keys_.end()) {
    throw std::logic_error("YamlMap::Find: '" + std::string(key) +
                           "' is not an allowed key of '" + value_.path() + "'");
  }
  for (const auto& [name, child] : entries_) {
    if (name == key) return child;
  }
  return std::nullopt;
}

YamlValue YamlMap::Get(std::string_view key) const {
  std::optional<YamlValue> child = Find(key);
  if (!child) value_.Fail("missing key " + Quote(key));
  return *std::move(child);
}

}  // namespace vfas::app::internal
