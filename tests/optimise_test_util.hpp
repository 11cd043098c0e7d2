#pragma once
// Shared by the optimiser's tests: the pieces of a small mock experiment they all write.

#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>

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

}  // namespace boodle::testing
