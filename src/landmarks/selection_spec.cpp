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

Expected<SelectionSpec> spec_at(const json& j, std::string_view where, const std::string& ptr) {
  if (!j.is_object()) return dj::json_error(where, ptr, "not an object", "a selection spec");
  const json* m = dj::member(j, "mode");
  if (!m) return dj::missing(where, ptr, "mode", kModes);
  auto mode = dj::string(*m, where, ptr + "/mode");
  if (!mode) return mode.error();
  SelectionSpec s;
  auto positive = [&](const char* key, double& out) -> Expected<void> {
    const json* v = dj::member(j, key);
    if (!v) return dj::missing(where, ptr, key, "a number > 0");
    auto x = dj::number(*v, where, ptr + "/" + key);
    if (!x) return x.error();
    if (!(*x > 0.0)) return dj::json_error(where, ptr + "/" + key, "not positive", "a number > 0");
    out = *x;
    return ok();
  };
  auto landmarks = [&]() -> Expected<void> {
    if (const json* v = dj::member(j, "landmarks")) {
      auto ids = id_list(*v, where, ptr + "/landmarks");
      if (!ids) return ids.error();
      s.landmark_ids = std::move(*ids);
    }
    return ok();
  };
  if (*mode == "sphere") {
    s.mode = Mode::kSphere;
    if (auto k = dj::only_keys(j, {"mode", "radius_um", "landmarks", "curve_step_um"}, where, ptr);
        !k)
      return k.error();
    if (auto r = positive("radius_um", s.radius_um); !r) return r.error();
    if (auto r = landmarks(); !r) return r.error();
    if (dj::member(j, "curve_step_um")) {
      double step = 0.0;
      if (auto r = positive("curve_step_um", step); !r) return r.error();
      s.curve_step_um = step;
    }
  } else if (*mode == "knn") {
    s.mode = Mode::kKnn;
    if (auto k = dj::only_keys(j, {"mode", "k", "landmarks"}, where, ptr); !k) return k.error();
    const json* kv = dj::member(j, "k");
    if (!kv) return dj::missing(where, ptr, "k", "an integer >= 1");
    auto n = dj::unsigned_integer(*kv, where, ptr + "/k");
    if (!n) return n.error();
    if (*n == 0) return dj::json_error(where, ptr + "/k", "k = 0", "an integer >= 1");
    s.k = static_cast<std::size_t>(*n);
    if (auto r = landmarks(); !r) return r.error();
  } else if (*mode == "polygon") {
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
      if (!pins->is_array())
        return dj::json_error(where, ptr + "/pins_um", "not an array", "[[x,y,z],...]");
      for (std::size_t i = 0; i < pins->size(); ++i) {
        auto p = dj::vec3((*pins)[i], where, ptr + "/pins_um/" + std::to_string(i));
        if (!p) return p.error();
        s.pins_um.push_back(*p);
      }
    } else {
      auto id = dj::unsigned_integer(*lm, where, ptr + "/landmark");
      if (!id) return id.error();
      s.polygon_landmark = *id;
    }
    if (const json* v = dj::member(j, "view_dir")) {
      auto d = dj::vec3(*v, where, ptr + "/view_dir");
      if (!d) return d.error();
      s.view_dir = *d;
    }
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
    if (dj::member(j, "slice_thickness_um")) {
      double t = 0.0;
      if (auto r = positive("slice_thickness_um", t); !r) return r.error();
      s.slice_thickness_um = t;
    }
  } else if (*mode == "union" || *mode == "intersection" || *mode == "difference") {
    s.mode = *mode == "union"          ? Mode::kUnion
             : *mode == "intersection" ? Mode::kIntersection
                                       : Mode::kDifference;
    if (auto k = dj::only_keys(j, {"mode", "of"}, where, ptr); !k) return k.error();
    const json* of = dj::member(j, "of");
    if (!of || !of->is_array() || of->size() != 2)
      return dj::json_error(where, ptr + "/of", "missing or not two specs", "\"of\": [spec, spec]");
    for (std::size_t i = 0; i < 2; ++i) {
      auto sub = spec_at((*of)[i], where, ptr + "/of/" + std::to_string(i));
      if (!sub) return sub.error();
      s.operands.push_back(std::move(*sub));
    }
  } else {
    return dj::json_error(where, ptr + "/mode", "unknown mode '" + *mode + "'", kModes);
  }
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
