// Fuzz target for the volume readers on small inputs: the input is written as the file its
// first bytes say it is (NRRD, MetaImage, NIfTI, gzipped NIfTI, TIFF, or a DICOM series of one
// or two slices) and read_volume reads it with a 64 MB memory budget; a NRRD or MetaImage input
// is read by read_labels too. A header that splits at "@@DATA@@" (fuzz_files.hpp) becomes a
// detached .nhdr/.mhd with its fuzz.raw, or a DICOM series of two slices. Every input must be
// read or refused with an error; nothing may crash, hang or allocate beyond the budget. See
// docs/testing.md, "Fuzzing".
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "boodle/volume/io.hpp"
#include "fuzz_files.hpp"

namespace {

enum class Kind { kNone, kNrrd, kMeta, kNifti, kNiftiGz, kTiff, kDicom };

Kind sniff(std::string_view h) {
  if (h.starts_with("NRRD")) return Kind::kNrrd;
  if (h.starts_with("\x1f\x8b")) return Kind::kNiftiGz;
  if (h.starts_with("II*") || h.starts_with(std::string_view("MM\0*", 4)) ||
      h.starts_with("II+") || h.starts_with(std::string_view("MM\0+", 4))) {
    return Kind::kTiff;
  }
  if (h.size() >= 132 && h.substr(128, 4) == "DICM") return Kind::kDicom;
  const std::string_view head = h.substr(0, 4096);
  if (head.find("NDims") != std::string_view::npos ||
      head.find("ObjectType") != std::string_view::npos) {
    return Kind::kMeta;
  }
  if ((h.size() >= 348 && h.substr(344, 3) == "n+1") || (h.size() >= 540 && h.substr(4, 3) == "n+2")) {
    return Kind::kNifti;
  }
  return Kind::kNone;
}

template <class T>
void consume(const boodle::Expected<T>& result) {
  // Rendering the error must work too.
  volatile std::size_t n = result ? result->geometry.voxel_count() : result.error().message().size();
  (void)n;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const boodle::fuzz::ScratchDir scratch;  // one per process: the harness, not the library
  scratch.clear();
  const std::string_view input(reinterpret_cast<const char*>(data), size);
  const boodle::fuzz::Detached parts = boodle::fuzz::split_detached(input);
  boodle::volume::ReadOptions options;
  options.memory_budget_bytes = std::uint64_t{64} << 20;
  std::filesystem::path path;
  bool labels = false;
  switch (sniff(parts.header)) {
    case Kind::kNone:
      return 0;
    case Kind::kNrrd:
      path = scratch.write(parts.has_data ? "fuzz.nhdr" : "fuzz.nrrd", parts.header);
      labels = true;
      break;
    case Kind::kMeta:
      path = scratch.write(parts.has_data ? "fuzz.mhd" : "fuzz.mha", parts.header);
      labels = true;
      break;
    case Kind::kNifti:
      path = scratch.write("fuzz.nii", input);
      break;
    case Kind::kNiftiGz:
      path = scratch.write("fuzz.nii.gz", input);
      break;
    case Kind::kTiff:
      path = scratch.write("fuzz.tif", input);
      break;
    case Kind::kDicom:
      scratch.write("dicom/slice1.dcm", parts.header);
      if (parts.has_data) scratch.write("dicom/slice2.dcm", parts.data);
      path = scratch.path() / "dicom";
      break;
  }
  if (parts.has_data && labels) scratch.write("fuzz.raw", parts.data);
  consume(boodle::volume::read_volume(path, options));
  if (labels) consume(boodle::volume::read_labels(path));
  return 0;
}
