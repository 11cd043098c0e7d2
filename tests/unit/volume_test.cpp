#include <gtest/gtest.h>
#include <tiffio.h>

#include <Eigen/Geometry>

#include <cmath>
#include <fstream>

#include "boodle/volume/io.hpp"
#include "test_util.hpp"

namespace boodle::volume {
namespace {

using boodle::testing::real_data;
using boodle::testing::TempDir;

Volume sample_volume(const Eigen::Matrix3d& direction) {
  Volume v;
  v.geometry.size = {12, 10, 8};
  v.geometry.spacing_um = {4.0, 5.0, 6.5};
  v.geometry.origin_um = {-1200.5, 340.25, 987.0};
  v.geometry.direction = direction;
  v.source_pixel_type = PixelType::kUInt16;
  v.values.resize(static_cast<std::size_t>(v.geometry.voxel_count()));
  for (std::size_t i = 0; i < v.values.size(); ++i) {
    v.values[i] = static_cast<float>((i * 37) % 3001);
  }
  return v;
}

Eigen::Matrix3d oblique() {
  // A rotation about an oblique axis, with a flipped first axis (negative space direction).
  Eigen::Matrix3d r = Eigen::AngleAxisd(0.4, Eigen::Vector3d(1, 2, 3).normalized()).matrix();
  r.col(0) = -r.col(0);
  return r;
}

void expect_same_geometry(const Geometry& a, const Geometry& b, double tol_um) {
  EXPECT_EQ(a.size, b.size);
  EXPECT_LT((a.spacing_um - b.spacing_um).cwiseAbs().maxCoeff(), tol_um);
  EXPECT_LT((a.origin_um - b.origin_um).cwiseAbs().maxCoeff(), tol_um);
  EXPECT_LT((a.direction - b.direction).cwiseAbs().maxCoeff(), 1e-5);
}

void expect_same_values(const Volume& a, const Volume& b) {
  ASSERT_EQ(a.values.size(), b.values.size());
  for (std::size_t i = 0; i < a.values.size(); ++i) {
    ASSERT_FLOAT_EQ(a.values[i], b.values[i]) << "voxel " << i;
  }
}

class RoundTrip : public ::testing::TestWithParam<const char*> {};

TEST_P(RoundTrip, KeepsGeometryAndValues) {
  TempDir dir("volume");
  const Volume v = sample_volume(oblique());
  const auto path = dir / (std::string("v") + GetParam());
  WriteOptions options;
  options.pixel_type = PixelType::kUInt16;
  ASSERT_TRUE(write_volume(v, path, options));
  auto back = read_volume(path);
  ASSERT_TRUE(back) << back.error().message();
  expect_same_geometry(v.geometry, back->geometry, 2e-3);
  expect_same_values(v, *back);
  EXPECT_EQ(back->source_pixel_type, PixelType::kUInt16);
}

INSTANTIATE_TEST_SUITE_P(Formats, RoundTrip,
                         ::testing::Values(".nrrd", ".nhdr", ".nii.gz", ".nii", ".mha", ".mhd"));

TEST(RoundTrip, DetachedHeadersNameTheirDataFiles) {
  TempDir dir("volume");
  const Volume v = sample_volume(Eigen::Matrix3d::Identity());
  for (const char* name : {"d.nhdr", "d.mhd"}) {
    ASSERT_TRUE(write_volume(v, dir / name));
    auto info = inspect_source(dir / name);
    ASSERT_TRUE(info) << info.error().message();
    ASSERT_EQ(info->files.size(), 2u) << name << ": header and data both feed the content hash";
    EXPECT_TRUE(std::filesystem::exists(info->files[1])) << info->files[1];
  }
}

TEST(RoundTrip, DicomSeriesKeepsSliceGeometry) {
  TempDir dir("volume");
  Eigen::Matrix3d d = Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitZ()).matrix();
  const Volume v = sample_volume(d);
  WriteOptions options;
  options.format = Format::kDicom;
  ASSERT_TRUE(write_volume(v, dir / "series", options));
  auto info = inspect_source(dir / "series");
  ASSERT_TRUE(info) << info.error().message();
  EXPECT_EQ(info->format, Format::kDicom);
  EXPECT_EQ(info->files.size(), 8u);
  auto back = read_volume(dir / "series");
  ASSERT_TRUE(back) << back.error().message();
  expect_same_geometry(v.geometry, back->geometry, 1e-3);
  expect_same_values(v, *back);
}

TEST(RoundTrip, TiffStackKeepsSpacingThroughImageJDescription) {
  TempDir dir("volume");
  const Volume v = sample_volume(Eigen::Matrix3d::Identity());
  WriteOptions options;
  options.pixel_type = PixelType::kUInt16;
  ASSERT_TRUE(write_volume(v, dir / "stack.tif", options));
  auto back = read_volume(dir / "stack.tif");
  ASSERT_TRUE(back) << back.error().message();
  EXPECT_EQ(back->geometry.size, v.geometry.size);
  EXPECT_NEAR(back->geometry.spacing_um[0], 4.0, 1e-4);
  EXPECT_NEAR(back->geometry.spacing_um[1], 5.0, 1e-4);
  EXPECT_NEAR(back->geometry.spacing_um[2], 6.5, 1e-4);
  expect_same_values(v, *back);
}

TEST(RoundTrip, FolderOfNumberedTiffSlicesSortsNaturally) {
  TempDir dir("volume");
  Volume v = sample_volume(Eigen::Matrix3d::Identity());
  const auto folder = dir / "slices";
  std::filesystem::create_directories(folder);
  for (int k = 0; k < 8; ++k) {
    Volume slice;
    slice.geometry = v.geometry;
    slice.geometry.size[2] = 1;
    const auto n = static_cast<std::size_t>(v.geometry.size[0] * v.geometry.size[1]);
    slice.values.assign(v.values.begin() + static_cast<std::ptrdiff_t>(n * k),
                        v.values.begin() + static_cast<std::ptrdiff_t>(n * (k + 1)));
    WriteOptions options;
    options.pixel_type = PixelType::kUInt16;
    ASSERT_TRUE(write_volume(slice, folder / ("img" + std::to_string(k * 5) + ".tif"), options));
  }
  ReadOptions ro;
  ro.spacing_um = Eigen::Vector3d(4.0, 5.0, 6.5);
  auto back = read_volume(folder, ro);
  ASSERT_TRUE(back) << back.error().message();
  EXPECT_EQ(back->geometry.size, v.geometry.size);
  expect_same_values(v, *back);  // img5 after img0, img10 after img5: natural order
}

TEST(RoundTrip, NiftiIntensityScalingIsApplied) {
  TempDir dir("volume");
  const Volume v = sample_volume(Eigen::Matrix3d::Identity());
  WriteOptions options;
  options.pixel_type = PixelType::kInt16;
  ASSERT_TRUE(write_volume(v, dir / "s.nii", options));
  {
    // scl_slope and scl_inter are float32 at bytes 112 and 116 of the NIfTI-1 header.
    std::fstream f(dir / "s.nii", std::ios::in | std::ios::out | std::ios::binary);
    const float slope = 0.5f, inter = -1024.0f;
    f.seekp(112);
    f.write(reinterpret_cast<const char*>(&slope), 4);
    f.write(reinterpret_cast<const char*>(&inter), 4);
  }
  auto back = read_volume(dir / "s.nii");
  ASSERT_TRUE(back) << back.error().message();
  for (std::size_t i = 0; i < v.values.size(); i += 97) {
    ASSERT_FLOAT_EQ(back->values[i], v.values[i] * 0.5f - 1024.0f) << i;
  }
  // ITK reports the rescaled type (float32), not the stored int16.
  EXPECT_EQ(back->source_pixel_type, PixelType::kFloat32);
}

// --- real files (../shared/data/real, see its README) --------------------------------------------

TEST(RealData, PhilipsCtDicomSeriesWithoutExtensions) {
  auto v = read_volume(real_data("dicom-ct-philips"));
  ASSERT_TRUE(v) << v.error().message();
  EXPECT_EQ(v->geometry.size, (std::array<std::int64_t, 3>{512, 512, 6}));
  EXPECT_NEAR(v->geometry.spacing_um[0], 451.171875, 1e-3);
  EXPECT_NEAR(v->geometry.spacing_um[1], 451.171875, 1e-3);
  EXPECT_NEAR(v->geometry.spacing_um[2], 5000.0, 1e-2);
  EXPECT_NEAR(v->geometry.origin_um[2], 696210.0, 10.0);  // sorted along the slice normal
  // RescaleIntercept applied: Hounsfield units. The README's range is that of the first slice
  // (I10, the lowest z); slice I20 reaches 777.
  const auto first = v->values.begin() + 512 * 512;
  EXPECT_FLOAT_EQ(*std::min_element(v->values.begin(), first), -1024.0f);
  EXPECT_FLOAT_EQ(*std::max_element(v->values.begin(), first), 770.0f);
  EXPECT_FLOAT_EQ(*std::max_element(v->values.begin(), v->values.end()), 777.0f);
  // A single slice file stands for its series.
  auto one = read_volume(real_data("dicom-ct-philips/I30"));
  ASSERT_TRUE(one) << one.error().message();
  EXPECT_EQ(one->geometry.size[2], 6);
}

TEST(RealData, CompressedSingleFileMetaImage) {
  auto v = read_volume(real_data("metaimage/CT_3D_lung_fixed_mask.mha"));
  ASSERT_TRUE(v) << v.error().message();
  EXPECT_EQ(v->geometry.size, (std::array<std::int64_t, 3>{115, 157, 129}));
  EXPECT_NEAR(v->geometry.spacing_um[0], 1366.0, 1.0);
  EXPECT_NEAR(v->geometry.spacing_um[2], 2500.0, 1e-3);
  EXPECT_NEAR(v->geometry.origin_um[0], -153827.0, 1.0);
  EXPECT_NEAR(v->geometry.origin_um[1], -150352.0, 1.0);
  EXPECT_NEAR(v->geometry.origin_um[2], -1434500.0, 1.0);
  EXPECT_EQ(v->source_pixel_type, PixelType::kUInt8);
}

TEST(RealData, DetachedHeaderMetaImageWithZraw) {
  auto info = inspect_source(real_data("metaimage/frogtissue.mhd"));
  ASSERT_TRUE(info) << info.error().message();
  ASSERT_EQ(info->files.size(), 2u);  // header and data file both feed the content hash
  EXPECT_EQ(info->files[1].filename(), "frogtissue.zraw");
  auto v = read_volume(real_data("metaimage/frogtissue.mhd"));
  ASSERT_TRUE(v) << v.error().message();
  EXPECT_EQ(v->geometry.size, (std::array<std::int64_t, 3>{500, 470, 136}));
  EXPECT_NEAR(v->geometry.spacing_um[2], 1500.0, 1e-3);
  EXPECT_FLOAT_EQ(*std::max_element(v->values.begin(), v->values.end()), 29.0f);
}

TEST(RealData, ImageJTiffStack) {
  auto v = read_volume(real_data("tiff/_blobs_3d_fiji_skeleton.tif"));
  ASSERT_TRUE(v) << v.error().message();
  EXPECT_EQ(v->geometry.size, (std::array<std::int64_t, 3>{32, 32, 30}));
  EXPECT_EQ(v->source_pixel_type, PixelType::kUInt8);
}

// --- bad input ---------------------------------------------------------------------------------

void expect_error(const Expected<Volume>& r, ErrorCode code, const std::string& fragment,
                  const std::filesystem::path& path) {
  ASSERT_FALSE(r) << "expected an error mentioning '" << fragment << "'";
  EXPECT_EQ(r.error().code, code) << r.error().message();
  EXPECT_NE(r.error().message().find(fragment), std::string::npos) << r.error().message();
  EXPECT_NE(r.error().message().find(path.filename().string()), std::string::npos)
      << r.error().message();
  EXPECT_FALSE(r.error().expected.empty()) << r.error().message();
}

TEST(BadInput, MissingFile) {
  TempDir dir("volume");
  expect_error(read_volume(dir / "nope.nrrd"), ErrorCode::kNotFound, "no such file", "nope.nrrd");
}

TEST(BadInput, UnsupportedFormat) {
  TempDir dir("volume");
  std::ofstream(dir / "notes.txt") << "these are not voxels\n";
  expect_error(read_volume(dir / "notes.txt"), ErrorCode::kUnsupported, "unrecognised",
               "notes.txt");
}

TEST(BadInput, CorruptNrrdHeader) {
  TempDir dir("volume");
  std::ofstream(dir / "bad.nrrd") << "NRRD0004\ntype: banana\ndimension: 3\n\n";
  auto r = read_volume(dir / "bad.nrrd");
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().code, ErrorCode::kFormat) << r.error().message();
  EXPECT_NE(r.error().message().find("bad.nrrd"), std::string::npos);
}

TEST(BadInput, TruncatedNrrd) {
  TempDir dir("volume");
  const Volume v = sample_volume(Eigen::Matrix3d::Identity());
  WriteOptions options;
  options.compress = false;
  ASSERT_TRUE(write_volume(v, dir / "t.nrrd", options));
  const auto size = std::filesystem::file_size(dir / "t.nrrd");
  std::filesystem::resize_file(dir / "t.nrrd", size - 1000);
  expect_error(read_volume(dir / "t.nrrd"), ErrorCode::kFormat, "truncated", "t.nrrd");
}

TEST(BadInput, TwoDimensionalImage) {
  TempDir dir("volume");
  {
    std::ofstream f(dir / "flat.nrrd", std::ios::binary);
    f << "NRRD0004\ntype: uint8\ndimension: 2\nsizes: 4 4\nencoding: raw\n\n";
    f << std::string(16, '\x05');
  }
  expect_error(read_volume(dir / "flat.nrrd"), ErrorCode::kUnsupported, "2D image", "flat.nrrd");
}

TEST(BadInput, NiftiWithZeroSpacing) {
  TempDir dir("volume");
  const Volume v = sample_volume(Eigen::Matrix3d::Identity());
  ASSERT_TRUE(write_volume(v, dir / "z.nii"));
  {
    // pixdim[2] (the y spacing) is a float32 at byte 84 of the NIfTI-1 header. Clear qform_code
    // and sform_code (shorts at 252 and 254) so readers take the spacing from pixdim, as for
    // files written by older Analyze-era tools.
    std::fstream f(dir / "z.nii", std::ios::in | std::ios::out | std::ios::binary);
    const float zero = 0.0f;
    const std::int16_t no_transform = 0;
    f.seekp(84);
    f.write(reinterpret_cast<const char*>(&zero), 4);
    f.seekp(252);
    f.write(reinterpret_cast<const char*>(&no_transform), 2);
    f.write(reinterpret_cast<const char*>(&no_transform), 2);
  }
  expect_error(read_volume(dir / "z.nii"), ErrorCode::kFormat, "spacing", "z.nii");
}

TEST(BadInput, DicomFolderWithTwoSeriesNeedsAChoice) {
  TempDir dir("volume");
  const Volume v = sample_volume(Eigen::Matrix3d::Identity());
  WriteOptions options;
  options.format = Format::kDicom;
  ASSERT_TRUE(write_volume(v, dir / "a", options));
  ASSERT_TRUE(write_volume(v, dir / "b", options));
  const auto both = dir / "both";
  std::filesystem::create_directories(both);
  for (const char* s : {"a", "b"}) {
    for (const auto& e : std::filesystem::directory_iterator(dir / s)) {
      std::filesystem::copy_file(e.path(), both / (std::string(s) + e.path().filename().string()));
    }
  }
  auto r = read_volume(both);
  expect_error(r, ErrorCode::kInvalidArgument, "2 DICOM series", "both");
  EXPECT_NE(r.error().message().find("--dicom-series"), std::string::npos);
  auto a = inspect_source(dir / "a");
  ASSERT_TRUE(a);
  ReadOptions pick;
  pick.dicom_series = a->series_uid.substr(0, a->series_uid.find('.', 20));
  pick.dicom_series = a->series_uid;
  auto chosen = read_volume(both, pick);
  ASSERT_TRUE(chosen) << chosen.error().message();
  EXPECT_EQ(chosen->geometry.size[2], 8);
}

TEST(BadInput, GantryTiltIsRefused) {
  TempDir dir("volume");
  Eigen::Matrix3d sheared = Eigen::Matrix3d::Identity();
  sheared.col(2) = Eigen::Vector3d(0.0, 0.25, 1.0).normalized();  // slices slide along y
  const Volume v = sample_volume(sheared);
  WriteOptions options;
  options.format = Format::kDicom;
  ASSERT_TRUE(write_volume(v, dir / "tilted", options));
  expect_error(read_volume(dir / "tilted"), ErrorCode::kUnsupported, "gantry tilt", "tilted");
}

TEST(BadInput, TiffSlicesOfDifferentSizes) {
  TempDir dir("volume");
  const auto folder = dir / "mixed";
  std::filesystem::create_directories(folder);
  for (int k = 0; k < 3; ++k) {
    Volume s;
    s.geometry.size = {k == 2 ? 9 : 8, 8, 1};
    s.values.assign(static_cast<std::size_t>(s.geometry.voxel_count()), 7.0f);
    ASSERT_TRUE(write_volume(s, folder / ("s" + std::to_string(k) + ".tif")));
  }
  expect_error(read_volume(folder), ErrorCode::kFormat, "slice is 9x8", "s2.tif");
}

TEST(BadInput, EmptyFolder) {
  TempDir dir("volume");
  std::filesystem::create_directories(dir / "empty");
  auto r = read_volume(dir / "empty");
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message().find("no DICOM series"), std::string::npos)
      << r.error().message();
}

}  // namespace
}  // namespace boodle::volume
