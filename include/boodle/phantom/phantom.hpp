#pragma once
/// The demo phantom: a deterministic synthetic micro-CT time series that resembles the region of a
/// chick embryo in the paper's mock experiment (Fig. 7: 219, 889 and 1296 cells at t0, t2, t3,
/// target states about 12 h apart, two cell types).
///
/// Each stage is a blobby body (a bending, elongating trunk of metaballs, two lateral buds and a
/// dorsal ridge) made of two tissues, an outer epithelium-like layer and a mesenchyme-like core,
/// in a low-density medium, with Gaussian noise, a few single-voxel bright speckles and one small
/// detached blob (debris for outlier removal to remove). The shape is scaled per stage, by a
/// deterministic secant search on the voxel count, so that the tissue volumes follow the cell
/// counts 219 : 554 : 889 : 1296.
///
/// All lengths are micrometres in the LPS world frame (see boodle/volume/volume.hpp).

#include <Eigen/Core>
#include <Eigen/LU>  // volume.hpp uses inverse() and determinant()
#include <array>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "boodle/core/error.hpp"
#include "boodle/core/progress.hpp"
#include "boodle/volume/io.hpp"
#include "boodle/volume/volume.hpp"

namespace boodle::phantom {

/// Grey values of the classes (uint16 CT-like units) and the noise. The gaps between classes are
/// 12.5 σ or more, so Otsu with two tissue classes recovers the classes almost without error.
struct GreyLevels {
  double medium = 400.0;       ///< surrounding low-density medium
  double epithelium = 1400.0;  ///< tissue A: the outer layer
  double mesenchyme = 2400.0;  ///< tissue B: the inner core
  double speckle = 4000.0;     ///< single-voxel bright outliers in the medium
  double blob = 2400.0;        ///< the detached debris blob (tissue-like density)
  double noise_sigma = 80.0;   ///< standard deviation of the additive Gaussian noise
};

/// Labels of the ground-truth label map.
enum class PhantomLabel : std::uint8_t {
  kMedium = 0,
  kEpithelium = 1,
  kMesenchyme = 2,
  kOutlier = 3,  ///< a speckle or the detached blob
};

/// The paper's cell counts (t0, t2, t3) with t1 = 554 between t0 and t2.
constexpr std::array<int, 4> kPaperCellCounts{219, 554, 889, 1296};
/// Hours between stages (the paper's target states are "about 12 h apart").
constexpr double kStageIntervalH = 12.0;
/// Number of single-voxel speckles per stage.
constexpr int kSpeckleCount = 20;
/// Tissue volume of the last stage (options.stages - 1) as a fraction of the grid volume; the
/// other stages follow by the cell-count ratio. At 128³ the t3 body spans ~83 % of the grid along
/// x and z and keeps >= 11 voxels from every face. The shape changes until t3, then only grows.
constexpr double kLastStageFill = 0.075;
/// Limits of PhantomOptions.
constexpr int kMaxStages = 8;
constexpr int kMinSize = 48;
constexpr int kMaxSize = 512;

/// What to generate. `format` forces one file format for every stage; without it the stages
/// cycle DICOM, NRRD, NIfTI, TIFF so that every reader is exercised.
struct PhantomOptions {
  int stages = 4;          ///< 1..kMaxStages
  int size = 128;          ///< voxels along each axis, kMinSize..kMaxSize
  std::uint64_t seed = 1;  ///< noise, speckle and blob positions
  std::optional<volume::Format> format;
  double spacing_um = 4.0;  ///< isotropic voxel size
};

/// Checks the ranges of PhantomOptions; errors name the option and the accepted range.
[[nodiscard]] Expected<void> validate(const PhantomOptions& options);

/// A named anatomical point, LPS µm.
struct Landmark {
  std::string name;
  Eigen::Vector3d position_um = Eigen::Vector3d::Zero();
};

/// One generated stage with its ground truth.
struct PhantomStage {
  int index = 0;
  double time_h = 0.0;             ///< index * kStageIntervalH
  volume::Volume volume;           ///< integer grey values in [0, 65535], source type kUInt16
  volume::LabelVolume labels;      ///< PhantomLabel per voxel, on the same grid
  double tissue_volume_um3 = 0.0;  ///< epithelium + mesenchyme (outliers excluded)
  double epithelium_volume_um3 = 0.0;
  double mesenchyme_volume_um3 = 0.0;
  std::int64_t tissue_voxels = 0;
  int expected_cells = 0;    ///< kPaperCellCounts, extrapolated beyond stage 3
  double shape_scale = 1.0;  ///< the calibrated linear scale of the body
  double epithelium_thickness_um = 0.0;
  std::vector<Landmark> landmarks;  ///< apex, base, left_bud, right_bud, core, dorsal_ridge
  std::vector<Eigen::Vector3d> speckles_um;  ///< centres of the speckle voxels
  Eigen::Vector3d blob_centre_um = Eigen::Vector3d::Zero();
  double blob_radius_um = 0.0;
};

/// The expected cell count of `stage`: the paper's counts for stages 0..3, then growing by the
/// t2 → t3 ratio per stage.
[[nodiscard]] int expected_cell_count(int stage);

/// The grid of every stage: `size`³ voxels of `spacing_um`, identity direction, origin (0,0,0).
/// The origin is zero because TIFF stores none: a reader puts a TIFF stack at the origin, so with
/// a zero origin every stage, in every format, and the landmarks share one frame.
[[nodiscard]] volume::Geometry phantom_geometry(const PhantomOptions& options);
/// World position (LPS µm) of the grid centre, about which the body is placed and scaled.
[[nodiscard]] Eigen::Vector3d phantom_centre_um(const PhantomOptions& options);

/// Generates one stage. Pure and deterministic: the same options and stage give identical voxels.
/// Precondition: validate(options) succeeded and 0 <= stage < options.stages.
[[nodiscard]] PhantomStage make_phantom_stage(const PhantomOptions& options, int stage);

/// The cell radius r (µm) for which tissue_volume_um3 / (4/3 π r³) == cells.
[[nodiscard]] double cell_radius_um(double tissue_volume_um3, int cells);

/// The file format of `stage`: options.format, or DICOM, NRRD, NIfTI, TIFF cycling.
[[nodiscard]] volume::Format stage_format(const PhantomOptions& options, int stage);
/// The file or folder name of a stage: "stage0_dicom", "stage1.nrrd", "stage2.nii.gz",
/// "stage3.tif", "stage4.mha".
[[nodiscard]] std::string stage_file_name(volume::Format format, int stage);

/// A 3D Slicer markups file (schema v1.0.3): one "Fiducial" markup in LPS, positions in mm.
[[nodiscard]] std::string landmarks_to_markups_json(const std::vector<Landmark>& landmarks);

/// The ground truth of one written stage.
struct StageRecord {
  int index = 0;
  double time_h = 0.0;
  volume::Format format = volume::Format::kAuto;
  std::string path;            ///< relative to the phantom folder
  std::string landmarks_path;  ///< relative to the phantom folder
  volume::Geometry geometry;
  double tissue_volume_um3 = 0.0;
  double epithelium_volume_um3 = 0.0;
  double mesenchyme_volume_um3 = 0.0;
  int expected_cells = 0;
  double shape_scale = 1.0;
  std::vector<Landmark> landmarks;
  std::vector<Eigen::Vector3d> speckles_um;
  Eigen::Vector3d blob_centre_um = Eigen::Vector3d::Zero();
  double blob_radius_um = 0.0;
};

/// What write_phantom wrote; phantom.json holds the same.
struct PhantomManifest {
  std::filesystem::path root;  ///< the output folder (not stored in phantom.json)
  std::uint64_t seed = 1;
  double spacing_um = 4.0;
  int size = 128;
  GreyLevels grey;
  double cell_radius_um = 0.0;  ///< tissue volume / cell volume == 219 at stage 0
  double epithelium_thickness_um = 0.0;
  std::vector<StageRecord> stages;
};

/// The record of a generated stage, before it is written.
[[nodiscard]] StageRecord make_record(const PhantomOptions& options, const PhantomStage& stage);

/// phantom.json text for a manifest.
[[nodiscard]] std::string manifest_to_json(const PhantomManifest& manifest);
/// Reads <dir>/phantom.json (or the given file). Errors name the file and JSON pointer.
[[nodiscard]] Expected<PhantomManifest> read_manifest(const std::filesystem::path& path);

/// Writes every stage (volume, <stage>.mrk.json) and then phantom.json into `out_dir`, creating
/// it. Each file (and the DICOM folder) is written beside its target and renamed into place, so
/// a crash leaves either the old file or the new one; phantom.json comes last.
[[nodiscard]] Expected<PhantomManifest> write_phantom(const std::filesystem::path& out_dir,
                                                      const PhantomOptions& options,
                                                      Progress* progress = nullptr);

}  // namespace boodle::phantom
