#include "core/learned/pointnet_config.h"

#include <sstream>
#include <stdexcept>

#include <nlohmann/json.hpp>

namespace vfas::core::learned {
namespace {

void Require(bool ok, const std::string& field, double value, const std::string& rule) {
  if (ok) return;
  std::ostringstream s;
  s << "PointNetEvaluatorConfig: " << field << " must be " << rule << ", got " << value;
  throw std::invalid_argument(s.str());
}

void RequireWidths(const std::vector<int>& widths, const std::string& field, bool allow_empty) {
  if (!allow_empty && widths.empty()) {
    throw std::invalid_argument("PointNetEvaluatorConfig: " + field + " must not be empty");
  }
  for (std::size_t i = 0; i < widths.size(); ++i) {
    Require(widths[i] >= 1 && widths[i] <= 8192, field + "[" + std::to_string(i) + "]", widths[i],
            "in [1, 8192]");
  }
}

void ValidateLevel(const SetAbstractionConfig& level, const std::string& name) {
  Require(level.centres >= 1 && level.centres <= 4096, name + ".centres", level.centres, "in [1, 4096]");
  Require(level.radius_m > 0.0 && level.radius_m <= 1.0, name + ".radius_m", level.radius_m, "in (0, 1]");
  Require(level.neighbours >= 1 && level.neighbours <= 1024, name + ".neighbours", level.neighbours,
          "in [1, 1024]");
  RequireWidths(level.mlp, name + ".mlp", false);
}

/// Multiply-adds of an MLP applied to `rows` rows of `in` inputs (plus `extra_out` outputs of
/// a final linear layer when non-zero).
double MlpMacs(double rows, int in, const std::vector<int>& widths, int extra_out = 0) {
  double macs = 0.0;
  for (int w : widths) {
    macs += rows * in * w;
    in = w;
  }
  if (extra_out > 0) macs += rows * in * extra_out;
  return macs;
}

std::int64_t MlpParams(int in, const std::vector<int>& widths) {
  std::int64_t n = 0;
  for (int w : widths) {
    n += static_cast<std::int64_t>(in) * w + w  // linear
         + 2 * w;                               // batch-norm scale and shift
    in = w;
  }
  return n;
}

nlohmann::json LevelJson(const SetAbstractionConfig& level) {
  return {{"centres", level.centres}, {"radius_m", level.radius_m}, {"neighbours", level.neighbours},
          {"mlp", level.mlp}};
}

template <typename T>
T Field(const nlohmann::json& j, const std::string& key, const std::string& path) {
  if (!j.is_object() || !j.contains(key)) {
    throw std::invalid_argument("PointNetEvaluatorConfig: missing field " + path + key);
  }
  try {
    return j.at(key).get<T>();
  } catch (const nlohmann::json::exception& e) {
    throw std::invalid_argument("PointNetEvaluatorConfig: bad field " + path + key + ": " + e.what());
  }
}

SetAbstractionConfig LevelFromJson(const nlohmann::json& j, const std::string& name) {
  if (!j.contains(name)) throw std::invalid_argument("PointNetEvaluatorConfig: missing field " + name);
  const nlohmann::json& l = j.at(name);
  const std::string path = name + ".";
  return {Field<int>(l, "centres", path), Field<double>(l, "radius_m", path),
          Field<int>(l, "neighbours", path), Field<std::vector<int>>(l, "mlp", path)};
}

}  // namespace

PointNetEvaluatorConfig PointNetEvaluatorConfig::Small() { return PointNetEvaluatorConfig{}; }

PointNetEvaluatorConfig PointNetEvaluatorConfig::Full() {
  PointNetEvaluatorConfig c;
  c.name = "full";
  c.sa1 = {128, 0.02, 32, {64, 64, 128}};
  c.sa2 = {32, 0.04, 64, {128, 128, 256}};
  c.global_mlp = {256, 512, 1024};
  c.head_mlp = {512, 256};
  return c;
}

PointNetEvaluatorConfig PointNetEvaluatorConfig::FromName(const std::string& name) {
  if (name == "small") return Small();
  if (name == "full") return Full();
  throw std::invalid_argument("PointNetEvaluatorConfig: unknown architecture \"" + name +
                              "\" (expected small or full)");
}

void PointNetEvaluatorConfig::Validate() const {
  if (name.empty()) throw std::invalid_argument("PointNetEvaluatorConfig: name must not be empty");
  ValidateLevel(sa1, "sa1");
  ValidateLevel(sa2, "sa2");
  Require(sa2.centres <= sa1.centres, "sa2.centres", sa2.centres,
          "<= sa1.centres (" + std::to_string(sa1.centres) + ")");
  RequireWidths(global_mlp, "global_mlp", false);
  RequireWidths(head_mlp, "head_mlp", true);
  Require(head_dropout >= 0.0 && head_dropout < 1.0, "head_dropout", head_dropout, "in [0, 1)");
  Require(gripper_points >= 0 && gripper_points <= 65535, "gripper_points", gripper_points,
          "in [0, 65535]");
}

double PointNetEvaluatorConfig::FlopsPerCrop() const {
  const double macs =
      MlpMacs(static_cast<double>(sa1.centres) * sa1.neighbours, 4, sa1.mlp) +
      MlpMacs(static_cast<double>(sa2.centres) * sa2.neighbours, 3 + sa1.mlp.back(), sa2.mlp) +
      MlpMacs(sa2.centres, 3 + sa2.mlp.back(), global_mlp) +
      MlpMacs(1.0, global_mlp.back(), head_mlp, 1);
  return 2.0 * macs;
}

std::int64_t PointNetEvaluatorConfig::NumParameters() const {
  const int head_in = head_mlp.empty() ? global_mlp.back() : head_mlp.back();
  return MlpParams(4, sa1.mlp) + MlpParams(3 + sa1.mlp.back(), sa2.mlp) +
         MlpParams(3 + sa2.mlp.back(), global_mlp) + MlpParams(global_mlp.back(), head_mlp) +
         head_in + 1;
}

std::string PointNetEvaluatorConfig::ToJson() const {
  const nlohmann::json j = {{"name", name},
                            {"sa1", LevelJson(sa1)},
                            {"sa2", LevelJson(sa2)},
                            {"global_mlp", global_mlp},
                            {"head_mlp", head_mlp},
                            {"head_dropout", head_dropout},
                            {"gripper_points", gripper_points}};
  return j.dump();
}

PointNetEvaluatorConfig PointNetEvaluatorConfig::FromJson(const std::string& json_text) {
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(json_text);
  } catch (const nlohmann::json::exception& e) {
    throw std::invalid_argument(std::string("PointNetEvaluatorConfig: not JSON: ") + e.what());
  }
  PointNetEvaluatorConfig c;
  c.name = Field<std::string>(j, "name", "");
  c.sa1 = LevelFromJson(j, "sa1");
  c.sa2 = LevelFromJson(j, "sa2");
  c.global_mlp = Field<std::vector<int>>(j, "global_mlp", "");
  c.head_mlp = Field<std::vector<int>>(j, "head_mlp", "");
  c.head_dropout = Field<double>(j, "head_dropout", "");
  c.gripper_points = Field<int>(j, "gripper_points", "");
  c.Validate();
  return c;
}

}  // namespace vfas::core::learned
