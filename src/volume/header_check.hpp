#pragma once
// Checks of a volume file's header, done by Boodle before the file reaches ITK: a hostile or
// broken header must be refused with one clear line, never crash, hang or allocate.
//
// Why not let ITK parse first: MetaIO dereferences a zero NDims (a segfault) and loops on an
// absurd one; the NRRD reader allocates whatever the sizes declare (175 TB for a first size of
// 4294967297). So each format's few shape fields are read here, as text or bytes with bounded
// parsing, and only a header that passes goes on to the reader.

#include <array>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>

#include "boodle/core/error.hpp"
#include "boodle/volume/io.hpp"

namespace boodle::volume::detail {

/// The largest size along one axis a header may declare. 2^20 voxels is far beyond any CT or
/// light-sheet axis today and keeps the voxel count of three axes within 64 bits.
inline constexpr std::uint64_t kMaxAxisVoxels = std::uint64_t{1} << 20;
/// The most components (channels) per voxel a header may declare; Boodle reads one, and the
/// readers say so, but a count beyond this is a broken header, not colour data.
inline constexpr std::uint64_t kMaxComponents = 1024;

/// What a checked header declares: the shape and the bytes the voxels take in the file.
struct HeaderFacts {
  std::array<std::uint64_t, 3> size{1, 1, 1};  ///< voxels along i, j, k (a 2D image: k = 1)
  std::uint64_t components = 1;                ///< values per voxel
  std::uint64_t bytes_per_component = 0;       ///< of the stored type (1 for uint8 ... 8)

  [[nodiscard]] std::uint64_t voxel_count() const { return size[0] * size[1] * size[2]; }
  /// The bytes of the raw, uncompressed voxel data. Cannot overflow: each axis is at most
  /// kMaxAxisVoxels (2^60 voxels), but components × bytes can; nullopt then.
  [[nodiscard]] std::optional<std::uint64_t> data_bytes() const;
};

/// MetaImage (.mha, .mhd): NDims, DimSize, ElementNumberOfChannels, ElementType,
/// ElementSpacing, and for raw local or detached data, the file's size.
[[nodiscard]] Expected<HeaderFacts> check_meta_header(const std::filesystem::path& path);
/// NRRD (.nrrd, .nhdr): dimension, sizes, type, kinds (a non-spatial first axis holds the
/// components), spacings or space directions, encoding, and for raw data, the data's size.
[[nodiscard]] Expected<HeaderFacts> check_nrrd_header(const std::filesystem::path& path);

/// NIfTI-1 and NIfTI-2 (.nii, .nii.gz, read through zlib): dim[0] and dim[1..], datatype
/// and bitpix, pixdim, vox_offset, and for .nii the file's size.
[[nodiscard]] Expected<HeaderFacts> check_nifti_header(const std::filesystem::path& path);

/// Refuses an image whose estimated memory (voxels × (file bytes per voxel + the options'
/// working bytes per voxel)) exceeds the options' budget (default_memory_budget_bytes() when
/// unset): kUnsupported with the image's size in GB and the budget.
[[nodiscard]] Expected<void> check_memory_budget(const HeaderFacts& facts,
                                                 const std::filesystem::path& path,
                                                 const ReadOptions& options);

// Shared by the format checks (and their tests).

/// A whole token as a count: decimal digits only (no sign, exponent or fraction), no
/// overflow. "4294967297" parses; "1e308", "-1", "3.0" and "99999999999999999999" do not.
[[nodiscard]] std::optional<std::uint64_t> parse_count(std::string_view token);
/// A whole token as a finite double.
[[nodiscard]] std::optional<double> parse_real(std::string_view token);

/// Where raw voxel data lies: in `file`, from `offset`, or (`at_end`) its last bytes.
struct RawData {
  std::filesystem::path file;
  std::uint64_t offset = 0;
  bool at_end = false;
};
/// The longest token ASCII voxel data may hold: far more than any number needs, and below the
/// fixed buffer that ITK's NrrdIO reads each token into with an unbounded fscanf (1 024 bytes).
inline constexpr std::uint64_t kMaxAsciiTokenChars = 256;
/// Refuses ASCII voxel data (from `data` on) with a token longer than kMaxAsciiTokenChars,
/// before NrrdIO reads it; the error names the byte.
[[nodiscard]] Expected<void> check_ascii_tokens(const std::filesystem::path& path,
                                                std::string_view format, const RawData& data);
/// kFormat at `path` unless `data` holds the facts' data_bytes(): a header that declares more
/// bytes than the file has (truncated, or a hostile size) is refused before any allocation.
[[nodiscard]] Expected<void> check_raw_size(const std::filesystem::path& path,
                                            std::string_view format, const HeaderFacts& facts,
                                            const RawData& data);

}  // namespace boodle::volume::detail
