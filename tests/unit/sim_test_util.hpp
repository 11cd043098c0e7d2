#pragma once
// Shared by the sim unit tests: compile a scene that the test expects to be valid.

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>
#include <string>

#include "boodle/sim/scene.hpp"

namespace boodle::sim::test_util {

/// Parses and compiles scene JSON text; a failure is reported and aborts at value().
inline Model scene(const std::string& text, const SceneOptions& options = {}) {
  auto m = parse_scene(text, "test", options);
  EXPECT_TRUE(m.has_value()) << (m ? "" : m.error().message());
  return std::move(m).value();
}

/// The same for a parsed scene.
inline Model compile(const nlohmann::json& j, const SceneOptions& options = {}) {
  auto m = compile_scene(j, "test", options);
  EXPECT_TRUE(m.has_value()) << (m ? "" : m.error().message());
  return std::move(m).value();
}

}  // namespace boodle::sim::test_util
