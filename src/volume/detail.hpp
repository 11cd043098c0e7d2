#pragma once
// Internal pieces of the volume readers and writers.

#include <itkImageIOBase.h>

#include <filesystem>
#include <string>
#include <vector>

#include "boodle/core/error.hpp"
#include "boodle/core/progress.hpp"
#include "boodle/volume/io.hpp"

namespace boodle::volume::detail {

namespace fs = std::filesystem;

/// Reads one file through the given ITK ImageIO, with all geometry and shape checks.
Expected<Volume> read_itk_file(itk::ImageIOBase* io, const fs::path& path, Progress* progress);
/// Maps an ITK component type to ours.
PixelType pixel_type_of(itk::IOComponentEnum component);
/// Checks a geometry read from a file: 3D, positive spacing, invertible direction.
Expected<void> check_geometry(const Geometry& g, const std::string& where);

// DICOM (dicom.cpp)
struct DicomSeries {
  std::string uid;
  std::vector<fs::path> files;  ///< sorted along the slice normal
};
Expected<DicomSeries> find_dicom_series(const fs::path& folder, const std::string& wanted_uid);
bool looks_like_dicom(const fs::path& file);
/// Checks the first slice's shape tags, the memory budget and the slice positions, then reads
/// the series. A gantry-tilted series is resampled onto a grid along the slice normal, with a
/// "warning: ..." note to `progress` naming the tilt angle; uneven slice gaps are refused.
Expected<Volume> read_dicom_series(const DicomSeries& series, const ReadOptions& options,
                                   Progress* progress);
/// Writes one int16 CT file per slice; options.gantry_tilt_deg slides the slices as a tilted
/// gantry does (see WriteOptions).
Expected<void> write_dicom_series(const Volume& v, const fs::path& folder,
                                  const WriteOptions& options);

// TIFF (tiff.cpp)
struct TiffInfo {
  std::int64_t width = 0, height = 0, pages = 0;
  std::uint64_t bytes_per_sample = 1;  ///< BitsPerSample / 8 (8, 16, 32 or 64 bits)
  bool has_imagej_spacing = false;
  Eigen::Vector3d spacing_um{1.0, 1.0, 1.0};
};
Expected<TiffInfo> inspect_tiff(const fs::path& file);
std::vector<fs::path> numbered_tiff_slices(const fs::path& folder);
Expected<Volume> read_tiff(const std::vector<fs::path>& files, const ReadOptions& options,
                           Progress* progress);
Expected<void> write_tiff(const Volume& v, const fs::path& path, PixelType type);

/// Turns an ITK exception into one clear line.
std::string itk_message(const std::exception& e);

}  // namespace boodle::volume::detail
