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
/// ParaView PolyData: the cloud as vertices with "grey" and "label" point arrays.
[[nodiscard]] Expected<void> write_cloud_vtp(const preprocess::VoxelCloud& cloud,
                                             const std::filesystem::path& path);
[[nodiscard]] Expected<void> write_mesh_vtp(const preprocess::TriangleMesh& mesh,
                                            const std::filesystem::path& path);

}  // namespace boodle::io
