#include <algorithm>
#include <array>
#include <initializer_list>
#include <nlohmann/json.hpp>
#include <string>

#include "boodle/core/fs.hpp"
#include "boodle/core/units.hpp"
#include "boodle/phantom/phantom.hpp"

namespace boodle::phantom {
namespace {

using Json = nlohmann::ordered_json;

constexpr int kManifestVersion = 1;
constexpr const char* kMarkupsSchema =
    "https://raw.githubusercontent.com/slicer/slicer/master/Modules/Loadable/Markups/Resources/"
    "Schema/markups-schema-v1.0.3.json#";

struct FormatName {
  volume::Format format;
  const char* name;
};
constexpr std::array<FormatName, 5> kFormatNames{{{volume::Format::kDicom, "dicom"},
                                                  {volume::Format::kNrrd, "nrrd"},
                                                  {volume::Format::kNifti, "nifti"},
                                                  {volume::Format::kMeta, "meta"},
                                                  {volume::Format::kTiff, "tiff"}}};

const char* format_name(volume::Format f) {
  for (const auto& e : kFormatNames) {
    if (e.format == f) return e.name;
  }
  return "auto";
}

Json vec3(const Eigen::Vector3d& v) { return Json::array({v.x(), v.y(), v.z()}); }

Json landmarks_json(const std::vector<Landmark>& landmarks) {
  Json out = Json::array();
  for (const auto& l : landmarks)
    out.push_back({{"name", l.name}, {"position_um", vec3(l.position_um)}});
  return out;
}

// ---- reading ----

/// Reads phantom.json with errors that name the file and the JSON pointer.
class Reader {
 public:
  explicit Reader(std::string file) : file_(std::move(file)) {}

  [[nodiscard]] Error error(const std::string& pointer, const std::string& what,
                            const std::string& expected) const {
    return make_error(ErrorCode::kFormat, file_ + ":" + (pointer.empty() ? "/" : pointer), what,
                      expected);
  }

  /// Checks that `object` is an object with exactly the keys `allowed` (all required).
  [[nodiscard]] Expected<void> keys(const Json& object, const std::string& pointer,
                                    std::initializer_list<const char*> allowed) const {
    if (!object.is_object()) return error(pointer, "not an object", "a JSON object");
    for (auto it = object.begin(); it != object.end(); ++it) {
      const std::string& key = it.key();
      const bool known =
          std::any_of(allowed.begin(), allowed.end(), [&](const char* a) { return key == a; });
      if (!known) return error(pointer + "/" + key, "unknown key", "one of the manifest's keys");
    }
    for (const char* key : allowed) {
      if (!object.contains(key)) return error(pointer + "/" + key, "missing key", "present");
    }
    return ok();
  }

  [[nodiscard]] Expected<double> number(const Json& object, const std::string& pointer,
                                        const char* key) const {
    const auto& v = object.at(key);
    if (!v.is_number()) return error(pointer + "/" + key, "not a number", "a number");
    return v.get<double>();
  }

  [[nodiscard]] Expected<std::string> string(const Json& object, const std::string& pointer,
                                             const char* key) const {
    const auto& v = object.at(key);
    if (!v.is_string()) return error(pointer + "/" + key, "not a string", "a string");
    return v.get<std::string>();
  }

  /// Reads each (key, destination) pair of `object` as a number.
  [[nodiscard]] Expected<void> numbers(
      const Json& object, const std::string& pointer,
      std::initializer_list<std::pair<const char*, double*>> fields) const {
    for (auto [key, dst] : fields) {
      auto v = number(object, pointer, key);
      if (!v) return v.error();
      *dst = *v;
    }
    return ok();
  }

  /// Reads each (key, destination) pair of `object` as a string.
  [[nodiscard]] Expected<void> strings(
      const Json& object, const std::string& pointer,
      std::initializer_list<std::pair<const char*, std::string*>> fields) const {
    for (auto [key, dst] : fields) {
      auto v = string(object, pointer, key);
      if (!v) return v.error();
      *dst = *v;
    }
    return ok();
  }

  [[nodiscard]] Expected<Eigen::Vector3d> point(const Json& v, const std::string& pointer) const {
    if (!v.is_array() || v.size() != 3 || !v[0].is_number() || !v[1].is_number() ||
        !v[2].is_number()) {
      return error(pointer, "not a 3-vector", "[x, y, z] numbers");
    }
    return Eigen::Vector3d(v[0].get<double>(), v[1].get<double>(), v[2].get<double>());
  }

  [[nodiscard]] Expected<std::vector<Landmark>> landmarks(const Json& v,
                                                          const std::string& pointer) const {
    if (!v.is_array()) return error(pointer, "not an array", "an array of landmarks");
    std::vector<Landmark> out;
    for (std::size_t i = 0; i < v.size(); ++i) {
      const std::string p = pointer + "/" + std::to_string(i);
      if (auto k = keys(v[i], p, {"name", "position_um"}); !k) return k.error();
      auto name = string(v[i], p, "name");
      if (!name) return name.error();
      auto pos = point(v[i]["position_um"], p + "/position_um");
      if (!pos) return pos.error();
      out.push_back({*name, *pos});
    }
    return out;
  }

 private:
  std::string file_;
};

}  // namespace

std::string landmarks_to_markups_json(const std::vector<Landmark>& landmarks) {
  Json points = Json::array();
  int id = 0;
  for (const auto& l : landmarks) {
    const Eigen::Vector3d mm = l.position_um / kUmPerMm;
    points.push_back({
        {"id", std::to_string(++id)},
        {"label", l.name},
        {"description", ""},
        {"associatedNodeID", ""},
        {"position", vec3(mm)},
        // Slicer's identity orientation for an LPS file.
        {"orientation", Json::array({-1.0, -0.0, -0.0, -0.0, -1.0, -0.0, 0.0, 0.0, 1.0})},
        {"selected", true},
        {"locked", false},
        {"visibility", true},
        {"positionStatus", "defined"},
    });
  }
  Json markup = {
      {"type", "Fiducial"},
      {"coordinateSystem", "LPS"},
      {"coordinateUnits", "mm"},
      {"locked", false},
      {"fixedNumberOfControlPoints", false},
      {"labelFormat", "%N-%d"},
      {"lastUsedControlPointNumber", id},
      {"controlPoints", points},
      {"measurements", Json::array()},
  };
  const Json doc = {{"@schema", kMarkupsSchema}, {"markups", Json::array({markup})}};
  return doc.dump(4) + "\n";
}

StageRecord make_record(const PhantomOptions& options, const PhantomStage& stage) {
  StageRecord r;
  r.index = stage.index;
  r.time_h = stage.time_h;
  r.format = stage_format(options, stage.index);
  r.path = stage_file_name(r.format, stage.index);
  r.landmarks_path = "stage" + std::to_string(stage.index) + ".mrk.json";
  r.geometry = stage.volume.geometry;
  r.tissue_volume_um3 = stage.tissue_volume_um3;
  r.epithelium_volume_um3 = stage.epithelium_volume_um3;
  r.mesenchyme_volume_um3 = stage.mesenchyme_volume_um3;
  r.expected_cells = stage.expected_cells;
  r.shape_scale = stage.shape_scale;
  r.landmarks = stage.landmarks;
  r.speckles_um = stage.speckles_um;
  r.blob_centre_um = stage.blob_centre_um;
  r.blob_radius_um = stage.blob_radius_um;
  return r;
}

std::string manifest_to_json(const PhantomManifest& m) {
  Json stages = Json::array();
  for (const auto& s : m.stages) {
    Json speckles = Json::array();
    for (const auto& p : s.speckles_um) speckles.push_back(vec3(p));
    Json direction = Json::array();
    for (int c = 0; c < 3; ++c) direction.push_back(vec3(s.geometry.direction.col(c)));
    stages.push_back({
        {"index", s.index},
        {"time_h", s.time_h},
        {"format", format_name(s.format)},
        {"path", s.path},
        {"landmarks_path", s.landmarks_path},
        {"size", Json::array({s.geometry.size[0], s.geometry.size[1], s.geometry.size[2]})},
        {"spacing_um", vec3(s.geometry.spacing_um)},
        {"origin_um", vec3(s.geometry.origin_um)},
        {"direction", direction},
        {"tissue_volume_um3", s.tissue_volume_um3},
        {"class_volumes_um3",
         {{"epithelium", s.epithelium_volume_um3}, {"mesenchyme", s.mesenchyme_volume_um3}}},
        {"expected_cells", s.expected_cells},
        {"shape_scale", s.shape_scale},
        {"landmarks", landmarks_json(s.landmarks)},
        {"speckles_um", speckles},
        {"blob", {{"centre_um", vec3(s.blob_centre_um)}, {"radius_um", s.blob_radius_um}}},
    });
  }
  const Json doc = {
      {"boodle_phantom", kManifestVersion},
      {"seed", m.seed},
      {"size", m.size},
      {"spacing_um", m.spacing_um},
      {"pixel_type", "uint16"},
      {"labels", {{"0", "medium"}, {"1", "epithelium"}, {"2", "mesenchyme"}}},
      {"grey_levels",
       {{"medium", m.grey.medium},
        {"epithelium", m.grey.epithelium},
        {"mesenchyme", m.grey.mesenchyme},
        {"speckle", m.grey.speckle},
        {"blob", m.grey.blob}}},
      {"noise_sigma", m.grey.noise_sigma},
      {"cell_radius_um", m.cell_radius_um},
      {"epithelium_thickness_um", m.epithelium_thickness_um},
      {"stages", stages},
  };
  return doc.dump(2) + "\n";
}

namespace {

/// The manifest's top level, up to its stages: seed, grid, grey levels and tissue sizes.
Expected<void> read_header(const Reader& rd, const Json& doc, PhantomManifest& m) {
  if (auto k = rd.keys(
          doc, "",
          {"boodle_phantom", "seed", "size", "spacing_um", "pixel_type", "labels", "grey_levels",
           "noise_sigma", "cell_radius_um", "epithelium_thickness_um", "stages"});
      !k) {
    return k.error();
  }
  if (!doc["boodle_phantom"].is_number_integer() || doc["boodle_phantom"] != kManifestVersion) {
    return rd.error("/boodle_phantom", "unsupported manifest version",
                    "version " + std::to_string(kManifestVersion));
  }
  if (!doc["seed"].is_number_unsigned())
    return rd.error("/seed", "not a seed", "an unsigned integer");
  m.seed = doc["seed"].get<std::uint64_t>();
  if (!doc["size"].is_number_integer()) return rd.error("/size", "not an integer", "voxels");
  m.size = doc["size"].get<int>();
  if (auto r = rd.numbers(doc, "", {{"spacing_um", &m.spacing_um}}); !r) return r;
  const auto& g = doc["grey_levels"];
  if (auto k =
          rd.keys(g, "/grey_levels", {"medium", "epithelium", "mesenchyme", "speckle", "blob"});
      !k) {
    return k.error();
  }
  if (auto r = rd.numbers(g, "/grey_levels",
                          {{"medium", &m.grey.medium},
                           {"epithelium", &m.grey.epithelium},
                           {"mesenchyme", &m.grey.mesenchyme},
                           {"speckle", &m.grey.speckle},
                           {"blob", &m.grey.blob}});
      !r) {
    return r;
  }
  return rd.numbers(doc, "",
                    {{"noise_sigma", &m.grey.noise_sigma},
                     {"cell_radius_um", &m.cell_radius_um},
                     {"epithelium_thickness_um", &m.epithelium_thickness_um}});
}

/// A stage's grid: size, spacing, origin and direction columns.
Expected<void> read_stage_geometry(const Reader& rd, const Json& s, const std::string& p,
                                   volume::Geometry& geometry) {
  const auto& size = s["size"];
  if (!size.is_array() || size.size() != 3) {
    return rd.error(p + "/size", "not a grid size", "[ni, nj, nk]");
  }
  for (std::size_t a = 0; a < 3; ++a) {
    if (!size[a].is_number_integer()) return rd.error(p + "/size", "not a grid size", "integers");
    geometry.size[a] = size[a].get<std::int64_t>();
  }
  auto sp = rd.point(s["spacing_um"], p + "/spacing_um");
  if (!sp) return sp.error();
  geometry.spacing_um = *sp;
  auto origin = rd.point(s["origin_um"], p + "/origin_um");
  if (!origin) return origin.error();
  geometry.origin_um = *origin;
  const auto& dir = s["direction"];
  if (!dir.is_array() || dir.size() != 3) {
    return rd.error(p + "/direction", "not a direction matrix", "three column 3-vectors");
  }
  for (std::size_t c = 0; c < 3; ++c) {
    auto col = rd.point(dir[c], p + "/direction/" + std::to_string(c));
    if (!col) return col.error();
    geometry.direction.col(static_cast<Eigen::Index>(c)) = *col;
  }
  return ok();
}

/// What a stage holds besides its grid: landmarks, speckles and the debris blob.
Expected<void> read_stage_truth(const Reader& rd, const Json& s, const std::string& p,
                                StageRecord& r) {
  auto lm = rd.landmarks(s["landmarks"], p + "/landmarks");
  if (!lm) return lm.error();
  r.landmarks = std::move(*lm);
  const auto& speckles = s["speckles_um"];
  if (!speckles.is_array()) return rd.error(p + "/speckles_um", "not an array", "3-vectors");
  for (std::size_t j = 0; j < speckles.size(); ++j) {
    auto pt = rd.point(speckles[j], p + "/speckles_um/" + std::to_string(j));
    if (!pt) return pt.error();
    r.speckles_um.push_back(*pt);
  }
  const auto& blob = s["blob"];
  if (auto k = rd.keys(blob, p + "/blob", {"centre_um", "radius_um"}); !k) return k.error();
  auto centre = rd.point(blob["centre_um"], p + "/blob/centre_um");
  if (!centre) return centre.error();
  r.blob_centre_um = *centre;
  return rd.numbers(blob, p + "/blob", {{"radius_um", &r.blob_radius_um}});
}

Expected<StageRecord> read_stage(const Reader& rd, const Json& s, const std::string& p) {
  if (auto k = rd.keys(s, p,
                       {"index", "time_h", "format", "path", "landmarks_path", "size", "spacing_um",
                        "origin_um", "direction", "tissue_volume_um3", "class_volumes_um3",
                        "expected_cells", "shape_scale", "landmarks", "speckles_um", "blob"});
      !k) {
    return k.error();
  }
  StageRecord r;
  if (!s["index"].is_number_integer()) return rd.error(p + "/index", "not an integer", "0, 1, ...");
  r.index = s["index"].get<int>();
  if (!s["expected_cells"].is_number_integer()) {
    return rd.error(p + "/expected_cells", "not an integer", "a cell count");
  }
  r.expected_cells = s["expected_cells"].get<int>();
  auto fmt = rd.string(s, p, "format");
  if (!fmt) return fmt.error();
  const auto found = std::find_if(kFormatNames.begin(), kFormatNames.end(),
                                  [&](const FormatName& f) { return *fmt == f.name; });
  if (found == kFormatNames.end()) {
    return rd.error(p + "/format", "unknown format '" + *fmt + "'",
                    "dicom, nrrd, nifti, meta or tiff");
  }
  r.format = found->format;
  if (auto v = rd.strings(s, p, {{"path", &r.path}, {"landmarks_path", &r.landmarks_path}}); !v)
    return v.error();
  if (auto v = rd.numbers(s, p,
                          {{"time_h", &r.time_h},
                           {"tissue_volume_um3", &r.tissue_volume_um3},
                           {"shape_scale", &r.shape_scale}});
      !v)
    return v.error();
  const auto& cv = s["class_volumes_um3"];
  if (auto k = rd.keys(cv, p + "/class_volumes_um3", {"epithelium", "mesenchyme"}); !k) {
    return k.error();
  }
  if (auto v = rd.numbers(
          cv, p + "/class_volumes_um3",
          {{"epithelium", &r.epithelium_volume_um3}, {"mesenchyme", &r.mesenchyme_volume_um3}});
      !v)
    return v.error();
  if (auto g = read_stage_geometry(rd, s, p, r.geometry); !g) return g.error();
  if (auto t = read_stage_truth(rd, s, p, r); !t) return t.error();
  return r;
}

}  // namespace

Expected<PhantomManifest> read_manifest(const std::filesystem::path& path) {
  std::filesystem::path file = path;
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) file = path / "phantom.json";
  auto text = read_file(file);
  if (!text) return text.error();
  const Reader rd(file.string());
  Json doc;
  try {
    doc = Json::parse(*text);
  } catch (const Json::parse_error& e) {
    return make_error(ErrorCode::kFormat, file.string(), std::string("invalid JSON: ") + e.what(),
                      "the phantom.json that 'boodle phantom' writes");
  }
  PhantomManifest m;
  m.root = file.parent_path();
  if (auto h = read_header(rd, doc, m); !h) return h.error();
  const auto& stages = doc["stages"];
  if (!stages.is_array()) return rd.error("/stages", "not an array", "an array of stages");
  for (std::size_t i = 0; i < stages.size(); ++i) {
    auto r = read_stage(rd, stages[i], "/stages/" + std::to_string(i));
    if (!r) return r.error();
    m.stages.push_back(std::move(*r));
  }
  return m;
}

}  // namespace boodle::phantom
