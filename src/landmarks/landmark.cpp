#include "boodle/landmarks/landmark.hpp"

#include <fmt/format.h>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <limits>
#include <set>

#include "boodle/landmarks/detail/json_fields.hpp"
#include "boodle/volume/volume.hpp"

namespace boodle::landmarks {

using nlohmann::json;
namespace dj = detail;

const char* to_string(CoordinateSystem cs) { return cs == CoordinateSystem::kLps ? "LPS" : "RAS"; }

const char* to_string(LandmarkKind kind) {
  switch (kind) {
    case LandmarkKind::kPoint:
      return "point";
    case LandmarkKind::kCurve:
      return "curve";
    case LandmarkKind::kClosedCurve:
      return "closed_curve";
  }
  return "point";
}

Landmark make_point(std::string label, const Eigen::Vector3d& position_um, std::uint64_t id) {
  Landmark l;
  l.id = id;
  l.label = std::move(label);
  l.points_um = {position_um};
  return l;
}

const Landmark* LandmarkSet::find(std::uint64_t id) const {
  for (const auto& l : landmarks)
    if (l.id == id) return &l;
  return nullptr;
}

Landmark* LandmarkSet::find(std::uint64_t id) {
  for (auto& l : landmarks)
    if (l.id == id) return &l;
  return nullptr;
}

const Landmark* LandmarkSet::find_label(std::string_view label) const {
  for (const auto& l : landmarks)
    if (l.label == label) return &l;
  return nullptr;
}

std::uint64_t LandmarkSet::append(Landmark landmark) {
  if (landmark.id == 0) landmark.id = next_id;
  next_id = std::max(next_id, landmark.id + 1);
  landmarks.push_back(std::move(landmark));
  return landmarks.back().id;
}

namespace {
std::size_t min_points(LandmarkKind kind) {
  switch (kind) {
    case LandmarkKind::kPoint:
      return 1;
    case LandmarkKind::kCurve:
      return 2;
    case LandmarkKind::kClosedCurve:
      return 3;
  }
  return 1;
}
}  // namespace

Expected<void> validate(const LandmarkSet& set) {
  std::set<std::uint64_t> ids;
  for (const auto& l : set.landmarks) {
    const std::string where = fmt::format("landmark set '{}', landmark '{}'", set.name, l.label);
    if (l.id == 0 || l.id >= set.next_id)
      return make_error(ErrorCode::kInvalidArgument, where, fmt::format("bad id {}", l.id),
                        fmt::format("an id in 1..{}", set.next_id - 1));
    if (!ids.insert(l.id).second)
      return make_error(ErrorCode::kInvalidArgument, where, fmt::format("duplicate id {}", l.id),
                        "unique ids");
    const std::size_t need = min_points(l.kind);
    if (l.points_um.size() < need || (l.kind == LandmarkKind::kPoint && l.points_um.size() != 1))
      return make_error(ErrorCode::kInvalidArgument, where,
                        fmt::format("a {} with {} points", to_string(l.kind), l.points_um.size()),
                        l.kind == LandmarkKind::kPoint ? "exactly 1 point"
                                                       : fmt::format("at least {} points", need));
    for (const auto& p : l.points_um)
      if (!p.allFinite())
        return make_error(ErrorCode::kInvalidArgument, where, "a non-finite coordinate",
                          "finite x, y, z");
  }
  return ok();
}

LandmarkSet copy_landmark_set(const LandmarkSet& source, std::string name) {
  LandmarkSet copy = source;
  copy.name = std::move(name);
  return copy;
}

Bounds bounds_of(const volume::Geometry& g) {
  Bounds b;
  b.min_um.setConstant(std::numeric_limits<double>::infinity());
  b.max_um.setConstant(-std::numeric_limits<double>::infinity());
  for (int corner = 0; corner < 8; ++corner) {
    Eigen::Vector3d index;
    for (int a = 0; a < 3; ++a)
      index[a] = ((corner >> a) & 1)
                     ? static_cast<double>(g.size[static_cast<std::size_t>(a)]) - 0.5
                     : -0.5;
    const Eigen::Vector3d w = g.index_to_world(index);
    b.min_um = b.min_um.cwiseMin(w);
    b.max_um = b.max_um.cwiseMax(w);
  }
  return b;
}

std::vector<LandmarkWarning> check_inside(const LandmarkSet& set, const Bounds& bounds) {
  std::vector<LandmarkWarning> warnings;
  for (const auto& l : set.landmarks) {
    for (std::size_t i = 0; i < l.points_um.size(); ++i) {
      const auto& p = l.points_um[i];
      if (bounds.contains(p)) continue;
      warnings.push_back(
          {l.id, l.label,
           fmt::format("landmark '{}' {}at ({:.6g}, {:.6g}, {:.6g}) µm LPS lies outside the volume "
                       "[{:.6g}, {:.6g}] x [{:.6g}, {:.6g}] x [{:.6g}, {:.6g}] µm; it is kept",
                       l.label,
                       l.kind == LandmarkKind::kPoint ? "" : fmt::format("(control point {}) ", i),
                       p.x(), p.y(), p.z(), bounds.min_um.x(), bounds.max_um.x(), bounds.min_um.y(),
                       bounds.max_um.y(), bounds.min_um.z(), bounds.max_um.z())});
      break;  // one warning per landmark
    }
  }
  return warnings;
}

json to_json(const Landmark& l) {
  json points = json::array();
  for (const auto& p : l.points_um) points.push_back(dj::vec3_json(p));
  json j = {{"id", l.id},
            {"label", l.label},
            {"kind", to_string(l.kind)},
            {"points_um", points},
            {"visible", l.visible}};
  if (l.description) j["description"] = *l.description;
  return j;
}

json to_json(const LandmarkSet& set) {
  json list = json::array();
  for (const auto& l : set.landmarks) list.push_back(to_json(l));
  return {{"name", set.name}, {"next_id", set.next_id}, {"landmarks", list}};
}

namespace {
Expected<Landmark> landmark_at(const json& j, std::string_view where, const std::string& ptr) {
  if (auto k = dj::only_keys(j, {"id", "label", "kind", "points_um", "visible", "description"},
                             where, ptr);
      !k)
    return k.error();
  Landmark l;
  auto id =
      dj::read_required(j, "id", where, ptr, dj::unsigned_integer, "a landmark id (integer >= 1)");
  if (!id) return id.error();
  l.id = *id;
  if (auto r = dj::read_optional(j, "label", where, ptr, dj::string, l.label); !r) return r.error();
  if (const json* v = dj::member(j, "kind")) {
    auto s = dj::string(*v, where, ptr + "/kind");
    if (!s) return s.error();
    if (*s == "point")
      l.kind = LandmarkKind::kPoint;
    else if (*s == "curve")
      l.kind = LandmarkKind::kCurve;
    else if (*s == "closed_curve")
      l.kind = LandmarkKind::kClosedCurve;
    else
      return dj::json_error(where, ptr + "/kind", "unknown kind '" + *s + "'",
                            "point, curve or closed_curve");
  }
  const json* pts = dj::member(j, "points_um");
  if (!pts) return dj::missing(where, ptr, "points_um", "[[x, y, z], ...] in LPS µm");
  auto points = dj::vec3_list(*pts, where, ptr + "/points_um", "[[x, y, z], ...]");
  if (!points) return points.error();
  l.points_um = std::move(*points);
  if (auto r = dj::read_optional(j, "visible", where, ptr, dj::boolean, l.visible); !r)
    return r.error();
  if (auto r = dj::read_optional(j, "description", where, ptr, dj::string, l.description); !r)
    return r.error();
  const std::size_t need = min_points(l.kind);
  if (l.points_um.size() < need || (l.kind == LandmarkKind::kPoint && l.points_um.size() != 1))
    return dj::json_error(where, ptr + "/points_um",
                          fmt::format("{} points for a {}", l.points_um.size(), to_string(l.kind)),
                          l.kind == LandmarkKind::kPoint ? "exactly 1 point"
                                                         : fmt::format("at least {} points", need));
  return l;
}
}  // namespace

Expected<Landmark> landmark_from_json(const json& j, std::string_view where) {
  return landmark_at(j, where, "");
}

Expected<LandmarkSet> landmark_set_from_json(const json& j, std::string_view where) {
  if (auto k = dj::only_keys(j, {"name", "next_id", "landmarks"}, where, ""); !k) return k.error();
  LandmarkSet set;
  if (auto r = dj::read_optional(j, "name", where, "", dj::string, set.name); !r) return r.error();
  const json* list = dj::member(j, "landmarks");
  if (!list) return dj::missing(where, "", "landmarks", "an array of landmarks");
  if (!list->is_array())
    return dj::json_error(where, "/landmarks", "not an array", "an array of landmarks");
  std::set<std::uint64_t> ids;
  std::uint64_t max_id = 0;
  for (std::size_t i = 0; i < list->size(); ++i) {
    const std::string ptr = "/landmarks/" + std::to_string(i);
    auto l = landmark_at((*list)[i], where, ptr);
    if (!l) return l.error();
    if (l->id == 0 || !ids.insert(l->id).second)
      return dj::json_error(where, ptr + "/id", fmt::format("id {} is zero or repeated", l->id),
                            "unique ids >= 1");
    max_id = std::max(max_id, l->id);
    set.landmarks.push_back(std::move(*l));
  }
  set.next_id = max_id + 1;
  if (const json* v = dj::member(j, "next_id")) {
    auto n = dj::unsigned_integer(*v, where, "/next_id");
    if (!n) return n.error();
    if (*n <= max_id)
      return dj::json_error(where, "/next_id", fmt::format("next_id {} is not above every id", *n),
                            fmt::format("an integer > {}", max_id));
    set.next_id = *n;
  }
  return set;
}

}  // namespace boodle::landmarks
