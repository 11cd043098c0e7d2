/// Scene JSON -> Model. Schema: docs/model.md ("Scene files"). Every key is checked: unknown keys,
/// wrong types and out-of-range values are errors naming the JSON pointer and the expected form.

#include "boodle/sim/scene.hpp"

#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>
#include <numbers>
#include <optional>
#include <set>
#include <sstream>
#include <string>

#include "boodle/core/fs.hpp"
#include "boodle/sim/fields.hpp"

namespace boodle::sim {

namespace {

using json = nlohmann::json;

std::string fmt_num(double v) {
  std::ostringstream o;
  o << v;
  return o.str();
}

std::string escape_pointer(const std::string& key) {
  std::string out;
  for (char ch : key) {
    if (ch == '~')
      out += "~0";
    else if (ch == '/')
      out += "~1";
    else
      out += ch;
  }
  return out;
}

/// Most voxels of one field (2 x 8 bytes each: 4 GiB at the limit).
constexpr std::size_t kMaxFieldVoxels = std::size_t{1} << 28;

/// Largest magnitude of a vector component (positions, velocities, gravity, normals).
constexpr double kMaxCoordinate = 1e9;

/// Reads one JSON object, remembering the first error and the keys it consumed.
class Reader {
 public:
  Reader(const json& j, std::string pointer, std::string_view where, std::optional<Error>& error)
      : j_(j), ptr_(std::move(pointer)), where_(where), error_(error) {
    if (!j_.is_object()) fail(ptr_, "not an object", "a JSON object");
  }

  [[nodiscard]] std::string at(const std::string& key) const {
    return ptr_ + "/" + escape_pointer(key);
  }

  void fail(const std::string& pointer, std::string what, std::string expected) {
    if (!error_) {
      error_ = make_error(ErrorCode::kInvalidArgument,
                          std::string(where_) + "#" + (pointer.empty() ? "/" : pointer),
                          std::move(what), std::move(expected));
    }
  }

  const json* get(const std::string& key) {
    seen_.insert(key);
    if (!j_.is_object()) return nullptr;
    auto it = j_.find(key);
    return it == j_.end() ? nullptr : &*it;
  }

  bool has(const std::string& key) const { return j_.is_object() && j_.contains(key); }
  [[nodiscard]] std::string_view where() const { return where_; }
  [[nodiscard]] std::optional<Error>& error() const { return error_; }

  double number(const std::string& key, double fallback, double lo, double hi,
                bool required = false) {
    const json* v = get(key);
    const std::string range = "a number in [" + fmt_num(lo) + ", " + fmt_num(hi) + "]";
    if (!v) {
      if (required) fail(at(key), "missing", range);
      return fallback;
    }
    if (!v->is_number()) {
      fail(at(key), "is " + std::string(v->type_name()), range);
      return fallback;
    }
    const double x = v->get<double>();
    if (!(x >= lo && x <= hi)) fail(at(key), "value " + fmt_num(x) + " is out of range", range);
    return x;
  }

  long long integer(const std::string& key, long long fallback, long long lo, long long hi) {
    const json* v = get(key);
    const std::string range =
        "an integer in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]";
    if (!v) return fallback;
    if (!v->is_number_integer()) {
      fail(at(key), "is " + std::string(v->type_name()), range);
      return fallback;
    }
    const long long x = v->get<long long>();
    if (x < lo || x > hi) fail(at(key), "value " + std::to_string(x) + " is out of range", range);
    return x;
  }

  bool boolean(const std::string& key, bool fallback) {
    const json* v = get(key);
    if (!v) return fallback;
    if (!v->is_boolean()) {
      fail(at(key), "is " + std::string(v->type_name()), "true or false");
      return fallback;
    }
    return v->get<bool>();
  }

  std::string string(const std::string& key, std::string fallback, bool required = false) {
    const json* v = get(key);
    if (!v) {
      if (required) fail(at(key), "missing", "a string");
      return fallback;
    }
    if (!v->is_string()) {
      fail(at(key), "is " + std::string(v->type_name()), "a string");
      return fallback;
    }
    return v->get<std::string>();
  }

  Vec3f vec3(const std::string& key, Vec3f fallback, bool required = false) {
    const json* v = get(key);
    if (!v) {
      if (required) fail(at(key), "missing", "an array of 3 numbers");
      return fallback;
    }
    if (!v->is_array() || v->size() != 3 || !(*v)[0].is_number() || !(*v)[1].is_number() ||
        !(*v)[2].is_number()) {
      fail(at(key), "is not an array of 3 numbers", "an array of 3 numbers");
      return fallback;
    }
    for (std::size_t a = 0; a < 3; ++a) {
      // Beyond this a float overflows (or the simulation's arithmetic does).
      const double x = (*v)[a].get<double>();
      if (!(std::abs(x) <= kMaxCoordinate)) {
        fail(at(key) + "/" + std::to_string(a), "value " + fmt_num(x) + " is out of range",
             "a number in [-" + fmt_num(kMaxCoordinate) + ", " + fmt_num(kMaxCoordinate) + "]");
        return fallback;
      }
    }
    return {(*v)[0].get<float>(), (*v)[1].get<float>(), (*v)[2].get<float>()};
  }

  const json* array(const std::string& key, bool required = false) {
    const json* v = get(key);
    if (!v) {
      if (required) fail(at(key), "missing", "an array");
      return nullptr;
    }
    if (!v->is_array()) {
      fail(at(key), "is " + std::string(v->type_name()), "an array");
      return nullptr;
    }
    return v;
  }

  /// Call after reading every key: anything not read is an unknown key.
  void finish(const std::string& known) {
    if (!j_.is_object()) return;
    for (auto it = j_.begin(); it != j_.end(); ++it) {
      if (!seen_.count(it.key()))
        fail(at(it.key()), "unknown key '" + it.key() + "'", "one of: " + known);
    }
  }

 private:
  const json& j_;
  std::string ptr_;
  std::string_view where_;
  std::optional<Error>& error_;
  std::set<std::string> seen_;
};

constexpr const char* kTopKeys =
    "boodle_scene, name, description, scene_unit_um, dt_s, substeps, seed, gravity_um_per_s2, "
    "damping_per_s, max_edge_stiffness_pg_per_s2, volume_compliance, cohesion_compliance, "
    "contact_margin_um, max_cells, sort_every_steps, cell_types, cells, populate, colliders, fields, reactions";
constexpr const char* kTypeKeys =
    "name, particles, radius_um, density_pg_per_um3, cohesion_distance, cohesion_threshold, "
    "stiffness, max_clusters, stress_division, stress_level, bidirectional_division, "
    "chemical_division, division_signal_strength, emission_rate, morphogen_reactivity, "
    "morphogen_reaction, growth_rate_per_s, apoptosis_rate_per_s, min_division_interval_s, "
    "chemotaxis_accel_um_per_s2, field, shape_model, behaviours";

/// Index of the named behaviour, or nullopt.
std::optional<std::uint32_t> behaviour_index(const std::vector<Behaviour>& behaviours,
                                             std::string_view name) {
  for (std::size_t b = 0; b < behaviours.size(); ++b) {
    if (behaviours[b].name == name) return static_cast<std::uint32_t>(b);
  }
  return std::nullopt;
}

std::string names_of(const std::vector<Behaviour>& behaviours) {
  std::string out;
  for (const Behaviour& b : behaviours) out += (out.empty() ? "" : ", ") + b.name;
  return out;
}

/// Reads parameter `p` of a behaviour from key `key` (range, kind and default from its ParamSpec).
float read_param(Reader& r, const std::string& key, const ParamSpec& p,
                 const std::vector<FieldSpec>& fields, float fallback) {
  switch (p.kind) {
    case ParamKind::kBool:
      return r.boolean(key, fallback != 0) ? 1.0f : 0.0f;
    case ParamKind::kInteger:
        return static_cast<float>(r.integer(key, static_cast<long long>(fallback),
                                          static_cast<long long>(p.min),
                                          static_cast<long long>(p.max)));
    case ParamKind::kField: {
      if (!r.has(key)) return fallback;
      const std::string name = r.string(key, "");
      for (std::size_t f = 0; f < fields.size(); ++f) {
        if (fields[f].name == name) return static_cast<float>(f);
      }
      r.fail(r.at(key), "no field named '" + name + "'", "the name of an entry of /fields");
      return fallback;
    }
    case ParamKind::kReal:
      break;
  }
  return static_cast<float>(r.number(key, fallback, p.min, p.max));
}

/// Adds an instance of the named behaviour to `t` (an error when it is there already).
BehaviourInstance* add_instance(Reader& r, const std::string& pointer, CellType& t,
                                const std::vector<Behaviour>& behaviours, std::string_view name) {
  const auto b = behaviour_index(behaviours, name);
  if (!b) {
    r.fail(pointer, "no behaviour named '" + std::string(name) + "'",
           "one of: " + names_of(behaviours));
    return nullptr;
  }
  for (const BehaviourInstance& inst : t.behaviours) {
    if (inst.behaviour == *b) {
      r.fail(pointer, "behaviour '" + std::string(name) + "' is enabled twice",
             "each behaviour at most once per cell type (Table 1 keys enable built-ins)");
      return nullptr;
    }
  }
  t.behaviours.push_back(default_instance(behaviours[*b], *b));
  return &t.behaviours.back();
}

/// Table 1's switches and the extension keys enable built-in behaviours (docs/model.md).
void read_table1_behaviours(Reader& r, CellType& t, const std::vector<Behaviour>& behaviours,
                            const std::vector<FieldSpec>& fields) {
  auto spec = [&](std::string_view b, std::size_t k) -> const ParamSpec& {
    return behaviours[*behaviour_index(behaviours, b)].params[k];
  };
  const auto field = static_cast<float>(t.field);
  // Parameters are read (and range-checked) even when their switch is off.
  const float growth = read_param(r, "growth_rate_per_s", spec("growth", 0), fields, 0);
  const float apoptosis = read_param(r, "apoptosis_rate_per_s", spec("apoptosis", 0), fields, 0);
  const bool stress = r.boolean("stress_division", false);
  const float level = read_param(r, "stress_level", spec("stress_division", 0), fields, 1.3f);
  const bool bidirectional = r.boolean("bidirectional_division", false);
  const bool chemical = r.boolean("chemical_division", false);
  const float signal =
      read_param(r, "division_signal_strength", spec("chemical_division", 0), fields, 10);
  const float emission = read_param(r, "emission_rate", spec("emission", 0), fields, 0);
  const bool reactive = r.boolean("morphogen_reactivity", false);
  const std::string reaction = r.string("morphogen_reaction", "attraction");
  if (reaction != "attraction" && reaction != "repulsion") {
    r.fail(r.at("morphogen_reaction"), "'" + reaction + "'", "\"attraction\" or \"repulsion\"");
  }
  const float accel = read_param(r, "chemotaxis_accel_um_per_s2", spec("chemotaxis", 1), fields, 50);
  auto needs_field = [&](const char* key) {
    if (fields.empty()) r.fail(r.at(key), "needs a morphogen field", "an entry in /fields");
    return !fields.empty();
  };
  auto enable = [&](const char* key, std::string_view name) {
    return add_instance(r, r.at(key), t, behaviours, name);
  };
  if (growth != 0) {
    if (auto* i = enable("growth_rate_per_s", "growth")) i->params[0] = growth;
  }
  if (apoptosis > 0) {
    if (auto* i = enable("apoptosis_rate_per_s", "apoptosis")) i->params[0] = apoptosis;
  }
  if (stress) {
    if (auto* i = enable("stress_division", "stress_division")) i->params[0] = level;
  }
  if (chemical && needs_field("chemical_division")) {
    if (auto* i = enable("chemical_division", "chemical_division")) {
      i->params[0] = signal;
      i->params[1] = field;
    }
  }
  if (bidirectional) (void)enable("bidirectional_division", "bidirectional_division");
  if (reactive && needs_field("morphogen_reactivity")) {
    if (auto* i = enable("morphogen_reactivity", "chemotaxis")) {
      i->params[0] = reaction == "attraction" ? 1.0f : 0.0f;
      i->params[1] = accel;
      i->params[2] = field;
    }
  }
  if (emission > 0 && needs_field("emission_rate")) {
    if (auto* i = enable("emission_rate", "emission")) {
      i->params[0] = emission;
      i->params[1] = field;
    }
  }
}

/// One entry of a type's "behaviours" list: {"name": ..., <parameter>: value, ...}.
void read_behaviour(Reader& r, CellType& t, const std::vector<Behaviour>& behaviours,
                    const std::vector<FieldSpec>& fields) {
  const std::string name = r.string("name", "", true);
  if (name.empty()) return;
  BehaviourInstance* inst = add_instance(r, r.at("name"), t, behaviours, name);
  if (!inst) return;
  const Behaviour& b = behaviours[inst->behaviour];
  std::string known = "name";
  for (std::size_t k = 0; k < b.params.size(); ++k) {
    const ParamSpec& p = b.params[k];
    const float fallback = p.kind == ParamKind::kField ? static_cast<float>(t.field)
                                                       : p.default_value;
    if (p.kind == ParamKind::kField && !r.has(p.name) && fields.empty())
      r.fail(r.at("name"), "behaviour '" + name + "' needs a morphogen field",
             "an entry in /fields");
    inst->params[k] = read_param(r, p.name, p, fields, fallback);
    known += ", " + p.name;
  }
  r.finish(known);
}

CellType read_type(Reader& r, const std::vector<FieldSpec>& fields,
                   const std::vector<Behaviour>& behaviours) {
  CellType t;
  t.name = r.string("name", "", true);
  t.particles = static_cast<int>(r.integer("particles", 64, 1, kMaxShellParticles));
  if (t.particles > 1 && t.particles < 4)
    r.fail(r.at("particles"), "a shell needs 4 particles or more", "1 or 4..1024");
  t.radius_um = static_cast<float>(r.number("radius_um", 5, 0.01, 1e4));
  t.density_pg_per_um3 = static_cast<float>(r.number("density_pg_per_um3", 1, 1e-6, 1e6));
  // Table 1 ranges.
  t.cohesion_distance = static_cast<float>(r.number("cohesion_distance", 60, 54, 85));
  t.cohesion_threshold = static_cast<float>(r.number("cohesion_threshold", 50, 43, 58));
  t.stiffness = static_cast<float>(r.number("stiffness", 0.5, 0.01, 1.0));
  t.max_clusters = static_cast<int>(r.integer("max_clusters", 6, 0, kMaxBondsPerCell));
  t.min_division_interval_s = static_cast<float>(r.number("min_division_interval_s", 1, 0, 1e6));
  const std::string shape = r.string("shape_model", "volume");
  if (shape == "shape_matching") {
    t.shape_model = ShapeModel::kShapeMatching;
    if (t.particles < 4) r.fail(r.at("shape_model"), "needs a shell", "particles >= 4");
  } else if (shape != "volume") {
    r.fail(r.at("shape_model"), "'" + shape + "'", "\"volume\" or \"shape_matching\"");
  }
  const std::string field = r.string("field", fields.empty() ? "" : fields[0].name);
  t.field = static_cast<std::uint32_t>(fields.size());
  for (std::size_t f = 0; f < fields.size(); ++f) {
    if (fields[f].name == field) t.field = static_cast<std::uint32_t>(f);
  }
  if (!field.empty() && t.field == fields.size())
    r.fail(r.at("field"), "no field named '" + field + "'", "the name of an entry of /fields");
  read_table1_behaviours(r, t, behaviours, fields);
  if (const json* list = r.array("behaviours")) {
    for (std::size_t i = 0; i < list->size(); ++i) {
      Reader br((*list)[i], r.at("behaviours") + "/" + std::to_string(i), r.where(), r.error());
      read_behaviour(br, t, behaviours, fields);
    }
  }
  r.finish(kTypeKeys);
  return t;
}

/// Dynamic rigid-body keys of a sphere or box collider: "dynamic", "mass_pg" or
/// "density_pg_per_um3" (default 1); the mass of a dynamic body from its volume.
void read_dynamic(Reader& r, Collider& c, double volume_um3) {
  c.dynamic = r.boolean("dynamic", false);
  if (r.has("mass_pg") && r.has("density_pg_per_um3"))
    r.fail(r.at("mass_pg"), "given with density_pg_per_um3", "one of mass_pg, density_pg_per_um3");
  const double density = r.number("density_pg_per_um3", 1, 1e-9, 1e9);
  const double mass = r.number("mass_pg", density * volume_um3, 1e-9, 1e18);
  if (c.dynamic) c.mass_pg = static_cast<float>(mass);
  if (!c.dynamic && (r.has("mass_pg") || r.has("density_pg_per_um3")))
    r.fail(r.at(r.has("mass_pg") ? "mass_pg" : "density_pg_per_um3"),
           "given for a kinematic collider", "\"dynamic\": true with a mass or density");
  if (c.dynamic && !(c.mass_pg > 0))
    r.fail(r.at("mass_pg"), "the body has no mass", "a positive mass (or a non-zero volume)");
}

/// A mesh collider's triangles: a PLY file ("path", relative to base_dir) or inline
/// "vertices_um" and "triangles", then "scale" and "translate_um"; compiled into model.meshes.
void read_mesh(Reader& r, const std::string& pointer, Collider& c, Model& model,
               const SceneOptions& options) {
  const std::filesystem::path& base_dir = options.base_dir;
  std::vector<Vec3f> vertices;
  std::vector<std::array<std::uint32_t, 3>> triangles;
  const bool inline_mesh = r.has("vertices_um") || r.has("triangles");
  std::string source;  // JSON pointer of the triangles' source, for errors
  if (r.has("path")) {
    source = r.at("path");
    if (inline_mesh)
      r.fail(source, "given with vertices_um/triangles", "either path or both inline arrays");
    std::filesystem::path path = r.string("path", "");
    if (path.is_relative() && !base_dir.empty()) path = base_dir / path;
    if (!options.mesh_loader) {
      r.fail(source, "mesh files need a loader (SceneOptions::mesh_loader)",
             "inline vertices_um and triangles, or a loader such as boodle::io::read_mesh_ply");
      return;
    }
    auto mesh = options.mesh_loader(path);
    if (!mesh) {
      r.fail(source, "cannot read the mesh: " + mesh.error().message(),
             "a PLY triangle mesh (the path is relative to the scene file's folder)");
      return;
    }
    vertices = std::move(mesh->vertices_um);
    triangles = std::move(mesh->triangles);
  } else {
    const json* v = r.array("vertices_um", true);
    const json* t = r.array("triangles", true);
    if (!v || !t) return;
    source = r.at("triangles");
    for (std::size_t i = 0; i < v->size(); ++i) {
      const json& p = (*v)[i];
      if (!p.is_array() || p.size() != 3 || !p[0].is_number() || !p[1].is_number() ||
          !p[2].is_number()) {
        r.fail(r.at("vertices_um") + "/" + std::to_string(i), "is not an array of 3 numbers",
               "[x, y, z] in um");
        return;
      }
      vertices.push_back({p[0].get<float>(), p[1].get<float>(), p[2].get<float>()});
    }
    for (std::size_t i = 0; i < t->size(); ++i) {
      const json& tri = (*t)[i];
      const std::string at = source + "/" + std::to_string(i);
      if (!tri.is_array() || tri.size() != 3) {
        r.fail(at, "is not an array of 3 vertex indices", "[a, b, c] indices into vertices_um");
        return;
      }
      std::array<std::uint32_t, 3> abc{};
      for (std::size_t k = 0; k < 3; ++k) {
        const std::string range = "an integer in [0, " + std::to_string(vertices.size()) + ")";
        if (!tri[k].is_number_integer()) {
          r.fail(at + "/" + std::to_string(k), "is " + std::string(tri[k].type_name()), range);
          return;
        }
        const long long idx = tri[k].get<long long>();
        if (idx < 0 || idx >= static_cast<long long>(vertices.size())) {
          r.fail(at + "/" + std::to_string(k),
                 "vertex index " + std::to_string(idx) + " is out of range", range);
          return;
        }
        abc[k] = static_cast<std::uint32_t>(idx);
      }
      triangles.push_back(abc);
    }
  }
  const double scale = r.number("scale", 1, 1e-9, 1e9);
  const Vec3f shift = r.vec3("translate_um", {0, 0, 0});
  for (Vec3f& p : vertices) {
    for (std::size_t a = 0; a < 3; ++a)
      p[a] = static_cast<float>(p[a] * scale + static_cast<double>(shift[a]));
  }
  auto mesh = make_collision_mesh(std::move(vertices), std::move(triangles));
  if (!mesh) {
    const Error& e = mesh.error();
    // Inline meshes: the builder's location is relative to the collider ("triangles/3/1").
    if (r.has("path"))
      r.fail(source, e.where + ": " + e.what, e.expected);
    else
      r.fail(pointer + "/" + e.where, e.what, e.expected);
    return;
  }
  if (c.inside && !(mesh->enclosed_volume_um3 > 0)) {
    r.fail(r.at("inside"),
           "the mesh encloses a volume of " + fmt_num(mesh->enclosed_volume_um3) + " um^3",
           "a closed surface with outward-facing triangles (counter-clockwise seen from "
           "outside, positive enclosed volume)");
  }
  c.mesh = static_cast<std::uint32_t>(model.meshes.size());
  model.meshes.push_back(std::move(*mesh));
}

}  // namespace

Expected<Model> compile_scene(const json& scene, std::string_view where,
                              const SceneOptions& options) {
  std::optional<Error> error;
  Model m;
  if (options.behaviours) m.behaviours = options.behaviours->all();
  Reader top(scene, "", where, error);
  const long long version = top.integer("boodle_scene", 0, 1, 1);
  if (!top.has("boodle_scene") && !error)
    top.fail("/boodle_scene", "missing", "1 (the schema version)");
  (void)version;
  (void)top.string("name", "");
  (void)top.string("description", "");
  m.scene_unit_um = static_cast<float>(top.number("scene_unit_um", 0.2, 1e-6, 1e6));
  m.dt_s = top.number("dt_s", 1.0 / 60.0, 1e-6, 10);
  m.substeps = static_cast<int>(top.integer("substeps", 8, 1, 256));
  m.seed = static_cast<std::uint64_t>(top.integer("seed", 1, 0, (1LL << 62)));
  m.gravity_um_per_s2 = top.vec3("gravity_um_per_s2", {0, 0, 0});
  m.damping_per_s = static_cast<float>(top.number("damping_per_s", 2, 0, 1e6));
  m.max_edge_stiffness =
      static_cast<float>(top.number("max_edge_stiffness_pg_per_s2", 1e8, 1e-3, 1e15));
  m.volume_compliance = static_cast<float>(top.number("volume_compliance", 0, 0, 1e6));
  m.cohesion_compliance = static_cast<float>(top.number("cohesion_compliance", 1e-7, 0, 1e6));
  m.contact_margin_um = static_cast<float>(top.number("contact_margin_um", 0.5, 0, 1e3));
  m.max_cells = static_cast<std::uint32_t>(top.integer("max_cells", 20000, 1, 10000000));
  m.sort_every_steps = static_cast<std::uint32_t>(top.integer("sort_every_steps", 16, 0, 1000000));

  if (const json* fields = top.array("fields")) {
    for (std::size_t i = 0; i < fields->size(); ++i) {
      Reader r((*fields)[i], "/fields/" + std::to_string(i), where, error);
      FieldSpec f;
      f.name = r.string("name", "", true);
      f.origin_um = r.vec3("origin_um", {0, 0, 0});
      f.spacing_um = static_cast<float>(r.number("spacing_um", 5, 1e-3, 1e6));
      const json* dims = r.get("dims");
      if (dims) {
        if (!dims->is_array() || dims->size() != 3 || !(*dims)[0].is_number_integer() ||
            !(*dims)[1].is_number_integer() || !(*dims)[2].is_number_integer()) {
          r.fail(r.at("dims"), "is not 3 integers", "[nx, ny, nz], each in [1, 1024]");
        } else {
          for (std::size_t a = 0; a < 3; ++a) {
            const long long d = (*dims)[a].get<long long>();
            if (d < 1 || d > 1024)
              r.fail(r.at("dims") + "/" + std::to_string(a),
                     "value " + std::to_string(d) + " is out of range", "an integer in [1, 1024]");
            f.dims[a] = static_cast<int>(d);
          }
        }
      }
      f.diffusion_um2_per_s = static_cast<float>(r.number("diffusion_um2_per_s", 10, 0, 1e9));
      f.decay_per_s = static_cast<float>(r.number("decay_per_s", 0, 0, 1e6));
      f.production_per_s = static_cast<float>(r.number("production_per_s", 0, 0, 1e9));
      if (static_cast<double>(f.diffusion_um2_per_s) * m.dt_s /
              (static_cast<double>(f.spacing_um) * f.spacing_um) >
          kFieldCfl * kMaxFieldSubsteps) {
        r.fail(r.at("diffusion_um2_per_s"),
               "needs more than " + std::to_string(kMaxFieldSubsteps) +
                   " stable substeps per step with this dt_s and spacing_um",
               "diffusion_um2_per_s * dt_s / spacing_um^2 <= " +
                   fmt_num(kFieldCfl * kMaxFieldSubsteps));
      }
      const std::size_t voxels = static_cast<std::size_t>(f.dims[0]) *
                                 static_cast<std::size_t>(f.dims[1]) *
                                 static_cast<std::size_t>(f.dims[2]);
      if (voxels > kMaxFieldVoxels)
        r.fail(r.at("dims"), std::to_string(voxels) + " voxels",
               "at most " + std::to_string(kMaxFieldVoxels) + " voxels (nx * ny * nz)");
      r.finish(
          "name, origin_um, spacing_um, dims, diffusion_um2_per_s, decay_per_s, "
          "production_per_s");
      for (const FieldSpec& other : m.fields) {
        if (other.name == f.name)
          r.fail(r.at("name"), "duplicate field '" + f.name + "'", "a unique name");
      }
      m.fields.push_back(f);
    }
  }

  if (const json* reactions = top.array("reactions")) {
    // a + b -> product (mass action). Every field of a reaction must be on one grid.
    for (std::size_t i = 0; i < reactions->size(); ++i) {
      const std::string ptr = "/reactions/" + std::to_string(i);
      Reader r((*reactions)[i], ptr, where, error);
      auto field_index = [&](const std::string& key, bool required) -> std::uint32_t {
        const std::string name = r.string(key, "", required);
        if (!r.has(key) || !(*reactions)[i][key].is_string()) return kNoField;
        for (std::size_t f = 0; f < m.fields.size(); ++f) {
          if (m.fields[f].name == name) return static_cast<std::uint32_t>(f);
        }
        r.fail(r.at(key), "no field named '" + name + "'", "the name of an entry of /fields");
        return kNoField;
      };
      Reaction rx;
      rx.a = field_index("a", true);
      rx.b = field_index("b", true);
      rx.product = field_index("product", false);
      rx.rate_per_amount_s = static_cast<float>(r.number("rate", 0, 0, 1e12, true));
      r.finish("a, b, rate, product");
      if (rx.a == kNoField || rx.b == kNoField) continue;  // already an error
      if (rx.a == rx.b)
        r.fail(r.at("b"), "is the same field as /reactions/" + std::to_string(i) + "/a",
               "a field other than a");
      if (rx.product != kNoField && (rx.product == rx.a || rx.product == rx.b))
        r.fail(r.at("product"), "is one of the reactants", "a field other than a and b");
      const FieldSpec& ga = m.fields[rx.a];
      auto same_grid = [&](const std::string& key, std::uint32_t f) {
        const FieldSpec& g = m.fields[f];
        if (g.dims != ga.dims || g.spacing_um != ga.spacing_um || g.origin_um != ga.origin_um) {
          r.fail(r.at(key),
                 "field '" + g.name + "' is not on the grid of '" + ga.name + "' (/fields/" +
                     std::to_string(rx.a) + ")",
                 "a field with the dims, spacing_um and origin_um of /fields/" +
                     std::to_string(rx.a));
        }
      };
      same_grid("b", rx.b);
      if (rx.product != kNoField) same_grid("product", rx.product);
      m.reactions.push_back(rx);
    }
  }

  const json* types = top.array("cell_types", true);
  if (types) {
    if (types->empty()) top.fail("/cell_types", "is empty", "at least one cell type");
    for (std::size_t i = 0; i < types->size(); ++i) {
      Reader r((*types)[i], "/cell_types/" + std::to_string(i), where, error);
      CellType t = read_type(r, m.fields, m.behaviours);
      for (const CellType& other : m.types) {
        if (other.name == t.name)
          r.fail(r.at("name"), "duplicate cell type '" + t.name + "'", "a unique name");
      }
      m.types.push_back(t);
    }
  }
  auto type_index = [&](Reader& r, const std::string& key) -> std::uint32_t {
    const std::string name = r.string(key, "", true);
    for (std::size_t t = 0; t < m.types.size(); ++t) {
      if (m.types[t].name == name) return static_cast<std::uint32_t>(t);
    }
    r.fail(r.at(key), "no cell type named '" + name + "'", "the name of an entry of /cell_types");
    return 0;
  };

  if (const json* cells = top.array("cells")) {
    for (std::size_t i = 0; i < cells->size(); ++i) {
      Reader r((*cells)[i], "/cells/" + std::to_string(i), where, error);
      InitialCell c;
      c.type = type_index(r, "type");
      c.position_um = r.vec3("position_um", {0, 0, 0}, true);
      c.velocity_um_per_s = r.vec3("velocity_um_per_s", {0, 0, 0});
      c.radius_um = static_cast<float>(r.number("radius_um", 0, 0, 1e4));
      r.finish("type, position_um, velocity_um_per_s, radius_um");
      m.cells.push_back(c);
    }
  }

  if (const json* pops = top.array("populate")) {
    for (std::size_t i = 0; i < pops->size(); ++i) {
      const std::string ptr = "/populate/" + std::to_string(i);
      Reader r((*pops)[i], ptr, where, error);
      const std::uint32_t type = type_index(r, "type");
      const std::string shape = r.string("shape", "", true);
      if (shape == "sphere_surface") {
        // Cells evenly over a sphere (Fibonacci spiral): the population of Fig. 3.
        const Vec3f c = r.vec3("center_um", {0, 0, 0});
        const double radius = r.number("radius_um", 10, 0, 1e6, true);
        long long count = r.integer("count", 100, 1, 1000000);
        // Check the size before generating (the final max_cells check comes too late).
        if (m.cells.size() + static_cast<std::size_t>(count) > m.max_cells) {
          r.fail(r.at("count"),
                 "makes " + std::to_string(m.cells.size() + static_cast<std::size_t>(count)) +
                     " cells in all, above max_cells",
                 "at most max_cells (" + std::to_string(m.max_cells) + ") cells in all");
          count = 0;
        }
        const double golden = std::numbers::pi * (3.0 - std::sqrt(5.0));
        for (long long k = 0; k < count; ++k) {
          const double y = 1.0 - 2.0 * (static_cast<double>(k) + 0.5) / static_cast<double>(count);
          const double rr = std::sqrt(std::max(0.0, 1.0 - y * y));
          const double phi = golden * static_cast<double>(k);
          InitialCell cell;
          cell.type = type;
          cell.position_um = {static_cast<float>(c[0] + radius * std::cos(phi) * rr),
                              static_cast<float>(c[1] + radius * y),
                              static_cast<float>(c[2] + radius * std::sin(phi) * rr)};
          m.cells.push_back(cell);
        }
        r.finish("type, shape, center_um, radius_um, count");
      } else if (shape == "grid") {
        const Vec3f o = r.vec3("origin_um", {0, 0, 0});
        const double spacing = r.number("spacing_um", 10, 1e-3, 1e6, true);
        const json* counts = r.get("counts");
        long long n[3] = {1, 1, 1};
        if (!counts || !counts->is_array() || counts->size() != 3) {
          r.fail(r.at("counts"), counts ? "is not 3 integers" : "missing",
                 "[nx, ny, nz] integers >= 1");
        } else {
          for (std::size_t a = 0; a < 3; ++a) {
            if (!(*counts)[a].is_number_integer() || (*counts)[a].get<long long>() < 1) {
              r.fail(r.at("counts") + "/" + std::to_string(a), "is not an integer >= 1",
                     "an integer >= 1");
            } else {
              n[a] = (*counts)[a].get<long long>();
            }
          }
        }
        // The product may overflow: check the running count against what max_cells leaves.
        const long long room =
            static_cast<long long>(m.max_cells) - static_cast<long long>(m.cells.size());
        if (n[0] > room || n[1] > room || n[2] > room || n[0] * n[1] > room ||
            n[0] * n[1] * n[2] > room) {
          r.fail(r.at("counts"), "makes more cells than max_cells allows",
                 "at most max_cells (" + std::to_string(m.max_cells) + ") cells in all");
          n[0] = n[1] = n[2] = 0;
        }
        const double jitter = r.number("jitter_um", 0, 0, 1e6);
        std::uint64_t k = 0;
        for (long long z = 0; z < n[2]; ++z) {
          for (long long y = 0; y < n[1]; ++y) {
            for (long long x = 0; x < n[0]; ++x, ++k) {
              InitialCell cell;
              cell.type = type;
              // Deterministic jitter from the scene's seed: hash of the grid index.
              auto jit = [&](int a) {
                const std::uint64_t h =
                    (k * 3 + static_cast<std::uint64_t>(a) + 1) * 0x9e3779b97f4a7c15ULL;
                return jitter * ((static_cast<double>((h ^ (h >> 29)) >> 11) * 0x1.0p-53) * 2 - 1);
              };
              cell.position_um = {static_cast<float>(o[0] + spacing * x + jit(0)),
                                  static_cast<float>(o[1] + spacing * y + jit(1)),
                                  static_cast<float>(o[2] + spacing * z + jit(2))};
              m.cells.push_back(cell);
            }
          }
        }
        r.finish("type, shape, origin_um, spacing_um, counts, jitter_um");
      } else {
        r.fail(r.at("shape"), "'" + shape + "'", "\"sphere_surface\" or \"grid\"");
      }
    }
  }

  if (const json* cols = top.array("colliders")) {
    for (std::size_t i = 0; i < cols->size(); ++i) {
      Reader r((*cols)[i], "/colliders/" + std::to_string(i), where, error);
      Collider c;
      const std::string kind = r.string("type", "", true);
      if (kind == "sphere") {
        c.kind = ColliderKind::kSphere;
        c.center_um = r.vec3("center_um", {0, 0, 0});
        c.radius_um = static_cast<float>(r.number("radius_um", 10, 0, 1e6, true));
        c.volume_rate_um3_per_s =
            static_cast<float>(r.number("volume_rate_um3_per_s", 0, -1e12, 1e12));
        c.velocity_um_per_s = r.vec3("velocity_um_per_s", {0, 0, 0});
        c.inside = r.boolean("inside", false);
        read_dynamic(r, c, 4.0 / 3.0 * std::numbers::pi * std::pow(double{c.radius_um}, 3));
        if (c.dynamic && c.volume_rate_um3_per_s != 0)
          r.fail(r.at("volume_rate_um3_per_s"), "is set on a dynamic sphere",
                 "0 (only kinematic spheres grow)");
        r.finish("type, center_um, radius_um, volume_rate_um3_per_s, velocity_um_per_s, inside, "
                 "dynamic, mass_pg, density_pg_per_um3");
      } else if (kind == "plane") {
        c.kind = ColliderKind::kPlane;
        Vec3f n = r.vec3("normal", {0, 0, 1}, true);
        const float len = std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
        if (len < 1e-6f)
          r.fail(r.at("normal"), "is zero", "a non-zero vector");
        else
          n = {n[0] / len, n[1] / len, n[2] / len};
        c.normal = n;
        c.offset_um = static_cast<float>(r.number("offset_um", 0, -1e9, 1e9));
        r.finish("type, normal, offset_um");
      } else if (kind == "box") {
        c.kind = ColliderKind::kBox;
        c.min_um = r.vec3("min_um", {0, 0, 0}, true);
        c.max_um = r.vec3("max_um", {0, 0, 0}, true);
        for (std::size_t a = 0; a < 3; ++a) {
          if (!(c.min_um[a] < c.max_um[a]))
            r.fail(r.at("max_um"), "is not above min_um on every axis", "max_um > min_um");
        }
        c.inside = r.boolean("inside", false);
        c.velocity_um_per_s = r.vec3("velocity_um_per_s", {0, 0, 0});
        read_dynamic(r, c,
                     double{c.max_um[0] - c.min_um[0]} * double{c.max_um[1] - c.min_um[1]} *
                         double{c.max_um[2] - c.min_um[2]});
        r.finish("type, min_um, max_um, inside, velocity_um_per_s, dynamic, mass_pg, "
                 "density_pg_per_um3");
      } else if (kind == "mesh") {
        c.kind = ColliderKind::kMesh;
        c.inside = r.boolean("inside", false);
        c.velocity_um_per_s = r.vec3("velocity_um_per_s", {0, 0, 0});
        c.band_um = static_cast<float>(r.number("band_um", 1, 0, 1e4));
        read_mesh(r, "/colliders/" + std::to_string(i), c, m, options);
        r.finish("type, path, vertices_um, triangles, scale, translate_um, inside, "
                 "velocity_um_per_s, band_um");
      } else {
        r.fail(r.at("type"), "'" + kind + "'", "\"sphere\", \"plane\", \"box\" or \"mesh\"");
      }
      m.colliders.push_back(c);
    }
    if (m.colliders.size() > 16)
      top.fail("/colliders", "has more than 16 entries", "at most 16 colliders");
  }
  top.finish(kTopKeys);
  if (error) return *error;
  {
    // Particle and cell indices are 32-bit, and make_world reserves max_cells of the largest.
    std::uint64_t max_n = 1;
    for (const CellType& t : m.types) max_n = std::max<std::uint64_t>(max_n, t.particles);
    if (max_n * m.max_cells > 0xffffffffULL) {
      return make_error(ErrorCode::kInvalidArgument, std::string(where) + "#/max_cells",
                        std::to_string(m.max_cells) + " cells of " + std::to_string(max_n) +
                            " particles exceed 32-bit particle indices",
                        "max_cells * the largest cell type's particles <= 4294967295");
    }
  }
  if (m.cells.size() > m.max_cells) {
    return make_error(ErrorCode::kInvalidArgument, std::string(where) + "#/max_cells",
                      "the scene has " + std::to_string(m.cells.size()) + " cells, above max_cells",
                      "max_cells >= the initial cell count");
  }
  if (auto c = compile_model(m); !c) {
    Error e = c.error();
    e.where = std::string(where) + ": " + e.where;
    return e;
  }
  return m;
}

Expected<Model> parse_scene(std::string_view text, std::string_view where,
                            const SceneOptions& options) {
  json j;
  try {
    j = json::parse(text.begin(), text.end());
  } catch (const json::parse_error& e) {
    return make_error(ErrorCode::kFormat, std::string(where) + ":byte " + std::to_string(e.byte),
                      "invalid JSON: " + std::string(e.what()), "a JSON scene document");
  } catch (const json::exception& e) {
    // e.g. out_of_range 406: a number literal beyond double ("1e999").
    return make_error(ErrorCode::kFormat, std::string(where),
                      "invalid JSON: " + std::string(e.what()), "a JSON scene document");
  }
  return compile_scene(j, where, options);
}

Expected<Model> load_scene(const std::filesystem::path& path, const SceneOptions& options) {
  auto text = read_file(path);
  if (!text) return text.error();
  SceneOptions with_base = options;
  if (with_base.base_dir.empty()) with_base.base_dir = path.parent_path();
  return parse_scene(*text, path.string(), with_base);
}

}  // namespace boodle::sim
