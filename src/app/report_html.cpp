/// The run report's page (app/report.hpp, report_html): XHTML with inline CSS and SVG. Every plot
/// is drawn by one small SVG helper (SvgPlot over two Axis), and styled with presentation
/// attributes only, so that a plot cut out of the page is a valid .svg file on its own.

#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <optional>
#include <set>
#include <utility>

#include "boodle/app/report.hpp"
#include "boodle/optimize/genome.hpp"

namespace boodle::app {

namespace {

using json = nlohmann::json;
namespace opt = boodle::optimize;
using Xy = std::array<double, 2>;

constexpr const char* kBlue = "#1f77b4";    // best F, the simulated hull, the simulated cells
constexpr const char* kOrange = "#ff7f0e";  // mean F
constexpr const char* kRed = "#d62728";     // the target hull and the targets' counts
constexpr const char* kGreen = "#2ca02c";   // shortest-distance segments (Fig. 8)
constexpr const char* kBlack = "#000000";   // the front's chosen genome

/// Text for XML content and attribute values.
std::string esc(std::string_view text) {
  std::string out;
  for (char c : text) {
    switch (c) {
      case '&':
        out += "&amp;";
        break;
      case '<':
        out += "&lt;";
        break;
      case '>':
        out += "&gt;";
        break;
      case '"':
        out += "&quot;";
        break;
      default:
        out += c;
    }
  }
  return out;
}

/// A tick label: short, no trailing zeros.
std::string tick_label(double v) { return fmt::format("{:g}", std::abs(v) < 1e-12 ? 0.0 : v); }

/// One axis of a plot: a value range, linear or log10, and its label.
struct Axis {
  double lo = 0, hi = 1;
  bool log = false;
  std::string label;
  bool whole = false;  ///< ticks at whole numbers only (generations)

  /// An axis that spans `values` (finite ones; positive ones on a log axis), padded by `pad`
  /// of the span; a degenerate span widens to a unit (or a decade) around the value.
  static Axis fit(std::span<const double> values, std::string label, bool log = false,
                  double pad = 0.05) {
    Axis a{HUGE_VAL, -HUGE_VAL, log, std::move(label)};
    for (double v : values) {
      if (!std::isfinite(v) || (log && v <= 0)) continue;
      const double t = log ? std::log10(v) : v;
      a.lo = std::min(a.lo, t), a.hi = std::max(a.hi, t);
    }
    if (a.lo > a.hi) a.lo = 0, a.hi = 1;
    if (a.hi - a.lo < 1e-12) a.lo -= 0.5, a.hi += 0.5;
    const double span = a.hi - a.lo;
    a.lo -= pad * span, a.hi += pad * span;
    if (log) a.lo = std::pow(10.0, a.lo), a.hi = std::pow(10.0, a.hi);
    return a;
  }

  /// Where `v` falls on the axis, 0 at lo and 1 at hi.
  [[nodiscard]] double fraction(double v) const {
    if (log) return (std::log10(v) - std::log10(lo)) / (std::log10(hi) - std::log10(lo));
    return (v - lo) / (hi - lo);
  }

  /// Round values inside the range: 1, 2 or 5 times a power of ten apart (about five of them),
  /// or on a log axis the decades (with 2 and 5 between them when there are fewer than two).
  [[nodiscard]] std::vector<double> ticks() const {
    std::vector<double> out;
    if (log) {
      const int d0 = static_cast<int>(std::floor(std::log10(lo)));
      const int d1 = static_cast<int>(std::ceil(std::log10(hi)));
      const bool sparse = d1 - d0 <= 2;
      for (int d = d0; d <= d1; ++d)
        for (double m : sparse ? std::vector<double>{1, 2, 5} : std::vector<double>{1}) {
          const double v = m * std::pow(10.0, d);
          if (v >= lo && v <= hi) out.push_back(v);
        }
      return out;
    }
    const double raw = (hi - lo) / 5;
    const double p = std::pow(10.0, std::floor(std::log10(raw)));
    double step = raw / p < 1.5 ? p : raw / p < 3.5 ? 2 * p : raw / p < 7.5 ? 5 * p : 10 * p;
    if (whole) step = std::max(step, 1.0);
    for (double v = std::ceil(lo / step) * step; v <= hi + 1e-9 * step; v += step) out.push_back(v);
    return out;
  }
};

/// One SVG plot: a framed box with ticks and labels on both axes, a title and a legend, and the
/// marks drawn into it in data coordinates.
class SvgPlot {
 public:
  static constexpr double kLeft = 64, kRight = 16, kTop = 30, kBottom = 46;
  static constexpr double kLegend = 20;  ///< the legend's row under the plot

  SvgPlot(std::string id, std::string title, Axis x, Axis y, double width = 560,
          double height = 320)
      : id_(std::move(id)),
        title_(std::move(title)),
        x_(std::move(x)),
        y_(std::move(y)),
        width_(width),
        height_(height) {}

  /// Widens the shorter axis so that one unit is as long on both (a true-shape projection).
  void equal_aspect() {
    const double w = width_ - kLeft - kRight, h = height_ - kTop - kBottom;
    const double sx = (x_.hi - x_.lo) / w, sy = (y_.hi - y_.lo) / h, s = std::max(sx, sy);
    const double cx = (x_.lo + x_.hi) / 2, cy = (y_.lo + y_.hi) / 2;
    x_.lo = cx - s * w / 2, x_.hi = cx + s * w / 2;
    y_.lo = cy - s * h / 2, y_.hi = cy + s * h / 2;
  }

  [[nodiscard]] double px(double x) const {
    return kLeft + x_.fraction(x) * (width_ - kLeft - kRight);
  }
  [[nodiscard]] double py(double y) const {
    return height_ - kBottom - y_.fraction(y) * (height_ - kTop - kBottom);
  }
  [[nodiscard]] std::string point(const Xy& p) const {
    return fmt::format("{:.1f},{:.1f}", px(p[0]), py(p[1]));
  }

  /// A polyline through `points` with a dot at each.
  void line(std::span<const Xy> points, const char* colour, bool dots) {
    std::string d;
    for (const Xy& p : points) d += point(p) + " ";
    body_ += fmt::format(
        "<polyline points=\"{}\" fill=\"none\" stroke=\"{}\" stroke-width=\"1.8\"/>\n", d, colour);
    if (dots) markers(points, colour, 2.5);
  }
  void markers(std::span<const Xy> points, const char* colour, double radius) {
    for (const Xy& p : points)
      body_ += fmt::format("<circle cx=\"{:.1f}\" cy=\"{:.1f}\" r=\"{}\" fill=\"{}\"/>\n", px(p[0]),
                           py(p[1]), radius, colour);
  }
  /// Straight segments (pairs of points) as one path; `role` names them (class attribute).
  void segments(std::span<const std::pair<Xy, Xy>> lines, const char* colour, double width,
                double opacity, std::string_view role) {
    if (lines.empty()) return;
    std::string d;
    for (const auto& [a, b] : lines) d += "M" + point(a) + "L" + point(b);
    body_ += fmt::format(
        "<path class=\"{}\" d=\"{}\" fill=\"none\" stroke=\"{}\" stroke-width=\"{}\" "
        "stroke-opacity=\"{}\"/>\n",
        role, d, colour, width, opacity);
  }
  void polygon(std::span<const Xy> points, const char* colour, std::string_view role) {
    std::string d;
    for (const Xy& p : points) d += point(p) + " ";
    body_ += fmt::format(
        "<polygon class=\"{}\" points=\"{}\" fill=\"{}\" fill-opacity=\"0.08\" stroke=\"{}\" "
        "stroke-width=\"1.6\"/>\n",
        role, d, colour, colour);
  }
  void note(std::string_view text) {
    body_ +=
        fmt::format("<text x=\"{:.1f}\" y=\"{:.1f}\" font-size=\"12\" fill=\"#555\">{}</text>\n",
                    kLeft + 8, kTop + 16, esc(text));
  }
  /// A legend entry: a line sample, or a dot for marks drawn with markers().
  void legend(std::string name, const char* colour, bool dot = false) {
    legend_.push_back({std::move(name), colour, dot});
  }

  [[nodiscard]] std::string svg() const;

 private:
  [[nodiscard]] std::string axes() const;

  std::string id_, title_;
  Axis x_, y_;
  double width_, height_;
  std::string body_;
  struct LegendEntry {
    std::string name;
    const char* colour;
    bool dot;
  };
  std::vector<LegendEntry> legend_;
};

std::string SvgPlot::axes() const {
  std::string out;
  const double x0 = kLeft, x1 = width_ - kRight, y0 = kTop, y1 = height_ - kBottom;
  out += fmt::format(
      "<rect x=\"{}\" y=\"{}\" width=\"{}\" height=\"{}\" fill=\"none\" stroke=\"#333\"/>\n", x0,
      y0, x1 - x0, y1 - y0);
  for (double t : x_.ticks()) {
    const double x = px(t);
    out += fmt::format(
        "<line x1=\"{0:.1f}\" y1=\"{1}\" x2=\"{0:.1f}\" y2=\"{2}\" stroke=\"#333\"/>"
        "<text x=\"{0:.1f}\" y=\"{3}\" font-size=\"11\" text-anchor=\"middle\">{4}</text>\n",
        x, y1, y1 + 5, y1 + 17, tick_label(t));
  }
  for (double t : y_.ticks()) {
    const double y = py(t);
    out += fmt::format(
        "<line x1=\"{1}\" y1=\"{0:.1f}\" x2=\"{2}\" y2=\"{0:.1f}\" stroke=\"#333\"/>"
        "<text x=\"{3}\" y=\"{4:.1f}\" font-size=\"11\" text-anchor=\"end\">{5}</text>\n",
        y, x0 - 5, x0, x0 - 8, y + 4, tick_label(t));
  }
  out +=
      fmt::format("<text x=\"{:.1f}\" y=\"{}\" font-size=\"12\" text-anchor=\"middle\">{}</text>\n",
                  (x0 + x1) / 2, height_ - 10, esc(x_.label));
  out += fmt::format(
      "<text transform=\"translate(16,{:.1f}) rotate(-90)\" font-size=\"12\" "
      "text-anchor=\"middle\">{}</text>\n",
      (y0 + y1) / 2, esc(y_.label));
  return out;
}

std::string SvgPlot::svg() const {
  std::string out = fmt::format(
      "<svg xmlns=\"http://www.w3.org/2000/svg\" id=\"{}\" width=\"{}\" height=\"{}\" "
      "viewBox=\"0 0 {} {}\" font-family=\"sans-serif\">\n"
      "<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n"
      "<text x=\"{}\" y=\"18\" font-size=\"13\" font-weight=\"bold\">{}</text>\n",
      id_, width_, height_ + kLegend, width_, height_ + kLegend, kLeft, esc(title_));
  out += axes();
  // The marks stay inside the frame (an equal-aspect view or a log axis can cut them).
  out += fmt::format(
      "<clipPath id=\"{0}-clip\"><rect x=\"{1}\" y=\"{2}\" width=\"{3}\" height=\"{4}\"/>"
      "</clipPath>\n<g clip-path=\"url(#{0}-clip)\">\n{5}</g>\n",
      id_, kLeft, kTop, width_ - kLeft - kRight, height_ - kTop - kBottom, body_);
  // The legend in a row under the frame, clear of the marks.
  double x = kLeft;
  for (const LegendEntry& e : legend_) {
    const double y = height_ + kLegend - 8;
    out += e.dot ? fmt::format("<circle cx=\"{:.1f}\" cy=\"{:.1f}\" r=\"4\" fill=\"{}\"/>", x + 9,
                               y - 4, e.colour)
                 : fmt::format(
                       "<line x1=\"{0:.1f}\" y1=\"{1:.1f}\" x2=\"{2:.1f}\" y2=\"{1:.1f}\" "
                       "stroke=\"{3}\" stroke-width=\"3\"/>",
                       x, y - 4, x + 18, e.colour);
    out += fmt::format("<text x=\"{:.1f}\" y=\"{:.1f}\" font-size=\"11\">{}</text>\n", x + 24, y,
                       esc(e.name));
    x += 40 + 6.2 * static_cast<double>(e.name.size());
  }
  return out + "</svg>\n";
}

// ---- the plots ----

std::string fitness_plot(const json& generations) {
  std::vector<Xy> best, mean;
  std::vector<double> xs, ys;
  for (const json& g : generations) {
    const auto x = static_cast<double>(g.value("generation", std::int64_t{0}));
    xs.push_back(x);
    // A NaN fitness is stored as null: no point.
    for (auto [key, line] : {std::pair{"best_fitness", &best}, std::pair{"mean_fitness", &mean}}) {
      const json f = g.value(key, json());
      if (!f.is_number()) continue;
      line->push_back({x, f.get<double>()});
      ys.push_back(f.get<double>());
    }
  }
  Axis x = Axis::fit(xs, "generation", false, 0.02);
  x.whole = true;
  SvgPlot plot("fitness", "Fitness over generations", std::move(x), Axis::fit(ys, "F"));
  plot.line(best, kBlue, true);
  plot.line(mean, kOrange, true);
  plot.legend("best F", kBlue);
  plot.legend("mean F", kOrange);
  return plot.svg();
}

/// A number of a history entry (0 for a missing or null one: NaN is stored as null).
double number_of(const json& j, const char* key) {
  return j.is_object() && j.contains(key) && j[key].is_number() ? j[key].get<double>() : 0.0;
}

/// Whether a front member's cell count at the last target is within +-20 % of `expected` (the
/// issue's bar for the mock's t3: 1 296 cells).
bool near_count(const json& member, std::int64_t expected) {
  const json cells = member.value("cells", json::array());
  if (expected <= 0 || !cells.is_array() || cells.empty() || !cells.back().is_number())
    return false;
  const auto e = static_cast<double>(expected);
  return std::abs(cells.back().get<double>() - e) <= 0.2 * e;
}

std::int64_t last_expected_cells(const BestPhenotype& b) {
  const auto& targets = b.prepared.setup.targets;
  return targets.empty() ? 0 : targets.back().expected_cells;
}

/// The last front's chosen member (chosen_front_member), or null.
const json* chosen_member(const BestPhenotype& b) {
  const json& generations = b.run["generations"];
  const auto i = chosen_front_member(generations, last_expected_cells(b));
  return i ? &generations.back()["front"][*i] : nullptr;
}

std::string cells_plot(const BestPhenotype& b) {
  std::vector<Xy> counts, expected;
  std::vector<double> xs{0}, ys;
  for (std::size_t s = 0; s < b.evaluation.cells_per_s.size(); ++s) {
    counts.push_back({static_cast<double>(s), static_cast<double>(b.evaluation.cells_per_s[s])});
    xs.push_back(counts.back()[0]), ys.push_back(counts.back()[1]);
  }
  for (const opt::PreparedTarget& t : b.prepared.setup.targets) {
    xs.push_back(t.time_s);
    if (t.expected_cells <= 0) continue;
    expected.push_back({t.time_s, static_cast<double>(t.expected_cells)});
    ys.push_back(expected.back()[1]);
  }
  // A multi-objective run's chosen front member: its counts at the target times.
  std::vector<Xy> chosen;
  if (const json* c = chosen_member(b)) {
    const json cells = c->value("cells", json::array());
    for (std::size_t k = 0; k < cells.size() && k < b.prepared.setup.targets.size(); ++k) {
      if (!cells[k].is_number()) continue;
      chosen.push_back({b.prepared.setup.targets[k].time_s, cells[k].get<double>()});
      ys.push_back(chosen.back()[1]);
    }
  }
  const auto [lo, hi] = std::minmax_element(ys.begin(), ys.end());
  // A linear axis unless the counts span more than a decade (a diverging genome's growth).
  const bool log = !ys.empty() && *lo > 0 && *hi / *lo > 10;
  SvgPlot plot("cells", "Cell count of the best genome", Axis::fit(xs, "time (sim-s)", false, 0.02),
               Axis::fit(ys, log ? "cells (log)" : "cells", log));
  plot.line(counts, kBlue, false);
  plot.markers(expected, kRed, 4.5);
  plot.markers(chosen, kGreen, 4);
  plot.legend("best genome", kBlue);
  plot.legend("target's expected count", kRed, true);
  if (!chosen.empty()) plot.legend("chosen front member at the targets", kGreen, true);
  return plot.svg();
}

/// NSGA-II's non-dominated front (the history's "front") over every genome evaluated: shape F
/// against the cell-count error, the first generation's front and the last's, in green the last
/// front's members within +-20 % of the last target's expected count, and ringed in black the
/// chosen one of those (chosen_front_member).
std::string front_plot(const BestPhenotype& b) {
  const json& generations = b.run["generations"];
  std::vector<Xy> all, first, last, near;
  std::vector<double> xs, ys;
  auto add = [&](std::vector<Xy>& to, const json& g) {
    to.push_back({number_of(g, "count_error"), number_of(g, "shape")});
    xs.push_back(to.back()[0]), ys.push_back(to.back()[1]);
  };
  for (const json& g : generations)
    for (const json& genome : g.value("genomes", json::array())) add(all, genome);
  for (const json& m : generations.front().value("front", json::array())) add(first, m);
  for (const json& m : generations.back().value("front", json::array())) {
    add(last, m);
    if (near_count(m, last_expected_cells(b))) near.push_back(last.back());
  }
  std::vector<Xy> chosen;
  if (const json* c = chosen_member(b)) add(chosen, *c);
  std::sort(last.begin(), last.end());
  SvgPlot plot("front", "Non-dominated front (NSGA-II)", Axis::fit(xs, "cell-count error"),
               Axis::fit(ys, "shape F"));
  plot.markers(all, "#bbbbbb", 2);
  plot.markers(first, kOrange, 3.5);
  plot.line(last, kBlue, true);
  plot.markers(chosen, kBlack, 7.5);  // a black ring around its green dot
  plot.markers(near, kGreen, 5);
  plot.legend("every genome", "#bbbbbb", true);
  plot.legend("front, generation 0", kOrange, true);
  plot.legend("front, last generation", kBlue);
  plot.legend("within 20 % of the last target's count", kGreen, true);
  if (!chosen.empty()) plot.legend("chosen: the best F among those", kBlack, true);
  return plot.svg();
}

/// Which front member the report picks, in words: the bar, met or missed.
std::string chosen_text(const BestPhenotype& b) {
  const auto& targets = b.prepared.setup.targets;
  const std::int64_t expected = last_expected_cells(b);
  if (expected <= 0) return "<p>The last target has no expected cell count: no genome is chosen.</p>\n";
  const std::string band = fmt::format("within ±20 % of {} cells at {:g} s", expected,
                                       targets.back().time_s);
  const json* c = chosen_member(b);
  if (!c) return "<p>No member of the last front is " + band + ".</p>\n";
  std::string cells;
  for (const json& n : c->value("cells", json::array()))
    cells += (cells.empty() ? "" : " / ") + n.dump();
  return fmt::format(
      "<p id=\"chosen\">Chosen genome (the best shape among the last front's members {}): "
      "F {:.4f}, count error {:.3f}, cells {} at the targets.</p>\n",
      band, number_of(*c, "shape"), number_of(*c, "count_error"), cells);
}

/// The last front's members, best shape first; the chosen one in bold.
std::string front_table(const BestPhenotype& b) {
  std::string out = "<table><tr><th></th><th>F</th><th>count error</th><th>fitness</th>";
  for (const opt::PreparedTarget& t : b.prepared.setup.targets)
    out += fmt::format("<th>cells at {:g} s</th>", t.time_s);
  out += "</tr>\n";
  const json* chosen = chosen_member(b);
  for (const json& m : b.run["generations"].back()["front"]) {
    const char* mark = &m == chosen                                 ? "chosen"
                       : near_count(m, last_expected_cells(b)) ? "±20 %"
                                                                   : "";
    out += fmt::format("<tr{}><td>{}</td><td>{:.4f}</td><td>{:.3f}</td><td>{:.4f}</td>",
                       &m == chosen ? " style=\"font-weight:bold\"" : "", mark,
                       number_of(m, "shape"), number_of(m, "count_error"),
                       number_of(m, "fitness"));
    for (const json& c : m.value("cells", json::array())) out += "<td>" + c.dump() + "</td>";
    out += "</tr>\n";
  }
  return chosen_text(b) + out + "</table>\n";
}

/// The outline of points in the plane (Andrew's monotone chain): a convex hull's silhouette.
std::vector<Xy> outline(std::vector<Xy> p) {
  std::sort(p.begin(), p.end());
  if (p.size() < 3) return p;
  std::vector<Xy> h(2 * p.size());
  std::size_t k = 0;
  auto cross = [](const Xy& o, const Xy& a, const Xy& b) {
    return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0]);
  };
  for (std::size_t i = 0; i < p.size(); ++i) {
    while (k >= 2 && cross(h[k - 2], h[k - 1], p[i]) <= 0) --k;
    h[k++] = p[i];
  }
  for (std::size_t i = p.size() - 1, t = k + 1; i > 0; --i) {
    while (k >= t && cross(h[k - 2], h[k - 1], p[i - 1]) <= 0) --k;
    h[k++] = p[i - 1];
  }
  h.resize(k - 1);
  return h;
}

/// A projection onto two of the three axes.
struct View {
  int u, v;
  const char* name;  ///< "x-y"
};
constexpr std::array<View, 2> kViews{{{0, 1, "x-y"}, {0, 2, "x-z"}}};

Xy project(const opt::Point3& p, const View& view) { return {p[view.u], p[view.v]}; }

/// A hull's projected triangle edges (each once, faint) and its outline.
void draw_hull(SvgPlot& plot, std::span<const opt::Point3> vertices,
               std::span<const std::array<std::uint32_t, 3>> triangles, const View& view,
               const char* colour, std::string_view role) {
  std::set<std::pair<std::uint32_t, std::uint32_t>> edges;
  for (const auto& t : triangles)
    for (int e = 0; e < 3; ++e) edges.insert(std::minmax(t[e], t[(e + 1) % 3]));
  std::vector<std::pair<Xy, Xy>> lines;
  for (const auto& [a, b] : edges)
    lines.emplace_back(project(vertices[a], view), project(vertices[b], view));
  plot.segments(lines, colour, 0.6, 0.3, std::string(role) + "-edges");
  std::vector<Xy> points;
  for (const opt::Point3& p : vertices) points.push_back(project(p, view));
  plot.polygon(outline(std::move(points)), colour, role);
}

std::string hull_view(const BestPhenotype& b, std::size_t k, const View& view) {
  const opt::PreparedTarget& target = b.prepared.setup.targets[k];
  const opt::TargetScore& score = b.evaluation.targets[k];
  constexpr const char* kAxes = "xyz";
  std::vector<double> us, vs;
  for (const auto* hull : {&target.hull.vertices, &score.hull_vertices})
    for (const opt::Point3& p : *hull) us.push_back(p[view.u]), vs.push_back(p[view.v]);
  SvgPlot plot(fmt::format("target-{}-{}", k, view.name),
               fmt::format("{} at {:g} s: {} view", target.name, target.time_s, view.name),
               Axis::fit(us, fmt::format("{} (µm)", kAxes[view.u])),
               Axis::fit(vs, fmt::format("{} (µm)", kAxes[view.v])), 420, 380);
  plot.equal_aspect();
  draw_hull(plot, target.hull.vertices, target.hull.triangles, view, kRed, "target-hull");
  draw_hull(plot, score.hull_vertices, score.hull_triangles, view, kBlue, "simulated-hull");
  std::vector<std::pair<Xy, Xy>> lines;
  for (const opt::Segment& s : score.segments)
    lines.emplace_back(project(s.from, view), project(s.to, view));
  plot.segments(lines, kGreen, 1.2, 0.9, "segments");
  if (score.hull_vertices.empty())
    plot.note(score.reached ? "no simulated hull (too few cells)" : "not reached (diverged)");
  plot.legend("target", kRed);
  plot.legend("simulated", kBlue);
  plot.legend("shortest distances", kGreen);
  return plot.svg();
}

// ---- the tables ----

/// A gene path split into its cell type (unescaped) and the rest ("stiffness",
/// "behaviours/migration/speed_um_per_s"); the path's tokens are JSON pointer tokens.
std::pair<std::string, std::string> split_gene_path(const std::string& path) {
  json::json_pointer pointer("/" + path);
  std::vector<std::string> tokens;
  for (; !pointer.empty(); pointer.pop_back()) tokens.insert(tokens.begin(), pointer.back());
  if (tokens.size() < 3 || tokens[0] != "cell_types") return {"", path};
  const std::string rest = path.substr(path.find('/', std::string("cell_types/").size()) + 1);
  return {tokens[1], rest};
}

std::string gene_value(const opt::Gene& gene, double v) {
  switch (gene.kind) {
    case sim::SpecParameterKind::kBool:
      return v >= 0.5 ? "on" : "off";
    case sim::SpecParameterKind::kChoice:
      return v >= 0.5 ? "repulsion (1)" : "attraction (0)";
    case sim::SpecParameterKind::kInteger:
      return fmt::format("{}", std::llround(v));
    case sim::SpecParameterKind::kReal:
      break;
  }
  return fmt::format("{:.4g}", v);
}

std::string gene_range(const opt::Gene& gene) {
  switch (gene.kind) {
    case sim::SpecParameterKind::kBool:
      return "off / on";
    case sim::SpecParameterKind::kChoice:
      return "attraction / repulsion";
    case sim::SpecParameterKind::kInteger:
    case sim::SpecParameterKind::kReal:
      break;
  }
  return fmt::format("[{:g}, {:g}]", gene.min, gene.max);
}

/// Table 1 of the best genome, one table per cell type.
std::string genes_tables(const BestPhenotype& b) {
  const opt::Genotype& genotype = b.prepared.setup.genotype;
  const std::vector<double> values = genotype.decode(b.bits);
  const std::string text = opt::to_text(b.bits);
  std::string out, type = "\x01";
  for (std::size_t i = 0; i < genotype.genes().size(); ++i) {
    const opt::Gene& gene = genotype.genes()[i];
    auto [gene_type, key] = split_gene_path(gene.path);
    if (gene_type != type) {
      if (i > 0) out += "</table>\n";
      type = gene_type;
      out += fmt::format(
          "<h3>{}</h3>\n<table><tr><th>gene</th><th>value</th><th>range</th><th>bits</th></tr>\n",
          esc(type.empty() ? "other" : type));
    }
    const std::string bits = gene.frozen ? "frozen"
                                         : fmt::format("{}: <code>{}</code>", gene.bits,
                                                       text.substr(gene.offset, gene.bits));
    out += fmt::format("<tr><td>{}</td><td>{}</td><td>{}</td><td>{}</td></tr>\n", esc(key),
                       esc(gene_value(gene, values[i])), esc(gene_range(gene)), bits);
  }
  return genotype.genes().empty() ? out : out + "</table>\n";
}

std::string targets_table(const BestPhenotype& b) {
  std::string out =
      "<table><tr><th>target</th><th>time (sim-s)</th><th>F</th><th>d (µm)</th><th>L (µm)</th>"
      "<th>cells</th><th>expected cells</th><th>count error</th></tr>\n";
  for (std::size_t k = 0; k < b.evaluation.targets.size(); ++k) {
    const opt::TargetScore& s = b.evaluation.targets[k];
    const opt::PreparedTarget& t = b.prepared.setup.targets[k];
    out += fmt::format(
        "<tr><td>{}</td><td>{:g}</td><td>{:.4f}</td><td>{:.2f}</td><td>{:.2f}</td><td>{}</td>"
        "<td>{}</td><td>{:.3f}</td></tr>\n",
        esc(t.name), s.time_s, s.f, s.d_um, s.size_um, s.cells,
        t.expected_cells > 0 ? std::to_string(t.expected_cells) : "?", s.count_error);
  }
  return out + "</table>\n";
}

/// A JSON value as short text ("-" when missing).
std::string text_of(const json& j, const char* key) {
  if (!j.is_object() || !j.contains(key) || j[key].is_null()) return "-";
  return j[key].is_string() ? j[key].get<std::string>() : j[key].dump();
}

std::string header(const BestPhenotype& b) {
  const json& run = b.run;
  const json settings = run.value("settings", json::object());
  const opt::Evaluation& e = b.evaluation;
  std::string out =
      fmt::format("<h1>Run {}</h1>\n<table class=\"facts\">\n", esc(text_of(run, "name")));
  auto row = [&](std::string_view name, const std::string& value) {
    out += fmt::format("<tr><th>{}</th><td>{}</td></tr>\n", name, esc(value));
  };
  row("experiment", text_of(run.value("experiment", json::object()), "name") + " (" +
                        text_of(settings, "experiment_file") + ")");
  row("status", text_of(run, "status"));
  row("generations", text_of(run, "generations_done") + " of " + text_of(settings, "generations"));
  row("population", text_of(settings, "population"));
  row("seed", text_of(settings, "seed"));
  row("particles per cell", settings.value("particles", json()).is_null()
                                ? std::string("the scene's")
                                : text_of(settings, "particles"));
  row("date (UTC)",
      "created " + text_of(run, "created_utc") + ", updated " + text_of(run, "updated_utc"));
  row("best genome", fmt::format("generation {}, genome #{}: F {:.4f}", b.best.generation,
                                 b.best.index, b.best.fitness));
  row("re-evaluated",
      fmt::format("F {:.4f}, shape {:.4f}, count error {:.3f}{}{}", e.fitness, e.shape,
                  e.count_error, e.diverged.empty() ? "" : ", diverged: " + e.diverged,
                  b.reproduced ? " (as stored)"
                               : " (differs from the stored history: the engine "
                                 "changed since the run)"));
  return out + "</table>\n";
}

constexpr const char* kStyle =
    "body{font-family:sans-serif;margin:2em;color:#222;max-width:1400px}"
    "table{border-collapse:collapse;margin:0.5em 0 1em}"
    "th,td{border:1px solid #ccc;padding:2px 8px;text-align:left;font-size:13px}"
    "table.facts th{background:#f4f4f4}svg{margin:4px}h2{margin-top:1.5em}";

}  // namespace

std::optional<std::size_t> chosen_front_member(const json& generations,
                                               std::int64_t expected_last_cells) {
  if (!generations.is_array() || generations.empty()) return std::nullopt;
  const json& front = generations.back().is_object() && generations.back().contains("front")
                          ? generations.back()["front"]
                          : json::array();
  if (!front.is_array()) return std::nullopt;
  std::optional<std::size_t> chosen;
  for (std::size_t i = 0; i < front.size(); ++i) {
    if (!near_count(front[i], expected_last_cells)) continue;
    if (!chosen || number_of(front[i], "shape") > number_of(front[*chosen], "shape")) chosen = i;
  }
  return chosen;
}

std::string report_html(const BestPhenotype& b) {
  std::string out =
      "<!DOCTYPE html>\n<html xmlns=\"http://www.w3.org/1999/xhtml\" lang=\"en\">\n<head>\n"
      "<meta charset=\"utf-8\"/>\n";
  out += fmt::format("<title>Boodle run {}</title>\n<style>{}</style>\n</head>\n<body>\n",
                     esc(text_of(b.run, "name")), kStyle);
  out += header(b);
  out += "<h2>Targets (the best genome)</h2>\n" + targets_table(b);
  out += "<h2>Fitness</h2>\n" + fitness_plot(b.run["generations"]);
  out += "<h2>Cell count</h2>\n" + cells_plot(b);
  if (!b.run["generations"].empty() && b.run["generations"].back().contains("front"))
    out += "<h2>Non-dominated front</h2>\n<p>Shape and cell-count error of every genome NSGA-II "
           "evaluated; the front of the last generation, best shape first:</p>\n" +
           front_plot(b) + front_table(b);
  out +=
      "<h2>Hulls</h2>\n<p>Each target's hull (red) and the best phenotype's (blue), projected; "
      "green: shortest distances from the simulated sample to the target's (the paper's "
      "Fig. 8).</p>\n";
  for (std::size_t k = 0; k < b.evaluation.targets.size(); ++k) {
    out += "<div>\n";
    for (const View& view : kViews) out += hull_view(b, k, view);
    out += "</div>\n";
  }
  out += "<h2>Genome (Table 1)</h2>\n" + genes_tables(b);
  return out + "</body>\n</html>\n";
}

}  // namespace boodle::app
