#pragma once
// Boodle's own check of a PLY file, done before VTK's reader sees it: vtkPLY dereferences what
// a broken header leaves unset (a segfault in find_element on a vertex element without
// properties) and trusts the data (a short ASCII row, a binary list count past the end: both
// segfault). Like the volume header checks (src/volume/header_check.hpp), a hostile or broken
// file is refused with one line.

#include <cstdint>
#include <filesystem>

#include "boodle/core/error.hpp"

namespace boodle::io::detail {

/// The most bytes a PLY header may take before "end_header".
inline constexpr std::size_t kMaxPlyHeaderBytes = 64 * 1024;

/// What a checked header declares.
struct PlyFacts {
  std::uint64_t vertices = 0;
  std::uint64_t faces = 0;
};

/// kFormat at `path` unless its header is a PLY 1.0 header (ascii, binary_little_endian or
/// binary_big_endian) whose elements have known property types, with a "vertex" element with x,
/// y and z and, where a "face" element is declared, one list property vertex_indices (or
/// vertex_index), and unless its data holds every row the header declares: each binary list
/// count within the data, each ASCII row one line with a number per value, and every face index
/// naming a vertex. The error names the element and row.
[[nodiscard]] Expected<PlyFacts> check_ply(const std::filesystem::path& path);

}  // namespace boodle::io::detail
