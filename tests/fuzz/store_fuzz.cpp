// Fuzz target for what the project store decodes from its catalogue and its blob files:
// - an input that starts "ply" is a mesh blob, read by io::read_mesh_ply;
// - "NRRD": a label-map blob, read by volume::read_labels;
// - "{": a stored landmark set and a selection spec (landmark_set_from_json,
//   selection_spec_from_json);
// - anything else: a selection's voxel columns (store/selection_blob.hpp), laid out as an int64
//   voxel count, a uint32 byte length and the voxel bytes, a uint32 length and the sources JSON,
//   and the source voxels (the rest), all little-endian; lengths past the end take what is left.
// Each must be decoded or refused with an error; a decoded selection encodes back to the same
// columns. Nothing may crash, throw or allocate what a count claims. See docs/testing.md.
#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <nlohmann/json.hpp>
#include <string_view>

#include "boodle/io/mesh_io.hpp"
#include "boodle/landmarks/landmark.hpp"
#include "boodle/landmarks/selection.hpp"
#include "boodle/volume/io.hpp"
#include "fuzz_files.hpp"
#include "ply_header.hpp"
#include "selection_blob.hpp"

namespace {

template <class T>
void consume(const boodle::Expected<T>& result) {
  if (!result) {
    volatile std::size_t n = result.error().message().size();  // rendering must work too
    (void)n;
  }
}

/// Takes `n` little-endian bytes off the front of `in` (fewer where it is shorter).
std::uint64_t take_integer(std::string_view& in, std::size_t n) {
  std::uint64_t v = 0;
  for (std::size_t b = 0; b < n && b < in.size(); ++b) {
    v |= static_cast<std::uint64_t>(static_cast<unsigned char>(in[b])) << (8 * b);
  }
  in.remove_prefix(std::min(n, in.size()));
  return v;
}

std::string_view take_bytes(std::string_view& in) {
  // Taken first, in its own statement: it shortens `in` (as an argument of std::min beside
  // in.size() the order of the two was unspecified, and n could pass the end).
  const std::uint64_t declared = take_integer(in, 4);
  const auto n = static_cast<std::size_t>(std::min<std::uint64_t>(declared, in.size()));
  const std::string_view bytes = in.substr(0, n);
  in.remove_prefix(n);
  return bytes;
}

void selection_columns(std::string_view in) {
  const auto count = static_cast<std::int64_t>(take_integer(in, 8));
  const std::string_view voxels = take_bytes(in);
  const std::string_view sources = take_bytes(in);
  auto selection = boodle::store::detail::decode_selection(voxels, count, sources, in, "fuzz");
  consume(selection);
  if (!selection) return;
  // What decodes, encodes back to what decodes to the same selection.
  const auto columns = boodle::store::detail::encode_selection(*selection);
  auto again = boodle::store::detail::decode_selection(columns.voxels, columns.voxel_count,
                                                       columns.sources_json,
                                                       columns.source_voxels, "again");
  if (!again || !(*again == *selection)) std::abort();
}

void stored_json(std::string_view text) {
  const nlohmann::json j = nlohmann::json::parse(text, nullptr, false);
  if (j.is_discarded()) return;
  consume(boodle::landmarks::landmark_set_from_json(j, "fuzz"));
  consume(boodle::landmarks::selection_spec_from_json(j, "fuzz"));
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const boodle::fuzz::ScratchDir scratch;  // one per process: the harness, not the library
  const std::string_view input(reinterpret_cast<const char*>(data), size);
  if (input.starts_with("ply")) {
    // A mesh blob: Boodle's PLY check (header and rows), then VTK's reader on what passes.
    consume(boodle::io::read_mesh_ply(scratch.write("blob.ply", input)));
  } else if (input.starts_with("NRRD")) {
    consume(boodle::volume::read_labels(scratch.write("blob.nrrd", input)));
  } else if (input.starts_with("{")) {
    stored_json(input);
  } else {
    selection_columns(input);
  }
  return 0;
}
