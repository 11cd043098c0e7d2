#pragma once
/// Reading and writing volumes through ITK: DICOM series, NRRD, NIfTI, MetaImage, TIFF stacks.
/// Every reader keeps spacing, origin and direction, and every failure names the path, what is
/// wrong and what was expected.

#include <Eigen/Core>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "boodle/core/error.hpp"
#include "boodle/core/progress.hpp"
#include "boodle/volume/volume.hpp"

namespace boodle::volume {

enum class Format { kAuto, kDicom, kNrrd, kNifti, kMeta, kTiff };
[[nodiscard]] const char* to_string(Format f);
/// "dicom", "nrrd", "nifti", "meta"/"mha", "tiff". Errors list the accepted names.
[[nodiscard]] Expected<Format> parse_format(const std::string& name);

/// The bytes per voxel that a read and the import pipeline hold beyond the file's own voxels:
/// four float grids at the pipeline's peak (the read volume, its ITK copy, the filtered copy or
/// the float mask of the downsample stage, and the uint8 labels rounded up to a float grid).
inline constexpr std::uint64_t kWorkingBytesPerVoxel = 16;
/// The default memory budget is physical memory divided by this: half, because the estimate
/// above is already a peak, and the system, its page cache and the other programs of a
/// biologist's workstation (the viewer, the browser) need the rest.
inline constexpr std::uint64_t kMemoryBudgetDivisor = 2;
/// The budget when the system does not report its memory (sysconf fails): 4 GB.
inline constexpr std::uint64_t kFallbackMemoryBudgetBytes = 4'000'000'000;

/// Physical memory (sysconf(_SC_PHYS_PAGES) × page size) / kMemoryBudgetDivisor, in bytes.
[[nodiscard]] std::uint64_t default_memory_budget_bytes();

/// A budget given in GB (10^9 bytes), as `--max-memory` takes it: kInvalidArgument unless it
/// is finite and positive (and below 2^64 bytes).
[[nodiscard]] Expected<std::uint64_t> memory_budget_from_gb(double gb);

struct ReadOptions {
  /// Required when a DICOM folder holds several series: a SeriesInstanceUID (or a unique prefix).
  std::string dicom_series;
  /// Overrides the file's voxel spacing (µm), for formats that do not store it reliably (TIFF).
  std::optional<Eigen::Vector3d> spacing_um;
  /// The most memory, in bytes, reading (and processing) the volume may take: an image whose
  /// header declares more is refused before any voxel is read. nullopt:
  /// default_memory_budget_bytes(). `boodle import --max-memory GB` sets it.
  std::optional<std::uint64_t> memory_budget_bytes;
  /// The estimate is voxels × (the file's bytes per voxel + this).
  std::uint64_t working_bytes_per_voxel = kWorkingBytesPerVoxel;
};

/// What an input path resolves to, before any voxel is decoded.
struct SourceInfo {
  Format format = Format::kAuto;
  /// Every file whose bytes make up the volume (header and data files, DICOM slices in order).
  std::vector<std::filesystem::path> files;
  /// For DICOM: the chosen SeriesInstanceUID.
  std::string series_uid;
};

/// Resolves `path` (a file, a DICOM folder, or a folder of numbered TIFF slices) to its files.
[[nodiscard]] Expected<SourceInfo> inspect_source(const std::filesystem::path& path,
                                                  const ReadOptions& options = {});

/// What `path` looks like to a folder browser, cheaply and without decoding: a file by its
/// extension (or the DICOM "DICM" preamble for a file without one), a folder as a TIFF stack or a
/// DICOM series when one of its first kGuessFilesLooked files is a .tif/.tiff or a DICOM file.
/// kAuto: it does not look like a volume. A guess: inspect_source and read_volume decide.
[[nodiscard]] Format guess_format(const std::filesystem::path& path);
/// The files of a folder that guess_format looks at.
inline constexpr int kGuessFilesLooked = 64;

/// Reads a 3D volume. Rejects 2D images, 4D images, zero or negative spacing, DICOM slices
/// with uneven gaps, and slices of different sizes, each with a clear message. A gantry-tilted
/// DICOM series is resampled onto a regular grid along the slice normal, and a
/// "warning: ... gantry tilt of X degrees ..." note goes to `progress`. NRRD and MetaImage headers
/// are checked by Boodle before ITK sees them (dimension, sizes, type, components, spacing, the
/// raw data's length) and every image is held to the options' memory budget before any voxel
/// is allocated; see docs/import.md.
[[nodiscard]] Expected<Volume> read_volume(const std::filesystem::path& path,
                                           const ReadOptions& options = {},
                                           Progress* progress = nullptr);

/// The largest gantry tilt a DICOM series may be written with (degrees, exclusive).
inline constexpr double kMaxGantryTiltDeg = 60.0;

struct WriteOptions {
  Format format = Format::kAuto;  ///< kAuto: from the extension (a folder for DICOM)
  PixelType pixel_type = PixelType::kFloat32;
  bool compress = true;
  /// DICOM only: write the series as a CT scanner with its gantry tilted by this angle
  /// (degrees, |tilt| < kMaxGantryTiltDeg) does. Slice k's ImagePositionPatient moves along the
  /// column direction (the grid's j axis) by tan(tilt) × the slice's height above the first
  /// slice along the slice normal, and GantryDetectorTilt (0018,1120) holds the angle. The
  /// voxels are written as given, so they must be the scanner's samples at those slid
  /// positions. For test series (synthetic tilted CT); 0 writes the grid as it is.
  double gantry_tilt_deg = 0.0;
};

/// Writes a volume. DICOM writes one file per slice into the folder `path` (CT modality, with
/// ImagePositionPatient and ImageOrientationPatient per slice, so the geometry survives).
/// TIFF writes a multi-page stack with an ImageJ description carrying the spacing in µm.
[[nodiscard]] Expected<void> write_volume(const Volume& volume, const std::filesystem::path& path,
                                          const WriteOptions& options = {});

/// A grey grid the project store wrote (a scan's "grey" blob): a float32 NRRD, raw or gzip, is
/// read straight into the result's values (no copy through an ITK image); anything else as
/// read_volume reads it. The same voxels and geometry as read_volume.
[[nodiscard]] Expected<Volume> read_stored_volume(const std::filesystem::path& path);

/// Label maps as (compressed) NRRD/NIfTI/MHA via ITK, uint8. A uint8 NRRD is read straight into
/// the result's labels.
[[nodiscard]] Expected<void> write_labels(const LabelVolume& labels,
                                          const std::filesystem::path& path);
[[nodiscard]] Expected<LabelVolume> read_labels(const std::filesystem::path& path);

}  // namespace boodle::volume
