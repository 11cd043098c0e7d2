#pragma once
/// Scene files: JSON, validated against the schema documented in docs/model.md and compiled into
/// a Model. Errors name the JSON pointer and the expected value; unknown keys are errors.

#include <array>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <nlohmann/json_fwd.hpp>
#include <string_view>
#include <vector>

#include "boodle/core/error.hpp"
#include "boodle/sim/model.hpp"

namespace boodle::sim {

/// A triangle soup read from a file (µm, outward counter-clockwise triangles).
struct MeshFile {
  std::vector<Vec3f> vertices_um;
  std::vector<std::array<std::uint32_t, 3>> triangles;
};
/// Reads the mesh file of a mesh collider's "path". The engine reads no file formats itself; the
/// CLI passes a PLY reader (boodle::io::read_mesh_ply), see apps/boodle/mesh_loader.hpp.
using MeshLoader = std::function<Expected<MeshFile>(const std::filesystem::path&)>;

/// How a scene is compiled.
struct SceneOptions {
  /// The behaviours a scene may name (nullptr: BehaviourRegistry::builtin()). The model keeps a
  /// copy, so the registry need not outlive it.
  const BehaviourRegistry* behaviours = nullptr;
  /// Relative file paths in the scene (mesh colliders' "path") are taken from here (empty: the
  /// working directory). load_scene sets it to the scene file's folder.
  std::filesystem::path base_dir;
  /// Reads mesh colliders' "path" (empty: a scene with a mesh file is an error that says so;
  /// inline meshes need no loader).
  MeshLoader mesh_loader;
};

/// Validates and compiles a parsed scene. `where` prefixes error locations (e.g. the file name).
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
