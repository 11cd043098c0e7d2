#include "boodle/optimize/fitness.hpp"

#include <libqhull_r/qhull_ra.h>
#include <stdio.h>  // open_memstream (POSIX): qhull's messages go to memory, never to stderr

#include <algorithm>
#include <cassert>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <memory>
#include <nanoflann.hpp>
#include <numbers>
#include <string>

#include "boodle/core/rng.hpp"

namespace boodle::optimize {
namespace {

static_assert(sizeof(Point3) == 3 * sizeof(double), "Point3 must be three packed doubles");
static_assert(std::is_same_v<coordT, double>, "qhull's coordT must be double");

constexpr std::uint32_t kNoVertex = std::numeric_limits<std::uint32_t>::max();

Point3 sub(const Point3& a, const Point3& b) { return {a[0] - b[0], a[1] - b[1], a[2] - b[2]}; }
Point3 cross(const Point3& a, const Point3& b) {
  return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
}
double dot(const Point3& a, const Point3& b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
double norm(const Point3& a) { return std::sqrt(dot(a, a)); }

/// One qhull run with its own state (reentrant API: one qhT per call, so calls on several
/// threads never share anything). Everything qhull writes goes to a memory stream, so a
/// degenerate genome prints nothing; the destructor frees qhull's memory on every path.
class QhullRun {
 public:
  QhullRun() : qh_(std::make_unique<qhT>()) {
    messages_ = open_memstream(&text_, &text_size_);
    qh_zero(qh_.get(), messages_);
  }
  QhullRun(const QhullRun&) = delete;
  QhullRun& operator=(const QhullRun&) = delete;
  ~QhullRun() {
    int still_long = 0;
    int total_long = 0;
    qh_freeqhull(qh_.get(), !qh_ALL);
    qh_memfreeshort(qh_.get(), &still_long, &total_long);
    if (messages_ != nullptr) std::fclose(messages_);
    std::free(text_);
  }

  /// qh_new_qhull's exit code (qh_ERRnone on success). `coords` holds n * 3 doubles.
  int run(std::vector<double>& coords) {
    char options[] = "qhull Qt";  // triangulated output; qhull wants a mutable char*
    const int n = static_cast<int>(coords.size() / 3);
    return qh_new_qhull(qh_.get(), 3, n, coords.data(), False, options, nullptr, messages_);
  }

  /// The first line qhull wrote (its error message), for our own error text.
  std::string first_message_line() {
    if (messages_ == nullptr) return {};
    std::fflush(messages_);
    const std::string all = text_ != nullptr ? std::string(text_, text_size_) : std::string();
    const auto start = all.find_first_not_of(" \n");
    if (start == std::string::npos) return {};
    return all.substr(start, all.find('\n', start) - start);
  }

  qhT* qh() { return qh_.get(); }

 private:
  std::unique_ptr<qhT> qh_;
  FILE* messages_ = nullptr;
  char* text_ = nullptr;
  std::size_t text_size_ = 0;
};

Expected<std::vector<double>> checked_coordinates(std::span<const Point3> points,
                                                  std::string_view where) {
  if (points.size() < 4) {
    return make_error(ErrorCode::kInvalidArgument, std::string(where),
                      "a convex hull needs at least 4 points, got " + std::to_string(points.size()),
                      "4 or more points spanning a volume");
  }
  if (points.size() > static_cast<std::size_t>(std::numeric_limits<int>::max())) {
    return make_error(ErrorCode::kInvalidArgument, std::string(where), "too many points for qhull");
  }
  std::vector<double> coords;
  coords.reserve(points.size() * 3);
  for (std::size_t i = 0; i < points.size(); ++i) {
    for (double c : points[i]) {
      if (!std::isfinite(c)) {
        return make_error(ErrorCode::kInvalidArgument, std::string(where),
                          "point " + std::to_string(i) + " has a non-finite coordinate",
                          "finite coordinates");
      }
      coords.push_back(c);
    }
  }
  // A zero extent (e.g. every point the same) would reach a qhull internal error (QH6421, not
  // a precision error); flat boxes are refused here, slanted planes and lines by qhull below.
  for (int k = 0; k < 3; ++k) {
    const auto [lo, hi] =
        std::minmax_element(points.begin(), points.end(),
                            [k](const Point3& a, const Point3& b) { return a[k] < b[k]; });
    if ((*lo)[k] == (*hi)[k]) {
      return make_error(ErrorCode::kInvalidArgument, std::string(where),
                        "the " + std::to_string(points.size()) +
                            " points span no volume (all have " + "xyz"[k] + " = " +
                            std::to_string((*lo)[k]) + ")",
                        "points that span a volume");
    }
  }
  return coords;
}

/// Reads qhull's triangulated facets into `hull`: vertices renumbered densely in input order,
/// every triangle turned to face along its facet's outward normal, and the triangle list sorted,
/// so the hull (and every sample drawn on it) does not depend on qhull's internal facet order.
void read_triangles(qhT* qh, std::span<const Point3> points, Hull& hull) {
  std::vector<std::array<std::uint32_t, 3>> by_point;  // triangles as input point indices
  facetT* facet = nullptr;
  vertexT* vertex = nullptr;
  vertexT** vertexp = nullptr;
  FORALLfacets {
    std::array<std::uint32_t, 3> tri{};
    int k = 0;
    FOREACHvertex_(facet->vertices) {
      if (k < 3) tri[k] = static_cast<std::uint32_t>(qh_pointid(qh, vertex->point));
      ++k;
    }
    assert(k == 3);  // "Qt" makes every facet a triangle
    if (k != 3) continue;
    const Point3 normal{facet->normal[0], facet->normal[1], facet->normal[2]};
    const Point3 n =
        cross(sub(points[tri[1]], points[tri[0]]), sub(points[tri[2]], points[tri[0]]));
    const double along = dot(n, normal);
    if (along == 0) continue;  // a degenerate sliver of a triangulated coplanar facet: no area
    if (along < 0) std::swap(tri[1], tri[2]);
    by_point.push_back(tri);
  }
  std::vector<std::uint32_t> dense(points.size(), kNoVertex);
  for (const auto& tri : by_point) {
    for (std::uint32_t p : tri) dense[p] = 0;
  }
  for (std::size_t p = 0; p < points.size(); ++p) {
    if (dense[p] == kNoVertex) continue;
    dense[p] = static_cast<std::uint32_t>(hull.vertices.size());
    hull.vertices.push_back(points[p]);
  }
  hull.triangles.reserve(by_point.size());
  for (const auto& tri : by_point) {
    std::array<std::uint32_t, 3> t{dense[tri[0]], dense[tri[1]], dense[tri[2]]};
    // Rotate the smallest index first: same triangle, same winding, one canonical spelling.
    std::rotate(t.begin(), std::min_element(t.begin(), t.end()), t.end());
    hull.triangles.push_back(t);
  }
  std::sort(hull.triangles.begin(), hull.triangles.end());
}

/// Area and volume from the oriented triangles: the area sums |cross| / 2 and the volume the
/// signed tetrahedra to a point inside (divergence theorem), which equals qhull's totarea/totvol.
void measure(Hull& hull) {
  Point3 inside{0, 0, 0};
  for (const auto& v : hull.vertices) {
    for (int k = 0; k < 3; ++k) inside[k] += v[k] / static_cast<double>(hull.vertices.size());
  }
  double area = 0;
  double volume = 0;
  for (const auto& t : hull.triangles) {
    const Point3 a = sub(hull.vertices[t[0]], inside);
    const Point3 b = sub(hull.vertices[t[1]], inside);
    const Point3 c = sub(hull.vertices[t[2]], inside);
    const Point3 n = cross(sub(b, a), sub(c, a));
    area += 0.5 * norm(n);
    volume += dot(a, n) / 6.0;
  }
  hull.area_um2 = area;
  hull.volume_um3 = volume;
}

/// The points of one sample, seen by nanoflann (1.4 dataset-adaptor interface).
struct SampleCloud {
  std::span<const Point3> points;
  [[nodiscard]] std::size_t kdtree_get_point_count() const { return points.size(); }
  [[nodiscard]] double kdtree_get_pt(std::size_t i, std::size_t dim) const {
    return points[i][dim];
  }
  template <class Box>
  bool kdtree_get_bbox(Box& /*box*/) const {
    return false;  // let nanoflann compute the bounding box
  }
};

using SampleTree =
    nanoflann::KDTreeSingleIndexAdaptor<nanoflann::L2_Simple_Adaptor<double, SampleCloud>,
                                        SampleCloud, 3, std::uint32_t>;

/// nanoflann's default leaf size; at M = 2 000 both trees and all queries take about a
/// millisecond (bench_optimize BM_Compare), so it is not worth tuning.
constexpr std::size_t kLeafSize = 10;

struct Nearest {
  std::uint32_t index = 0;
  double distance_um = 0;
};

Nearest nearest(const SampleTree& tree, const Point3& query) {
  std::uint32_t index = 0;
  double distance_sq = 0;
  nanoflann::KNNResultSet<double, std::uint32_t> result(1);
  result.init(&index, &distance_sq);
  tree.findNeighbors(result, query.data(), nanoflann::SearchParams(32, 0.0F, false));
  return {index, std::sqrt(distance_sq)};
}

/// The mean distance from each point of `from` to its closest point of `to` (a KD-tree over
/// `to`); `on_point` sees each point's index and nearest neighbour, in order.
template <class OnPoint>
double mean_nearest(std::span<const Point3> from, std::span<const Point3> to, OnPoint on_point) {
  const SampleCloud cloud{to};
  const SampleTree tree(3, cloud, nanoflann::KDTreeSingleIndexAdaptorParams(kLeafSize));
  double sum = 0;
  for (std::size_t i = 0; i < from.size(); ++i) {
    const Nearest n = nearest(tree, from[i]);
    sum += n.distance_um;
    on_point(i, n);
  }
  return sum / static_cast<double>(from.size());
}

}  // namespace

Expected<Hull> convex_hull(std::span<const Point3> points, std::string_view where) {
  auto coords = checked_coordinates(points, where);
  if (!coords) return coords.error();
  QhullRun qhull;
  const int exit_code = qhull.run(*coords);
  if (exit_code != qh_ERRnone) {
    const bool degenerate = exit_code == qh_ERRsingular || exit_code == qh_ERRinput ||
                            exit_code == qh_ERRprec || exit_code == qh_ERRwide;
    return make_error(degenerate ? ErrorCode::kInvalidArgument : ErrorCode::kInternal,
                      std::string(where),
                      "qhull could not build the convex hull of " + std::to_string(points.size()) +
                          " points (qhull exit code " + std::to_string(exit_code) + ": " +
                          qhull.first_message_line() + ")",
                      "points that span a volume");
  }
  Hull hull;
  read_triangles(qhull.qh(), points, hull);
  measure(hull);
  if (hull.triangles.size() < 4 || !(hull.volume_um3 > 0)) {
    return make_error(
        ErrorCode::kInvalidArgument, std::string(where),
        "the convex hull of " + std::to_string(points.size()) + " points has no volume",
        "points that span a volume");
  }
  return hull;
}

std::vector<Point3> sample_surface(const Hull& hull, std::size_t count, std::uint64_t seed) {
  std::vector<Point3> samples;
  if (count == 0) return samples;
  assert(!hull.triangles.empty());
  std::vector<double> cumulative(hull.triangles.size());
  double total = 0;
  for (std::size_t t = 0; t < hull.triangles.size(); ++t) {
    const auto& tri = hull.triangles[t];
    const Point3& a = hull.vertices[tri[0]];
    total += 0.5 * norm(cross(sub(hull.vertices[tri[1]], a), sub(hull.vertices[tri[2]], a)));
    cumulative[t] = total;
  }
  CounterRng rng(seed);
  samples.reserve(count);
  for (std::size_t i = 0; i < count; ++i) {
    const double pick = rng.uniform() * total;
    const auto it = std::upper_bound(cumulative.begin(), cumulative.end(), pick);
    const auto t = std::min<std::size_t>(static_cast<std::size_t>(it - cumulative.begin()),
                                         cumulative.size() - 1);
    const auto& tri = hull.triangles[t];
    // Uniform in the triangle (Osada et al. 2002, eq. 1): sqrt makes the density flat in area.
    const double s = std::sqrt(rng.uniform());
    const double r = rng.uniform();
    const double wa = 1 - s;
    const double wb = s * (1 - r);
    const double wc = s * r;
    Point3 p{};
    for (int k = 0; k < 3; ++k) {
      p[k] = wa * hull.vertices[tri[0]][k] + wb * hull.vertices[tri[1]][k] +
             wc * hull.vertices[tri[2]][k];
    }
    samples.push_back(p);
  }
  return samples;
}

double hull_size_um(const Hull& hull) {
  return std::cbrt(3.0 * hull.volume_um3 / (4.0 * std::numbers::pi));
}

HullDistance compare_samples(std::span<const Point3> simulated, std::span<const Point3> target,
                             double size_um, std::size_t segments) {
  assert(!simulated.empty() && !target.empty() && size_um > 0);
  HullDistance out;
  out.size_um = size_um;
  const std::size_t kept = std::min(segments, simulated.size());
  const std::size_t stride = kept == 0 ? 0 : simulated.size() / kept;
  out.segments.reserve(kept);
  out.d_sim_to_target_um = mean_nearest(simulated, target, [&](std::size_t i, const Nearest& n) {
    if (out.segments.size() < kept && i % stride == 0) {
      out.segments.push_back({simulated[i], target[n.index], n.distance_um});
    }
  });
  out.d_target_to_sim_um = mean_nearest(target, simulated, [](std::size_t, const Nearest&) {});
  out.d_um = 0.5 * (out.d_sim_to_target_um + out.d_target_to_sim_um);
  out.f = 1.0 / (1.0 + out.d_um / size_um);
  return out;
}

}  // namespace boodle::optimize
