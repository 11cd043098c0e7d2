#include "boodle/landmarks/selection.hpp"

#include <fmt/format.h>

#include <Eigen/Dense>  // volume.hpp (via processed_scan.hpp) uses inverse()
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <functional>
#include <iterator>
#include <limits>
#include <map>
#include <nlohmann/json.hpp>

#include "boodle/core/parallel.hpp"
#include "boodle/landmarks/detail/json_fields.hpp"
#include "boodle/preprocess/processed_scan.hpp"

namespace boodle::landmarks {

using nlohmann::json;
namespace dj = detail;

namespace {

void sort_unique(std::vector<std::uint32_t>& v) {
  if (!std::is_sorted(v.begin(), v.end())) std::sort(v.begin(), v.end());
  v.erase(std::unique(v.begin(), v.end()), v.end());
}

/// Runs body(i) for i in [0, n), on the pool when there is one.
void for_each_index(std::size_t n, const ParallelFor* pool,
                    const std::function<void(std::size_t)>& body) {
  if (pool && n > 1) {
    pool->run(n, 1, [&](std::size_t b, std::size_t e) {
      for (std::size_t i = b; i < e; ++i) body(i);
    });
  } else {
    for (std::size_t i = 0; i < n; ++i) body(i);
  }
}

/// The union of the sources' voxels, sorted. Large unions go through a mask over the cloud,
/// which is linear instead of a sort of every source's voxels.
std::vector<std::uint32_t> merge_sources(const std::vector<SelectionSource>& sources,
                                         std::size_t cloud_size) {
  std::size_t total = 0;
  for (const auto& s : sources) total += s.voxels.size();
  std::vector<std::uint32_t> all;
  if (total > cloud_size / 16) {
    std::vector<std::uint8_t> mask(cloud_size, 0);
    for (const auto& s : sources)
      for (auto v : s.voxels) mask[v] = 1;
    all.reserve(std::min(total, cloud_size));
    for (std::size_t i = 0; i < cloud_size; ++i)
      if (mask[i]) all.push_back(static_cast<std::uint32_t>(i));
    return all;
  }
  all.reserve(total);
  for (const auto& s : sources) all.insert(all.end(), s.voxels.begin(), s.voxels.end());
  sort_unique(all);
  return all;
}

std::vector<std::uint32_t> intersect(const std::vector<std::uint32_t>& a,
                                     const std::vector<std::uint32_t>& b) {
  std::vector<std::uint32_t> out;
  std::set_intersection(a.begin(), a.end(), b.begin(), b.end(), std::back_inserter(out));
  return out;
}

/// Sources keyed by (id, label), in first-seen order, each restricted to `keep`.
std::vector<SelectionSource> merged_sources(std::initializer_list<const Selection*> from,
                                            const std::vector<std::uint32_t>& keep) {
  std::vector<SelectionSource> out;
  std::map<std::pair<std::uint64_t, std::string>, std::size_t> slot;
  for (const Selection* s : from) {
    for (const auto& src : s->sources) {
      auto restricted = intersect(src.voxels, keep);
      const auto key = std::make_pair(src.landmark_id, src.label);
      auto it = slot.find(key);
      if (it == slot.end()) {
        slot.emplace(key, out.size());
        out.push_back({src.landmark_id, src.label, std::move(restricted)});
      } else {
        auto& dst = out[it->second].voxels;
        std::vector<std::uint32_t> u;
        std::set_union(dst.begin(), dst.end(), restricted.begin(), restricted.end(),
                       std::back_inserter(u));
        dst = std::move(u);
      }
    }
  }
  return out;
}

Error empty_landmarks(const char* mode) {
  return make_error(ErrorCode::kInvalidArgument, std::string(mode) + " selection", "no landmarks",
                    "at least one landmark");
}

/// One source per landmark, its voxels those that `gather(landmark, hits, voxels)` appends
/// (`hits` is scratch space for the index's queries); the landmarks run in parallel on the pool.
template <class Gather>
Selection select_per_landmark(const VoxelIndex& index, std::span<const Landmark> landmarks,
                              const ParallelFor* pool, const Gather& gather) {
  Selection sel;
  sel.sources.resize(landmarks.size());
  for_each_index(landmarks.size(), pool, [&](std::size_t i) {
    const Landmark& l = landmarks[i];
    auto& src = sel.sources[i];
    src.landmark_id = l.id;
    src.label = l.label;
    std::vector<std::uint32_t> hits;
    gather(l, hits, src.voxels);
    sort_unique(src.voxels);
  });
  sel.voxels = merge_sources(sel.sources, index.cloud().size());
  return sel;
}

}  // namespace

SelectionStats selection_stats(const Selection& selection, const preprocess::VoxelCloud& cloud) {
  SelectionStats stats;
  stats.voxel_count = selection.voxels.size();
  double sum = 0.0;
  for (auto v : selection.voxels) sum += cloud.grey[v];
  stats.mean_grey = stats.voxel_count ? sum / static_cast<double>(stats.voxel_count) : 0.0;
  for (const auto& s : selection.sources)
    stats.per_source.push_back({s.landmark_id, s.label, s.voxels.size()});
  return stats;
}

std::vector<Eigen::Vector3d> sample_curve(const Landmark& landmark, double step_um) {
  const auto& cp = landmark.points_um;
  if (landmark.kind == LandmarkKind::kPoint || cp.size() < 2) return cp;
  std::vector<Eigen::Vector3d> out;
  const std::size_t segments =
      landmark.kind == LandmarkKind::kClosedCurve ? cp.size() : cp.size() - 1;
  for (std::size_t s = 0; s < segments; ++s) {
    const Eigen::Vector3d& a = cp[s];
    const Eigen::Vector3d& b = cp[(s + 1) % cp.size()];
    const double len = (b - a).norm();
    const auto n =
        static_cast<std::size_t>(step_um > 0.0 ? std::max(1.0, std::ceil(len / step_um)) : 1.0);
    for (std::size_t i = 0; i < n; ++i)
      out.push_back(a + (b - a) * (static_cast<double>(i) / static_cast<double>(n)));
  }
  if (landmark.kind == LandmarkKind::kCurve) out.push_back(cp.back());
  return out;
}

Expected<Selection> select_sphere(const VoxelIndex& index, std::span<const Landmark> landmarks,
                                  const SphereOptions& options, const ParallelFor* pool) {
  if (!(options.radius_um > 0.0) || !std::isfinite(options.radius_um))
    return make_error(ErrorCode::kInvalidArgument, "sphere selection",
                      fmt::format("radius {} µm", options.radius_um), "a radius > 0");
  const double step = options.curve_step_um.value_or(options.radius_um / 2.0);
  if (!(step > 0.0))
    return make_error(ErrorCode::kInvalidArgument, "sphere selection", "curve step <= 0",
                      "a step > 0");
  if (landmarks.empty()) return empty_landmarks("sphere");
  return select_per_landmark(
      index, landmarks, pool,
      [&](const Landmark& l, std::vector<std::uint32_t>& hits, std::vector<std::uint32_t>& voxels) {
        for (const auto& c : sample_curve(l, step)) {
          index.within_radius(c, options.radius_um, hits);
          for (auto h : hits) voxels.push_back(index.cloud_index(h));
        }
      });
}

Expected<Selection> select_knn(const VoxelIndex& index, std::span<const Landmark> landmarks,
                               std::size_t k, const ParallelFor* pool) {
  if (k == 0) return make_error(ErrorCode::kInvalidArgument, "knn selection", "k = 0", "k >= 1");
  if (landmarks.empty()) return empty_landmarks("knn");
  return select_per_landmark(
      index, landmarks, pool,
      [&](const Landmark& l, std::vector<std::uint32_t>& hits, std::vector<std::uint32_t>& voxels) {
        for (const auto& c : l.points_um) {
          index.nearest(c, k, hits);
          for (auto h : hits) voxels.push_back(index.cloud_index(h));
        }
      });
}

namespace {

/// The pins without the closing pick of the first one: at least 3, all finite.
Expected<std::vector<Eigen::Vector3d>> distinct_pins(std::span<const Eigen::Vector3d> pins_in) {
  std::vector<Eigen::Vector3d> pins(pins_in.begin(), pins_in.end());
  for (const auto& p : pins)
    if (!p.allFinite())
      return make_error(ErrorCode::kInvalidArgument, "polygon selection", "a non-finite pin",
                        "finite pin positions");
  if (pins.size() >= 2 && (pins.back() - pins.front()).norm() <= 1e-9 * (1.0 + pins.front().norm()))
    pins.pop_back();  // the closing pick of the first pin
  if (pins.size() < 3)
    return make_error(ErrorCode::kInvalidArgument, "polygon selection",
                      fmt::format("{} distinct pins", pins.size()), "at least 3 pins");
  return pins;
}

/// The prism's frame: the pins' centroid c, the unit view direction d, and u, v spanning the
/// plane across it.
struct PrismFrame {
  Eigen::Vector3d c, d, u, v;
};

Expected<PrismFrame> prism_frame(const std::vector<Eigen::Vector3d>& pins,
                                 const PolygonOptions& options) {
  PrismFrame f;
  f.c = Eigen::Vector3d::Zero();
  for (const auto& p : pins) f.c += p;
  f.c /= static_cast<double>(pins.size());
  if (options.view_dir) {
    f.d = *options.view_dir;
    if (!f.d.allFinite() || f.d.norm() == 0.0)
      return make_error(ErrorCode::kInvalidArgument, "polygon selection", "zero view direction",
                        "a non-zero view direction");
  } else {
    // Newell's normal of the pin polygon: the slice normal for pins drawn on a slice.
    f.d.setZero();
    for (std::size_t i = 0; i < pins.size(); ++i)
      f.d += (pins[i] - f.c).cross(pins[(i + 1) % pins.size()] - f.c);
    if (f.d.norm() == 0.0)
      return make_error(ErrorCode::kInvalidArgument, "polygon selection",
                        "the pins are collinear, so they define no plane",
                        "pins enclosing an area, or a view direction");
  }
  f.d.normalize();
  f.u = f.d.unitOrthogonal();
  f.v = f.d.cross(f.u);
  return f;
}

/// The depth range [lo, hi] along the view direction: a slice, explicit bounds, or unbounded.
Expected<std::pair<double, double>> depth_range(const PolygonOptions& options) {
  double lo = -std::numeric_limits<double>::infinity();
  double hi = std::numeric_limits<double>::infinity();
  if (options.slice_thickness_um) {
    if (options.depth_min_um || options.depth_max_um)
      return make_error(ErrorCode::kInvalidArgument, "polygon selection",
                        "both a slice thickness and a depth range",
                        "either slice_thickness_um or depth_min/max_um");
    if (!(*options.slice_thickness_um > 0.0))
      return make_error(ErrorCode::kInvalidArgument, "polygon selection", "slice thickness <= 0",
                        "a thickness > 0");
    hi = *options.slice_thickness_um / 2.0;
    lo = -hi;
  }
  if (options.depth_min_um) lo = *options.depth_min_um;
  if (options.depth_max_um) hi = *options.depth_max_um;
  if (!(lo <= hi))
    return make_error(ErrorCode::kInvalidArgument, "polygon selection",
                      fmt::format("depth range [{}, {}]", lo, hi), "min <= max");
  return std::pair{lo, hi};
}

/// The pin polygon projected onto (u, v), with its bounding box.
struct PlanePolygon {
  std::vector<double> px, py;
  double min_x = 0, max_x = 0, min_y = 0, max_y = 0;

  [[nodiscard]] bool contains(double x, double y) const {
    if (x < min_x || x > max_x || y < min_y || y > max_y) return false;
    // Even-odd crossing test (W. R. Franklin's pnpoly).
    const std::size_t m = px.size();
    bool inside = false;
    for (std::size_t a = 0, b = m - 1; a < m; b = a++) {
      if ((py[a] > y) != (py[b] > y) && x < (px[b] - px[a]) * (y - py[a]) / (py[b] - py[a]) + px[a])
        inside = !inside;
    }
    return inside;
  }
};

Expected<PlanePolygon> project_pins(const std::vector<Eigen::Vector3d>& pins, const PrismFrame& f) {
  const std::size_t m = pins.size();
  PlanePolygon poly;
  poly.px.resize(m);
  poly.py.resize(m);
  for (std::size_t i = 0; i < m; ++i) {
    poly.px[i] = (pins[i] - f.c).dot(f.u);
    poly.py[i] = (pins[i] - f.c).dot(f.v);
  }
  const auto& px = poly.px;
  const auto& py = poly.py;
  double area2 = 0.0;
  for (std::size_t i = 0, j = m - 1; i < m; j = i++) area2 += px[j] * py[i] - px[i] * py[j];
  if (std::abs(area2) <= 1e-12 * (1.0 + (pins[0] - f.c).squaredNorm()))
    return make_error(ErrorCode::kInvalidArgument, "polygon selection",
                      "the polygon has no area as seen along the view direction",
                      "pins that enclose an area when projected along view_dir");
  poly.min_x = *std::min_element(px.begin(), px.end());
  poly.max_x = *std::max_element(px.begin(), px.end());
  poly.min_y = *std::min_element(py.begin(), py.end());
  poly.max_y = *std::max_element(py.begin(), py.end());
  return poly;
}

/// The cloud voxels inside the prism, ascending: chunks of a fixed size, so the result does not
/// depend on the thread count.
std::vector<std::uint32_t> voxels_in_prism(const preprocess::VoxelCloud& cloud, const PrismFrame& f,
                                           std::pair<double, double> depth,
                                           const PlanePolygon& poly, const ParallelFor* pool) {
  const std::size_t n = cloud.x_um.size();
  constexpr std::size_t kGrain = 1 << 16;
  const std::size_t chunks = (n + kGrain - 1) / kGrain;
  std::vector<std::vector<std::uint32_t>> found(chunks);
  auto body = [&](std::size_t begin, std::size_t end) {
    auto& out = found[begin / kGrain];
    for (std::size_t i = begin; i < end; ++i) {
      const Eigen::Vector3d p(cloud.x_um[i], cloud.y_um[i], cloud.z_um[i]);
      const Eigen::Vector3d r = p - f.c;
      const double d = r.dot(f.d);
      if (d < depth.first || d > depth.second) continue;
      if (poly.contains(r.dot(f.u), r.dot(f.v))) out.push_back(static_cast<std::uint32_t>(i));
    }
  };
  if (pool)
    pool->run(n, kGrain, body);
  else if (n > 0)
    body(0, n);
  std::vector<std::uint32_t> voxels;
  for (auto& chunk : found) voxels.insert(voxels.end(), chunk.begin(), chunk.end());
  return voxels;
}

}  // namespace

Expected<Selection> select_polygon(const preprocess::VoxelCloud& cloud,
                                   std::span<const Eigen::Vector3d> pins_in,
                                   const PolygonOptions& options, const ParallelFor* pool) {
  auto pins = distinct_pins(pins_in);
  if (!pins) return pins.error();
  auto frame = prism_frame(*pins, options);
  if (!frame) return frame.error();
  auto depth = depth_range(options);
  if (!depth) return depth.error();
  auto poly = project_pins(*pins, *frame);
  if (!poly) return poly.error();
  Selection sel;
  sel.voxels = voxels_in_prism(cloud, *frame, *depth, *poly, pool);
  sel.sources.push_back({options.source_id, options.source_label, sel.voxels});
  return sel;
}

bool PinSequence::pick(const Eigen::Vector3d& p_um) {
  if (closed_) return false;
  if (pins_.size() >= 3 && (p_um - pins_.front()).norm() <= tolerance_um_) {
    closed_ = true;
    return true;
  }
  pins_.push_back(p_um);
  return false;
}

Selection selection_union(const Selection& a, const Selection& b) {
  Selection out;
  std::set_union(a.voxels.begin(), a.voxels.end(), b.voxels.begin(), b.voxels.end(),
                 std::back_inserter(out.voxels));
  out.sources = merged_sources({&a, &b}, out.voxels);
  return out;
}

Selection selection_intersection(const Selection& a, const Selection& b) {
  Selection out;
  out.voxels = intersect(a.voxels, b.voxels);
  out.sources = merged_sources({&a, &b}, out.voxels);
  return out;
}

Selection selection_difference(const Selection& a, const Selection& b) {
  Selection out;
  std::set_difference(a.voxels.begin(), a.voxels.end(), b.voxels.begin(), b.voxels.end(),
                      std::back_inserter(out.voxels));
  out.sources = merged_sources({&a}, out.voxels);
  return out;
}

json to_json(const Selection& selection) {
  json sources = json::array();
  for (const auto& s : selection.sources)
    sources.push_back({{"landmark_id", s.landmark_id}, {"label", s.label}, {"voxels", s.voxels}});
  return {{"voxels", selection.voxels}, {"sources", sources}};
}

namespace {
Expected<std::vector<std::uint32_t>> index_list(const json& j, std::string_view where,
                                                const std::string& ptr,
                                                std::optional<std::size_t> cloud_size) {
  if (!j.is_array()) return dj::json_error(where, ptr, "not an array", "sorted voxel indices");
  std::vector<std::uint32_t> out;
  out.reserve(j.size());
  for (std::size_t i = 0; i < j.size(); ++i) {
    const json& v = j[i];
    if (!v.is_number_unsigned() || v.get<std::uint64_t>() > 0xffffffffULL)
      return dj::json_error(where, ptr + "/" + std::to_string(i), "not a voxel index",
                            "an integer in 0..2^32-1");
    const auto x = static_cast<std::uint32_t>(v.get<std::uint64_t>());
    if (!out.empty() && x <= out.back())
      return dj::json_error(where, ptr + "/" + std::to_string(i), "indices not ascending",
                            "strictly ascending indices");
    if (cloud_size && x >= *cloud_size)
      return dj::json_error(where, ptr + "/" + std::to_string(i),
                            fmt::format("index {} outside a cloud of {}", x, *cloud_size),
                            fmt::format("an index below {}", *cloud_size));
    out.push_back(x);
  }
  return out;
}

/// One source of a selection: its voxels must lie within the selection's `voxels`.
Expected<SelectionSource> source_at(const json& src, std::string_view where, const std::string& ptr,
                                    const std::vector<std::uint32_t>& voxels,
                                    std::optional<std::size_t> cloud_size) {
  if (auto k = dj::only_keys(src, {"landmark_id", "label", "voxels"}, where, ptr); !k)
    return k.error();
  SelectionSource out;
  if (auto r =
          dj::read_optional(src, "landmark_id", where, ptr, dj::unsigned_integer, out.landmark_id);
      !r)
    return r.error();
  if (auto r = dj::read_optional(src, "label", where, ptr, dj::string, out.label); !r)
    return r.error();
  const json* sv = dj::member(src, "voxels");
  if (!sv) return dj::missing(where, ptr, "voxels", "an array of voxel indices");
  auto list = index_list(*sv, where, ptr + "/voxels", cloud_size);
  if (!list) return list.error();
  if (!std::includes(voxels.begin(), voxels.end(), list->begin(), list->end()))
    return dj::json_error(where, ptr + "/voxels", "a source voxel not in the selection",
                          "a subset of /voxels");
  out.voxels = std::move(*list);
  return out;
}
}  // namespace

Expected<Selection> selection_from_json(const json& j, std::string_view where,
                                        std::optional<std::size_t> cloud_size) {
  if (auto k = dj::only_keys(j, {"voxels", "sources"}, where, ""); !k) return k.error();
  Selection sel;
  const json* v = dj::member(j, "voxels");
  if (!v) return dj::missing(where, "", "voxels", "an array of voxel indices");
  auto voxels = index_list(*v, where, "/voxels", cloud_size);
  if (!voxels) return voxels.error();
  sel.voxels = std::move(*voxels);
  if (const json* s = dj::member(j, "sources")) {
    auto sources = dj::read_array(*s, where, "/sources", "[{...}]",
                                  [&](const json& src, std::string_view w, const std::string& ptr) {
                                    return source_at(src, w, ptr, sel.voxels, cloud_size);
                                  });
    if (!sources) return sources.error();
    sel.sources = std::move(*sources);
  }
  return sel;
}

}  // namespace boodle::landmarks
