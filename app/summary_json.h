#pragma once

/// @file
/// Writing a runner's `--json` summary.

#include <fstream>
#include <stdexcept>
#include <string>

#include <nlohmann/json.hpp>

namespace vfas::app {

/// Writes `summary` to `path`, indented, with a final newline. Throws std::runtime_error
/// "cannot write JSON 'PATH'" when the file cannot be opened or written.
inline void WriteSummaryJson(const std::string& path, const nlohmann::json& summary) {
  std::ofstream out(path);
  if (!out) throw std::runtime_error("cannot write JSON '" + path + "'");
  out << summary.dump(2) << "\n";
  if (!out) throw std::runtime_error("cannot write JSON '" + path + "'");
}

}  // namespace vfas::app
