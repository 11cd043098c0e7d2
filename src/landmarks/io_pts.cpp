// IDAV Landmark Editor points (.pts):
//   Version 1.0
//   3
//   S000   142.8287   98.0757   10.7738
//   ...
// A version line, a count, then one `NAME x y z` line per point (names without spaces). The file
// declares no unit or frame: mm and the data's own (LPS) frame are assumed (see io.hpp).

#include <cctype>

#include "io_detail.hpp"

namespace boodle::landmarks::io_detail {

namespace {
constexpr const char* kPointSyntax = "NAME x y z (a name without spaces, then three numbers)";

/// "Version 1.0", then the point count on the next line.
Expected<long long> read_header(LineCursor& lines, std::string_view source) {
  const Line* version = lines.next();
  if (!version) return syntax_error(source, 1, "empty file", "Version 1.0");
  const auto tok = split_ws(version->text);
  if (tok.size() != 2 || !iequals(tok[0], "Version") || !parse_double(tok[1]))
    return syntax_error(source, version->number,
                        fmt::format("'{}' is not a version line", std::string(trim(version->text))),
                        "Version 1.0");
  const Line* count_line = lines.next();
  if (!count_line)
    return syntax_error(source, version->number + 1, "missing point count",
                        "the number of points on the line after Version");
  const auto count = parse_int(count_line->text);
  if (!count || *count < 0)
    return syntax_error(
        source, count_line->number,
        fmt::format("'{}' is not a point count", std::string(trim(count_line->text))),
        "a non-negative integer");
  return *count;
}

/// One `NAME x y z` line.
Expected<Landmark> read_point(const Line& line, std::string_view source, const FileFrame& frame) {
  const auto tok = split_ws(line.text);
  if (tok.size() != 4)
    return syntax_error(source, line.number, fmt::format("{} fields", tok.size()), kPointSyntax);
  auto file = parse_xyz(std::span(tok).subspan(1), source, line.number, kPointSyntax);
  if (!file) return file.error();
  return make_point(std::string(tok[0]), to_world(*file, frame));
}
}  // namespace

Expected<std::vector<LandmarkSet>> parse_pts(std::string_view text, std::string_view source,
                                             const ReadOptions& options) {
  const FileFrame frame = file_frame(LandmarkFormat::kPts, options);
  LineCursor lines(text);
  const auto count = read_header(lines, source);
  if (!count) return count.error();
  LandmarkSet set;
  set.name = std::string(source);
  for (long long n = 0; n < *count; ++n) {
    const Line* line = lines.next();
    if (!line)
      return syntax_error(source, lines.last_number(),
                          fmt::format("the file ends after {} of {} points", n, *count),
                          kPointSyntax);
    auto point = read_point(*line, source, frame);
    if (!point) return point.error();
    set.append(std::move(*point));
  }
  if (const Line* extra = lines.next())
    return syntax_error(source, extra->number,
                        fmt::format("more than the {} points the header counts", *count),
                        "exactly the counted number of point lines");
  return std::vector<LandmarkSet>{std::move(set)};
}

Expected<std::string> write_pts(const LandmarkSet& set, const WriteOptions& options) {
  if (auto p = require_points_only(std::span<const LandmarkSet>(&set, 1), LandmarkFormat::kPts); !p)
    return p.error();
  const FileFrame frame = file_frame(LandmarkFormat::kPts, options);
  std::string out = fmt::format("Version 1.0\n{}\n", set.landmarks.size());
  std::size_t n = 0;
  for (const auto& l : set.landmarks) {
    // Names are one token: spaces become '_', an empty label becomes S<index>.
    std::string name = l.label.empty() ? fmt::format("S{:03}", n) : l.label;
    for (char& c : name)
      if (std::isspace(static_cast<unsigned char>(c))) c = '_';
    const Eigen::Vector3d f = from_world(l.points_um[0], frame);
    out += fmt::format("{:<19} {} {} {}\n", name, format_double(f.x()), format_double(f.y()),
                       format_double(f.z()));
    ++n;
  }
  return out;
}

}  // namespace boodle::landmarks::io_detail
