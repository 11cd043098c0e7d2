#pragma once
// Shared pieces of the landmark readers and writers.

#include <fmt/format.h>

#include <Eigen/Core>
#include <charconv>
#include <cmath>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "boodle/core/text.hpp"
#include "boodle/landmarks/io.hpp"

namespace boodle::landmarks::io_detail {

/// The lines of a text with their 1-based numbers. Every '\r' is dropped: files edited on
/// Windows end lines with CR LF, and some Slicer versions leave a stray CR inside a line.
struct Line {
  std::size_t number = 0;
  std::string text;
};
std::vector<Line> split_lines(std::string_view text);

/// Reads the lines of a text in order, passing over blank lines and, when `comment` is set,
/// lines whose first non-blank character it is. The line-oriented readers (pts, tag, tps,
/// Morphologika) walk their files with it, so every error names the line it read.
class LineCursor {
 public:
  explicit LineCursor(std::string_view text, std::optional<char> comment = std::nullopt)
      : lines_(split_lines(text)), comment_(comment) {}
  /// The next line with content, consumed; nullptr at the end of the text.
  const Line* next();
  /// The number of the text's last line, or `if_empty` for a text without lines: where an
  /// error about the text ending too early points.
  [[nodiscard]] std::size_t last_number(std::size_t if_empty = 1) const {
    return lines_.empty() ? if_empty : lines_.back().number;
  }

 private:
  std::vector<Line> lines_;
  std::optional<char> comment_;
  std::size_t next_ = 0;
};

using text::split_ws;
using text::trim;
bool iequals(std::string_view a, std::string_view b);
bool istarts_with(std::string_view s, std::string_view prefix);

/// A whole token as a finite double ("+1.5", "-2e3"); nullopt otherwise.
std::optional<double> parse_double(std::string_view s);
std::optional<long long> parse_int(std::string_view s);

/// Three whole numbers, `tokens` being exactly the x, y and z tokens of line `line`: fails with
/// "'TOKEN' is not a number" at source:line, `expected` saying what the line should hold.
Expected<Eigen::Vector3d> parse_xyz(std::span<const std::string_view> tokens,
                                    std::string_view source, std::size_t line,
                                    std::string_view expected);

/// Every byte of `s` as the Latin-1 (ISO 8859-1) character of that number, in UTF-8.
std::string latin1_to_utf8(std::string_view s);
/// nullopt when `text` is UTF-8. Otherwise the text with each line that is not UTF-8 decoded
/// as Latin-1, and one warning per such line naming "source:line" appended to `warnings`
/// (when given). Labels, descriptions and names must be UTF-8 for the store's JSON.
std::optional<std::string> decode_non_utf8_lines(std::string_view text, std::string_view source,
                                                 std::vector<std::string>* warnings);

/// Shortest text that parses back to exactly `v`.
std::string format_double(double v);

/// Error helpers: kFormat at "source:line".
inline Error syntax_error(std::string_view source, std::size_t line, std::string what,
                          std::string expected) {
  return make_error(ErrorCode::kFormat, fmt::format("{}:{}", source, line), std::move(what),
                    std::move(expected));
}

/// The unit and frame of a file's coordinates.
struct FileFrame {
  double unit_um = 1.0;  ///< µm per file unit
  CoordinateSystem cs = CoordinateSystem::kLps;
};
/// The options' unit and frame where they give one, the format's defaults otherwise
/// (`Options` is ReadOptions or WriteOptions).
template <class Options>
FileFrame file_frame(LandmarkFormat format, const Options& options) {
  return {options.unit_um.value_or(default_unit_um(format)),
          options.coordinate_system.value_or(default_coordinate_system(format))};
}

/// File coordinates → LPS µm.
inline Eigen::Vector3d to_world(const Eigen::Vector3d& file, double unit_um, CoordinateSystem cs) {
  return convert(file * unit_um, cs, CoordinateSystem::kLps);
}
inline Eigen::Vector3d to_world(const Eigen::Vector3d& file, const FileFrame& frame) {
  return to_world(file, frame.unit_um, frame.cs);
}
/// LPS µm → file coordinates.
inline Eigen::Vector3d from_world(const Eigen::Vector3d& world_um, double unit_um,
                                  CoordinateSystem cs) {
  return convert(world_um, CoordinateSystem::kLps, cs) / unit_um;
}
inline Eigen::Vector3d from_world(const Eigen::Vector3d& world_um, const FileFrame& frame) {
  return from_world(world_um, frame.unit_um, frame.cs);
}

Expected<double> checked_unit(std::optional<double> unit_um, double fallback);

Expected<void> require_points_only(std::span<const LandmarkSet> sets, LandmarkFormat format);

// Readers: `source` names the text in errors and is the set name where the file names none.
Expected<std::vector<LandmarkSet>> parse_slicer_json(std::string_view text, std::string_view source,
                                                     const ReadOptions& options);
Expected<std::vector<LandmarkSet>> parse_fcsv(std::string_view text, std::string_view source,
                                              const ReadOptions& options);
Expected<std::vector<LandmarkSet>> parse_pts(std::string_view text, std::string_view source,
                                             const ReadOptions& options);
Expected<std::vector<LandmarkSet>> parse_mni_tag(std::string_view text, std::string_view source,
                                                 const ReadOptions& options);
Expected<std::vector<LandmarkSet>> parse_tps(std::string_view text, std::string_view source,
                                             const ReadOptions& options);
Expected<std::vector<LandmarkSet>> parse_morphologika(std::string_view text,
                                                      std::string_view source,
                                                      const ReadOptions& options);

Expected<std::string> write_slicer_json(const LandmarkSet& set, const WriteOptions& options);
Expected<std::string> write_fcsv(const LandmarkSet& set, const WriteOptions& options);
Expected<std::string> write_pts(const LandmarkSet& set, const WriteOptions& options);
Expected<std::string> write_mni_tag(const LandmarkSet& set, const WriteOptions& options);
Expected<std::string> write_tps(std::span<const LandmarkSet> sets, const WriteOptions& options);
Expected<std::string> write_morphologika(std::span<const LandmarkSet> sets,
                                         const WriteOptions& options);

}  // namespace boodle::landmarks::io_detail
