#include "boodle/landmarks/io.hpp"

#include <algorithm>
#include <cassert>
#include <cctype>

#include "boodle/core/fs.hpp"
#include "boodle/core/units.hpp"
#include "io_detail.hpp"

namespace boodle::landmarks {

namespace io_detail {

std::vector<Line> split_lines(std::string_view text) {
  std::vector<Line> lines;
  std::size_t number = 1;
  std::string current;
  for (char c : text) {
    if (c == '\n') {
      lines.push_back({number++, std::move(current)});
      current.clear();
    } else if (c != '\r') {
      current.push_back(c);
    }
  }
  if (!current.empty()) lines.push_back({number, std::move(current)});
  return lines;
}

const Line* LineCursor::next() {
  while (next_ < lines_.size()) {
    const Line& line = lines_[next_++];
    const std::string_view t = trim(line.text);
    if (t.empty() || (comment_ && t.front() == *comment_)) continue;
    return &line;
  }
  return nullptr;
}

bool iequals(std::string_view a, std::string_view b) {
  return a.size() == b.size() && std::equal(a.begin(), a.end(), b.begin(), [](char x, char y) {
           return std::tolower(static_cast<unsigned char>(x)) ==
                  std::tolower(static_cast<unsigned char>(y));
         });
}

bool istarts_with(std::string_view s, std::string_view prefix) {
  return s.size() >= prefix.size() && iequals(s.substr(0, prefix.size()), prefix);
}

std::optional<double> parse_double(std::string_view s) {
  s = trim(s);
  if (!s.empty() && s.front() == '+') s.remove_prefix(1);
  if (s.empty()) return std::nullopt;
  double v = 0.0;
  const auto [ptr, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
  if (ec != std::errc() || ptr != s.data() + s.size() || !std::isfinite(v)) return std::nullopt;
  return v;
}

std::optional<long long> parse_int(std::string_view s) {
  s = trim(s);
  if (!s.empty() && s.front() == '+') s.remove_prefix(1);
  long long v = 0;
  const auto [ptr, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
  if (s.empty() || ec != std::errc() || ptr != s.data() + s.size()) return std::nullopt;
  return v;
}

Expected<Eigen::Vector3d> parse_xyz(std::span<const std::string_view> tokens,
                                    std::string_view source, std::size_t line,
                                    std::string_view expected) {
  assert(tokens.size() == 3);
  Eigen::Vector3d p;
  for (int a = 0; a < 3; ++a) {
    const std::string_view token = tokens[static_cast<std::size_t>(a)];
    const auto v = parse_double(token);
    if (!v)
      return syntax_error(source, line, fmt::format("'{}' is not a number", std::string(token)),
                          std::string(expected));
    p[a] = *v;
  }
  return p;
}

std::string format_double(double v) {
  char buf[64];
  const auto [ptr, ec] = std::to_chars(buf, buf + sizeof buf, v);
  (void)ec;
  return std::string(buf, ptr);
}

Expected<double> checked_unit(std::optional<double> unit_um, double fallback) {
  const double u = unit_um.value_or(fallback);
  if (!(u > 0.0) || !std::isfinite(u))
    return make_error(ErrorCode::kInvalidArgument, "unit_um", fmt::format("bad unit {}", u),
                      "a positive number of µm per file unit");
  return u;
}

Expected<void> require_points_only(std::span<const LandmarkSet> sets, LandmarkFormat format) {
  for (const auto& set : sets)
    for (const auto& l : set.landmarks)
      if (l.kind != LandmarkKind::kPoint)
        return make_error(ErrorCode::kUnsupported,
                          fmt::format("landmark set '{}', landmark '{}'", set.name, l.label),
                          fmt::format("{} files hold points only, not a {}", to_string(format),
                                      to_string(l.kind)),
                          "Slicer .mrk.json (or TPS for open curves)");
  return ok();
}

}  // namespace io_detail

namespace id = io_detail;

namespace {
/// The format that the options name, else the one the file name implies (`Options` is
/// ReadOptions or WriteOptions).
template <class Options>
Expected<LandmarkFormat> format_for(const std::filesystem::path& path, const Options& options) {
  if (options.format) return *options.format;
  return format_from_path(path);
}

/// Specimen `index` of the sets a file holds; kNotFound at `where` past the last one.
Expected<LandmarkSet> take_specimen(std::vector<LandmarkSet>& sets, std::size_t index,
                                    const std::string& where) {
  if (index >= sets.size())
    return make_error(ErrorCode::kNotFound, where,
                      fmt::format("no specimen {} (the file holds {})", index, sets.size()),
                      fmt::format("a specimen index below {}", sets.size()));
  return std::move(sets[index]);
}
}  // namespace

const char* to_string(LandmarkFormat format) {
  switch (format) {
    case LandmarkFormat::kSlicerJson:
      return "mrk.json";
    case LandmarkFormat::kFcsv:
      return "fcsv";
    case LandmarkFormat::kPts:
      return "pts";
    case LandmarkFormat::kMniTag:
      return "tag";
    case LandmarkFormat::kTps:
      return "tps";
    case LandmarkFormat::kMorphologika:
      return "morphologika";
  }
  return "?";
}

Expected<LandmarkFormat> parse_landmark_format(std::string_view name) {
  if (id::iequals(name, "mrk.json") || id::iequals(name, "json") || id::iequals(name, "slicer"))
    return LandmarkFormat::kSlicerJson;
  if (id::iequals(name, "fcsv")) return LandmarkFormat::kFcsv;
  if (id::iequals(name, "pts")) return LandmarkFormat::kPts;
  if (id::iequals(name, "tag") || id::iequals(name, "mni")) return LandmarkFormat::kMniTag;
  if (id::iequals(name, "tps")) return LandmarkFormat::kTps;
  if (id::iequals(name, "morphologika")) return LandmarkFormat::kMorphologika;
  return make_error(ErrorCode::kInvalidArgument, "landmark format",
                    "unknown format '" + std::string(name) + "'",
                    "mrk.json, fcsv, pts, tag, tps or morphologika");
}

Expected<LandmarkFormat> format_from_path(const std::filesystem::path& path) {
  std::string ext = path.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  if (ext == ".json") return LandmarkFormat::kSlicerJson;
  if (ext == ".fcsv") return LandmarkFormat::kFcsv;
  if (ext == ".pts") return LandmarkFormat::kPts;
  if (ext == ".tag") return LandmarkFormat::kMniTag;
  if (ext == ".tps") return LandmarkFormat::kTps;
  if (ext == ".txt") return LandmarkFormat::kMorphologika;
  return make_error(ErrorCode::kUnsupported, path.string(),
                    "unknown landmark file extension '" + ext + "'",
                    ".mrk.json, .json, .fcsv, .pts, .tag, .tps or .txt (Morphologika), or name "
                    "the format");
}

double default_unit_um(LandmarkFormat) { return kUmPerMm; }

CoordinateSystem default_coordinate_system(LandmarkFormat format) {
  switch (format) {
    case LandmarkFormat::kFcsv:
      return CoordinateSystem::kRas;
    case LandmarkFormat::kMniTag:
      return CoordinateSystem::kRas;
    default:
      return CoordinateSystem::kLps;
  }
}

Expected<std::vector<LandmarkSet>> parse_landmark_specimens(std::string_view text,
                                                            LandmarkFormat format,
                                                            std::string_view source,
                                                            const ReadOptions& options,
                                                            std::vector<std::string>* warnings) {
  if (options.unit_um) {
    if (auto u = id::checked_unit(options.unit_um, 1.0); !u) return u.error();
  }
  // Decoded, not refused: old Windows exporters write labels in Latin-1, and refusing the file
  // would lose a user's landmarks over a cosmetic byte. Decoding here, before any reader, makes
  // every label, description and set name UTF-8, as the store's JSON requires.
  const std::optional<std::string> decoded = id::decode_non_utf8_lines(text, source, warnings);
  if (decoded) text = *decoded;
  Expected<std::vector<LandmarkSet>> sets = [&]() -> Expected<std::vector<LandmarkSet>> {
    switch (format) {
      case LandmarkFormat::kSlicerJson:
        return id::parse_slicer_json(text, source, options);
      case LandmarkFormat::kFcsv:
        return id::parse_fcsv(text, source, options);
      case LandmarkFormat::kPts:
        return id::parse_pts(text, source, options);
      case LandmarkFormat::kMniTag:
        return id::parse_mni_tag(text, source, options);
      case LandmarkFormat::kTps:
        return id::parse_tps(text, source, options);
      case LandmarkFormat::kMorphologika:
        return id::parse_morphologika(text, source, options);
    }
    return make_error(ErrorCode::kInternal, std::string(source), "unknown format");
  }();
  if (!sets) return sets.error();
  for (const auto& s : *sets)
    if (auto v = validate(s); !v) return v.error();
  return sets;
}

Expected<LandmarkSet> parse_landmarks(std::string_view text, LandmarkFormat format,
                                      std::string_view source, const ReadOptions& options,
                                      std::vector<std::string>* warnings) {
  auto sets = parse_landmark_specimens(text, format, source, options, warnings);
  if (!sets) return sets.error();
  return take_specimen(*sets, options.specimen, std::string(source));
}

namespace {
/// "Gorilla.mrk.json" → "Gorilla". A file name is bytes on POSIX: one that is not UTF-8 is
/// read as Latin-1, like the text inside files, with a warning.
std::string stem_of(const std::filesystem::path& path, std::vector<std::string>* warnings) {
  std::string name = path.filename().string();
  std::string stem = path.stem().string();
  for (std::string_view ext : {".mrk.json", ".json", ".fcsv", ".pts", ".tag", ".tps", ".txt"}) {
    if (name.size() > ext.size() &&
        id::iequals(std::string_view(name).substr(name.size() - ext.size()), ext)) {
      stem = name.substr(0, name.size() - ext.size());
      break;
    }
  }
  if (boodle::text::is_utf8(stem)) return stem;
  if (warnings != nullptr)
    warnings->push_back(path.string() +
                        ": file name that is not valid UTF-8, read as Latin-1 (ISO 8859-1)");
  return id::latin1_to_utf8(stem);
}
}  // namespace

Expected<std::vector<LandmarkSet>> read_landmark_specimens(const std::filesystem::path& path,
                                                           const ReadOptions& options,
                                                           std::vector<std::string>* warnings) {
  auto format = format_for(path, options);
  if (!format) return format.error();
  auto text = read_file(path);
  if (!text) return text.error();
  // The stem names sets whose file gives no name; parsers get it through `source` otherwise.
  auto sets = parse_landmark_specimens(*text, *format, path.string(), options, warnings);
  if (!sets) return sets.error();
  const bool unnamed = std::any_of(sets->begin(), sets->end(),
                                   [&](const LandmarkSet& s) { return s.name == path.string(); });
  if (unnamed) {
    const std::string stem = stem_of(path, warnings);
    for (auto& s : *sets)
      if (s.name == path.string()) s.name = stem;
  }
  return sets;
}

Expected<LandmarkSet> read_landmarks(const std::filesystem::path& path,
                                     const ReadOptions& options,
                                     std::vector<std::string>* warnings) {
  auto sets = read_landmark_specimens(path, options, warnings);
  if (!sets) return sets.error();
  return take_specimen(*sets, options.specimen, path.string());
}

Expected<std::string> format_landmark_specimens(std::span<const LandmarkSet> sets,
                                                LandmarkFormat format,
                                                const WriteOptions& options) {
  if (auto u = id::checked_unit(options.unit_um, 1.0); !u) return u.error();
  for (const auto& s : sets)
    if (auto v = validate(s); !v) return v.error();
  const bool multi = format == LandmarkFormat::kTps || format == LandmarkFormat::kMorphologika;
  if (sets.empty() || (!multi && sets.size() != 1))
    return make_error(ErrorCode::kInvalidArgument, to_string(format),
                      fmt::format("{} landmark sets given", sets.size()),
                      multi ? "at least one set"
                            : "exactly one set (only TPS and Morphologika "
                              "hold several specimens)");
  switch (format) {
    case LandmarkFormat::kSlicerJson:
      return id::write_slicer_json(sets[0], options);
    case LandmarkFormat::kFcsv:
      return id::write_fcsv(sets[0], options);
    case LandmarkFormat::kPts:
      return id::write_pts(sets[0], options);
    case LandmarkFormat::kMniTag:
      return id::write_mni_tag(sets[0], options);
    case LandmarkFormat::kTps:
      return id::write_tps(sets, options);
    case LandmarkFormat::kMorphologika:
      return id::write_morphologika(sets, options);
  }
  return make_error(ErrorCode::kInternal, "format_landmarks", "unknown format");
}

Expected<std::string> format_landmarks(const LandmarkSet& set, LandmarkFormat format,
                                       const WriteOptions& options) {
  return format_landmark_specimens(std::span<const LandmarkSet>(&set, 1), format, options);
}

Expected<void> write_landmarks(const LandmarkSet& set, const std::filesystem::path& path,
                               const WriteOptions& options) {
  auto format = format_for(path, options);
  if (!format) return format.error();
  auto text = format_landmarks(set, *format, options);
  if (!text) return text.error();
  return write_file_atomic(path, *text);
}

}  // namespace boodle::landmarks
