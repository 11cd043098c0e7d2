// NIfTI-1 and NIfTI-2 headers (.nii, .nii.gz), checked before ITK reads them. The header is
// binary at fixed offsets (nifti1.h, nifti2.h); .nii.gz is read through zlib, which stops after
// the header's bytes, so a hostile file costs no more than its header.

#include <fmt/format.h>
#include <zlib.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>

#include "header_check.hpp"

namespace boodle::volume::detail {
namespace fs = std::filesystem;

namespace {

constexpr const char* kFormat = "NIfTI";

/// A NIfTI header's bytes, in either byte order.
class NiftiBytes {
 public:
  std::array<unsigned char, 540> bytes{};
  int got = 0;
  bool swapped = false;

  template <class T>
  [[nodiscard]] T at(std::size_t offset) const {
    std::array<unsigned char, sizeof(T)> raw{};
    std::memcpy(raw.data(), bytes.data() + offset, sizeof(T));
    if (swapped) std::reverse(raw.begin(), raw.end());
    T value;
    std::memcpy(&value, raw.data(), sizeof(T));
    return value;
  }
};

/// Bytes per voxel of a NIfTI datatype code and its component count; {0, 0} for the types
/// Boodle does not read (complex, float128, binary).
std::pair<std::uint64_t, std::uint64_t> nifti_type(std::int16_t datatype) {
  switch (datatype) {
    case 2:
    case 256:
      return {1, 1};  // uint8, int8
    case 4:
    case 512:
      return {2, 1};  // int16, uint16
    case 8:
    case 768:
    case 16:
      return {4, 1};  // int32, uint32, float32
    case 64:
    case 1024:
    case 1280:
      return {8, 1};  // float64, int64, uint64
    case 128:
      return {1, 3};  // RGB24
    case 2304:
      return {1, 4};  // RGBA32
    default:
      return {0, 0};
  }
}

Error nifti_error(const fs::path& path, std::string_view field, std::string_view held,
                  std::string expected) {
  return make_error(ErrorCode::kFormat, path.string(),
                    fmt::format("{} header field '{}' is '{}'", kFormat, field, held),
                    std::move(expected));
}

/// The dims, type, pixdim and vox_offset of a header, as the two versions lay them out.
struct NiftiFields {
  std::array<std::int64_t, 8> dim{};
  std::array<double, 8> pixdim{};
  std::int16_t datatype = 0, bitpix = 0;
  double vox_offset = 0.0;
  std::int64_t header_bytes = 348;
  std::int32_t qform_code = 0, sform_code = 0;
  std::array<double, 6> quatern{};            ///< quatern_b, c, d, qoffset_x, y, z
  std::array<std::array<double, 4>, 3> srow{};  ///< srow_x, srow_y, srow_z
};

NiftiFields nifti_fields(const NiftiBytes& h, bool version2) {
  NiftiFields f;
  if (version2) {
    f.header_bytes = 540;
    f.datatype = h.at<std::int16_t>(12);
    f.bitpix = h.at<std::int16_t>(14);
    for (std::size_t i = 0; i < 8; ++i) {
      f.dim[i] = h.at<std::int64_t>(16 + 8 * i);
      f.pixdim[i] = h.at<double>(104 + 8 * i);
    }
    f.vox_offset = static_cast<double>(h.at<std::int64_t>(168));
    f.qform_code = h.at<std::int32_t>(344);
    f.sform_code = h.at<std::int32_t>(348);
    for (std::size_t i = 0; i < 6; ++i) f.quatern[i] = h.at<double>(352 + 8 * i);
    for (std::size_t r = 0; r < 3; ++r)
      for (std::size_t c = 0; c < 4; ++c) f.srow[r][c] = h.at<double>(400 + 32 * r + 8 * c);
  } else {
    f.datatype = h.at<std::int16_t>(70);
    f.bitpix = h.at<std::int16_t>(72);
    for (std::size_t i = 0; i < 8; ++i) {
      f.dim[i] = h.at<std::int16_t>(40 + 2 * i);
      f.pixdim[i] = h.at<float>(76 + 4 * i);
    }
    f.vox_offset = h.at<float>(108);
    f.qform_code = h.at<std::int16_t>(252);
    f.sform_code = h.at<std::int16_t>(254);
    for (std::size_t i = 0; i < 6; ++i) f.quatern[i] = h.at<float>(256 + 4 * i);
    for (std::size_t r = 0; r < 3; ++r)
      for (std::size_t c = 0; c < 4; ++c) f.srow[r][c] = h.at<float>(280 + 16 * r + 4 * c);
  }
  return f;
}

/// The orientation ITK builds its direction matrix from: a qform (quaternion and offset) or an
/// sform (an affine), when their codes say they are set. A non-finite value or a singular
/// affine gives a direction with NaNs, on which ITK's matrix code aborts the process.
Expected<void> check_nifti_orientation(const fs::path& path, const NiftiFields& f) {
  static constexpr const char* kQuatern[] = {"quatern_b", "quatern_c", "quatern_d",
                                             "qoffset_x", "qoffset_y", "qoffset_z"};
  if (f.qform_code > 0) {
    for (std::size_t i = 0; i < 6; ++i)
      if (!std::isfinite(f.quatern[i]))
        return nifti_error(path, kQuatern[i], fmt::format("{}", f.quatern[i]),
                           "a finite number (the qform is set: qform_code > 0)");
    const double bcd = f.quatern[0] * f.quatern[0] + f.quatern[1] * f.quatern[1] +
                       f.quatern[2] * f.quatern[2];
    if (bcd > 1.0 + 1e-5)
      return nifti_error(path, "quatern_b/c/d",
                         fmt::format("{} {} {}", f.quatern[0], f.quatern[1], f.quatern[2]),
                         "a unit quaternion's b, c, d (b^2 + c^2 + d^2 <= 1)");
  }
  if (f.sform_code > 0) {
    static constexpr const char* kRow[] = {"srow_x", "srow_y", "srow_z"};
    for (std::size_t r = 0; r < 3; ++r)
      for (double v : f.srow[r])
        if (!std::isfinite(v))
          return nifti_error(path, kRow[r], fmt::format("{}", v),
                             "finite numbers (the sform is set: sform_code > 0)");
    const auto& m = f.srow;
    const double det = m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1]) -
                       m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0]) +
                       m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0]);
    double scale = 0.0;
    for (std::size_t r = 0; r < 3; ++r)
      for (std::size_t c = 0; c < 3; ++c) scale = std::max(scale, std::abs(m[r][c]));
    if (!std::isfinite(det) || !(std::abs(det) > 1e-12 * scale * scale * scale))
      return nifti_error(path, "srow_x/y/z", fmt::format("an affine of determinant {}", det),
                         "an invertible voxel-to-world affine");
  }
  return ok();
}

Expected<NiftiBytes> read_nifti_bytes(const fs::path& path) {
  gzFile file = gzopen(path.c_str(), "rb");
  if (file == nullptr)
    return make_error(ErrorCode::kIo, path.string(), "cannot open the file", "a readable file");
  NiftiBytes h;
  h.got = gzread(file, h.bytes.data(), static_cast<unsigned>(h.bytes.size()));
  gzclose(file);
  std::int32_t sizeof_hdr = h.at<std::int32_t>(0);
  if (h.got >= 4 && sizeof_hdr != 348 && sizeof_hdr != 540) {
    h.swapped = true;
    sizeof_hdr = h.at<std::int32_t>(0);
  }
  if (h.got < 348 || (sizeof_hdr != 348 && sizeof_hdr != 540) || (sizeof_hdr == 540 && h.got < 540))
    return make_error(
        ErrorCode::kFormat, path.string(),
        fmt::format("not a NIfTI header ({} bytes, sizeof_hdr {})", h.got, sizeof_hdr),
        "a NIfTI-1 (348-byte) or NIfTI-2 (540-byte) header");
  return h;
}

/// dim[0] and dim[1..dim[0]]: the shape.
Expected<std::array<std::uint64_t, 3>> nifti_shape(const fs::path& path, const NiftiFields& f) {
  const std::int64_t n = f.dim[0];
  if (n < 2 || n > 4 || (n == 4 && f.dim[4] != 1)) {
    std::string held = std::to_string(n);
    if (n >= 1 && n <= 7) {
      held += " (sizes";
      for (std::int64_t i = 1; i <= n; ++i) held += " " + std::to_string(f.dim[i]);
      held += ")";
    }
    return nifti_error(path, "dim[0]", held, "2 or 3 (or 4 with a last axis of length 1)");
  }
  std::array<std::uint64_t, 3> size{1, 1, 1};
  for (std::int64_t i = 1; i <= n; ++i) {
    if (f.dim[i] < 1 || static_cast<std::uint64_t>(f.dim[i]) > kMaxAxisVoxels)
      return nifti_error(path, fmt::format("dim[{}]", i), std::to_string(f.dim[i]),
                         fmt::format("a size from 1 to {} voxels", kMaxAxisVoxels));
    if (i <= 3) size[static_cast<std::size_t>(i - 1)] = static_cast<std::uint64_t>(f.dim[i]);
  }
  return size;
}

}  // namespace

Expected<HeaderFacts> check_nifti_header(const fs::path& path) {
  auto h = read_nifti_bytes(path);
  if (!h) return h.error();
  const NiftiFields f = nifti_fields(*h, h->at<std::int32_t>(0) == 540);
  auto size = nifti_shape(path, f);
  if (!size) return size.error();
  HeaderFacts facts;
  facts.size = *size;
  const auto [bytes, components] = nifti_type(f.datatype);
  if (bytes == 0 || f.bitpix != static_cast<std::int16_t>(8 * bytes * components))
    return nifti_error(path, "datatype", fmt::format("{} (bitpix {})", f.datatype, f.bitpix),
                       "an integer, float32 or float64 type (codes 2, 4, 8, 16, 64, 256, 512, "
                       "768, 1024, 1280; RGB 128, 2304) with its bitpix");
  facts.bytes_per_component = bytes;
  facts.components = components;
  // ITK quietly turns a zero pixdim into a spacing of 1; a zero voxel size is a broken header.
  for (std::int64_t axis = 1; axis <= std::min<std::int64_t>(f.dim[0], 3); ++axis) {
    const double p = f.pixdim[static_cast<std::size_t>(axis)];
    if (!(std::abs(p) > 0.0) || !std::isfinite(p))
      return nifti_error(path, fmt::format("pixdim[{}]", axis), fmt::format("{}", p),
                         fmt::format("a finite, non-zero voxel spacing along axis {}", axis - 1));
  }
  if (auto r = check_nifti_orientation(path, f); !r) return r.error();
  if (!std::isfinite(f.vox_offset) || f.vox_offset < static_cast<double>(f.header_bytes) ||
      f.vox_offset > 1e12)
    return nifti_error(
        path, "vox_offset", fmt::format("{}", f.vox_offset),
        fmt::format("an offset of at least {} bytes (the header's size)", f.header_bytes));
  // Only an uncompressed single file can be measured; .nii.gz is held to the memory budget.
  if (path.extension() == ".nii") {
    RawData data{path, static_cast<std::uint64_t>(f.vox_offset), false};
    if (auto r = check_raw_size(path, kFormat, facts, data); !r) return r.error();
  }
  return facts;
}

}  // namespace boodle::volume::detail
