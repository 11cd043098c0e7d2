#pragma once
// Shared by the optimiser's tests: the pieces of a small mock experiment they all write.

#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>

#include "boodle/app/demo_project.hpp"

namespace boodle::testing {

/// The mock experiment's scene (scenes/mock-experiment-scene.json in the source tree).
inline std::string mock_scene_path() {
  return (std::filesystem::path(BOODLE_SOURCE_DIR) / "scenes" / "mock-experiment-scene.json")
      .string();
}

/// The genome section that freezes the morphogen genes, as the paper (and the mock) does.
inline nlohmann::json frozen_morphogen_genome() {
  return {{"frozen",
           {{"chemical_division", false},
            {"division_signal_strength", 5},
            {"emission_rate", 0},
            {"morphogen_reactivity", false},
            {"morphogen_reaction", 0}}}};
}

/// The small demo project (48 voxels a side, one thread) that the optimiser's and the server's
/// tests run on: phantom/ and project/ inside `out`.
inline Expected<void> build_small_demo(const std::filesystem::path& out) {
  demo::DemoOptions options;
  options.out = out;
  options.size = 48;
  options.threads = 1;
  auto r = app::build_demo_project(options);
  if (!r) return r.error();
  return ok();
}

/// A short mock experiment on the small demo (targets at 0.5, 1 and 1.5 s; 4 genomes, 3
/// generations), with `changes` merged in (a JSON merge patch).
inline nlohmann::json small_experiment(const nlohmann::json& changes = nlohmann::json::object()) {
  nlohmann::json e = {
      {"boodle_experiment", 1},
      {"name", "small"},
      {"scene", mock_scene_path()},
      {"initial", {{"series", "phantom"}, {"index", 0}}},
      {"targets",
       {{{"series", "phantom"}, {"index", 1}, {"time_s", 0.5}, {"cells", 554}},
        {{"series", "phantom"}, {"index", 2}, {"time_s", 1.0}, {"cells", 889}},
        {{"series", "phantom"}, {"index", 3}, {"time_s", 1.5}, {"cells", 1296}}}},
      {"genome", frozen_morphogen_genome()},
      {"ga", {{"population", 4}, {"generations", 3}, {"tournament_size", 2}, {"seed", 3}}},
      {"fitness", {{"samples", 300}}}};
  e.merge_patch(changes);
  return e;
}

/// `j` without its timing fields ("wall_s", at any depth): what two runs of one seed must share.
inline nlohmann::json without_timing(nlohmann::json j) {
  if (j.is_object()) {
    j.erase("wall_s");
    for (auto& [key, value] : j.items()) value = without_timing(value);
  } else if (j.is_array()) {
    for (auto& value : j) value = without_timing(value);
  }
  return j;
}

}  // namespace boodle::testing
