#pragma once
// The PLY reader the CLI gives the cell engine for mesh colliders' "path" (the engine itself
// reads no file formats, so it depends on boodle::core only).

#include "boodle/io/mesh_io.hpp"
#include "boodle/sim/scene.hpp"

namespace boodle::cli {

inline sim::MeshLoader ply_mesh_loader() {
  return [](const std::filesystem::path& path) -> Expected<sim::MeshFile> {
    auto mesh = io::read_mesh_ply(path);
    if (!mesh) return mesh.error();
    return sim::MeshFile{std::move(mesh->vertices_um), std::move(mesh->triangles)};
  };
}

}  // namespace boodle::cli
