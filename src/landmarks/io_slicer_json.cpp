// 3D Slicer markups JSON (.mrk.json), schema markups-schema-v1.0.x. Reads Fiducial (one point
// landmark per control point), Curve, ClosedCurve and Line (one curve landmark each). The frame
// is the markup's "coordinateSystem" (LPS when absent, as Slicer does since 4.11); the unit is
// "coordinateUnits" ("mm" or "um", as a string or UCUM coded entry; mm when absent). Keys Boodle
// has no use for (display, measurements, orientation, ...) are Slicer's, not ours, and are
// skipped.

#include <algorithm>
#include <nlohmann/json.hpp>

#include "boodle/core/units.hpp"
#include "io_detail.hpp"

namespace boodle::landmarks::io_detail {

using nlohmann::json;

namespace {

constexpr std::string_view kSchema =
    "https://raw.githubusercontent.com/slicer/slicer/master/Modules/Loadable/Markups/Resources/"
    "Schema/markups-schema-v1.0.3.json#";

Error at_pointer(std::string_view source, const std::string& pointer, std::string what,
                 std::string expected) {
  return make_error(ErrorCode::kFormat, std::string(source) + "#" + pointer, std::move(what),
                    std::move(expected));
}

std::size_t line_of_byte(std::string_view text, std::size_t byte) {
  byte = std::min(byte, text.size());
  return 1 + static_cast<std::size_t>(
                 std::count(text.begin(), text.begin() + static_cast<std::ptrdiff_t>(byte), '\n'));
}

Expected<double> units_um(const json& markup, std::string_view source, const std::string& ptr) {
  auto it = markup.find("coordinateUnits");
  if (it == markup.end()) return kUmPerMm;
  std::string unit;
  if (it->is_string()) {
    unit = it->get<std::string>();
  } else if (it->is_object() && it->contains("codeValue") && (*it)["codeValue"].is_string()) {
    unit = (*it)["codeValue"].get<std::string>();
  } else {
    return at_pointer(source, ptr + "/coordinateUnits", "unreadable coordinateUnits",
                      "\"mm\" or \"um\"");
  }
  if (unit == "mm") return kUmPerMm;
  if (unit == "um" || unit == "µm") return 1.0;
  return at_pointer(source, ptr + "/coordinateUnits", "unsupported unit '" + unit + "'",
                    "\"mm\" or \"um\"");
}

Expected<LandmarkKind> markup_kind(const json& markup, std::string_view source,
                                   const std::string& ptr) {
  auto type_it = markup.find("type");
  if (type_it == markup.end() || !type_it->is_string())
    return at_pointer(source, ptr + "/type", "missing type",
                      "\"type\": \"Fiducial\", \"Curve\", \"ClosedCurve\" or \"Line\"");
  const std::string type = type_it->get<std::string>();
  if (type == "Fiducial") return LandmarkKind::kPoint;
  if (type == "Curve" || type == "Line") return LandmarkKind::kCurve;
  if (type == "ClosedCurve") return LandmarkKind::kClosedCurve;
  return make_error(ErrorCode::kUnsupported, std::string(source) + "#" + ptr + "/type",
                    "markup type '" + type + "' is not a landmark",
                    "Fiducial, Curve, ClosedCurve or Line");
}

/// The markup's frame and unit, unless the options override them.
Expected<FileFrame> markup_frame(const json& markup, std::string_view source,
                                 const std::string& ptr, const ReadOptions& options) {
  CoordinateSystem cs = CoordinateSystem::kLps;  // Slicer's default when absent
  if (auto c = markup.find("coordinateSystem"); c != markup.end()) {
    const std::string v = c->is_string() ? c->get<std::string>() : std::string();
    if (v == "LPS")
      cs = CoordinateSystem::kLps;
    else if (v == "RAS")
      cs = CoordinateSystem::kRas;
    else
      return at_pointer(source, ptr + "/coordinateSystem", "unknown coordinate system",
                        "\"LPS\" or \"RAS\"");
  }
  if (options.coordinate_system) cs = *options.coordinate_system;
  auto unit = units_um(markup, source, ptr);
  if (!unit) return unit.error();
  return FileFrame{options.unit_um.value_or(*unit), cs};
}

/// A placed control point: its position in LPS µm and whether it is shown.
struct PlacedPoint {
  Eigen::Vector3d world_um;
  bool visible = true;
};

/// The control point at `cptr`; nullopt for a placeholder of a point not yet placed.
Expected<std::optional<PlacedPoint>> control_point(const json& cp, std::string_view source,
                                                   const std::string& cptr,
                                                   const FileFrame& frame) {
  if (!cp.is_object()) return at_pointer(source, cptr, "not an object", "a control point");
  std::string status = "defined";
  if (auto s = cp.find("positionStatus"); s != cp.end()) {
    if (!s->is_string())
      return at_pointer(source, cptr + "/positionStatus", "not a string",
                        "\"defined\", \"preview\", \"undefined\" or \"missing\"");
    status = *s;
  }
  auto pos = cp.find("position");
  if (status == "missing" || status == "undefined" || (pos == cp.end() && status != "defined"))
    return std::optional<PlacedPoint>();
  if (pos == cp.end())
    return at_pointer(source, cptr + "/position", "missing position", "[x, y, z]");
  if (!pos->is_array() || pos->size() != 3 ||
      !std::all_of(pos->begin(), pos->end(), [](const json& v) { return v.is_number(); }))
    return at_pointer(source, cptr + "/position", "not a 3-element numeric array", "[x, y, z]");
  const Eigen::Vector3d file{(*pos)[0].get<double>(), (*pos)[1].get<double>(),
                             (*pos)[2].get<double>()};
  if (!file.allFinite())
    return at_pointer(source, cptr + "/position", "non-finite coordinate", "finite numbers");
  PlacedPoint placed{to_world(file, frame), true};
  if (auto v = cp.find("visibility"); v != cp.end() && v->is_boolean()) placed.visible = *v;
  return std::optional<PlacedPoint>(placed);
}

/// A string member that is present and not empty.
std::optional<std::string> nonempty_string(const json& j, const char* key) {
  if (auto v = j.find(key); v != j.end() && v->is_string() && !v->get<std::string>().empty())
    return v->get<std::string>();
  return std::nullopt;
}

/// One markup: a Fiducial adds a point landmark per control point, a curve adds one landmark.
Expected<void> read_markup(const json& markup, std::string_view source, const std::string& ptr,
                           const ReadOptions& options, LandmarkSet& set) {
  if (!markup.is_object()) return at_pointer(source, ptr, "not an object", "a markup object");
  auto kind = markup_kind(markup, source, ptr);
  if (!kind) return kind.error();
  auto frame = markup_frame(markup, source, ptr, options);
  if (!frame) return frame.error();
  auto cps = markup.find("controlPoints");
  if (cps == markup.end()) return ok();  // an empty markup
  if (!cps->is_array())
    return at_pointer(source, ptr + "/controlPoints", "not an array", "\"controlPoints\": [...]");

  Landmark curve;
  curve.kind = *kind;
  if (auto n = markup.find("name"); n != markup.end() && n->is_string()) {
    if (*kind == LandmarkKind::kPoint && set.name == source)
      set.name = *n;
    else
      curve.label = *n;
  }
  bool curve_visible = true;
  for (std::size_t i = 0; i < cps->size(); ++i) {
    const json& cp = (*cps)[i];
    auto placed = control_point(cp, source, ptr + "/controlPoints/" + std::to_string(i), *frame);
    if (!placed) return placed.error();
    if (!*placed) continue;
    if (*kind == LandmarkKind::kPoint) {
      Landmark l;
      l.kind = LandmarkKind::kPoint;
      if (auto v = cp.find("label"); v != cp.end() && v->is_string()) l.label = *v;
      l.description = nonempty_string(cp, "description");
      l.visible = (*placed)->visible;
      l.points_um = {(*placed)->world_um};
      set.append(std::move(l));
    } else {
      curve.points_um.push_back((*placed)->world_um);
      curve_visible = curve_visible && (*placed)->visible;
      if (i == 0 && curve.label.empty())
        if (auto v = cp.find("label"); v != cp.end() && v->is_string()) curve.label = *v;
    }
  }
  if (*kind == LandmarkKind::kPoint) return ok();
  curve.description = nonempty_string(markup, "description");
  const std::size_t need = *kind == LandmarkKind::kClosedCurve ? 3 : 2;
  if (curve.points_um.size() < need)
    return at_pointer(source, ptr + "/controlPoints",
                      fmt::format("a {} with {} defined control points",
                                  markup["type"].get<std::string>(), curve.points_um.size()),
                      fmt::format("at least {}", need));
  curve.visible = curve_visible;
  set.append(std::move(curve));
  return ok();
}

}  // namespace

Expected<std::vector<LandmarkSet>> parse_slicer_json(std::string_view text, std::string_view source,
                                                     const ReadOptions& options) {
  json doc;
  try {
    doc = json::parse(text.begin(), text.end());
  } catch (const json::parse_error& e) {
    return syntax_error(source, line_of_byte(text, e.byte == 0 ? 0 : e.byte - 1),
                        std::string("invalid JSON: ") + e.what(), "a Slicer markups JSON document");
  } catch (const json::exception& e) {
    // out_of_range 406: a number literal beyond double ("1e999"); nlohmann gives no position.
    return make_error(ErrorCode::kFormat, std::string(source),
                      std::string("invalid JSON: ") + e.what(), "a Slicer markups JSON document");
  }
  if (!doc.is_object())
    return at_pointer(source, "", "the document is not an object",
                      "{\"@schema\": ..., \"markups\": [...]}");
  if (auto s = doc.find("@schema"); s != doc.end()) {
    if (!s->is_string() || s->get<std::string>().find("markups-schema-v1.") == std::string::npos)
      return at_pointer(source, "/@schema", "not a Slicer markups schema",
                        "a markups-schema-v1.x.y.json URL");
  }
  auto markups = doc.find("markups");
  if (markups == doc.end() || !markups->is_array())
    return at_pointer(source, "/markups", "missing or not an array", "\"markups\": [ ... ]");

  LandmarkSet set;
  set.name = std::string(source);
  for (std::size_t m = 0; m < markups->size(); ++m)
    if (auto r = read_markup((*markups)[m], source, "/markups/" + std::to_string(m), options, set);
        !r)
      return r.error();
  return std::vector<LandmarkSet>{std::move(set)};
}

Expected<std::string> write_slicer_json(const LandmarkSet& set, const WriteOptions& options) {
  const double unit_um = options.unit_um.value_or(kUmPerMm);
  std::string unit;
  if (unit_um == kUmPerMm)
    unit = "mm";
  else if (unit_um == 1.0)
    unit = "um";
  else
    return make_error(
        ErrorCode::kInvalidArgument, "unit_um",
        fmt::format("Slicer JSON declares its unit; {} µm per unit is neither", unit_um),
        "1000 (mm) or 1 (um)");
  const CoordinateSystem cs = options.coordinate_system.value_or(CoordinateSystem::kLps);

  auto control_point = [&](const std::string& id, const std::string& label,
                           const std::string& description, const Eigen::Vector3d& p_um,
                           bool visible) {
    const Eigen::Vector3d f = from_world(p_um, unit_um, cs);
    return json{{"id", id},
                {"label", label},
                {"description", description},
                {"position", {f.x(), f.y(), f.z()}},
                {"visibility", visible},
                {"positionStatus", "defined"}};
  };
  auto markup = [&](const char* type) {
    return json{{"type", type},
                {"coordinateSystem", to_string(cs)},
                {"coordinateUnits", unit},
                {"controlPoints", json::array()}};
  };

  json markups = json::array();
  json points = markup("Fiducial");
  points["name"] = set.name;
  for (const auto& l : set.landmarks) {
    if (l.kind != LandmarkKind::kPoint) continue;
    points["controlPoints"].push_back(control_point(
        std::to_string(l.id), l.label, l.description.value_or(""), l.points_um[0], l.visible));
  }
  if (!points["controlPoints"].empty() ||
      std::none_of(set.landmarks.begin(), set.landmarks.end(),
                   [](const Landmark& l) { return l.kind != LandmarkKind::kPoint; }))
    markups.push_back(std::move(points));
  for (const auto& l : set.landmarks) {
    if (l.kind == LandmarkKind::kPoint) continue;
    json m = markup(l.kind == LandmarkKind::kClosedCurve ? "ClosedCurve" : "Curve");
    m["name"] = l.label;
    if (l.description) m["description"] = *l.description;
    for (std::size_t i = 0; i < l.points_um.size(); ++i)
      m["controlPoints"].push_back(control_point(fmt::format("{}-{}", l.id, i + 1),
                                                 fmt::format("{}-{}", l.label, i + 1), "",
                                                 l.points_um[i], l.visible));
    markups.push_back(std::move(m));
  }
  json doc = {{"@schema", kSchema}, {"markups", markups}};
  return doc.dump(4) + "\n";
}

}  // namespace boodle::landmarks::io_detail
