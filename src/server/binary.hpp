#pragma once
/// The binary downloads of the API (docs/protocol.md "Project, states, import and picking"):
/// little-endian, every field 4 bytes. A voxel cloud ("BCLD"), a triangle mesh ("BMSH") and a
/// grey thumbnail ("BIMG"), each a fixed header then arrays; a browser reads them with typed
/// arrays at 4-byte-aligned offsets.

#include <cstddef>
#include <cstdint>
#include <string>

#include "boodle/app/view.hpp"
#include "boodle/preprocess/processed_scan.hpp"
#include "boodle/server/http.hpp"

namespace boodle::server {

inline constexpr std::uint32_t kBinaryVersion = 1;
/// "BCLD", version, count, total, grey_min, grey_max, stride, reserved (0).
inline constexpr std::size_t kCloudHeaderBytes = 32;
/// "BMSH", version, vertices, triangles.
inline constexpr std::size_t kMeshHeaderBytes = 16;
/// "BIMG", version, width, height.
inline constexpr std::size_t kImageHeaderBytes = 16;

/// Header, then count*3 f32 positions (LPS µm), count f32 grey values, count u32 voxel indices.
[[nodiscard]] std::string encode_cloud(const app::VoxelCloudView& cloud);
/// Header, then vertices*3 f32 (LPS µm), then triangles*3 u32 vertex indices.
[[nodiscard]] std::string encode_mesh(const preprocess::TriangleMesh& mesh);
/// Header, then width*height u8, row by row (row 0 at the top).
[[nodiscard]] std::string encode_image(const app::Thumbnail& image);

/// `bytes` as an "application/octet-stream" response.
[[nodiscard]] Response binary_response(std::string bytes);

}  // namespace boodle::server
