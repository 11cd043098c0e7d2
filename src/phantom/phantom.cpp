#include "boodle/phantom/phantom.hpp"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <numbers>
#include <string>

#include "boodle/core/rng.hpp"
#include "shape.hpp"

namespace boodle::phantom {
namespace {

// RNG streams, keyed with (seed, stream | stage, substream).
constexpr std::uint64_t kNoiseStream = 1ULL << 32;
constexpr std::uint64_t kSpeckleStream = 2ULL << 32;
constexpr std::uint64_t kBlobStream = 3ULL << 32;

/// Radius of the debris blob and how far it and the speckles stay from tissue (voxels).
constexpr double kBlobRadiusVox = 2.5;
constexpr int kSpeckleClearanceVox = 4;

/// Epithelium thickness in voxels: 6 at size 128 (24 µm at 4 µm), never under 4 voxels, so the
/// layer survives a median filter and downsampling by 2.2.
double epithelium_thickness_vox(int n) { return std::max(4.0, 6.0 * n / 128.0); }

/// Clearance of the blob from the tissue surface (voxels).
double blob_clearance_vox(int n) { return std::max(8.0, 0.08 * n); }

struct Grid {
  int n;
  std::size_t nn;
  [[nodiscard]] std::size_t linear(int i, int j, int k) const {
    return static_cast<std::size_t>(i) +
           nn * (static_cast<std::size_t>(j) + nn * static_cast<std::size_t>(k));
  }
};

/// Whether no voxel within `radius` (voxels) of (ci, cj, ck) has a label other than medium.
bool clear_ball(const std::vector<std::uint8_t>& labels, const Grid& grid, int ci, int cj, int ck,
                double radius) {
  const int r = static_cast<int>(std::ceil(radius));
  const double r2 = radius * radius;
  for (int k = std::max(0, ck - r); k <= std::min(grid.n - 1, ck + r); ++k) {
    for (int j = std::max(0, cj - r); j <= std::min(grid.n - 1, cj + r); ++j) {
      for (int i = std::max(0, ci - r); i <= std::min(grid.n - 1, ci + r); ++i) {
        const auto d2 =
            static_cast<double>((i - ci) * (i - ci) + (j - cj) * (j - cj) + (k - ck) * (k - ck));
        if (d2 <= r2 && labels[grid.linear(i, j, k)] != 0) return false;
      }
    }
  }
  return true;
}

/// Draws a voxel uniformly in [margin, n - 1 - margin]³.
std::array<int, 3> draw_voxel(CounterRng& rng, int n, int margin) {
  const auto span = static_cast<std::uint64_t>(n - 2 * margin);
  return {margin + static_cast<int>(rng.below(span)), margin + static_cast<int>(rng.below(span)),
          margin + static_cast<int>(rng.below(span))};
}

}  // namespace

Expected<void> validate(const PhantomOptions& options) {
  if (options.stages < 1 || options.stages > kMaxStages) {
    return make_error(ErrorCode::kInvalidArgument, "--stages",
                      "stage count " + std::to_string(options.stages) + " is out of range",
                      "1.." + std::to_string(kMaxStages));
  }
  if (options.size < kMinSize || options.size > kMaxSize) {
    return make_error(ErrorCode::kInvalidArgument, "--size",
                      "grid size " + std::to_string(options.size) + " is out of range",
                      std::to_string(kMinSize) + ".." + std::to_string(kMaxSize) + " voxels");
  }
  if (!(options.spacing_um > 0.0) || !std::isfinite(options.spacing_um)) {
    return make_error(ErrorCode::kInvalidArgument, "--spacing",
                      "voxel spacing " + std::to_string(options.spacing_um) + " µm is not usable",
                      "a positive finite length");
  }
  if (options.format && *options.format == volume::Format::kAuto) {
    return make_error(ErrorCode::kInvalidArgument, "--format", "'auto' cannot be written",
                      "dicom, nrrd, nifti, meta or tiff");
  }
  return ok();
}

int expected_cell_count(int stage) {
  assert(stage >= 0);
  const auto last = static_cast<int>(kPaperCellCounts.size()) - 1;
  if (stage <= last) return kPaperCellCounts[static_cast<std::size_t>(stage)];
  const double growth = static_cast<double>(kPaperCellCounts[3]) / kPaperCellCounts[2];
  return static_cast<int>(std::lround(kPaperCellCounts[3] * std::pow(growth, stage - last)));
}

volume::Geometry phantom_geometry(const PhantomOptions& options) {
  volume::Geometry g;
  g.size = {options.size, options.size, options.size};
  g.spacing_um = Eigen::Vector3d::Constant(options.spacing_um);
  g.origin_um = Eigen::Vector3d::Zero();
  g.direction = Eigen::Matrix3d::Identity();
  return g;
}

Eigen::Vector3d phantom_centre_um(const PhantomOptions& options) {
  return Eigen::Vector3d::Constant(0.5 * (options.size - 1) * options.spacing_um);
}

double cell_radius_um(double tissue_volume_um3, int cells) {
  assert(cells > 0);
  return std::cbrt(3.0 * tissue_volume_um3 / (4.0 * std::numbers::pi * cells));
}

namespace {

/// Step 1 and 2: the body, scaled so that its voxel count follows the cell counts (the last stage
/// fills kLastStageFill of the grid), then split into two tissues: voxels within the epithelium
/// thickness of the medium form the outer layer.
std::vector<std::uint8_t> tissue_labels(const PhantomOptions& options, int stage,
                                        PhantomStage& out) {
  const int n = options.size;
  // The shape changes until t3 (the paper's last target state); later stages only grow.
  const auto shape = detail::body_shape(static_cast<double>(std::min(stage, 3)));
  const double grid_voxels = static_cast<double>(n) * n * n;
  const double target =
      kLastStageFill * grid_voxels * out.expected_cells / expected_cell_count(options.stages - 1);
  out.shape_scale = detail::calibrate_scale(shape, n, target);
  std::vector<std::uint8_t> labels;
  detail::rasterise(shape, out.shape_scale, n, &labels);

  const double thickness = epithelium_thickness_vox(n);
  out.epithelium_thickness_um = thickness * options.spacing_um;
  const auto d2 = detail::squared_distance_to_background(labels, n);
  const auto t2 = static_cast<float>(thickness * thickness);
  for (std::size_t v = 0; v < labels.size(); ++v) {
    if (labels[v] == 0) continue;
    labels[v] = static_cast<std::uint8_t>(d2[v] <= t2 ? PhantomLabel::kEpithelium
                                                      : PhantomLabel::kMesenchyme);
  }

  // World = grid centre + n·spacing·(scale · normalised position).
  const Eigen::Vector3d centre = phantom_centre_um(options);
  const double extent_um = n * options.spacing_um;
  for (const auto& p : shape.landmarks) {
    out.landmarks.push_back({p.name, centre + extent_um * out.shape_scale * p.position});
  }
  return labels;
}

/// The tissue volumes of the labelled grid.
void measure_tissues(const std::vector<std::uint8_t>& labels, PhantomStage& out) {
  std::int64_t epithelium = 0;
  std::int64_t mesenchyme = 0;
  for (const auto l : labels) {
    epithelium += l == static_cast<std::uint8_t>(PhantomLabel::kEpithelium) ? 1 : 0;
    mesenchyme += l == static_cast<std::uint8_t>(PhantomLabel::kMesenchyme) ? 1 : 0;
  }
  const double voxel_um3 = out.volume.geometry.voxel_volume_um3();
  out.tissue_voxels = epithelium + mesenchyme;
  out.epithelium_volume_um3 = static_cast<double>(epithelium) * voxel_um3;
  out.mesenchyme_volume_um3 = static_cast<double>(mesenchyme) * voxel_um3;
  out.tissue_volume_um3 = out.epithelium_volume_um3 + out.mesenchyme_volume_um3;
}

/// Step 3a: one detached blob of debris, far from the tissue.
void place_blob(const PhantomOptions& options, int stage, const Grid& grid,
                std::vector<std::uint8_t>& labels, PhantomStage& out) {
  const int n = grid.n;
  CounterRng rng(options.seed, kBlobStream | static_cast<std::uint64_t>(stage));
  const int margin = static_cast<int>(std::ceil(kBlobRadiusVox)) + 3;
  double clearance = blob_clearance_vox(n);
  std::array<int, 3> c{n / 2, n / 2, n / 2};
  for (int attempt = 0;; ++attempt) {
    // Relax the clearance every 500 misses; a crowded grid still gets a (closer) blob.
    if (attempt > 0 && attempt % 500 == 0) clearance = std::max(2.0, clearance - 1.0);
    c = draw_voxel(rng, n, margin);
    if (clear_ball(labels, grid, c[0], c[1], c[2], clearance + kBlobRadiusVox)) break;
  }
  const auto outlier = static_cast<std::uint8_t>(PhantomLabel::kOutlier);
  const int r = static_cast<int>(std::ceil(kBlobRadiusVox));
  for (int k = c[2] - r; k <= c[2] + r; ++k) {
    for (int j = c[1] - r; j <= c[1] + r; ++j) {
      for (int i = c[0] - r; i <= c[0] + r; ++i) {
        const auto d2 = static_cast<double>((i - c[0]) * (i - c[0]) + (j - c[1]) * (j - c[1]) +
                                            (k - c[2]) * (k - c[2]));
        if (d2 <= kBlobRadiusVox * kBlobRadiusVox) labels[grid.linear(i, j, k)] = outlier;
      }
    }
  }
  out.blob_centre_um = out.volume.geometry.index_to_world(Eigen::Vector3d(c[0], c[1], c[2]));
  out.blob_radius_um = kBlobRadiusVox * options.spacing_um;
}

/// Step 3b: single-voxel speckles in the medium, clear of tissue and blob.
void place_speckles(const PhantomOptions& options, int stage, const Grid& grid,
                    std::vector<std::uint8_t>& labels, PhantomStage& out) {
  const auto outlier = static_cast<std::uint8_t>(PhantomLabel::kOutlier);
  CounterRng rng(options.seed, kSpeckleStream | static_cast<std::uint64_t>(stage));
  for (int placed = 0, attempt = 0; placed < kSpeckleCount && attempt < 100000; ++attempt) {
    const auto c = draw_voxel(rng, grid.n, 2);
    if (!clear_ball(labels, grid, c[0], c[1], c[2], kSpeckleClearanceVox)) continue;
    labels[grid.linear(c[0], c[1], c[2])] = outlier;
    out.speckles_um.push_back(
        out.volume.geometry.index_to_world(Eigen::Vector3d(c[0], c[1], c[2])));
    ++placed;
  }
}

/// The mean grey level of a label (outliers get the blob's; speckles are lifted afterwards).
double label_grey(std::uint8_t label, const GreyLevels& grey) {
  switch (static_cast<PhantomLabel>(label)) {
    case PhantomLabel::kMedium:
      return grey.medium;
    case PhantomLabel::kEpithelium:
      return grey.epithelium;
    case PhantomLabel::kMesenchyme:
      return grey.mesenchyme;
    case PhantomLabel::kOutlier:
      return grey.blob;
  }
  return grey.medium;
}

/// Step 4: grey values with Gaussian noise, one RNG substream per slice, rounded to uint16.
void render_grey(const PhantomOptions& options, int stage, const Grid& grid,
                 const std::vector<std::uint8_t>& labels, PhantomStage& out) {
  const GreyLevels grey;
  const int n = grid.n;
  out.volume.source_pixel_type = volume::PixelType::kUInt16;
  out.volume.values.resize(labels.size());
  for (int k = 0; k < n; ++k) {
    CounterRng rng(options.seed, kNoiseStream | static_cast<std::uint64_t>(stage),
                   static_cast<std::uint64_t>(k));
    for (int j = 0; j < n; ++j) {
      for (int i = 0; i < n; ++i) {
        const std::size_t v = grid.linear(i, j, k);
        const double value =
            std::round(label_grey(labels[v], grey) + grey.noise_sigma * rng.normal());
        out.volume.values[v] = static_cast<float>(std::clamp(value, 0.0, 65535.0));
      }
    }
  }
  for (const auto& s : out.speckles_um) {
    const Eigen::Vector3d index = out.volume.geometry.world_to_index(s);
    const auto v = grid.linear(static_cast<int>(std::lround(index.x())),
                               static_cast<int>(std::lround(index.y())),
                               static_cast<int>(std::lround(index.z())));
    // Keep the voxel's noise: speckle level plus the same deviation it drew.
    out.volume.values[v] += static_cast<float>(grey.speckle - grey.blob);
  }
}

}  // namespace

PhantomStage make_phantom_stage(const PhantomOptions& options, int stage) {
  assert(validate(options).has_value());
  assert(stage >= 0 && stage < options.stages);
  const Grid grid{options.size, static_cast<std::size_t>(options.size)};

  PhantomStage out;
  out.index = stage;
  out.time_h = stage * kStageIntervalH;
  out.expected_cells = expected_cell_count(stage);
  out.volume.geometry = phantom_geometry(options);

  std::vector<std::uint8_t> labels = tissue_labels(options, stage, out);  // 1. body, 2. tissues
  measure_tissues(labels, out);
  place_blob(options, stage, grid, labels, out);  // 3. outliers
  place_speckles(options, stage, grid, labels, out);
  render_grey(options, stage, grid, labels, out);  // 4. grey values

  out.labels.geometry = out.volume.geometry;
  out.labels.labels = std::move(labels);
  return out;
}

volume::Format stage_format(const PhantomOptions& options, int stage) {
  if (options.format) return *options.format;
  constexpr std::array<volume::Format, 4> kCycle{volume::Format::kDicom, volume::Format::kNrrd,
                                                 volume::Format::kNifti, volume::Format::kTiff};
  return kCycle[static_cast<std::size_t>(stage) % kCycle.size()];
}

std::string stage_file_name(volume::Format format, int stage) {
  std::string base = "stage" + std::to_string(stage);
  switch (format) {
    case volume::Format::kDicom:
      return base + "_dicom";
    case volume::Format::kNrrd:
      return base + ".nrrd";
    case volume::Format::kNifti:
      return base + ".nii.gz";
    case volume::Format::kMeta:
      return base + ".mha";
    case volume::Format::kTiff:
      return base + ".tif";
    case volume::Format::kAuto:
      break;
  }
  assert(false && "stage_file_name: kAuto has no file name");
  return base;
}

}  // namespace boodle::phantom
