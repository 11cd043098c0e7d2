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

constexpr const char* kCoordinateSyntax = "x y z (three numbers)";

struct Specimen {
  LandmarkSet set;
  double scale = 1.0;
};

/// A TPS file, one KEY=value line at a time; LM3= opens a specimen, the other keys describe the
/// last one opened.
class TpsReader {
 public:
  TpsReader(std::string_view text, std::string_view source) : lines_(text), source_(source) {}

  Expected<std::vector<Specimen>> read() {
    while (const Line* line = lines_.next())
      if (auto r = read_key_line(*line); !r) return r.error();
    if (specimens_.empty())
      return syntax_error(source_, lines_.last_number(), "no specimen",
                          "LM3=<count> followed by x y z lines");
    return std::move(specimens_);
  }

 private:
  Expected<void> read_key_line(const Line& line) {
    const std::string_view t = trim(line.text);
    const auto eq = t.find('=');
    if (eq == std::string_view::npos)
      return syntax_error(source_, line.number,
                          fmt::format("'{}' is not a KEY=value line", std::string(t)), kKeys);
    const std::string_view key = trim(t.substr(0, eq));
    const std::string_view value = trim(t.substr(eq + 1));
    if (iequals(key, "LM"))
      return make_error(ErrorCode::kUnsupported, fmt::format("{}:{}", source_, line.number),
                        "a 2D TPS file (LM=)", "3D landmarks: LM3=");
    if (iequals(key, "LM3")) return read_specimen(line, key, value);
    if (specimens_.empty())
      return syntax_error(source_, line.number, fmt::format("'{}=' before any LM3=", key),
                          "LM3=<count> first");
    Specimen& s = specimens_.back();
    if (iequals(key, "CURVES")) {
      auto n = count(line, key, value);
      if (!n) return n.error();
      return read_curves(line, *n, s.set);
    }
    if (iequals(key, "ID")) {
      if (!value.empty()) s.set.name = std::string(value);
    } else if (iequals(key, "SCALE")) {
      const auto v = parse_double(value);
      if (!v || *v <= 0.0)
        return syntax_error(source_, line.number,
                            fmt::format("'{}' is not a scale", std::string(value)),
                            "SCALE=<positive number>");
      s.scale = *v;
    } else if (!iequals(key, "IMAGE") && !iequals(key, "COMMENT") && !iequals(key, "VARIABLES")) {
      // IMAGE, COMMENT and VARIABLES are descriptive only.
      return syntax_error(source_, line.number, "unknown key '" + std::string(key) + "='", kKeys);
    }
    return ok();
  }

  Expected<long long> count(const Line& line, std::string_view key, std::string_view value) {
    const auto n = parse_int(value);
    if (!n || *n < 0)
      return syntax_error(source_, line.number,
                          fmt::format("'{}' is not a count", std::string(value)),
                          std::string(key) + "=<non-negative integer>");
    return *n;
  }

  /// LM3=n and its n landmark lines, labelled "1".."n".
  Expected<void> read_specimen(const Line& line, std::string_view key, std::string_view value) {
    auto n = count(line, key, value);
    if (!n) return n.error();
    Specimen s;
    s.set.name = std::string(source_);
    std::vector<Eigen::Vector3d> points;
    if (auto r = read_points(*n, points, line.number); !r) return r.error();
    for (std::size_t k = 0; k < points.size(); ++k)
      s.set.append(make_point(std::to_string(k + 1), points[k]));
    specimens_.push_back(std::move(s));
    return ok();
  }

  /// CURVES=n: n open curves, each a POINTS=m line and m coordinate lines.
  Expected<void> read_curves(const Line& line, long long n, LandmarkSet& set) {
    for (long long c = 0; c < n; ++c) {
      const Line* points_line = lines_.next();
      const std::size_t at = points_line ? points_line->number : line.number;
      const std::string_view pl = points_line ? trim(points_line->text) : std::string_view();
      const auto peq = pl.find('=');
      if (peq == std::string_view::npos || !iequals(trim(pl.substr(0, peq)), "POINTS"))
        return syntax_error(source_, at,
                            fmt::format("curve {} of {} has no POINTS= line", c + 1, n),
                            "POINTS=<count>");
      const auto m = parse_int(pl.substr(peq + 1));
      if (!m || *m < 2)
        return syntax_error(source_, at, "bad curve point count", "POINTS=<integer >= 2>");
      Landmark curve;
      curve.kind = LandmarkKind::kCurve;
      curve.label = fmt::format("curve{}", c + 1);
      if (auto r = read_points(*m, curve.points_um, at); !r) return r.error();
      set.append(std::move(curve));
    }
    return ok();
  }

  /// The next `n` "x y z" lines into `points` (file units, scale not yet applied).
  Expected<void> read_points(long long n, std::vector<Eigen::Vector3d>& points,
                             std::size_t header_line) {
    for (long long k = 0; k < n; ++k) {
      const Line* line = lines_.next();
      if (!line)
        return syntax_error(source_, lines_.last_number(header_line),
                            fmt::format("the file ends after {} of {} points", k, n), "x y z");
      const auto tok = split_ws(line->text);
      if (tok.size() != 3)
        return syntax_error(source_, line->number,
                            fmt::format("{} fields in a coordinate line", tok.size()),
                            kCoordinateSyntax);
      auto p = parse_xyz(tok, source_, line->number, kCoordinateSyntax);
      if (!p) return p.error();
      points.push_back(*p);
    }
    return ok();
  }

  LineCursor lines_;
  std::string_view source_;
  std::vector<Specimen> specimens_;
};
}  // namespace

Expected<std::vector<LandmarkSet>> parse_tps(std::string_view text, std::string_view source,
                                             const ReadOptions& options) {
  const FileFrame frame = file_frame(LandmarkFormat::kTps, options);
  auto specimens = TpsReader(text, source).read();
  if (!specimens) return specimens.error();
  std::vector<LandmarkSet> sets;
  for (auto& s : *specimens) {
    for (auto& l : s.set.landmarks)
      for (auto& p : l.points_um) p = to_world(p * s.scale, frame);
    sets.push_back(std::move(s.set));
  }
  return sets;
}

Expected<std::string> write_tps(std::span<const LandmarkSet> sets, const WriteOptions& options) {
  const FileFrame frame = file_frame(LandmarkFormat::kTps, options);
  std::string out;
  auto line = [&](const Eigen::Vector3d& p_um) {
    const Eigen::Vector3d f = from_world(p_um, frame);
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
