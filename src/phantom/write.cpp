#include <filesystem>
#include <string>

#include "boodle/core/fs.hpp"
#include "boodle/phantom/phantom.hpp"

namespace boodle::phantom {
namespace {

namespace fs = std::filesystem;

Error fs_error(const fs::path& path, const std::string& what, const std::error_code& ec) {
  return make_error(ErrorCode::kIo, path.string(), what + ": " + ec.message());
}

/// Writes a stage volume beside `target` and renames it into place. A DICOM series is a folder:
/// the new folder is written whole, then swapped with the old one.
Expected<void> write_stage_volume(const volume::Volume& volume, const fs::path& target,
                                  volume::Format format) {
  volume::WriteOptions wo;
  wo.format = format;
  wo.pixel_type = volume::PixelType::kUInt16;
  wo.compress = true;
  const fs::path tmp = temp_path_beside(target);
  std::error_code ec;
  if (format == volume::Format::kDicom) {
    fs::create_directories(tmp, ec);
    if (ec) return fs_error(tmp, "cannot create folder", ec);
  }
  if (auto w = volume::write_volume(volume, tmp, wo); !w) {
    fs::remove_all(tmp, ec);
    return w.error();
  }
  if (format == volume::Format::kDicom) {
    for (const auto& entry : fs::directory_iterator(tmp, ec)) {
      if (auto s = fsync_file(entry.path()); !s) return s.error();
    }
    if (auto s = fsync_dir(tmp); !s) return s.error();
    // rename() cannot replace a non-empty folder: move the old one aside first.
    if (fs::exists(target, ec)) {
      const fs::path old = temp_path_beside(target);
      fs::rename(target, old, ec);
      if (ec) return fs_error(target, "cannot move the old series aside", ec);
      fs::rename(tmp, target, ec);
      if (ec) return fs_error(target, "cannot move the new series into place", ec);
      fs::remove_all(old, ec);
    } else {
      fs::rename(tmp, target, ec);
      if (ec) return fs_error(target, "cannot move the new series into place", ec);
    }
  } else {
    if (auto s = fsync_file(tmp); !s) return s.error();
    if (fs::is_directory(target, ec)) fs::remove_all(target, ec);
    fs::rename(tmp, target, ec);
    if (ec) {
      fs::remove(tmp, ec);
      return fs_error(target, "cannot move the new file into place", ec);
    }
  }
  return fsync_dir(target.parent_path());
}

}  // namespace

Expected<PhantomManifest> write_phantom(const fs::path& out_dir, const PhantomOptions& options,
                                        Progress* progress) {
  if (auto v = validate(options); !v) return v.error();
  NullProgress null_progress;
  Progress& report = progress != nullptr ? *progress : null_progress;

  std::error_code ec;
  fs::create_directories(out_dir, ec);
  if (ec) return fs_error(out_dir, "cannot create the output folder", ec);
  if (!fs::is_directory(out_dir, ec)) {
    return make_error(ErrorCode::kInvalidArgument, out_dir.string(), "is not a folder",
                      "a folder for the phantom");
  }

  PhantomManifest manifest;
  manifest.root = out_dir;
  manifest.seed = options.seed;
  manifest.size = options.size;
  manifest.spacing_um = options.spacing_um;

  report.begin("phantom");
  for (int k = 0; k < options.stages; ++k) {
    const PhantomStage stage = make_phantom_stage(options, k);
    if (k == 0) {
      manifest.cell_radius_um = cell_radius_um(stage.tissue_volume_um3, stage.expected_cells);
      manifest.epithelium_thickness_um = stage.epithelium_thickness_um;
    }
    report.update((k + 0.5) / options.stages);
    StageRecord record = make_record(options, stage);
    if (auto w = write_stage_volume(stage.volume, out_dir / record.path, record.format); !w) {
      return w.error();
    }
    if (auto w = write_file_atomic(out_dir / record.landmarks_path,
                                   landmarks_to_markups_json(stage.landmarks));
        !w) {
      return w.error();
    }
    manifest.stages.push_back(std::move(record));
    report.update((k + 1.0) / options.stages);
  }
  // Last, so a complete phantom.json means every stage it lists is on disk.
  if (auto w = write_file_atomic(out_dir / "phantom.json", manifest_to_json(manifest)); !w) {
    return w.error();
  }
  report.end(std::to_string(options.stages) + " stages written to " + out_dir.string());
  return manifest;
}

}  // namespace boodle::phantom
