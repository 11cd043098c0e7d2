#pragma once
// The stored form of a selection's voxels (the selections table's voxel_count, voxels, sources
// and source_voxels columns), apart from SQLite so that its decoder can be fuzzed on its own
// (tests/fuzz/store_fuzz.cpp): a damaged or hostile catalogue must be refused with one line,
// never crash or allocate what a count claims.

#include <cstdint>
#include <string>
#include <string_view>

#include "boodle/core/error.hpp"
#include "boodle/landmarks/selection.hpp"

namespace boodle::store::detail {

/// The columns as stored: the voxel indices and every source's indices (concatenated, in the
/// sources' order) as uint32 little-endian, the sources as a JSON array of
/// {"landmark_id", "label", "count"}.
struct SelectionColumns {
  std::int64_t voxel_count = 0;
  std::string voxels;
  std::string sources_json;
  std::string source_voxels;
};

/// The columns of a selection's voxels and sources.
[[nodiscard]] SelectionColumns encode_selection(const landmarks::Selection& selection);

/// The selection the columns hold. kFormat at `where`: a voxel count that is negative or does
/// not match the packed bytes, sources that are not valid JSON or not an array of objects, a
/// source field of the wrong type (landmark_id and count: unsigned integers, label: a string),
/// or counts that need more source voxels than are stored.
[[nodiscard]] Expected<landmarks::Selection> decode_selection(std::string_view voxels_blob,
                                                             std::int64_t voxel_count,
                                                             std::string_view sources_json,
                                                             std::string_view source_voxels_blob,
                                                             const std::string& where);

}  // namespace boodle::store::detail
