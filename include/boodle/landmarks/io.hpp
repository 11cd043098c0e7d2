#pragma once
/// Landmark file formats, read and write. Every reader converts into Boodle's frame: LPS, µm.
///
/// Per format (extension): the frame, then the unit, each used when the file declares none.
/// - Slicer JSON (.mrk.json, .json): "coordinateSystem", else LPS (Slicer since 4.11);
///   "coordinateUnits" ("mm" or "um"), else mm.
/// - Slicer fcsv (.fcsv): "# CoordinateSystem" (0 or RAS: RAS; 1 or LPS: LPS), else RAS (files
///   before Slicer 4.11); mm.
/// - IDAV pts (.pts): LPS, i.e. the data's own frame taken as is; mm.
/// - MNI tag (.tag): RAS (MINC world space); mm.
/// - 3D TPS (.tps): LPS (the data's own frame); mm, times the file's SCALE=.
/// - Morphologika (.txt): LPS (the data's own frame); mm.
///
/// PTS, TPS and Morphologika declare no unit. They are usually digitised on meshes or volumes
/// exported from CT in millimetres, so mm is the default; pass `unit_um` when a file is in other
/// units (e.g. 1.0 for µm). An explicit `unit_um` or `coordinate_system` overrides what a file
/// declares. Writers use the same defaults and accept the same overrides.
///
/// Formats without landmark names (TPS, Morphologika) label landmarks "1".."N" on read and drop
/// labels on write; only Slicer JSON and fcsv keep visibility and descriptions. Curves are kept
/// by Slicer JSON (Curve, ClosedCurve; a Line reads as a curve) and TPS (CURVES=, open curves);
/// writing a curve to a point-only format is an error (kUnsupported).
///
/// Text that is not UTF-8 is decoded as Latin-1 with a warning, not refused (see
/// parse_landmark_specimens).
///
/// Parse errors are kFormat with where = "path:line" (or "path#/json/pointer" for JSON), what is
/// wrong, and the expected syntax.

#include <cstddef>
#include <filesystem>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "boodle/core/error.hpp"
#include "boodle/landmarks/landmark.hpp"

namespace boodle::landmarks {

enum class LandmarkFormat { kSlicerJson, kFcsv, kPts, kMniTag, kTps, kMorphologika };

[[nodiscard]] const char* to_string(LandmarkFormat format);
/// Parses a format name: "mrk.json"/"json"/"slicer", "fcsv", "pts", "tag", "tps", "morphologika".
[[nodiscard]] Expected<LandmarkFormat> parse_landmark_format(std::string_view name);
/// The format for a path's extension. ".txt" is Morphologika (the tool's usual extension).
[[nodiscard]] Expected<LandmarkFormat> format_from_path(const std::filesystem::path& path);

/// The µm per file unit a format assumes when neither the file nor the caller says otherwise.
[[nodiscard]] double default_unit_um(LandmarkFormat format);
/// The frame a format assumes when the file declares none.
[[nodiscard]] CoordinateSystem default_coordinate_system(LandmarkFormat format);

struct ReadOptions {
  std::optional<LandmarkFormat> format;  ///< nullopt: from the extension
  std::optional<double> unit_um;         ///< µm per file unit; overrides the file and the default
  std::optional<CoordinateSystem> coordinate_system;  ///< overrides the file and the default
  std::size_t specimen = 0;  ///< which individual of a multi-specimen TPS/Morphologika file
};

struct WriteOptions {
  std::optional<LandmarkFormat> format;  ///< nullopt: from the extension
  std::optional<double> unit_um;         ///< µm per file unit; nullopt: the format's default
  /// nullopt: LPS for Slicer JSON and fcsv (what Slicer writes since 4.11), RAS for MNI tag,
  /// LPS for the others.
  std::optional<CoordinateSystem> coordinate_system;
};

/// Parses every specimen in `text` (one set for single-set formats). `source` names the text in
/// errors and becomes the set name where the file gives none. Lines that are not valid UTF-8
/// are decoded as Latin-1 (ISO 8859-1), so every label, description and name is UTF-8; each
/// such line adds a warning "source:line: ..." to `warnings` when it is given (nullptr: the
/// caller does not want them).
[[nodiscard]] Expected<std::vector<LandmarkSet>> parse_landmark_specimens(
    std::string_view text, LandmarkFormat format, std::string_view source,
    const ReadOptions& options = {}, std::vector<std::string>* warnings = nullptr);

/// Parses one set: the options' specimen. Warnings as for parse_landmark_specimens.
[[nodiscard]] Expected<LandmarkSet> parse_landmarks(std::string_view text, LandmarkFormat format,
                                                    std::string_view source,
                                                    const ReadOptions& options = {},
                                                    std::vector<std::string>* warnings = nullptr);

/// Reads a file; the set is named after the file's stem unless the file names it (a stem that
/// is not UTF-8 is decoded as Latin-1, with a warning). Warnings as for parse_landmark_specimens.
[[nodiscard]] Expected<LandmarkSet> read_landmarks(const std::filesystem::path& path,
                                                   const ReadOptions& options = {},
                                                   std::vector<std::string>* warnings = nullptr);
[[nodiscard]] Expected<std::vector<LandmarkSet>> read_landmark_specimens(
    const std::filesystem::path& path, const ReadOptions& options = {},
    std::vector<std::string>* warnings = nullptr);

/// Renders sets in a format. Several sets only for TPS and Morphologika (specimens).
[[nodiscard]] Expected<std::string> format_landmark_specimens(std::span<const LandmarkSet> sets,
                                                              LandmarkFormat format,
                                                              const WriteOptions& options = {});
[[nodiscard]] Expected<std::string> format_landmarks(const LandmarkSet& set, LandmarkFormat format,
                                                     const WriteOptions& options = {});

/// Writes a file atomically (temp file, fsync, rename).
[[nodiscard]] Expected<void> write_landmarks(const LandmarkSet& set,
                                             const std::filesystem::path& path,
                                             const WriteOptions& options = {});

}  // namespace boodle::landmarks
