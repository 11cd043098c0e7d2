#include <fmt/format.h>

#include <Eigen/Dense>  // volume.hpp (via processed_scan.hpp) uses inverse()
#include <algorithm>
#include <iterator>
#include <nlohmann/json.hpp>

#include "boodle/landmarks/detail/json_fields.hpp"
#include "boodle/landmarks/selection.hpp"
#include "boodle/preprocess/processed_scan.hpp"

namespace boodle::landmarks {

using nlohmann::json;
namespace dj = detail;
using Mode = SelectionSpec::Mode;

namespace {

const char* mode_name(Mode m) {
  switch (m) {
    case Mode::kSphere:
      return "sphere";
    case Mode::kKnn:
      return "knn";
    case Mode::kPolygon:
      return "polygon";
    case Mode::kUnion:
      return "union";
    case Mode::kIntersection:
      return "intersection";
    case Mode::kDifference:
      return "difference";
  }
  return "?";
}

constexpr const char* kModes = "sphere, knn, polygon, union, intersection or difference";

json optional_number(const std::optional<double>& v) { return v ? json(*v) : json(nullptr); }

Expected<std::vector<std::uint64_t>> id_list(const json& j, std::string_view where,
                                             const std::string& ptr) {
  if (!j.is_array()) return dj::json_error(where, ptr, "not an array", "[landmark ids]");
  std::vector<std::uint64_t> ids;
  for (std::size_t i = 0; i < j.size(); ++i) {
    auto n = dj::unsigned_integer(j[i], where, ptr + "/" + std::to_string(i));
    if (!n) return n.error();
    ids.push_back(*n);
  }
  return ids;
}

Expected<SelectionSpec> spec_at(const json& j, std::string_view where, const std::string& ptr);

/// The required member `key`, a number > 0.
Expected<double> positive(const json& j, const char* key, std::string_view where,
                          const std::string& ptr) {
  auto x = dj::read_required(j, key, where, ptr, dj::number, "a number > 0");
  if (!x) return x;
  if (!(*x > 0.0)) return dj::json_error(where, ptr + "/" + key, "not positive", "a number > 0");
  return x;
}

/// The optional member `key`, a number > 0 when present.
Expected<void> optional_positive(const json& j, const char* key, std::string_view where,
                                 const std::string& ptr, std::optional<double>& out) {
  if (!dj::member(j, key)) return ok();
  auto x = positive(j, key, where, ptr);
  if (!x) return x.error();
  out = *x;
  return ok();
}

/// {"mode": "sphere", "radius_um": r, "landmarks": [ids], "curve_step_um": s}
Expected<void> read_sphere(const json& j, std::string_view where, const std::string& ptr,
                           SelectionSpec& s) {
  s.mode = Mode::kSphere;
  if (auto k = dj::only_keys(j, {"mode", "radius_um", "landmarks", "curve_step_um"}, where, ptr);
      !k)
    return k.error();
  auto r = positive(j, "radius_um", where, ptr);
  if (!r) return r.error();
  s.radius_um = *r;
  if (auto ids = dj::read_optional(j, "landmarks", where, ptr, id_list, s.landmark_ids); !ids)
    return ids.error();
  return optional_positive(j, "curve_step_um", where, ptr, s.curve_step_um);
}

/// {"mode": "knn", "k": n, "landmarks": [ids]}
Expected<void> read_knn(const json& j, std::string_view where, const std::string& ptr,
                        SelectionSpec& s) {
  s.mode = Mode::kKnn;
  if (auto k = dj::only_keys(j, {"mode", "k", "landmarks"}, where, ptr); !k) return k.error();
  auto n = dj::read_required(j, "k", where, ptr, dj::unsigned_integer, "an integer >= 1");
  if (!n) return n.error();
  if (*n == 0) return dj::json_error(where, ptr + "/k", "k = 0", "an integer >= 1");
  s.k = static_cast<std::size_t>(*n);
  return dj::read_optional(j, "landmarks", where, ptr, id_list, s.landmark_ids);
}

/// {"mode": "polygon", "pins_um" or "landmark", "view_dir", "depth_um", "slice_thickness_um"}
Expected<void> read_polygon(const json& j, std::string_view where, const std::string& ptr,
                            SelectionSpec& s) {
  s.mode = Mode::kPolygon;
  if (auto k = dj::only_keys(
          j, {"mode", "pins_um", "landmark", "view_dir", "depth_um", "slice_thickness_um"}, where,
          ptr);
      !k)
    return k.error();
  const json* pins = dj::member(j, "pins_um");
  const json* lm = dj::member(j, "landmark");
  if ((pins == nullptr) == (lm == nullptr))
    return dj::json_error(where, ptr, "a polygon needs exactly one of pins_um and landmark",
                          "\"pins_um\": [[x,y,z],...] or \"landmark\": <closed curve id>");
  if (pins) {
    auto p = dj::vec3_list(*pins, where, ptr + "/pins_um", "[[x,y,z],...]");
    if (!p) return p.error();
    s.pins_um = std::move(*p);
  } else {
    auto id = dj::unsigned_integer(*lm, where, ptr + "/landmark");
    if (!id) return id.error();
    s.polygon_landmark = *id;
  }
  if (auto d = dj::read_optional(j, "view_dir", where, ptr, dj::vec3, s.view_dir); !d)
    return d.error();
  if (const json* v = dj::member(j, "depth_um")) {
    if (!v->is_array() || v->size() != 2)
      return dj::json_error(where, ptr + "/depth_um", "not a pair", "[min or null, max or null]");
    for (std::size_t i = 0; i < 2; ++i) {
      if ((*v)[i].is_null()) continue;
      auto x = dj::number((*v)[i], where, ptr + "/depth_um/" + std::to_string(i));
      if (!x) return x.error();
      (i == 0 ? s.depth_min_um : s.depth_max_um) = *x;
    }
  }
  return optional_positive(j, "slice_thickness_um", where, ptr, s.slice_thickness_um);
}

/// {"mode": "union" | "intersection" | "difference", "of": [spec, spec]}
Expected<void> read_combination(const json& j, std::string_view where, const std::string& ptr,
                                Mode mode, SelectionSpec& s) {
  s.mode = mode;
  if (auto k = dj::only_keys(j, {"mode", "of"}, where, ptr); !k) return k.error();
  const json* of = dj::member(j, "of");
  if (!of || !of->is_array() || of->size() != 2)
    return dj::json_error(where, ptr + "/of", "missing or not two specs", "\"of\": [spec, spec]");
  for (std::size_t i = 0; i < 2; ++i) {
    auto sub = spec_at((*of)[i], where, ptr + "/of/" + std::to_string(i));
    if (!sub) return sub.error();
    s.operands.push_back(std::move(*sub));
  }
  return ok();
}

Expected<SelectionSpec> spec_at(const json& j, std::string_view where, const std::string& ptr) {
  if (!j.is_object()) return dj::json_error(where, ptr, "not an object", "a selection spec");
  auto mode = dj::read_required(j, "mode", where, ptr, dj::string, kModes);
  if (!mode) return mode.error();
  SelectionSpec s;
  Expected<void> read = ok();
  if (*mode == "sphere")
    read = read_sphere(j, where, ptr, s);
  else if (*mode == "knn")
    read = read_knn(j, where, ptr, s);
  else if (*mode == "polygon")
    read = read_polygon(j, where, ptr, s);
  else if (*mode == "union")
    read = read_combination(j, where, ptr, Mode::kUnion, s);
  else if (*mode == "intersection")
    read = read_combination(j, where, ptr, Mode::kIntersection, s);
  else if (*mode == "difference")
    read = read_combination(j, where, ptr, Mode::kDifference, s);
  else
    return dj::json_error(where, ptr + "/mode", "unknown mode '" + *mode + "'", kModes);
  if (!read) return read.error();
  return s;
}

Expected<std::vector<Landmark>> pick(const LandmarkSet& set,
                                     const std::vector<std::uint64_t>& ids) {
  if (ids.empty()) return set.landmarks;
  std::vector<Landmark> out;
  for (auto id : ids) {
    const Landmark* l = set.find(id);
    if (!l)
      return make_error(ErrorCode::kNotFound, fmt::format("landmark set '{}'", set.name),
                        fmt::format("no landmark with id {}", id), "ids of the set's landmarks");
    out.push_back(*l);
  }
  return out;
}

}  // namespace

json to_json(const SelectionSpec& s) {
  json j = {{"mode", mode_name(s.mode)}};
  switch (s.mode) {
    case Mode::kSphere:
      j["radius_um"] = s.radius_um;
      if (s.curve_step_um) j["curve_step_um"] = *s.curve_step_um;
      if (!s.landmark_ids.empty()) j["landmarks"] = s.landmark_ids;
      break;
    case Mode::kKnn:
      j["k"] = s.k;
      if (!s.landmark_ids.empty()) j["landmarks"] = s.landmark_ids;
      break;
    case Mode::kPolygon:
      if (s.polygon_landmark) {
        j["landmark"] = *s.polygon_landmark;
      } else {
        json pins = json::array();
        for (const auto& p : s.pins_um) pins.push_back(dj::vec3_json(p));
        j["pins_um"] = pins;
      }
      if (s.view_dir) j["view_dir"] = dj::vec3_json(*s.view_dir);
      if (s.depth_min_um || s.depth_max_um)
        j["depth_um"] = {optional_number(s.depth_min_um), optional_number(s.depth_max_um)};
      if (s.slice_thickness_um) j["slice_thickness_um"] = *s.slice_thickness_um;
      break;
    case Mode::kUnion:
    case Mode::kIntersection:
    case Mode::kDifference: {
      json of = json::array();
      for (const auto& o : s.operands) of.push_back(to_json(o));
      j["of"] = of;
      break;
    }
  }
  return j;
}

Expected<SelectionSpec> selection_spec_from_json(const json& j, std::string_view where) {
  return spec_at(j, where, "");
}

Expected<Selection> evaluate(const SelectionSpec& spec, const VoxelIndex& index,
                             const LandmarkSet& set, const ParallelFor* pool) {
  switch (spec.mode) {
    case Mode::kSphere: {
      auto ls = pick(set, spec.landmark_ids);
      if (!ls) return ls.error();
      return select_sphere(index, *ls, SphereOptions{spec.radius_um, spec.curve_step_um}, pool);
    }
    case Mode::kKnn: {
      auto ls = pick(set, spec.landmark_ids);
      if (!ls) return ls.error();
      return select_knn(index, *ls, spec.k, pool);
    }
    case Mode::kPolygon: {
      PolygonOptions o;
      o.view_dir = spec.view_dir;
      o.depth_min_um = spec.depth_min_um;
      o.depth_max_um = spec.depth_max_um;
      o.slice_thickness_um = spec.slice_thickness_um;
      std::vector<Eigen::Vector3d> pins = spec.pins_um;
      if (spec.polygon_landmark) {
        const Landmark* l = set.find(*spec.polygon_landmark);
        if (!l)
          return make_error(ErrorCode::kNotFound, fmt::format("landmark set '{}'", set.name),
                            fmt::format("no landmark with id {}", *spec.polygon_landmark),
                            "the id of a closed curve");
        if (l->kind != LandmarkKind::kClosedCurve)
          return make_error(ErrorCode::kInvalidArgument, fmt::format("landmark '{}'", l->label),
                            fmt::format("a {} cannot be a polygon", to_string(l->kind)),
                            "a closed curve");
        pins = l->points_um;
        o.source_id = l->id;
        o.source_label = l->label;
      }
      // Selection indices are cloud indices; a subset index would need mapping.
      auto sel = select_polygon(index.cloud(), pins, o, pool);
      if (!sel || index.size() == index.cloud().size()) return sel;
      std::vector<std::uint32_t> members;
      members.reserve(index.size());
      for (std::uint32_t i = 0; i < index.size(); ++i) members.push_back(index.cloud_index(i));
      std::sort(members.begin(), members.end());
      Selection restricted;
      restricted.voxels.clear();
      std::set_intersection(sel->voxels.begin(), sel->voxels.end(), members.begin(), members.end(),
                            std::back_inserter(restricted.voxels));
      restricted.sources = {{o.source_id, o.source_label, restricted.voxels}};
      return restricted;
    }
    case Mode::kUnion:
    case Mode::kIntersection:
    case Mode::kDifference: {
      if (spec.operands.size() != 2)
        return make_error(ErrorCode::kInvalidArgument, mode_name(spec.mode),
                          fmt::format("{} operands", spec.operands.size()), "exactly 2");
      auto a = evaluate(spec.operands[0], index, set, pool);
      if (!a) return a.error();
      auto b = evaluate(spec.operands[1], index, set, pool);
      if (!b) return b.error();
      if (spec.mode == Mode::kUnion) return selection_union(*a, *b);
      if (spec.mode == Mode::kIntersection) return selection_intersection(*a, *b);
      return selection_difference(*a, *b);
    }
  }
  return make_error(ErrorCode::kInternal, "evaluate", "unknown selection mode");
}

}  // namespace boodle::landmarks
