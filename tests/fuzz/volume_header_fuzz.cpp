// Fuzz target for Boodle's own volume header checks (src/volume/header_check.cpp,
// header_nifti.cpp): the input is written as a MetaImage (.mha, or .mhd with a detached
// fuzz.raw), a NRRD (.nrrd, or .nhdr with fuzz.raw) and a NIfTI file (.nii, and .nii.gz when it
// starts with gzip's magic), and each check reads it. Each must refuse or pass it with facts that
// fit its bounds, and the memory budget must hold; nothing may crash, hang or allocate beyond a
// header. See docs/testing.md, "Fuzzing".
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string_view>

#include "fuzz_files.hpp"
#include "header_check.hpp"

namespace {

namespace detail = boodle::volume::detail;

void check_facts(const boodle::Expected<detail::HeaderFacts>& facts,
                 const std::filesystem::path& path) {
  if (!facts) {
    volatile std::size_t n = facts.error().message().size();  // rendering must work too
    (void)n;
    return;
  }
  // A header that passes declares a shape within the documented bounds.
  for (std::uint64_t s : facts->size) {
    if (s == 0 || s > detail::kMaxAxisVoxels) std::abort();
  }
  if (facts->components == 0 || facts->components > detail::kMaxComponents) std::abort();
  boodle::volume::ReadOptions options;
  options.memory_budget_bytes = std::uint64_t{64} << 20;
  (void)detail::check_memory_budget(*facts, path, options);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const boodle::fuzz::ScratchDir scratch;  // one per process: the harness, not the library
  scratch.clear();
  const std::string_view input(reinterpret_cast<const char*>(data), size);
  const boodle::fuzz::Detached parts = boodle::fuzz::split_detached(input);
  if (parts.has_data) {
    scratch.write("fuzz.raw", parts.data);
    const auto mhd = scratch.write("fuzz.mhd", parts.header);
    check_facts(detail::check_meta_header(mhd), mhd);
    const auto nhdr = scratch.write("fuzz.nhdr", parts.header);
    check_facts(detail::check_nrrd_header(nhdr), nhdr);
    return 0;
  }
  const auto mha = scratch.write("fuzz.mha", input);
  check_facts(detail::check_meta_header(mha), mha);
  const auto nrrd = scratch.write("fuzz.nrrd", input);
  check_facts(detail::check_nrrd_header(nrrd), nrrd);
  const bool gzip = size >= 2 && data[0] == 0x1f && data[1] == 0x8b;
  const auto nii = scratch.write(gzip ? "fuzz.nii.gz" : "fuzz.nii", input);
  check_facts(detail::check_nifti_header(nii), nii);
  return 0;
}
