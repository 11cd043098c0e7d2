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
}

Expected<std::vector<LandmarkSet>> parse_pts(std::string_view text, std::string_view source,
                                             const ReadOptions& options) {
  const double unit_um = options.unit_um.value_or(default_unit_um(LandmarkFormat::kPts));
  const CoordinateSystem cs =
      options.coordinate_system.value_or(default_coordinate_system(LandmarkFormat::kPts));
  const auto lines = split_lines(text);
  std::size_t i = 0;
  auto next_nonblank = [&]() -> const Line* {
    while (i < lines.size() && trim(lines[i].text).empty()) ++i;
    return i < lines.size() ? &lines[i++] : nullptr;
  };
  const Line* version = next_nonblank();
  if (!version) return syntax_error(source, 1, "empty file", "Version 1.0");
  {
    const auto tok = split_ws(version->text);
    if (tok.size() != 2 || !iequals(tok[0], "Version") || !parse_double(tok[1]))
      return syntax_error(
          source, version->number,
          fmt::format("'{}' is not a version line", std::string(trim(version->text))),
          "Version 1.0");
  }
  const Line* count_line = next_nonblank();
  if (!count_line)
    return syntax_error(source, version->number + 1, "missing point count",
                        "the number of points on the line after Version");
  const auto count = parse_int(count_line->text);
  if (!count || *count < 0)
    return syntax_error(
        source, count_line->number,
        fmt::format("'{}' is not a point count", std::string(trim(count_line->text))),
        "a non-negative integer");

  LandmarkSet set;
  set.name = std::string(source);
  for (long long n = 0; n < *count; ++n) {
    const Line* line = next_nonblank();
    if (!line)
      return syntax_error(source, lines.empty() ? 1 : lines.back().number,
                          fmt::format("the file ends after {} of {} points", n, *count),
                          kPointSyntax);
    const auto tok = split_ws(line->text);
    if (tok.size() != 4)
      return syntax_error(source, line->number, fmt::format("{} fields", tok.size()), kPointSyntax);
    Eigen::Vector3d file;
    for (int a = 0; a < 3; ++a) {
      auto v = parse_double(tok[static_cast<std::size_t>(a) + 1]);
      if (!v)
        return syntax_error(
            source, line->number,
            fmt::format("'{}' is not a number", std::string(tok[static_cast<std::size_t>(a) + 1])),
            kPointSyntax);
      file[a] = *v;
    }
    set.append(make_point(std::string(tok[0]), to_world(file, unit_um, cs)));
  }
  if (const Line* extra = next_nonblank())
    return syntax_error(source, extra->number,
                        fmt::format("more than the {} points the header counts", *count),
                        "exactly the counted number of point lines");
  return std::vector<LandmarkSet>{std::move(set)};
}

Expected<std::string> write_pts(const LandmarkSet& set, const WriteOptions& options) {
  if (auto p = require_points_only(std::span<const LandmarkSet>(&set, 1), LandmarkFormat::kPts); !p)
    return p.error();
  const double unit_um = options.unit_um.value_or(default_unit_um(LandmarkFormat::kPts));
  const CoordinateSystem cs =
      options.coordinate_system.value_or(default_coordinate_system(LandmarkFormat::kPts));
  std::string out = fmt::format("Version 1.0\n{}\n", set.landmarks.size());
  std::size_t n = 0;
  for (const auto& l : set.landmarks) {
    // Names are one token: spaces become '_', an empty label becomes S<index>.
    std::string name = l.label.empty() ? fmt::format("S{:03}", n) : l.label;
    for (char& c : name)
      if (std::isspace(static_cast<unsigned char>(c))) c = '_';
    const Eigen::Vector3d f = from_world(l.points_um[0], unit_um, cs);
    out += fmt::format("{:<19} {} {} {}\n", name, format_double(f.x()), format_double(f.y()),
                       format_double(f.z()));
    ++n;
  }
  return out;
}

}  // namespace boodle::landmarks::io_detail
