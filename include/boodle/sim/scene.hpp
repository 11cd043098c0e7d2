#pragma once
/// Scene files: JSON, validated against the schema documented in docs/model.md and compiled into
/// a Model. Errors name the JSON pointer and the expected value; unknown keys are errors.

#include <filesystem>
#include <nlohmann/json_fwd.hpp>
#include <string_view>

#include "boodle/core/error.hpp"
#include "boodle/sim/model.hpp"

namespace boodle::sim {

/// Validates and compiles a parsed scene. `where` prefixes error locations (e.g. the file name);
/// relative file paths in the scene (mesh colliders' "path") are taken from `base_dir` (empty:
/// the working directory).
[[nodiscard]] Expected<Model> compile_scene(const nlohmann::json& scene, std::string_view where,
                                            const std::filesystem::path& base_dir = {});
/// Parses JSON text, then compile_scene.
[[nodiscard]] Expected<Model> parse_scene(std::string_view text, std::string_view where,
                                          const std::filesystem::path& base_dir = {});
/// Reads a scene file (relative paths in it are relative to its folder).
[[nodiscard]] Expected<Model> load_scene(const std::filesystem::path& path);

}  // namespace boodle::sim
