#include <gtest/gtest.h>
#include <tiffio.h>

#include <Eigen/Geometry>

#include <itkGDCMImageIO.h>
#include <itkMetaDataObject.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <iomanip>
#include <sstream>
#include <string_view>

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

template <class T>
void expect_error(const Expected<T>& r, ErrorCode code, const std::string& fragment,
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

// --- gantry tilt: a tilted series imports, resampled along the slice normal ----------------------

/// Keeps the progress notes (the volume reader's warnings).
class NoteRecorder final : public Progress {
 public:
  void begin(std::string_view) override {}
  void update(double) override {}
  void end(std::string_view) override {}
  void note(std::string_view line) override { notes.emplace_back(line); }
  std::vector<std::string> notes;
};

/// A sphere of CT values (1000 inside, 0 outside, a linear ramp one pixel wide at the surface)
/// as an axial scanner with its gantry tilted by `tilt_deg` samples it: slice k lies k × 600 µm
/// along the normal (+z) and slides along the column direction (+y) by tan(tilt) × its height,
/// as write_volume's gantry_tilt_deg writes it.
struct TiltedSphere {
  Volume scan;  // the acquisition grid, untilted; the voxels are samples at the slid positions
  Eigen::Vector3d centre_um{2000.0, -1500.0, 30000.0};
  double radius_um = 3200.0;
};

TiltedSphere tilted_sphere(double tilt_deg) {
  TiltedSphere s;
  Geometry& g = s.scan.geometry;
  g.size = {40, 40, 16};
  g.spacing_um = {400.0, 400.0, 600.0};
  g.origin_um = s.centre_um - Eigen::Vector3d(7800.0, 7800.0, 4500.0);
  // The slices slide along +y with height; start them lower in y so the sphere stays inside.
  g.origin_um[1] -= std::tan(tilt_deg * M_PI / 180.0) * 4500.0;
  s.scan.source_pixel_type = PixelType::kInt16;
  s.scan.values.resize(static_cast<std::size_t>(g.voxel_count()));
  const double slide = std::tan(tilt_deg * M_PI / 180.0);
  for (std::int64_t k = 0; k < g.size[2]; ++k) {
    for (std::int64_t j = 0; j < g.size[1]; ++j) {
      for (std::int64_t i = 0; i < g.size[0]; ++i) {
        Eigen::Vector3d p = g.index_to_world(Eigen::Vector3d(i, j, k));
        p[1] += slide * (p[2] - g.origin_um[2]);
        const double inside = 0.5 - ((p - s.centre_um).norm() - s.radius_um) / g.spacing_um[0];
        s.scan.at(i, j, k) = static_cast<float>(std::round(1000.0 * std::clamp(inside, 0.0, 1.0)));
      }
    }
  }
  return s;
}

/// Writes `v` as a DICOM series into `folder`, as a gantry tilted by `tilt_deg` would.
std::filesystem::path write_dicom(const Volume& v, const std::filesystem::path& folder,
                                  double tilt_deg = 0.0) {
  WriteOptions options;
  options.format = Format::kDicom;
  options.gantry_tilt_deg = tilt_deg;
  EXPECT_TRUE(write_volume(v, folder, options));
  return folder;
}

/// The voxels above 500 as a sphere: centre (their mean) and radius (from their volume).
struct SphereFit {
  Eigen::Vector3d centre_um = Eigen::Vector3d::Zero();
  double radius_um = 0.0;
};

SphereFit fit_sphere(const Volume& v) {
  SphereFit fit;
  std::int64_t count = 0;
  const Geometry& g = v.geometry;
  for (std::int64_t k = 0; k < g.size[2]; ++k) {
    for (std::int64_t j = 0; j < g.size[1]; ++j) {
      for (std::int64_t i = 0; i < g.size[0]; ++i) {
        if (v.at(i, j, k) <= 500.0f) continue;
        fit.centre_um += g.index_to_world(Eigen::Vector3d(i, j, k));
        ++count;
      }
    }
  }
  if (count == 0) return fit;
  fit.centre_um /= static_cast<double>(count);
  fit.radius_um = std::cbrt(3.0 * count * g.voxel_volume_um3() / (4.0 * M_PI));
  return fit;
}

class GantryTilt : public ::testing::TestWithParam<double> {};

TEST_P(GantryTilt, SeriesImportsAsASphereWithAWarning) {
  const double tilt_deg = GetParam();
  TempDir dir("volume");
  const TiltedSphere s = tilted_sphere(tilt_deg);
  const auto folder = write_dicom(s.scan, dir / "tilted", tilt_deg);
  NoteRecorder notes;
  auto v = read_volume(folder, {}, &notes);
  ASSERT_TRUE(v) << v.error().message();
  // True LPS geometry: the in-plane axes kept, the third axis the slice normal, 600 µm apart.
  const Geometry& g = v->geometry;
  EXPECT_LT((g.direction - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff(), 1e-6);
  EXPECT_NEAR(g.spacing_um[2], 600.0, 1e-3);
  EXPECT_EQ(g.size[2], 16);
  // The grid widens along y by the slide of the last slice (15 × 600 µm × tan tilt), in pixels.
  const double slide_px = 15.0 * 600.0 * std::abs(std::tan(tilt_deg * M_PI / 180.0)) / 400.0;
  EXPECT_EQ(g.size[0], 40);
  EXPECT_EQ(g.size[1], 40 + static_cast<std::int64_t>(std::ceil(slide_px - 1e-6)));
  // Every voxel clearly inside the analytic sphere is bright, every one clearly outside dark:
  // the sphere is where it is in the world, within a voxel.
  const double voxel_um = g.spacing_um.maxCoeff();
  for (std::int64_t k = 0; k < g.size[2]; ++k) {
    for (std::int64_t j = 0; j < g.size[1]; ++j) {
      for (std::int64_t i = 0; i < g.size[0]; ++i) {
        const double r = (g.index_to_world(Eigen::Vector3d(i, j, k)) - s.centre_um).norm();
        if (r < s.radius_um - voxel_um) {
          ASSERT_GT(v->at(i, j, k), 500.0f) << i << " " << j << " " << k;
        } else if (r > s.radius_um + voxel_um) {
          ASSERT_LT(v->at(i, j, k), 500.0f) << i << " " << j << " " << k;
        }
      }
    }
  }
  const SphereFit fit = fit_sphere(*v);
  EXPECT_LT((fit.centre_um - s.centre_um).norm(), 400.0) << fit.centre_um.transpose();
  EXPECT_NEAR(fit.radius_um, s.radius_um, 400.0);
  // The padding is the background (the minimum), so nothing new turns bright.
  EXPECT_FLOAT_EQ(*std::min_element(v->values.begin(), v->values.end()), 0.0f);
  // One warning, naming the angle.
  ASSERT_EQ(notes.notes.size(), 1u);
  std::ostringstream angle;
  angle << std::fixed << std::setprecision(1) << "gantry tilt of " << std::abs(tilt_deg)
        << " degrees";
  EXPECT_NE(notes.notes[0].find(angle.str()), std::string::npos) << notes.notes[0];
  EXPECT_EQ(notes.notes[0].rfind("warning: ", 0), 0u) << notes.notes[0];
}

INSTANTIATE_TEST_SUITE_P(Angles, GantryTilt, ::testing::Values(20.0, -12.5, 3.0));

TEST(GantryTilt, WriterSetsGantryDetectorTilt) {
  TempDir dir("volume");
  const auto folder = write_dicom(tilted_sphere(20.0).scan, dir / "tilted", 20.0);
  auto io = itk::GDCMImageIO::New();
  io->SetFileName((folder / "slice0003.dcm").string());
  io->ReadImageInformation();
  std::string tilt;
  ASSERT_TRUE(itk::ExposeMetaData<std::string>(io->GetMetaDataDictionary(), "0018|1120", tilt));
  EXPECT_NEAR(std::stod(tilt), 20.0, 1e-9);
  std::string position;
  ASSERT_TRUE(itk::ExposeMetaData<std::string>(io->GetMetaDataDictionary(), "0020|0032", position));
  // Slice 3 is 1.8 mm up and slid by tan(20°) × 1.8 mm along y from the first slice.
  const TiltedSphere s = tilted_sphere(20.0);
  std::replace(position.begin(), position.end(), '\\', ' ');
  std::istringstream in(position);
  Eigen::Vector3d p;
  in >> p[0] >> p[1] >> p[2];
  const Eigen::Vector3d expected =
      (s.scan.geometry.origin_um +
       Eigen::Vector3d(0.0, std::tan(20.0 * M_PI / 180.0) * 1800.0, 1800.0)) /
      1000.0;
  EXPECT_LT((p - expected).cwiseAbs().maxCoeff(), 1e-6) << position;
  WriteOptions nrrd;
  nrrd.gantry_tilt_deg = 5.0;
  expect_error(write_volume(s.scan, dir / "t.nrrd", nrrd), ErrorCode::kInvalidArgument,
               "gantry tilt", "t.nrrd");
  WriteOptions steep;
  steep.format = Format::kDicom;
  steep.gantry_tilt_deg = 75.0;
  expect_error(write_volume(s.scan, dir / "steep", steep), ErrorCode::kInvalidArgument,
               "gantry tilt of 75", "steep");
}

TEST(GantryTilt, UntiltedSeriesReadsAsBefore) {
  // No tilt: no warning, and the voxels and grid come back exactly as written (the reader's
  // path before the correction existed; nothing is resampled).
  TempDir dir("volume");
  const TiltedSphere s = tilted_sphere(0.0);
  const auto folder = write_dicom(s.scan, dir / "straight");
  NoteRecorder notes;
  auto v = read_volume(folder, {}, &notes);
  ASSERT_TRUE(v) << v.error().message();
  EXPECT_TRUE(notes.notes.empty());
  expect_same_geometry(s.scan.geometry, v->geometry, 1e-3);
  expect_same_values(s.scan, *v);
  auto io = itk::GDCMImageIO::New();
  io->SetFileName((folder / "slice0000.dcm").string());
  io->ReadImageInformation();
  std::string tilt;
  EXPECT_FALSE(itk::ExposeMetaData<std::string>(io->GetMetaDataDictionary(), "0018|1120", tilt));
}

TEST(GantryTilt, ShearedGridImportsOnTheSliceNormal) {
  // Was BadInput.GantryTiltIsRefused: a grid whose third axis leans (slices slide along y by a
  // quarter of their height) imports now, onto the normal, each slice in place.
  Eigen::Matrix3d sheared = Eigen::Matrix3d::Identity();
  sheared.col(2) = Eigen::Vector3d(0.0, 0.25, 1.0).normalized();
  const Volume v = sample_volume(sheared);
  TempDir dir("volume");
  NoteRecorder notes;
  auto back = read_volume(write_dicom(v, dir / "tilted"), {}, &notes);
  ASSERT_TRUE(back) << back.error().message();
  ASSERT_EQ(notes.notes.size(), 1u);
  EXPECT_NE(notes.notes[0].find("gantry tilt of 14.0 degrees"), std::string::npos)
      << notes.notes[0];  // atan(0.25)
  EXPECT_LT((back->geometry.direction - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff(), 1e-6);
  // Every written voxel is at its world position in the corrected grid (stored as int16: exact).
  for (std::int64_t k = 0; k < v.geometry.size[2]; ++k) {
    for (std::int64_t j = 0; j < v.geometry.size[1]; ++j) {
      for (std::int64_t i = 0; i < v.geometry.size[0]; ++i) {
        const Eigen::Vector3d at =
            back->geometry.world_to_index(v.geometry.index_to_world(Eigen::Vector3d(i, j, k)));
        const double u = at[0], w = at[1];
        ASSERT_NEAR(at[2], static_cast<double>(k), 1e-6);
        // Shifts here are fractional; the sampled value lies between its neighbours.
        if (std::abs(w - std::round(w)) < 1e-6 && std::abs(u - std::round(u)) < 1e-6) {
          ASSERT_FLOAT_EQ(back->at(std::lround(u), std::lround(w), k), v.at(i, j, k));
        }
      }
    }
  }
}

TEST(BadInput, DicomMissingSliceIsRefused) {
  TempDir dir("volume");
  const auto folder = write_dicom(sample_volume(Eigen::Matrix3d::Identity()), dir / "gap");
  std::filesystem::remove(folder / "slice0004.dcm");
  expect_error(read_volume(folder), ErrorCode::kUnsupported, "slice spacing varies", "gap");
}

TEST(BadInput, TiltedDicomMissingSliceIsRefused) {
  TempDir dir("volume");
  const auto folder = write_dicom(tilted_sphere(20.0).scan, dir / "tiltgap", 20.0);
  std::filesystem::remove(folder / "slice0007.dcm");
  expect_error(read_volume(folder), ErrorCode::kUnsupported, "slice spacing varies", "tiltgap");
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

/// A multi-page TIFF of 8 x 8 pages: per page its NewSubfileType (-1: no tag) and bits.
std::filesystem::path write_pages(const std::filesystem::path& file,
                                  const std::vector<std::pair<int, int>>& pages) {
  TIFF* t = TIFFOpen(file.c_str(), "w");
  EXPECT_NE(t, nullptr);
  for (const auto& [subfile, bits] : pages) {
    TIFFSetField(t, TIFFTAG_IMAGEWIDTH, 8u);
    TIFFSetField(t, TIFFTAG_IMAGELENGTH, 8u);
    TIFFSetField(t, TIFFTAG_BITSPERSAMPLE, static_cast<std::uint16_t>(bits));
    TIFFSetField(t, TIFFTAG_SAMPLESPERPIXEL, static_cast<std::uint16_t>(1));
    TIFFSetField(t, TIFFTAG_PHOTOMETRIC, PHOTOMETRIC_MINISBLACK);
    TIFFSetField(t, TIFFTAG_PLANARCONFIG, PLANARCONFIG_CONTIG);
    TIFFSetField(t, TIFFTAG_ROWSPERSTRIP, 8u);
    if (subfile >= 0) TIFFSetField(t, TIFFTAG_SUBFILETYPE, static_cast<std::uint32_t>(subfile));
    std::vector<std::uint8_t> row(static_cast<std::size_t>(bits), 7);
    for (std::uint32_t y = 0; y < 8; ++y) TIFFWriteScanline(t, row.data(), y, 0);
    TIFFWriteDirectory(t);
  }
  TIFFClose(t);
  return file;
}

// ITK's TIFF reader sizes a stack by the pages of NewSubfileType 0 (when any), skips thumbnails
// and masks, and writes the other pages at their directory index: a thumbnail page first, or
// type-0 pages mixed with others, overflowed its buffer (a volume_read fuzz finding,
// corpus/volume_read/finding-tiff-reduced-first-page.tif). Boodle refuses such files first.
TEST(BadInput, TiffPagesThatItkWouldMiscountAreRefused) {
  TempDir dir("volume");
  expect_error(read_volume(write_pages(dir / "thumb.tif", {{1, 8}, {0, 8}, {0, 8}, {0, 8}})),
               ErrorCode::kFormat, "page 0 is a reduced-resolution image or a mask (NewSubfileType 0x1)",
               "thumb.tif");
  expect_error(read_volume(write_pages(dir / "mask.tif", {{0, 8}, {0, 8}, {4, 8}})),
               ErrorCode::kFormat, "page 2 is a reduced-resolution image or a mask", "mask.tif");
  expect_error(read_volume(write_pages(dir / "mixed.tif", {{0, 8}, {2, 8}, {0, 8}})),
               ErrorCode::kFormat, "2 of 3 pages have NewSubfileType 0", "mixed.tif");
  expect_error(read_volume(write_pages(dir / "untagged.tif", {{0, 8}, {-1, 8}, {-1, 8}})),
               ErrorCode::kFormat, "1 of 3 pages have NewSubfileType 0", "untagged.tif");
  expect_error(read_volume(write_pages(dir / "bits.tif", {{0, 8}, {0, 8}, {0, 16}})),
               ErrorCode::kFormat, "page 2 has 1 sample(s) of 16 bits", "bits.tif");
  // One type for every page (0, the page flag, or none) reads.
  for (const auto& [name, type] : {std::pair{"zero.tif", 0}, {"page.tif", 2}, {"none.tif", -1}}) {
    auto v = read_volume(write_pages(dir / name, {{type, 8}, {type, 8}, {type, 8}}));
    ASSERT_TRUE(v) << name << ": " << v.error().message();
    EXPECT_EQ(v->geometry.size[2], 3) << name;
  }
}

// A detached data file name the file system refuses (too long) threw std::filesystem_error out
// of inspect_source (a volume_read fuzz finding,
// corpus/volume_read/finding-nrrd-data-file-name-too-long.nrrd).
TEST(BadInput, ADataFileNameTheFileSystemRefusesIsAnError) {
  TempDir dir("volume");
  std::ofstream(dir / "long.nhdr") << "NRRD0004\ntype: uchar\ndimension: 3\nsizes: 2 2 2\n"
                                      "encoding: raw\ndata file: "
                                   << std::string(5000, 'a') << ".raw\n\n";
  expect_error(read_volume(dir / "long.nhdr"), ErrorCode::kNotFound, "cannot be looked up",
               "long.nhdr");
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

namespace boodle::volume {
namespace {

void expect_same_volume(const Volume& a, const Volume& b) {
  EXPECT_EQ(a.geometry.size, b.geometry.size);
  EXPECT_EQ(a.geometry.spacing_um, b.geometry.spacing_um);  // exactly: the same doubles
  EXPECT_EQ(a.geometry.origin_um, b.geometry.origin_um);
  EXPECT_EQ(a.geometry.direction, b.geometry.direction);
  EXPECT_EQ(a.source_pixel_type, b.source_pixel_type);
  EXPECT_EQ(a.values, b.values);
}

// A store's grey blob reads with read_stored_volume straight into the volume, raw (as Boodle
// stores it now) or gzip (as projects made before stored it): the same voxels and geometry, to
// the bit, as read_volume's ITK image reader gives; a NRRD of another type reads as read_volume.
TEST(StoredVolume, RawAndGzipBlobsReadAsReadVolumeReadsThem) {
  TempDir dir("stored_volume");
  Volume v = sample_volume(oblique());
  v.source_pixel_type = PixelType::kFloat32;
  for (std::size_t i = 0; i < v.values.size(); ++i) v.values[i] = 0.37F * static_cast<float>(i) - 11.0F;
  for (const bool compress : {false, true}) {
    const auto path = dir / (compress ? "gzip.nrrd" : "raw.nrrd");
    ASSERT_TRUE(write_volume(v, path, {Format::kNrrd, PixelType::kFloat32, compress}));
    auto itk = read_volume(path);
    auto stored = read_stored_volume(path);
    ASSERT_TRUE(itk && stored) << path;
    expect_same_volume(*stored, *itk);
    EXPECT_EQ(stored->values, v.values);
  }
  const auto path = dir / "int16.nrrd";
  ASSERT_TRUE(write_volume(v, path, {Format::kNrrd, PixelType::kInt16, true}));
  auto itk = read_volume(path);
  auto stored = read_stored_volume(path);
  ASSERT_TRUE(itk && stored);
  expect_same_volume(*stored, *itk);
  EXPECT_EQ(stored->source_pixel_type, PixelType::kInt16);
  // A truncated raw blob is an error, not a short grid.
  ASSERT_TRUE(write_volume(v, dir / "t.nrrd", {Format::kNrrd, PixelType::kFloat32, false}));
  std::filesystem::resize_file(dir / "t.nrrd", std::filesystem::file_size(dir / "t.nrrd") - 100);
  EXPECT_FALSE(read_stored_volume(dir / "t.nrrd"));
}

// Label maps read straight into the labels: the same as through ITK's image reader.
TEST(StoredVolume, LabelsReadWithTheirGeometry) {
  TempDir dir("stored_labels");
  LabelVolume l;
  l.geometry = sample_volume(oblique()).geometry;
  l.labels.resize(static_cast<std::size_t>(l.geometry.voxel_count()));
  for (std::size_t i = 0; i < l.labels.size(); ++i) l.labels[i] = static_cast<std::uint8_t>(i % 3);
  ASSERT_TRUE(write_labels(l, dir / "labels.nrrd"));
  auto back = read_labels(dir / "labels.nrrd");
  ASSERT_TRUE(back) << back.error().message();
  EXPECT_EQ(back->labels, l.labels);
  auto grey = read_volume(dir / "labels.nrrd");  // ITK's image reader: the same geometry
  ASSERT_TRUE(grey);
  EXPECT_EQ(back->geometry.spacing_um, grey->geometry.spacing_um);
  EXPECT_EQ(back->geometry.origin_um, grey->geometry.origin_um);
  EXPECT_EQ(back->geometry.direction, grey->geometry.direction);
  EXPECT_TRUE(back->geometry.same_grid(l.geometry, 1e-9));
}

}  // namespace
}  // namespace boodle::volume
