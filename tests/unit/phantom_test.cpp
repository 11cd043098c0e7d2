#include "boodle/phantom/phantom.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <numbers>
#include <string>
#include <vector>

#include "boodle/core/fs.hpp"
#include "boodle/core/hash.hpp"
#include "boodle/volume/io.hpp"

namespace boodle::phantom {
namespace {

namespace fs = std::filesystem;

constexpr auto kMedium = static_cast<std::uint8_t>(PhantomLabel::kMedium);
constexpr auto kEpithelium = static_cast<std::uint8_t>(PhantomLabel::kEpithelium);
constexpr auto kMesenchyme = static_cast<std::uint8_t>(PhantomLabel::kMesenchyme);
constexpr auto kOutlier = static_cast<std::uint8_t>(PhantomLabel::kOutlier);

PhantomOptions small_options(std::uint64_t seed = 1) {
  PhantomOptions o;
  o.size = 64;
  o.seed = seed;
  return o;
}

bool is_tissue(std::uint8_t l) { return l == kEpithelium || l == kMesenchyme; }

Hash128 voxel_hash(const PhantomStage& s) {
  return hash_bytes(s.volume.values.data(), s.volume.values.size() * sizeof(float));
}

std::array<std::int64_t, 3> nearest_voxel(const volume::Geometry& g, const Eigen::Vector3d& w) {
  const Eigen::Vector3d idx = g.world_to_index(w);
  return {std::lround(idx.x()), std::lround(idx.y()), std::lround(idx.z())};
}

std::uint8_t label_at(const PhantomStage& s, const std::array<std::int64_t, 3>& v) {
  return s.labels.labels[static_cast<std::size_t>(s.labels.geometry.linear(v[0], v[1], v[2]))];
}

/// Whether a ball of `radius` voxels about `c` holds a voxel for which `pred(label)` is true.
template <class Pred>
bool ball_has(const PhantomStage& s, const std::array<std::int64_t, 3>& c, double radius,
              Pred pred) {
  const auto n = s.labels.geometry.size[0];
  const auto r = static_cast<std::int64_t>(std::ceil(radius));
  for (auto k = std::max<std::int64_t>(0, c[2] - r); k <= std::min(n - 1, c[2] + r); ++k) {
    for (auto j = std::max<std::int64_t>(0, c[1] - r); j <= std::min(n - 1, c[1] + r); ++j) {
      for (auto i = std::max<std::int64_t>(0, c[0] - r); i <= std::min(n - 1, c[0] + r); ++i) {
        const double d2 = static_cast<double>((i - c[0]) * (i - c[0]) + (j - c[1]) * (j - c[1]) +
                                              (k - c[2]) * (k - c[2]));
        if (d2 <= radius * radius && pred(label_at(s, {i, j, k}))) return true;
      }
    }
  }
  return false;
}

/// Three-class Otsu (two thresholds) on a 256-bin histogram of [0, 4096): brute force.
std::pair<double, double> otsu_two_thresholds(const std::vector<float>& values) {
  constexpr int kBins = 256;
  constexpr double kBinWidth = 4096.0 / kBins;
  std::array<double, kBins> hist{};
  for (const float v : values) {
    hist[static_cast<std::size_t>(std::clamp(static_cast<int>(v / kBinWidth), 0, kBins - 1))] += 1;
  }
  std::array<double, kBins + 1> w{};
  std::array<double, kBins + 1> mu{};
  for (int b = 0; b < kBins; ++b) {
    w[b + 1] = w[b] + hist[b];
    mu[b + 1] = mu[b] + hist[b] * (b + 0.5);
  }
  const auto between = [&](int lo, int hi) {  // bins [lo, hi)
    const double wc = w[hi] - w[lo];
    return wc > 0 ? (mu[hi] - mu[lo]) * (mu[hi] - mu[lo]) / wc : 0.0;
  };
  double best = -1;
  std::pair<int, int> t{0, 0};
  for (int a = 1; a < kBins - 1; ++a) {
    for (int b = a + 1; b < kBins; ++b) {
      const double s = between(0, a) + between(a, b) + between(b, kBins);
      if (s > best) {
        best = s;
        t = {a, b};
      }
    }
  }
  return {t.first * kBinWidth, t.second * kBinWidth};
}

class TempDir {
 public:
  explicit TempDir(const std::string& name)
      : path_(fs::temp_directory_path() /
              ("boodle-phantom-test-" + name + "-" + std::to_string(::getpid()))) {
    fs::remove_all(path_);
  }
  ~TempDir() {
    std::error_code ec;
    fs::remove_all(path_, ec);
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  [[nodiscard]] const fs::path& path() const { return path_; }

 private:
  fs::path path_;
};

TEST(Phantom, SameSeedGivesIdenticalVoxelsAndAnotherSeedDiffers) {
  const auto a = make_phantom_stage(small_options(1), 1);
  const auto b = make_phantom_stage(small_options(1), 1);
  const auto c = make_phantom_stage(small_options(2), 1);
  EXPECT_EQ(voxel_hash(a), voxel_hash(b));
  EXPECT_EQ(a.labels.labels, b.labels.labels);
  EXPECT_EQ(a.speckles_um, b.speckles_um);
  EXPECT_NE(voxel_hash(a), voxel_hash(c));
  // The seed moves the noise and the outliers, not the body.
  EXPECT_EQ(a.tissue_voxels, c.tissue_voxels);
  EXPECT_NE(a.speckles_um, c.speckles_um);
}

TEST(Phantom, GreyValuesAreUint16Integers) {
  const auto s = make_phantom_stage(small_options(), 0);
  EXPECT_EQ(s.volume.source_pixel_type, volume::PixelType::kUInt16);
  ASSERT_EQ(static_cast<std::int64_t>(s.volume.values.size()), s.volume.geometry.voxel_count());
  for (const float v : s.volume.values) {
    ASSERT_GE(v, 0.0f);
    ASSERT_LE(v, 65535.0f);
    ASSERT_EQ(v, std::round(v));
  }
}

TEST(Phantom, TissueVolumesFollowThePaperCellCounts) {
  const auto options = small_options();
  std::vector<PhantomStage> stages;
  for (int k = 0; k < options.stages; ++k) stages.push_back(make_phantom_stage(options, k));
  const double v0 = stages[0].tissue_volume_um3;
  for (int k = 0; k < options.stages; ++k) {
    const auto& s = stages[static_cast<std::size_t>(k)];
    EXPECT_EQ(s.expected_cells, kPaperCellCounts[static_cast<std::size_t>(k)]);
    EXPECT_DOUBLE_EQ(s.time_h, 12.0 * k);
    const double want = static_cast<double>(s.expected_cells) / kPaperCellCounts[0];
    EXPECT_NEAR(s.tissue_volume_um3 / v0, want, 0.02 * want) << "stage " << k;
    EXPECT_NEAR(s.epithelium_volume_um3 + s.mesenchyme_volume_um3, s.tissue_volume_um3, 1e-6);
    // The ground truth is the label map.
    const auto tissue = std::count_if(s.labels.labels.begin(), s.labels.labels.end(), is_tissue);
    EXPECT_EQ(tissue, s.tissue_voxels);
  }
  // The cell radius turns the stage-0 volume into 219 cells.
  const double r = cell_radius_um(v0, kPaperCellCounts[0]);
  EXPECT_NEAR(v0 / (4.0 / 3.0 * std::numbers::pi * r * r * r), 219.0, 1e-6);
}

TEST(Phantom, DefaultSizeFillsTheGridWithAMargin) {
  PhantomOptions options;  // 128³ at 4 µm: the demo
  for (const int k : {0, 3}) {
    const auto s = make_phantom_stage(options, k);
    const auto n = s.labels.geometry.size[0];
    std::array<std::int64_t, 3> lo{n, n, n};
    std::array<std::int64_t, 3> hi{-1, -1, -1};
    for (std::int64_t z = 0; z < n; ++z) {
      for (std::int64_t y = 0; y < n; ++y) {
        for (std::int64_t x = 0; x < n; ++x) {
          if (!is_tissue(label_at(s, {x, y, z}))) continue;
          const std::array<std::int64_t, 3> v{x, y, z};
          for (int a = 0; a < 3; ++a) {
            lo[a] = std::min(lo[a], v[a]);
            hi[a] = std::max(hi[a], v[a]);
          }
        }
      }
    }
    for (int a = 0; a < 3; ++a) {
      EXPECT_GE(lo[a], 6) << "stage " << k << " axis " << a;
      EXPECT_LE(hi[a], n - 1 - 6) << "stage " << k << " axis " << a;
    }
    if (k == 3) {
      // "A good part of the grid": the last stage spans most of it along its long axes.
      EXPECT_GT(hi[0] - lo[0], n * 3 / 4);
      EXPECT_GT(hi[2] - lo[2], n * 3 / 4);
      EXPECT_NEAR(static_cast<double>(s.tissue_voxels) / (n * n * n), kLastStageFill, 1e-3);
    }
  }
}

TEST(Phantom, TwoTissueDensitiesAreRecoveredByOtsu) {
  const auto s = make_phantom_stage(small_options(), 3);
  const GreyLevels grey;
  std::array<std::int64_t, 4> count{};
  std::array<double, 4> sum{};
  for (std::size_t v = 0; v < s.labels.labels.size(); ++v) {
    count[s.labels.labels[v]] += 1;
    sum[s.labels.labels[v]] += s.volume.values[v];
  }
  ASSERT_GT(count[kEpithelium], 1000);
  ASSERT_GT(count[kMesenchyme], 1000);
  EXPECT_NEAR(sum[kMedium] / count[kMedium], grey.medium, 2.0);
  EXPECT_NEAR(sum[kEpithelium] / count[kEpithelium], grey.epithelium, 5.0);
  EXPECT_NEAR(sum[kMesenchyme] / count[kMesenchyme], grey.mesenchyme, 5.0);

  const auto [t1, t2] = otsu_two_thresholds(s.volume.values);
  EXPECT_GT(t1, grey.medium + 3 * grey.noise_sigma);
  EXPECT_LT(t1, grey.epithelium - 3 * grey.noise_sigma);
  EXPECT_GT(t2, grey.epithelium + 3 * grey.noise_sigma);
  EXPECT_LT(t2, grey.mesenchyme - 3 * grey.noise_sigma);
  std::int64_t wrong = 0;
  std::int64_t tissue = 0;
  for (std::size_t v = 0; v < s.labels.labels.size(); ++v) {
    const auto l = s.labels.labels[v];
    if (!is_tissue(l)) continue;
    ++tissue;
    const float g = s.volume.values[v];
    const std::uint8_t otsu = g < t1 ? kMedium : (g < t2 ? kEpithelium : kMesenchyme);
    wrong += otsu != l ? 1 : 0;
  }
  EXPECT_LT(static_cast<double>(wrong) / static_cast<double>(tissue), 1e-3);
}

TEST(Phantom, EpitheliumIsAtLeastFourVoxelsThick) {
  const auto s = make_phantom_stage(small_options(), 1);
  EXPECT_GE(s.epithelium_thickness_um, 4 * s.volume.geometry.spacing_um[0]);
  const auto n = s.labels.geometry.size[0];
  std::int64_t core = 0;
  for (std::int64_t z = 0; z < n; ++z) {
    for (std::int64_t y = 0; y < n; ++y) {
      for (std::int64_t x = 0; x < n; ++x) {
        if (label_at(s, {x, y, z}) != kMesenchyme) continue;
        ++core;
        ASSERT_FALSE(ball_has(s, {x, y, z}, 4.0, [](std::uint8_t l) { return l == kMedium; }))
            << "mesenchyme voxel " << x << "," << y << "," << z << " is within 4 voxels of medium";
      }
    }
  }
  EXPECT_GT(core, 500);
}

TEST(Phantom, SpecklesAndBlobAreDetachedFromTheTissue) {
  const auto s = make_phantom_stage(small_options(), 3);
  const GreyLevels grey;
  ASSERT_EQ(static_cast<int>(s.speckles_um.size()), kSpeckleCount);
  for (const auto& p : s.speckles_um) {
    const auto v = nearest_voxel(s.volume.geometry, p);
    EXPECT_EQ(label_at(s, v), kOutlier);
    EXPECT_GT(s.volume.values[static_cast<std::size_t>(s.volume.geometry.linear(v[0], v[1], v[2]))],
              grey.mesenchyme + 6 * grey.noise_sigma);
    EXPECT_FALSE(ball_has(s, v, 3.0, is_tissue));
    // Single voxels: no other outlier among the 26 neighbours.
    int outliers = 0;
    for (int dz = -1; dz <= 1; ++dz) {
      for (int dy = -1; dy <= 1; ++dy) {
        for (int dx = -1; dx <= 1; ++dx) {
          outliers += label_at(s, {v[0] + dx, v[1] + dy, v[2] + dz}) == kOutlier ? 1 : 0;
        }
      }
    }
    EXPECT_EQ(outliers, 1);
  }
  const auto blob = nearest_voxel(s.volume.geometry, s.blob_centre_um);
  EXPECT_EQ(label_at(s, blob), kOutlier);
  const double r_vox = s.blob_radius_um / s.volume.geometry.spacing_um[0];
  EXPECT_GE(r_vox, 2.0);
  EXPECT_LE(r_vox, 3.0);
  std::int64_t blob_voxels = 0;
  const auto n = s.labels.geometry.size[0];
  for (std::int64_t z = 0; z < n; ++z) {
    for (std::int64_t y = 0; y < n; ++y) {
      for (std::int64_t x = 0; x < n; ++x) {
        const double d2 =
            static_cast<double>((x - blob[0]) * (x - blob[0]) + (y - blob[1]) * (y - blob[1]) +
                                (z - blob[2]) * (z - blob[2]));
        if (d2 <= r_vox * r_vox && label_at(s, {x, y, z}) == kOutlier) ++blob_voxels;
      }
    }
  }
  EXPECT_NEAR(static_cast<double>(blob_voxels), 4.0 / 3.0 * std::numbers::pi * std::pow(r_vox, 3),
              0.35 * 4.0 / 3.0 * std::numbers::pi * std::pow(r_vox, 3));
  EXPECT_FALSE(ball_has(s, blob, r_vox + 8.0, is_tissue)) << "the blob touches the tissue";

  // The tissue is one 6-connected component: outlier removal by size keeps all of it.
  std::vector<std::uint8_t> seen(s.labels.labels.size(), 0);
  std::vector<std::array<std::int64_t, 3>> stack{
      nearest_voxel(s.volume.geometry, s.landmarks.front().position_um)};
  ASSERT_TRUE(is_tissue(label_at(s, stack.front())));
  std::int64_t reached = 0;
  while (!stack.empty()) {
    const auto v = stack.back();
    stack.pop_back();
    const auto lin = static_cast<std::size_t>(s.labels.geometry.linear(v[0], v[1], v[2]));
    if (seen[lin] != 0 || !is_tissue(s.labels.labels[lin])) continue;
    seen[lin] = 1;
    ++reached;
    for (int a = 0; a < 3; ++a) {
      for (const int d : {-1, 1}) {
        auto w = v;
        w[a] += d;
        if (w[a] >= 0 && w[a] < n) stack.push_back(w);
      }
    }
  }
  EXPECT_EQ(reached, s.tissue_voxels);
}

TEST(Phantom, LandmarksLieInsideTheTissueAndMoveWithIt) {
  const auto options = small_options();
  std::vector<PhantomStage> stages;
  for (int k = 0; k < options.stages; ++k) stages.push_back(make_phantom_stage(options, k));
  const std::vector<std::string> names{"apex",      "base", "left_bud",
                                       "right_bud", "core", "dorsal_ridge"};
  for (const auto& s : stages) {
    ASSERT_EQ(s.landmarks.size(), names.size());
    for (std::size_t i = 0; i < names.size(); ++i) {
      EXPECT_EQ(s.landmarks[i].name, names[i]);
      EXPECT_TRUE(
          is_tissue(label_at(s, nearest_voxel(s.volume.geometry, s.landmarks[i].position_um))))
          << names[i] << " at stage " << s.index;
    }
    EXPECT_EQ(label_at(s, nearest_voxel(s.volume.geometry, s.landmarks[4].position_um)),
              kMesenchyme)
        << "core at stage " << s.index;
  }
  const auto at = [&](int stage, int landmark) {
    return stages[static_cast<std::size_t>(stage)]
        .landmarks[static_cast<std::size_t>(landmark)]
        .position_um;
  };
  for (int k = 1; k < options.stages; ++k) {
    EXPECT_GT(at(k, 0).z(), at(k - 1, 0).z()) << "apex grows cranially (+S)";
    EXPECT_LT(at(k, 1).z(), at(k - 1, 1).z()) << "base grows caudally (-S)";
    EXPECT_GT(at(k, 2).x(), at(k - 1, 2).x()) << "left bud grows out (+L)";
    EXPECT_LT(at(k, 3).x(), at(k - 1, 3).x()) << "right bud grows out (-L)";
  }
}

TEST(Phantom, MarkupsJsonIsSlicerFiducialInLpsMillimetres) {
  const auto s = make_phantom_stage(small_options(), 0);
  const auto doc = nlohmann::json::parse(landmarks_to_markups_json(s.landmarks));
  EXPECT_EQ(doc["@schema"],
            "https://raw.githubusercontent.com/slicer/slicer/master/Modules/Loadable/Markups/"
            "Resources/Schema/markups-schema-v1.0.3.json#");
  ASSERT_EQ(doc["markups"].size(), 1u);
  const auto& m = doc["markups"][0];
  EXPECT_EQ(m["type"], "Fiducial");
  EXPECT_EQ(m["coordinateSystem"], "LPS");
  EXPECT_EQ(m["coordinateUnits"], "mm");
  ASSERT_EQ(m["controlPoints"].size(), s.landmarks.size());
  for (std::size_t i = 0; i < s.landmarks.size(); ++i) {
    const auto& p = m["controlPoints"][i];
    EXPECT_EQ(p["label"], s.landmarks[i].name);
    EXPECT_EQ(p["id"], std::to_string(i + 1));
    for (int a = 0; a < 3; ++a) {
      EXPECT_NEAR(p["position"][a].get<double>(), s.landmarks[i].position_um[a] / 1000.0, 1e-12);
    }
  }
}

TEST(Phantom, ValidateRejectsBadOptions) {
  EXPECT_TRUE(validate(PhantomOptions{}).has_value());
  PhantomOptions o;
  o.stages = 0;
  EXPECT_FALSE(validate(o).has_value());
  o = {};
  o.size = 8;
  ASSERT_FALSE(validate(o).has_value());
  EXPECT_NE(validate(o).error().message().find("--size"), std::string::npos);
  o = {};
  o.spacing_um = 0.0;
  EXPECT_FALSE(validate(o).has_value());
  o = {};
  o.format = volume::Format::kAuto;
  EXPECT_FALSE(validate(o).has_value());
}

TEST(Phantom, FormatsCycleAndCanBeForced) {
  PhantomOptions o;
  o.stages = 6;
  EXPECT_EQ(stage_format(o, 0), volume::Format::kDicom);
  EXPECT_EQ(stage_format(o, 1), volume::Format::kNrrd);
  EXPECT_EQ(stage_format(o, 2), volume::Format::kNifti);
  EXPECT_EQ(stage_format(o, 3), volume::Format::kTiff);
  EXPECT_EQ(stage_format(o, 4), volume::Format::kDicom);
  EXPECT_EQ(stage_file_name(volume::Format::kDicom, 0), "stage0_dicom");
  EXPECT_EQ(stage_file_name(volume::Format::kNrrd, 1), "stage1.nrrd");
  EXPECT_EQ(stage_file_name(volume::Format::kNifti, 2), "stage2.nii.gz");
  EXPECT_EQ(stage_file_name(volume::Format::kTiff, 3), "stage3.tif");
  o.format = volume::Format::kNrrd;
  EXPECT_EQ(stage_format(o, 0), volume::Format::kNrrd);
  EXPECT_EQ(stage_format(o, 3), volume::Format::kNrrd);
}

TEST(PhantomWrite, EveryStageReadsBackWithItsGeometryAndValues) {
  const TempDir dir("write");
  const auto options = small_options(5);
  auto manifest = write_phantom(dir.path(), options);
  ASSERT_TRUE(manifest.has_value()) << manifest.error().message();
  ASSERT_EQ(manifest->stages.size(), 4u);
  EXPECT_TRUE(fs::is_directory(dir.path() / "stage0_dicom"));
  EXPECT_EQ(
      std::distance(fs::directory_iterator(dir.path() / "stage0_dicom"), fs::directory_iterator{}),
      options.size);
  for (const char* f : {"stage1.nrrd", "stage2.nii.gz", "stage3.tif", "stage0.mrk.json",
                        "stage1.mrk.json", "stage2.mrk.json", "stage3.mrk.json", "phantom.json"}) {
    EXPECT_TRUE(fs::is_regular_file(dir.path() / f)) << f;
  }
  for (const auto& entry : fs::directory_iterator(dir.path())) {
    EXPECT_NE(entry.path().filename().string().rfind(".tmp", 0), 0u)
        << "left a temp file: " << entry.path();
  }

  for (const auto& record : manifest->stages) {
    const auto truth = make_phantom_stage(options, record.index);
    auto read = volume::read_volume(dir.path() / record.path);
    ASSERT_TRUE(read.has_value()) << record.path << ": " << read.error().message();
    const auto& g = read->geometry;
    EXPECT_EQ(g.size, truth.volume.geometry.size) << record.path;
    EXPECT_LT((g.spacing_um - truth.volume.geometry.spacing_um).cwiseAbs().maxCoeff(), 1e-3)
        << record.path;
    EXPECT_LT((g.origin_um - truth.volume.geometry.origin_um).cwiseAbs().maxCoeff(), 1e-3)
        << record.path;
    EXPECT_LT((g.direction - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff(), 1e-6)
        << record.path;
    ASSERT_EQ(read->values.size(), truth.volume.values.size());
    float max_diff = 0.0f;
    for (std::size_t v = 0; v < read->values.size(); ++v) {
      max_diff = std::max(max_diff, std::abs(read->values[v] - truth.volume.values[v]));
    }
    EXPECT_LE(max_diff, 0.5f) << record.path;

    auto markups = read_file(dir.path() / record.landmarks_path);
    ASSERT_TRUE(markups.has_value());
    EXPECT_EQ(*markups, landmarks_to_markups_json(truth.landmarks));
  }

  auto back = read_manifest(dir.path());
  ASSERT_TRUE(back.has_value()) << back.error().message();
  EXPECT_EQ(back->seed, 5u);
  EXPECT_NEAR(back->cell_radius_um, manifest->cell_radius_um, 1e-9);
  ASSERT_EQ(back->stages.size(), 4u);
  for (std::size_t k = 0; k < 4; ++k) {
    const auto& a = manifest->stages[k];
    const auto& b = back->stages[k];
    EXPECT_EQ(b.path, a.path);
    EXPECT_EQ(b.format, a.format);
    EXPECT_EQ(b.expected_cells, kPaperCellCounts[k]);
    EXPECT_DOUBLE_EQ(b.tissue_volume_um3, a.tissue_volume_um3);
    EXPECT_EQ(b.speckles_um, a.speckles_um);
    ASSERT_EQ(b.landmarks.size(), a.landmarks.size());
    EXPECT_EQ(b.landmarks[0].position_um, a.landmarks[0].position_um);
  }
}

TEST(PhantomWrite, ForcedFormatAndRewriteReplaceFiles) {
  const TempDir dir("forced");
  auto options = small_options();
  options.size = 48;
  options.stages = 2;
  options.format = volume::Format::kNrrd;
  auto first = write_phantom(dir.path(), options);
  ASSERT_TRUE(first.has_value()) << first.error().message();
  EXPECT_TRUE(fs::is_regular_file(dir.path() / "stage0.nrrd"));
  EXPECT_TRUE(fs::is_regular_file(dir.path() / "stage1.nrrd"));
  // Writing again over an existing DICOM series replaces it whole.
  options.format = volume::Format::kDicom;
  options.stages = 1;
  ASSERT_TRUE(write_phantom(dir.path(), options).has_value());
  ASSERT_TRUE(write_phantom(dir.path(), options).has_value());
  EXPECT_EQ(
      std::distance(fs::directory_iterator(dir.path() / "stage0_dicom"), fs::directory_iterator{}),
      48);
  auto manifest = read_manifest(dir.path() / "phantom.json");
  ASSERT_TRUE(manifest.has_value()) << manifest.error().message();
  EXPECT_EQ(manifest->stages.size(), 1u);
}

TEST(PhantomManifest, ReadRejectsUnknownKeysWithAPointer) {
  const TempDir dir("manifest");
  fs::create_directories(dir.path());
  PhantomManifest m;
  m.stages.push_back(make_record(small_options(), make_phantom_stage(small_options(), 0)));
  auto doc = nlohmann::json::parse(manifest_to_json(m));
  doc["stages"][0]["colour"] = "red";
  ASSERT_TRUE(write_file_atomic(dir.path() / "phantom.json", doc.dump()).has_value());
  auto read = read_manifest(dir.path());
  ASSERT_FALSE(read.has_value());
  EXPECT_NE(read.error().message().find("/stages/0/colour"), std::string::npos)
      << read.error().message();
}

TEST(PhantomCli, WritesAPhantomAndRejectsABadFormat) {
  const TempDir dir("cli");
  const std::string cli = BOODLE_CLI;
  const std::string out = dir.path().string();
  const int ok_rc =
      std::system((cli + " phantom --out '" + out +
                   "' --size 48 --stages 2 --seed 3 --format nrrd > '" + out + ".log' 2>&1")
                      .c_str());
  EXPECT_EQ(ok_rc, 0);
  EXPECT_TRUE(fs::is_regular_file(dir.path() / "phantom.json"));
  EXPECT_TRUE(fs::is_regular_file(dir.path() / "stage1.nrrd"));
  auto log = read_file(out + ".log");
  ASSERT_TRUE(log.has_value());
  EXPECT_NE(log->find("stage1.nrrd"), std::string::npos) << *log;
  EXPECT_NE(log->find("554"), std::string::npos) << *log;
  const int bad_rc = std::system(
      (cli + " phantom --out '" + out + "-bad' --format jpeg > /dev/null 2>&1").c_str());
  EXPECT_NE(bad_rc, 0);
  EXPECT_FALSE(fs::exists(out + "-bad/phantom.json"));
  fs::remove(out + ".log");
}

}  // namespace
}  // namespace boodle::phantom
