#pragma once
/// Exports of processed scans in standard formats that ParaView, MeshLab and 3D Slicer open:
/// binary little-endian PLY (voxel clouds with grey value and label per vertex; triangle
/// meshes) and VTK XML PolyData (.vtp). Coordinates are µm, LPS.

#include <filesystem>

#include "boodle/core/error.hpp"
#include "boodle/preprocess/processed_scan.hpp"

namespace boodle::io {

/// PLY with vertex properties x y z (float), grey (float), label (uchar).
[[nodiscard]] Expected<void> write_cloud_ply(const preprocess::VoxelCloud& cloud,
                                             const std::filesystem::path& path);
/// PLY with float vertices and uint32 triangle faces.
[[nodiscard]] Expected<void> write_mesh_ply(const preprocess::TriangleMesh& mesh,
                                            const std::filesystem::path& path);
/// Reads a triangle mesh from any PLY (ASCII or binary) through VTK.
[[nodiscard]] Expected<preprocess::TriangleMesh> read_mesh_ply(const std::filesystem::path& path);
/// A cloud that write_cloud_ply wrote (a scan's "cloud" blob), read without VTK. kFormat when
/// the header or the file's size is not what write_cloud_ply writes.
[[nodiscard]] Expected<preprocess::VoxelCloud> read_cloud_ply(const std::filesystem::path& path);
/// The vertex and triangle counts of a mesh that write_mesh_ply wrote, from its header alone
/// (what read_mesh_ply would return the sizes of). kFormat when the header or the file's size is
/// not what write_mesh_ply writes.
struct MeshCounts {
  std::size_t vertices = 0, triangles = 0;
};
[[nodiscard]] Expected<MeshCounts> read_mesh_ply_counts(const std::filesystem::path& path);
/// ParaView PolyData: the cloud as vertices with "grey" and "label" point arrays.
[[nodiscard]] Expected<void> write_cloud_vtp(const preprocess::VoxelCloud& cloud,
                                             const std::filesystem::path& path);
[[nodiscard]] Expected<void> write_mesh_vtp(const preprocess::TriangleMesh& mesh,
                                            const std::filesystem::path& path);

}  // namespace boodle::io
