#pragma once

/// @file
/// Runs the `vfas` binary (VFAS_CLI, set by tests/CMakeLists.txt) as a user would, for the
/// command-line tests.

#include <array>
#include <cstdio>
#include <string>

#include <sys/wait.h>

namespace vfas::test {

/// What one `vfas` invocation gave.
struct CliResult {
  int exit_code = -1;   ///< -1 when it could not be started or did not exit normally
  std::string output;   ///< stdout and stderr, interleaved
};

/// Runs `vfas ARGS` through the shell (ARGS is shell text: quote what needs quoting).
inline CliResult RunVfas(const std::string& args) {
  CliResult r;
  FILE* pipe = popen((std::string(VFAS_CLI) + " " + args + " 2>&1").c_str(), "r");
  if (!pipe) return r;
  std::array<char, 4096> buffer;
  while (fgets(buffer.data(), buffer.size(), pipe)) r.output += buffer.data();
  const int status = pclose(pipe);
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return r;
}

}  // namespace vfas::test
