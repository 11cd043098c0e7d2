// Boodle's own checks of MetaImage and NRRD headers before ITK reads them, and the memory
// budget (src/volume/header_check.hpp). Regressions of issue 11: NDims = 0 was a segfault in
// ITK, NDims = 1e308 a hang of minutes, a NRRD first size of 4294967297 a 175 TB allocation.
// Each hostile header is refused quickly with one line naming the file and the field, and an
// import of it leaves the project as it was.

#include <gtest/gtest.h>

#include <chrono>
#include <fstream>
#include <limits>
#include <map>
#include <sstream>

#include "boodle/app/scans.hpp"
#include "boodle/phantom/phantom.hpp"
#include "boodle/volume/io.hpp"
#include "dicom_walk.hpp"
#include "header_check.hpp"
#include "test_util.hpp"

namespace boodle::volume {
namespace {

namespace fs = std::filesystem;
using boodle::testing::real_data;
using boodle::testing::TempDir;

void write_bytes(const fs::path& path, const std::string& bytes) {
  std::ofstream(path, std::ios::binary) << bytes;
}

std::string meta_header(const std::string& ndims, const std::string& dim_size,
                        const std::string& extra = "") {
  return "ObjectType = Image\nNDims = " + ndims + "\nBinaryData = True\n" + extra +
         "DimSize = " + dim_size + "\nElementType = MET_UCHAR\nElementDataFile = LOCAL\n";
}

std::string nrrd_header(const std::string& fields) { return "NRRD0004\n" + fields + "\n"; }

/// Reads `path`, which must be refused quickly (well under a second, where the unchecked
/// readers crashed, hung for minutes or tried to allocate terabytes) with one line holding
/// the file's name and every fragment.
void expect_refused(const fs::path& path, std::initializer_list<std::string> fragments,
                    const ReadOptions& options = {}) {
  const auto start = std::chrono::steady_clock::now();
  auto r = read_volume(path, options);
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  ASSERT_FALSE(r) << path;
  const std::string m = r.error().message();
  EXPECT_EQ(m.find('\n'), std::string::npos) << m;
  EXPECT_NE(m.find(path.filename().string()), std::string::npos) << m;
  EXPECT_NE(m.find("expected"), std::string::npos) << m;
  for (const auto& f : fragments) EXPECT_NE(m.find(f), std::string::npos) << m;
  EXPECT_LT(seconds, 1.0) << m;
}

TEST(HeaderCheck, CountsAreWholeNumbersWithoutOverflow) {
  EXPECT_EQ(detail::parse_count("4294967297"), 4294967297u);
  EXPECT_EQ(detail::parse_count("18446744073709551615"), 18446744073709551615u);
  for (const char* bad : {"", "1e308", "-1", "+3", "3.0", "0x10", "18446744073709551616", "3 "})
    EXPECT_FALSE(detail::parse_count(bad)) << bad;
  EXPECT_EQ(detail::parse_real("2.5"), 2.5);
  for (const char* bad : {"nan", "inf", "1e999", "1,5", ""})
    EXPECT_FALSE(detail::parse_real(bad)) << bad;
}

TEST(HeaderCheck, MetaImageDimensionCount) {
  TempDir dir("header");
  write_bytes(dir / "zero.mha", meta_header("0", "4 4 4") + std::string(64, '\0'));
  expect_refused(dir / "zero.mha", {"NDims", "'0'", "2 or 3"});
  write_bytes(dir / "huge.mha", meta_header("1e308", "4 4 4") + std::string(64, '\0'));
  expect_refused(dir / "huge.mha", {"NDims", "'1e308'"});
  write_bytes(dir / "five.mha", meta_header("5", "4 4 4 1 1") + std::string(64, '\0'));
  expect_refused(dir / "five.mha", {"NDims", "'5'"});
  // 4D with a last axis of length 2: two volumes.
  write_bytes(dir / "two.mha", meta_header("4", "4 4 4 2") + std::string(128, '\0'));
  expect_refused(dir / "two.mha", {"NDims", "4 axes, sizes 4 4 4 2"});
  // Label maps (a project's blobs) pass the same check.
  auto labels = read_labels(dir / "zero.mha");
  ASSERT_FALSE(labels);
  EXPECT_NE(labels.error().message().find("'NDims' is '0'"), std::string::npos);
  write_bytes(dir / "none.mha",
              "ObjectType = Image\nDimSize = 4 4 4\nElementType = MET_UCHAR\n"
              "ElementDataFile = LOCAL\n");
  expect_refused(dir / "none.mha", {"no 'NDims' field"});
  write_bytes(dir / "endless.mha", "ObjectType = Image\nNDims = 3\n" + std::string(4096, 'x'));
  expect_refused(dir / "endless.mha", {"ElementDataFile"});
}

TEST(HeaderCheck, MetaImageSizesTypeChannelsAndSpacing) {
  TempDir dir("header");
  const std::string data(64, '\0');
  const std::map<std::string, std::pair<std::string, std::string>> cases = {
      {"few.mha", {meta_header("3", "4 4") + data, "DimSize"}},
      {"neg.mha", {meta_header("3", "4 -4 4") + data, "'4 -4 4'"}},
      {"zero.mha", {meta_header("3", "4 0 4") + data, "DimSize"}},
      {"wrap.mha", {meta_header("3", "4294967297 4 4") + data, "4294967297"}},
      {"float.mha", {meta_header("3", "4 4 4.5") + data, "DimSize"}},
      {"chan.mha",
       {meta_header("3", "4 4 4", "ElementNumberOfChannels = 0\n") + data,
        "ElementNumberOfChannels"}},
      {"spacing.mha",
       {meta_header("3", "4 4 4", "ElementSpacing = 1 0 1\n") + data, "ElementSpacing"}},
      {"nan.mha",
       {meta_header("3", "4 4 4", "ElementSpacing = 1 nan 1\n") + data, "ElementSpacing"}},
      {"type.mha",
       {"NDims = 3\nDimSize = 4 4 4\nElementType = MET_BANANA\n"
        "ElementDataFile = LOCAL\n" +
            data,
        "MET_BANANA"}},
  };
  for (const auto& [name, c] : cases) {
    write_bytes(dir / name, c.first);
    expect_refused(dir / name, {c.second});
  }
}

TEST(HeaderCheck, MetaImageRawDataMustBeAsLongAsDeclared) {
  TempDir dir("header");
  // Local data: 4x4x4 uint8 needs 64 bytes after the header.
  write_bytes(dir / "short.mha", meta_header("3", "4 4 4") + std::string(63, '\0'));
  expect_refused(dir / "short.mha", {"64 bytes", "holds 63", "truncated"});
  // Detached data, declaring about 20 GB with a tiny data file.
  write_bytes(dir / "big.mhd",
              "NDims = 3\nDimSize = 2048 2048 4800\nElementType = MET_UCHAR\n"
              "BinaryData = True\nElementDataFile = big.raw\n");
  write_bytes(dir / "big.raw", std::string(100, '\0'));
  expect_refused(dir / "big.mhd", {"20132659200 bytes", "big.raw holds 100"});
  // A good local file passes the check and reads.
  write_bytes(dir / "good.mha", meta_header("3", "4 4 4") + std::string(64, '\x07'));
  auto good = read_volume(dir / "good.mha");
  ASSERT_TRUE(good) << good.error().message();
  EXPECT_EQ(good->values.at(5), 7.0f);
}

// MetaIO reads an ElementDataFile with a '%' and more than one word as a slice file pattern and
// divides by its step: without one it died of a division by zero (a volume_read fuzz finding,
// corpus/volume_read/finding-meta-pattern-without-step.mha).
TEST(HeaderCheck, MetaImageSliceFilePatternsNeedAStep) {
  TempDir dir("header");
  const auto header = [](const std::string& file) {
    return "ObjectType = Image\nNDims = 3\nBinaryData = True\nDimSize = 3 2 2\n"
           "ElementType = MET_UCHAR\nElementDataFile = " + file + "\n";
  };
  write_bytes(dir / "s1.raw", "abcdef");
  write_bytes(dir / "s2.raw", "ghijkl");
  for (const std::string bad : {"s%d.raw 1 2", "s%d.raw 1 2 0", "s%d.raw 2 1 1", "s%d.raw 1 x 1",
                                "s%d.raw 1 2 1 9", "LOCAL CompressedData =% True"}) {
    write_bytes(dir / "pattern.mha", header(bad));
    expect_refused(dir / "pattern.mha", {"ElementDataFile", "MIN MAX STEP"});
  }
  // MetaIO reads keys as C strings: "ElementDataFile\0..." is ElementDataFile to it (the second
  // finding, corpus/volume_read/finding-meta-nul-in-key.mha). A NUL in a header is refused.
  write_bytes(dir / "nul.mha", "ObjectType = Image\nNDims = 3\nDimSize = 3 2 2\n"
                               "ElementType = MET_UCHAR\nElementDataFile" + std::string(3, '\0') +
                               " = s%d.raw 1 2\nElementDataFile = LOCAL\n" + std::string(12, 'a'));
  expect_refused(dir / "nul.mha", {"holds a NUL byte (byte 84)"});
  write_bytes(dir / "nul.nrrd", "NRRD0004\ntype: uchar\ndimension: 3\nsizes: 3 2 2" +
                                    std::string(1, '\0') + "\nencoding: raw\n\n" + std::string(12, 'a'));
  expect_refused(dir / "nul.nrrd", {"holds a NUL byte"});
  write_bytes(dir / "good.mhd", header("s%d.raw 1 2 1"));
  auto good = read_volume(dir / "good.mhd");
  ASSERT_TRUE(good) << good.error().message();
  EXPECT_EQ(good->values.at(6), static_cast<float>('g'));
}

TEST(HeaderCheck, NrrdDimensionSizesAndType) {
  TempDir dir("header");
  const std::map<std::string, std::pair<std::string, std::string>> cases = {
      {"zero.nrrd",
       {nrrd_header("type: uint8\ndimension: 0\nsizes: \nencoding: raw\n"), "'dimension' is '0'"}},
      {"huge.nrrd",
       {nrrd_header("type: uint8\ndimension: 1e308\nsizes: 4 4 4\nencoding: raw\n"), "'1e308'"}},
      // The regression: a first size of 2^32 + 1 tried to allocate about 175 TB.
      {"wrap.nrrd",
       {nrrd_header("type: short\ndimension: 3\nsizes: 4294967297 100 200\nencoding: raw\n"),
        "4294967297"}},
      {"fewer.nrrd",
       {nrrd_header("type: uint8\ndimension: 3\nsizes: 4 4\nencoding: raw\n"), "'sizes'"}},
      {"type.nrrd",
       {nrrd_header("type: block\ndimension: 3\nsizes: 4 4 4\nencoding: raw\n"),
        "'type' is 'block'"}},
      {"enc.nrrd",
       {nrrd_header("type: uint8\ndimension: 3\nsizes: 4 4 4\nencoding: zip\n"),
        "'encoding' is 'zip'"}},
      {"spacing.nrrd",
       {nrrd_header("type: uint8\ndimension: 3\nsizes: 4 4 4\nspacings: 1 -1 1\nencoding: raw\n"),
        "'spacings'"}},
      {"dirs.nrrd",
       {nrrd_header("type: uint8\ndimension: 3\nsizes: 4 4 4\nspace: left-posterior-superior\n"
                    "space directions: (1,0,0) (0,0,0) (0,0,1)\nencoding: raw\n"),
        "'space directions'"}},
      {"magic.nrrd", {"NRRB0004\ntype: uint8\n", "NRRD000"}},
  };
  for (const auto& [name, c] : cases) {
    write_bytes(dir / name, c.first + std::string(64, '\0'));
    expect_refused(dir / name, {c.second});
  }
}

// Fuzz findings (tests/fuzz/volume_read_fuzz.cpp): NrrdIO overran a buffer ("buffer overflow
// detected") on a megabyte-long line that was no field; such lines are refused first.
TEST(HeaderCheck, NrrdLinesThatAreNoFieldsOrTooLongAreRefused) {
  TempDir dir("header");
  const std::string sizes = "type: uchar\ndimension: 3\nsizes: 3 2 2\n";
  const fs::path garbage = dir / "garbage.nrrd";
  write_bytes(garbage, nrrd_header(sizes + "space direc{\"a\":{\"a\":1}}\nencoding: raw\n") +
                           std::string(12, '\0'));
  expect_refused(garbage, {"'header line'", "field: value"});
  const fs::path long_line = dir / "long.nrrd";
  write_bytes(long_line, nrrd_header(sizes + "content: " + std::string(5000, 'x') +
                                     "\nencoding: raw\n") + std::string(12, '\0'));
  expect_refused(long_line, {"at most 4096 bytes"});
}

// A fuzz finding (docs/testing.md): NrrdIO reads ASCII voxel tokens into a fixed buffer with an
// unbounded fscanf, so a long token overran its stack (segfault). The header check refuses it
// first; ASCII data of ordinary numbers still reads.
TEST(HeaderCheck, NrrdAsciiDataWithAnOverlongTokenIsRefused) {
  TempDir dir("header");
  const std::string head = "type: short\ndimension: 3\nsizes: 3 2 2\nspacings: 1 1 1\n";
  write_bytes(dir / "long-token.nrrd", nrrd_header(head + "encoding: ascii\n") +
                                           "-6 -5 -4 -3 -2 -1 0 " + std::string(5000, '7') +
                                           " 2 3 4 5\n");
  expect_refused(dir / "long-token.nrrd", {"ASCII data", "token of more than 256", "byte"});
  write_bytes(dir / "detached.nhdr", "NRRD0004\n" + head + "encoding: txt\ndata file: d.txt\n");
  write_bytes(dir / "d.txt", "1 2 3 " + std::string(300, '9') + "\n");
  expect_refused(dir / "detached.nhdr", {"d.txt", "token of more than 256"});
  write_bytes(dir / "fine.nrrd",
              nrrd_header(head + "encoding: ascii\n") + "-6 -5 -4\n-3 -2 -1\n0 1 2\n3 4 5\n");
  auto fine = read_volume(dir / "fine.nrrd");
  ASSERT_TRUE(fine) << fine.error().message();
  EXPECT_EQ(fine->values.size(), 12u);
  EXPECT_FLOAT_EQ(fine->values[0], -6.0f);
  EXPECT_FLOAT_EQ(fine->values[11], 5.0f);
}

TEST(HeaderCheck, NrrdRawDataMustBeAsLongAsDeclared) {
  TempDir dir("header");
  // About 20 GB declared, a tiny file: refused by its size, before any allocation.
  write_bytes(dir / "big.nrrd",
              nrrd_header("type: float\ndimension: 3\nsizes: 2048 2048 1200\nencoding: raw\n") +
                  std::string(1000, '\0'));
  expect_refused(dir / "big.nrrd", {"20132659200 bytes", "holds 1000"});
  // A detached header names a short data file.
  write_bytes(dir / "d.nhdr",
              "NRRD0004\ntype: uint16\ndimension: 3\nsizes: 4 4 4\nencoding: raw\n"
              "data file: d.raw\n");
  write_bytes(dir / "d.raw", std::string(100, '\0'));
  expect_refused(dir / "d.nhdr", {"128 bytes", "d.raw holds 100"});
  // A short raw file, written by Boodle and cut.
  Volume v;
  v.geometry.size = {12, 10, 8};
  v.values.assign(960, 3.0f);
  WriteOptions w;
  w.compress = false;
  w.pixel_type = PixelType::kUInt16;
  ASSERT_TRUE(write_volume(v, dir / "cut.nrrd", w));
  fs::resize_file(dir / "cut.nrrd", fs::file_size(dir / "cut.nrrd") - 10);
  expect_refused(dir / "cut.nrrd", {"1920 bytes", "truncated"});
  // The same file whole reads, as does a vector image's component axis reach the reader's
  // own "one grey value per voxel" refusal (the header check lets components through).
  ASSERT_TRUE(write_volume(v, dir / "whole.nrrd", w));
  EXPECT_TRUE(read_volume(dir / "whole.nrrd"));
  write_bytes(dir / "rgb.nrrd",
              nrrd_header("type: uint8\ndimension: 4\nsizes: 3 4 4 4\nkinds: RGB-color domain "
                          "domain domain\nencoding: raw\n") +
                  std::string(192, '\0'));
  expect_refused(dir / "rgb.nrrd", {"3 components"});
}

TEST(HeaderCheck, MemoryBudgetRefusesWithTheSizeInGb) {
  TempDir dir("header");
  // gzip data cannot be counted against the file size; the budget still holds it back.
  write_bytes(dir / "big.nrrd",
              nrrd_header("type: float\ndimension: 3\nsizes: 2048 2048 1200\nencoding: gzip\n") +
                  std::string(1000, '\0'));
  ReadOptions eight_gb;
  eight_gb.memory_budget_bytes = 8'000'000'000;
  // 2048·2048·1200 voxels × (4 bytes + 16 working) = 100.7 GB.
  expect_refused(dir / "big.nrrd", {"100.7 GB", "budget of 8.0 GB"}, eight_gb);
  // A real file over a tiny budget, then read under the default one.
  const auto mha = real_data("metaimage/CT_3D_lung_fixed_mask.mha");
  ReadOptions tiny;
  tiny.memory_budget_bytes = 1'000'000;
  auto refused = read_volume(mha, tiny);
  ASSERT_FALSE(refused);
  EXPECT_EQ(refused.error().code, ErrorCode::kUnsupported);
  EXPECT_NE(refused.error().message().find("0.0 GB"), std::string::npos);
  EXPECT_TRUE(read_volume(mha));
  EXPECT_GT(default_memory_budget_bytes(), 100'000'000u);
  EXPECT_FALSE(memory_budget_from_gb(0.0));
  EXPECT_FALSE(memory_budget_from_gb(-3.0));
  EXPECT_FALSE(memory_budget_from_gb(std::nan("")));
  EXPECT_EQ(memory_budget_from_gb(48.0).value(), 48'000'000'000u);
}

TEST(HeaderCheck, RealFilesStillPass) {
  for (const char* name : {"metaimage/CT_3D_lung_fixed_mask.mha", "metaimage/frogtissue.mhd"}) {
    auto facts = detail::check_meta_header(real_data(name));
    ASSERT_TRUE(facts) << facts.error().message();
    EXPECT_EQ(facts->bytes_per_component, 1u) << name;
  }
  auto frog = detail::check_meta_header(real_data("metaimage/frogtissue.mhd"));
  EXPECT_EQ(frog->size, (std::array<std::uint64_t, 3>{500, 470, 136}));
}

/// A 12x10x8 int16 NIfTI-1 written by Boodle, with `patch` bytes written at `offset`.
template <class T>
fs::path patched_nifti(const TempDir& dir, const std::string& name, std::streamoff offset,
                       T patch) {
  Volume v;
  v.geometry.size = {12, 10, 8};
  v.values.assign(960, 1.0f);
  WriteOptions w;
  w.pixel_type = PixelType::kInt16;
  EXPECT_TRUE(write_volume(v, dir / name, w));
  std::fstream f(dir / name, std::ios::in | std::ios::out | std::ios::binary);
  f.seekp(offset);
  f.write(reinterpret_cast<const char*>(&patch), sizeof patch);
  return dir / name;
}

TEST(HeaderCheck, NiftiHeaderFields) {
  TempDir dir("header");
  // NIfTI-1 offsets: dim[] int16 at 40, datatype int16 at 70, bitpix at 72, pixdim float at 76,
  // vox_offset float at 108.
  expect_refused(patched_nifti(dir, "d0.nii", 40, std::int16_t{0}), {"'dim[0]' is '0'"});
  expect_refused(patched_nifti(dir, "d9.nii", 40, std::int16_t{9}), {"'dim[0]' is '9'"});
  expect_refused(patched_nifti(dir, "neg.nii", 44, std::int16_t{-5}), {"'dim[2]' is '-5'"});
  expect_refused(patched_nifti(dir, "type.nii", 70, std::int16_t{32}), {"'datatype'"});
  expect_refused(patched_nifti(dir, "bitpix.nii", 72, std::int16_t{64}), {"bitpix 64"});
  expect_refused(patched_nifti(dir, "pix.nii", 84, std::numeric_limits<float>::quiet_NaN()),
                 {"'pixdim[2]'", "spacing"});
  expect_refused(patched_nifti(dir, "off.nii", 108, 1e20f), {"'vox_offset'"});
  // The orientation ITK builds its direction from (Boodle writes qform_code = sform_code = 1
  // and a diagonal affine): a NaN in the sform (a fuzz finding: ITK's matrix code aborted), a
  // singular sform, a quaternion that is no rotation.
  expect_refused(patched_nifti(dir, "nan-sform.nii", 320, std::numeric_limits<float>::quiet_NaN()),
                 {"'srow_z'", "finite"});
  expect_refused(patched_nifti(dir, "flat-sform.nii", 320, 0.0f), {"determinant 0", "invertible"});
  expect_refused(patched_nifti(dir, "quatern.nii", 256, 2.0f), {"'quatern_b/c/d'", "unit"});
  expect_refused(patched_nifti(dir, "qoffset.nii", 268, std::numeric_limits<float>::infinity()),
                 {"'qoffset_x'"});
  // A cut file: 960 int16 voxels declared after vox_offset.
  const auto cut = patched_nifti(dir, "cut.nii", 40, std::int16_t{3});
  fs::resize_file(cut, fs::file_size(cut) - 100);
  expect_refused(cut, {"1920 bytes", "truncated"});
  // Whole files read, uncompressed and gzip (whose header is read through zlib).
  EXPECT_TRUE(read_volume(patched_nifti(dir, "good.nii", 40, std::int16_t{3})));
  Volume v;
  v.geometry.size = {12, 10, 8};
  v.values.assign(960, 1.0f);
  ASSERT_TRUE(write_volume(v, dir / "good.nii.gz"));
  EXPECT_TRUE(read_volume(dir / "good.nii.gz"));
  ReadOptions tiny;
  tiny.memory_budget_bytes = 1000;
  expect_refused(dir / "good.nii.gz", {"budget of 0.0 GB"}, tiny);
}

TEST(HeaderCheck, TiffAndDicomAreHeldToTheBudget) {
  ReadOptions tiny;
  tiny.memory_budget_bytes = 10'000;
  // 30 pages of 32x32 uint8: 30720 voxels x 17 bytes.
  const auto tiff = real_data("tiff/_blobs_3d_fiji_skeleton.tif");
  expect_refused(tiff, {"32x32x30 voxels of 1 bytes", "budget of 0.0 GB"}, tiny);
  EXPECT_TRUE(read_volume(tiff));
  // 6 slices of 512x512, 16 bits allocated.
  auto dicom = read_volume(real_data("dicom-ct-philips"), tiny);
  ASSERT_FALSE(dicom);
  EXPECT_NE(dicom.error().message().find("512x512x6 voxels of 2 bytes"), std::string::npos)
      << dicom.error().message();
  EXPECT_TRUE(read_volume(real_data("dicom-ct-philips")));
}

/// The byte offset of the first `tag` (4 bytes, little endian group then element) in `file`.
std::size_t find_tag(const fs::path& file, const std::string& tag) {
  std::ifstream in(file, std::ios::binary);
  std::ostringstream bytes;
  bytes << in.rdbuf();
  const std::size_t at = bytes.str().find(tag);
  EXPECT_NE(at, std::string::npos);
  return at;
}

// A fuzz finding (docs/testing.md): GDCM allocates and zeroes whatever length an element
// declares (up to 4 GB) while ITK lists the series, so a damaged slice took minutes. Boodle
// walks every DICOM file's elements first and refuses the folder, naming the file, the byte and
// the element.
TEST(HeaderCheck, DicomElementsThatDoNotFitTheFileAreRefused) {
  TempDir dir("header");
  Volume v;
  v.geometry.size = {12, 10, 4};
  v.values.assign(480, 100.0f);
  WriteOptions w;
  w.format = Format::kDicom;
  ASSERT_TRUE(write_volume(v, dir / "huge", w));
  ASSERT_TRUE(write_volume(v, dir / "cut", w));
  ASSERT_TRUE(write_volume(v, dir / "fine", w));
  // Boodle's slices are implicit VR little endian: the pixel data's tag, then its 4-byte length.
  const std::string pixel_data("\xE0\x7F\x10\x00", 4);
  // The pixel data of one slice declares 3 GB.
  const fs::path slice = fs::directory_iterator(dir / "huge")->path();
  {
    std::fstream f(slice, std::ios::in | std::ios::out | std::ios::binary);
    f.seekp(static_cast<std::streamoff>(find_tag(slice, pixel_data) + 4));
    const std::uint32_t huge = 0xC0000000u;
    f.write(reinterpret_cast<const char*>(&huge), 4);
  }
  expect_refused(dir / "huge", {slice.filename().string(), "element (7FE0,0010) of 3221225472 bytes"});
  // A slice cut short inside its pixel data.
  const fs::path cut = fs::directory_iterator(dir / "cut")->path();
  fs::resize_file(cut, fs::file_size(cut) - 50);
  expect_refused(dir / "cut", {cut.filename().string(), "(7FE0,0010)", "bytes remain"});
  // An untouched series and the real Philips CT series (with sequences) pass the walk.
  EXPECT_TRUE(boodle::volume::detail::check_dicom_elements(fs::directory_iterator(dir / "fine")->path()));
  EXPECT_TRUE(read_volume(dir / "fine"));
  const fs::path philips = real_data("dicom-ct-philips");
  if (fs::exists(philips))
    for (const auto& e : fs::directory_iterator(philips)) {
      auto r = boodle::volume::detail::check_dicom_elements(e.path());
      EXPECT_TRUE(r) << r.error().message();
    }
  // The fuzzer's input itself.
  const fs::path finding = fs::path(BOODLE_SOURCE_DIR) /
                           "tests/fuzz/corpus/volume_read/finding-dicom-element-length.dcm";
  fs::create_directories(dir / "finding");
  fs::copy_file(finding, dir / "finding" / "slice.dcm");
  expect_refused(dir / "finding", {"slice.dcm", "(4601,C902)", "bytes remain"});
  // A slice that ends after its first File Meta elements, whose group length (0002,0000)
  // declares 258 bytes: GDCM asserted (aborted) reading past the end (the second finding,
  // corpus/volume_read/finding-dicom-meta-group-length.dcm, cut where its slice ends).
  std::string meta(128, '\0');
  meta += "DICM";
  meta += std::string("\x02\x00\x00\x00UL\x04\x00\x02\x01\x00\x00", 12);
  meta += std::string("\x02\x00\x01\x00OB\x00\x00\x02\x00\x00\x00\x00\x01", 14);
  meta += std::string("\x02\x00\x02\x00UI\x1a\x00", 8) + "1.2.840.10008.5.1.4.1.1.2" + '\0';
  fs::create_directories(dir / "meta");
  write_bytes(dir / "meta" / "slice.dcm", meta);
  expect_refused(dir / "meta", {"slice.dcm", "File Meta group (0002,0000) of 258 bytes"});
}

/// Every file under `dir` with its bytes: a project's whole state on disk.
std::map<std::string, std::string> snapshot(const fs::path& dir) {
  std::map<std::string, std::string> files;
  if (!fs::exists(dir)) return files;
  for (const auto& e : fs::recursive_directory_iterator(dir)) {
    if (!e.is_regular_file()) continue;
    std::ifstream in(e.path(), std::ios::binary);
    std::ostringstream bytes;
    bytes << in.rdbuf();
    files[fs::relative(e.path(), dir).string()] = bytes.str();
  }
  return files;
}

TEST(HeaderCheck, ImportOfAHostileHeaderLeavesTheProjectUnchanged) {
  TempDir dir("header");
  phantom::PhantomOptions o;
  o.size = 48;
  o.stages = 1;
  o.format = Format::kNrrd;
  auto m = phantom::write_phantom(dir / "phantom", o);
  ASSERT_TRUE(m) << m.error().message();
  scans::ImportRequest r;
  r.source = dir / "phantom" / m->stages[0].path;
  r.project = dir / "project";
  r.series = "ph";
  r.params.downsample = 1.2;
  r.params.threads = 1;
  r.params.segment.tissue_classes = 2;
  ASSERT_TRUE(app::import_scan(r)) << "the phantom imports";
  const auto before = snapshot(r.project);
  write_bytes(dir / "zero.mha", meta_header("0", "4 4 4") + std::string(64, '\0'));
  write_bytes(dir / "huge.mha", meta_header("1e308", "4 4 4") + std::string(64, '\0'));
  write_bytes(dir / "wrap.nrrd",
              nrrd_header("type: short\ndimension: 3\nsizes: 4294967297 10 10\nencoding: raw\n"));
  write_bytes(dir / "big.nrrd",
              nrrd_header("type: float\ndimension: 3\nsizes: 2048 2048 1200\nencoding: raw\n"));
  for (const char* name : {"zero.mha", "huge.mha", "wrap.nrrd", "big.nrrd"}) {
    r.source = dir / name;
    r.index = 1;
    auto refused = app::import_scan(r);
    ASSERT_FALSE(refused) << name;
    EXPECT_NE(refused.error().message().find(name), std::string::npos) << refused.error().message();
    EXPECT_EQ(snapshot(r.project), before) << name;
    r.project = dir / "fresh";
    EXPECT_FALSE(app::import_scan(r));
    EXPECT_FALSE(fs::exists(dir / "fresh")) << name;
    r.project = dir / "project";
  }
}

}  // namespace
}  // namespace boodle::volume
