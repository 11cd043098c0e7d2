#pragma once
/// Scene files: JSON, read into a SceneSpec (spec.hpp) and compiled into a Model. The reader
/// checks the JSON's shape (types, unknown keys, missing required keys); compile checks every
/// value. Errors name the JSON pointer and the expected value.

#include <nlohmann/json_fwd.hpp>
#include <string_view>

#include "boodle/core/error.hpp"
#include "boodle/sim/model.hpp"
#include "boodle/sim/spec.hpp"

namespace boodle::sim {

/// How a scene is compiled (the scene functions' name for CompileOptions).
using SceneOptions = CompileOptions;

/// Reads a parsed scene into a spec, checking its shape only: JSON types, unknown keys (those of
/// a "behaviours" entry come from `behaviours`' ParamSpec tables; nullptr: builtin()) and
/// missing required keys. `where` becomes SceneSpec::origin and prefixes error locations.
[[nodiscard]] Expected<SceneSpec> read_scene_spec(const nlohmann::json& scene,
                                                  std::string_view where,
                                                  const BehaviourRegistry* behaviours = nullptr);
/// Reads a scene file into a spec: JSON errors at `path`:byte, spec errors at `where` (empty:
/// the file name).
[[nodiscard]] Expected<SceneSpec> read_scene_spec_file(const std::filesystem::path& path,
                                                       std::string_view where = {},
                                                       const BehaviourRegistry* behaviours = nullptr);
/// Reads one cell_types entry (errors at `where` + "#/<key>").
[[nodiscard]] Expected<CellTypeSpec> read_cell_type_spec(
    const nlohmann::json& entry, std::string_view where,
    const BehaviourRegistry* behaviours = nullptr);

/// read_scene_spec, then compile. `where` prefixes error locations (e.g. the file name).
[[nodiscard]] Expected<Model> compile_scene(const nlohmann::json& scene, std::string_view where,
                                            const SceneOptions& options = {});
/// Parses JSON text, then compile_scene.
[[nodiscard]] Expected<Model> parse_scene(std::string_view text, std::string_view where,
                                          const SceneOptions& options = {});
/// Reads a scene file (relative paths in it are relative to its folder unless
/// options.base_dir is set).
[[nodiscard]] Expected<Model> load_scene(const std::filesystem::path& path,
                                         const SceneOptions& options = {});

}  // namespace boodle::sim
