#pragma once

/// @file
/// The scenario tests' check that a YAML text fails to load with a ScenarioError whose message
/// names where (file:line:col and the key) and what is wrong.

#include <initializer_list>
#include <string>
#include <string_view>

#include <gtest/gtest.h>

#include "app/scenario.h"
#include "tests/support/expect_throw.h"

namespace vfas::test {

/// `yaml`, loaded as the file "t.yaml", throws app::ScenarioError with every part in its message.
inline void ExpectScenarioError(const std::string& yaml, std::initializer_list<std::string_view> parts) {
  EXPECT_TRUE(ThrowsWithMessage<app::ScenarioError>([&] { app::LoadScenarioFromString(yaml, "t.yaml"); }, parts))
      << "for:\n" << yaml;
}

/// The same with one part.
inline void ExpectScenarioError(const std::string& yaml, std::string_view part) { ExpectScenarioError(yaml, {part}); }

}  // namespace vfas::test
