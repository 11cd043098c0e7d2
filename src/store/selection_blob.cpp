#include "selection_blob.hpp"

#include <nlohmann/json.hpp>
#include <vector>

namespace boodle::store::detail {

namespace {

using nlohmann::json;

// Packs uint32 indices little-endian (the store's blob format for voxel lists).
std::string pack_u32(const std::vector<std::uint32_t>& values) {
  std::string bytes(values.size() * 4, '\0');
  for (std::size_t i = 0; i < values.size(); ++i) {
    const std::uint32_t v = values[i];
    for (int b = 0; b < 4; ++b) bytes[i * 4 + b] = static_cast<char>((v >> (8 * b)) & 0xffu);
  }
  return bytes;
}

// `count` indices from `bytes` at `offset`; the caller has checked that they are there.
std::vector<std::uint32_t> unpack_u32(std::string_view bytes, std::size_t offset,
                                      std::size_t count) {
  std::vector<std::uint32_t> values(count);
  for (std::size_t i = 0; i < count; ++i) {
    std::uint32_t v = 0;
    for (int b = 0; b < 4; ++b)
      v |= static_cast<std::uint32_t>(static_cast<unsigned char>(bytes[offset + i * 4 + b]))
           << (8 * b);
    values[i] = v;
  }
  return values;
}

Error stored_error(const std::string& where, std::string what) {
  return make_error(ErrorCode::kFormat, where, std::move(what),
                    "the voxel lists and sources that save_selection writes");
}

// A source's unsigned field, or 0 where the field is absent (as save_selection never leaves it).
Expected<std::uint64_t> unsigned_field(const json& source, const char* key, std::size_t index,
                                       const std::string& where) {
  const auto it = source.find(key);
  if (it == source.end()) return std::uint64_t{0};
  if (!it->is_number_unsigned()) {
    return stored_error(where, "stored source " + std::to_string(index) + "'s '" + key +
                                   "' is not an unsigned integer");
  }
  return it->get<std::uint64_t>();
}

Expected<landmarks::SelectionSource> decode_source(const json& src, std::size_t index,
                                                   const std::string& where) {
  if (!src.is_object()) {
    return stored_error(where, "stored source " + std::to_string(index) + " is not an object");
  }
  landmarks::SelectionSource source;
  auto id = unsigned_field(src, "landmark_id", index, where);
  if (!id) return id.error();
  source.landmark_id = *id;
  if (const auto it = src.find("label"); it != src.end()) {
    if (!it->is_string()) {
      return stored_error(where,
                          "stored source " + std::to_string(index) + "'s 'label' is not a string");
    }
    source.label = it->get<std::string>();
  }
  return source;
}

}  // namespace

SelectionColumns encode_selection(const landmarks::Selection& selection) {
  json sources = json::array();
  std::vector<std::uint32_t> source_voxels;
  for (const auto& s : selection.sources) {
    sources.push_back({{"landmark_id", s.landmark_id}, {"label", s.label}, {"count", s.voxels.size()}});
    source_voxels.insert(source_voxels.end(), s.voxels.begin(), s.voxels.end());
  }
  return {static_cast<std::int64_t>(selection.voxels.size()), pack_u32(selection.voxels),
          sources.dump(), pack_u32(source_voxels)};
}

Expected<landmarks::Selection> decode_selection(std::string_view voxels_blob,
                                                std::int64_t voxel_count,
                                                std::string_view sources_json,
                                                std::string_view source_voxels_blob,
                                                const std::string& where) {
  // The count is checked against the bytes, not multiplied: a hostile count must not wrap.
  if (voxel_count < 0 || voxels_blob.size() % 4 != 0 ||
      voxels_blob.size() / 4 != static_cast<std::uint64_t>(voxel_count)) {
    return stored_error(where, "stored voxel list has the wrong size (" +
                                   std::to_string(voxels_blob.size()) + " bytes for " +
                                   std::to_string(voxel_count) + " voxels)");
  }
  landmarks::Selection result;
  result.voxels = unpack_u32(voxels_blob, 0, voxels_blob.size() / 4);
  const json sources = json::parse(sources_json, nullptr, false);
  if (sources.is_discarded() || !sources.is_array()) {
    return stored_error(where, "stored sources are not a JSON array");
  }
  std::size_t offset = 0;  // in voxels
  const std::size_t stored = source_voxels_blob.size() / 4;
  for (std::size_t i = 0; i < sources.size(); ++i) {
    auto source = decode_source(sources[i], i, where);
    if (!source) return source.error();
    auto n = unsigned_field(sources[i], "count", i, where);
    if (!n) return n.error();
    if (*n > stored - offset) return stored_error(where, "stored source voxels are truncated");
    source->voxels = unpack_u32(source_voxels_blob, offset * 4, static_cast<std::size_t>(*n));
    offset += static_cast<std::size_t>(*n);
    result.sources.push_back(std::move(*source));
  }
  return result;
}

}  // namespace boodle::store::detail
