// 3D TPS (Rohlf's tps series, 3D variant), one or more specimens:
//   LM3=3
//   1.0 2.0 3.0
//   ...                 (one "x y z" line per landmark)
//   CURVES=1            (optional: open curves, each POINTS=m then m lines)
//   POINTS=4
//   ...
//   IMAGE=skull01.ply   (optional)
//   ID=skull01          (optional; names the set)
//   SCALE=0.01          (optional; coordinates × SCALE are in the file's unit)
// Keys are case-insensitive; COMMENT= and VARIABLES= lines are skipped. A 2D "LM=" file is not
// supported. Landmarks are labelled "1".."N", curves "curve1".."curveC".

#include <cctype>

#include "io_detail.hpp"

namespace boodle::landmarks::io_detail {

namespace {
constexpr const char* kKeys = "LM3=, CURVES=, POINTS=, ID=, IMAGE=, SCALE=, COMMENT= or VARIABLES=";

struct Specimen {
  LandmarkSet set;
  double scale = 1.0;
};
}  // namespace

Expected<std::vector<LandmarkSet>> parse_tps(std::string_view text, std::string_view source,
                                             const ReadOptions& options) {
  const double unit_um = options.unit_um.value_or(default_unit_um(LandmarkFormat::kTps));
  const CoordinateSystem cs =
      options.coordinate_system.value_or(default_coordinate_system(LandmarkFormat::kTps));
  const auto lines = split_lines(text);
  std::vector<Specimen> specimens;
  std::size_t i = 0;

  // Reads `n` "x y z" lines after line i-1 into `points` (file units, scale not yet applied).
  auto read_points = [&](long long n, std::vector<Eigen::Vector3d>& points,
                         std::size_t header_line) -> Expected<void> {
    for (long long k = 0; k < n; ++k) {
      while (i < lines.size() && trim(lines[i].text).empty()) ++i;
      if (i == lines.size())
        return syntax_error(source, lines.empty() ? header_line : lines.back().number,
                            fmt::format("the file ends after {} of {} points", k, n), "x y z");
      const Line& line = lines[i++];
      const auto tok = split_ws(line.text);
      Eigen::Vector3d p;
      if (tok.size() != 3)
        return syntax_error(source, line.number,
                            fmt::format("{} fields in a coordinate line", tok.size()),
                            "x y z (three numbers)");
      for (int a = 0; a < 3; ++a) {
        auto v = parse_double(tok[static_cast<std::size_t>(a)]);
        if (!v)
          return syntax_error(
              source, line.number,
              fmt::format("'{}' is not a number", std::string(tok[static_cast<std::size_t>(a)])),
              "x y z (three numbers)");
        p[a] = *v;
      }
      points.push_back(p);
    }
    return ok();
  };

  while (i < lines.size()) {
    const Line& line = lines[i++];
    const std::string_view t = trim(line.text);
    if (t.empty()) continue;
    const auto eq = t.find('=');
    if (eq == std::string_view::npos)
      return syntax_error(source, line.number,
                          fmt::format("'{}' is not a KEY=value line", std::string(t)), kKeys);
    const std::string_view key = trim(t.substr(0, eq));
    const std::string_view value = trim(t.substr(eq + 1));
    auto count = [&]() -> Expected<long long> {
      const auto n = parse_int(value);
      if (!n || *n < 0)
        return syntax_error(source, line.number,
                            fmt::format("'{}' is not a count", std::string(value)),
                            std::string(key) + "=<non-negative integer>");
      return *n;
    };
    if (iequals(key, "LM")) {
      return make_error(ErrorCode::kUnsupported, fmt::format("{}:{}", source, line.number),
                        "a 2D TPS file (LM=)", "3D landmarks: LM3=");
    }
    if (iequals(key, "LM3")) {
      auto n = count();
      if (!n) return n.error();
      Specimen s;
      s.set.name = std::string(source);
      std::vector<Eigen::Vector3d> points;
      if (auto r = read_points(*n, points, line.number); !r) return r.error();
      for (std::size_t k = 0; k < points.size(); ++k)
        s.set.append(make_point(std::to_string(k + 1), points[k]));
      specimens.push_back(std::move(s));
      continue;
    }
    if (specimens.empty())
      return syntax_error(source, line.number, fmt::format("'{}=' before any LM3=", key),
                          "LM3=<count> first");
    Specimen& s = specimens.back();
    if (iequals(key, "CURVES")) {
      auto n = count();
      if (!n) return n.error();
      for (long long c = 0; c < *n; ++c) {
        while (i < lines.size() && trim(lines[i].text).empty()) ++i;
        const std::size_t at = i < lines.size() ? lines[i].number : line.number;
        const std::string_view pl = i < lines.size() ? trim(lines[i].text) : std::string_view();
        const auto peq = pl.find('=');
        if (peq == std::string_view::npos || !iequals(trim(pl.substr(0, peq)), "POINTS"))
          return syntax_error(source, at,
                              fmt::format("curve {} of {} has no POINTS= line", c + 1, *n),
                              "POINTS=<count>");
        const auto m = parse_int(pl.substr(peq + 1));
        if (!m || *m < 2)
          return syntax_error(source, at, "bad curve point count", "POINTS=<integer >= 2>");
        ++i;
        Landmark curve;
        curve.kind = LandmarkKind::kCurve;
        curve.label = fmt::format("curve{}", c + 1);
        if (auto r = read_points(*m, curve.points_um, at); !r) return r.error();
        s.set.append(std::move(curve));
      }
    } else if (iequals(key, "ID")) {
      if (!value.empty()) s.set.name = std::string(value);
    } else if (iequals(key, "SCALE")) {
      const auto v = parse_double(value);
      if (!v || *v <= 0.0)
        return syntax_error(source, line.number,
                            fmt::format("'{}' is not a scale", std::string(value)),
                            "SCALE=<positive number>");
      s.scale = *v;
    } else if (iequals(key, "IMAGE") || iequals(key, "COMMENT") || iequals(key, "VARIABLES")) {
      // descriptive only
    } else {
      return syntax_error(source, line.number, "unknown key '" + std::string(key) + "='", kKeys);
    }
  }
  if (specimens.empty())
    return syntax_error(source, lines.empty() ? 1 : lines.back().number, "no specimen",
                        "LM3=<count> followed by x y z lines");
  std::vector<LandmarkSet> sets;
  for (auto& s : specimens) {
    for (auto& l : s.set.landmarks)
      for (auto& p : l.points_um) p = to_world(p * s.scale, unit_um, cs);
    sets.push_back(std::move(s.set));
  }
  return sets;
}

Expected<std::string> write_tps(std::span<const LandmarkSet> sets, const WriteOptions& options) {
  const double unit_um = options.unit_um.value_or(default_unit_um(LandmarkFormat::kTps));
  const CoordinateSystem cs =
      options.coordinate_system.value_or(default_coordinate_system(LandmarkFormat::kTps));
  std::string out;
  auto line = [&](const Eigen::Vector3d& p_um) {
    const Eigen::Vector3d f = from_world(p_um, unit_um, cs);
    out +=
        fmt::format("{} {} {}\n", format_double(f.x()), format_double(f.y()), format_double(f.z()));
  };
  for (const auto& set : sets) {
    std::size_t points = 0, curves = 0;
    for (const auto& l : set.landmarks) {
      if (l.kind == LandmarkKind::kPoint)
        ++points;
      else if (l.kind == LandmarkKind::kCurve)
        ++curves;
      else
        return make_error(ErrorCode::kUnsupported,
                          fmt::format("landmark set '{}', landmark '{}'", set.name, l.label),
                          "TPS holds points and open curves, not a closed curve",
                          "Slicer .mrk.json for closed curves");
    }
    out += fmt::format("LM3={}\n", points);
    for (const auto& l : set.landmarks)
      if (l.kind == LandmarkKind::kPoint) line(l.points_um[0]);
    if (curves > 0) {
      out += fmt::format("CURVES={}\n", curves);
      for (const auto& l : set.landmarks) {
        if (l.kind != LandmarkKind::kCurve) continue;
        out += fmt::format("POINTS={}\n", l.points_um.size());
        for (const auto& p : l.points_um) line(p);
      }
    }
    std::string id = set.name;
    for (char& c : id)
      if (c == '\n' || c == '\r') c = ' ';
    out += fmt::format("ID={}\n", id);
  }
  return out;
}

}  // namespace boodle::landmarks::io_detail
