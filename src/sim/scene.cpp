/// Scene JSON -> SceneSpec (read_scene_spec), then compile (spec_compile.cpp) -> Model. Schema:
/// docs/model.md ("Scene files"). The reader checks the JSON's shape: types, unknown keys and
/// missing required keys, each error naming the JSON pointer and the expected form. Every value
/// check (ranges, names that resolve, limits) is compile's, so a spec built in code gets them too.

#include "boodle/sim/scene.hpp"

#include <nlohmann/json.hpp>
#include <optional>
#include <set>
#include <string>

#include "boodle/core/fs.hpp"
#include "boodle/core/json_reader.hpp"
#include "graph_read.hpp"
#include "spec_check.hpp"

namespace boodle::sim {

namespace {

using json = nlohmann::json;
using detail::escape_pointer;

using Reader = JsonReader;

constexpr const char* kTopKeys =
    "boodle_scene, name, description, scene_unit_um, dt_s, substeps, seed, gravity_um_per_s2, "
    "damping_per_s, max_edge_stiffness_pg_per_s2, volume_compliance, cohesion_compliance, "
    "contact_margin_um, max_depenetration_um_per_s, max_cells, sort_every_steps, cell_types, cells, populate, colliders, "
    "fields, reactions";
constexpr const char* kTypeKeys =
    "name, particles, radius_um, density_pg_per_um3, cohesion_distance, cohesion_threshold, "
    "stiffness, max_clusters, stress_division, stress_level, bidirectional_division, "
    "chemical_division, division_signal_strength, emission_rate, morphogen_reactivity, "
    "morphogen_reaction, growth_rate_per_s, apoptosis_rate_per_s, min_division_interval_s, "
    "chemotaxis_accel_um_per_s2, field, shape_model, behaviours, graph, graph_mode";

/// One entry of a type's "behaviours" list: {"name": ..., <parameter>: value, ...}. The
/// behaviour's ParamSpec table gives each parameter's JSON type; an unknown behaviour is left to
/// compile, which names it.
BehaviourSpec read_behaviour(Reader& r, const BehaviourRegistry& registry) {
  BehaviourSpec spec;
  r.string("name", spec.name, true);
  const Behaviour* b = registry.find(spec.name);
  if (!b) return spec;
  std::string known = "name";
  for (const ParamSpec& p : b->params) {
    known += ", " + p.name;
    if (!r.has(p.name)) continue;
    ParamSetting s{p.name, 0, ""};
    bool on = false;
    std::int64_t n = 0;
    switch (p.kind) {
      case ParamKind::kBool:
        r.boolean(p.name, on);
        s.value = on ? 1 : 0;
        break;
      case ParamKind::kInteger:
        r.integer(p.name, n);
        s.value = static_cast<double>(n);
        break;
      case ParamKind::kField:
        r.string(p.name, s.field);
        break;
      case ParamKind::kReal:
        r.number(p.name, s.value);
        break;
    }
    spec.params.push_back(std::move(s));
  }
  r.finish(known);
  return spec;
}

/// Table 1 and the physical parameters of one cell type.
void read_type_values(Reader& r, CellTypeSpec& t) {
  r.integer("particles", t.particles);
  r.number("radius_um", t.radius_um);
  r.number("density_pg_per_um3", t.density_pg_per_um3);
  r.number("cohesion_distance", t.cohesion_distance);
  r.number("cohesion_threshold", t.cohesion_threshold);
  r.number("stiffness", t.stiffness);
  r.integer("max_clusters", t.max_clusters);
  r.boolean("stress_division", t.stress_division);
  r.number("stress_level", t.stress_level);
  r.boolean("bidirectional_division", t.bidirectional_division);
  r.boolean("chemical_division", t.chemical_division);
  r.number("division_signal_strength", t.division_signal_strength);
  r.number("emission_rate", t.emission_rate);
  r.boolean("morphogen_reactivity", t.morphogen_reactivity);
  if (auto k = r.choice("morphogen_reaction", {"attraction", "repulsion"},
                        "\"attraction\" or \"repulsion\""))
    t.morphogen_reaction = static_cast<MorphogenReaction>(*k);
  r.number("growth_rate_per_s", t.growth_rate_per_s);
  r.number("apoptosis_rate_per_s", t.apoptosis_rate_per_s);
  r.number("min_division_interval_s", t.min_division_interval_s);
  r.number("chemotaxis_accel_um_per_s2", t.chemotaxis_accel_um_per_s2);
  r.string("field", t.field);
  if (auto k =
          r.choice("shape_model", {"volume", "shape_matching"}, "\"volume\" or \"shape_matching\""))
    t.shape_model = *k == 0 ? ShapeModel::kVolume : ShapeModel::kShapeMatching;
}

CellTypeSpec read_type(Reader& r, const BehaviourRegistry& registry) {
  CellTypeSpec t;
  r.string("name", t.name, true);
  read_type_values(r, t);
  r.each("behaviours", false,
         [&](Reader& br) { t.behaviours.push_back(read_behaviour(br, registry)); });
  if (const json* g = r.get("graph")) {
    if (g->is_string()) {
      t.graph = GraphSpec{};
      t.graph->path = g->get<std::string>();
    } else if (g->is_object()) {
      Reader gr = r.child(*g, r.at("graph"));
      t.graph = detail::read_graph_object(gr);
    } else {
      r.fail(r.at("graph"), "is " + std::string(g->type_name()),
             "a graph file's path (\"graphs/NAME.json\") or an inline graph object");
    }
  }
  if (auto k = r.choice("graph_mode", {"add", "replace"}, "\"add\" or \"replace\""))
    t.graph_mode = *k == 0 ? GraphMode::kAdd : GraphMode::kReplace;
  r.finish(kTypeKeys);
  return t;
}

FieldSpec read_field(Reader& r) {
  FieldSpec f;
  r.string("name", f.name, true);
  Vec3d origin{0, 0, 0};
  r.vec3("origin_um", origin);
  f.origin_um = {detail::to_float(origin[0]), detail::to_float(origin[1]),
                 detail::to_float(origin[2])};
  r.number("spacing_um", f.spacing_um);
  if (const json* dims = r.get("dims")) {
    if (!dims->is_array() || dims->size() != 3 || !(*dims)[0].is_number_integer() ||
        !(*dims)[1].is_number_integer() || !(*dims)[2].is_number_integer()) {
      r.fail(r.at("dims"), "is not 3 integers", "[nx, ny, nz], each in [1, 1024]");
    } else {
      // The spec holds ints: values past kMaxFieldDim are refused here, before narrowing (the
      // same check and message as compile's).
      for (std::size_t a = 0; a < 3; ++a) {
        const long long d = (*dims)[a].get<long long>();
        if (d < 1 || d > detail::kMaxFieldDim)
          r.fail(r.at("dims") + "/" + std::to_string(a),
                 "value " + std::to_string(d) + " is out of range", "an integer in [1, 1024]");
        else
          f.dims[a] = static_cast<int>(d);
      }
    }
  }
  r.number("diffusion_um2_per_s", f.diffusion_um2_per_s);
  r.number("decay_per_s", f.decay_per_s);
  r.number("production_per_s", f.production_per_s);
  r.finish("name, origin_um, spacing_um, dims, diffusion_um2_per_s, decay_per_s, production_per_s");
  return f;
}

ReactionSpec read_reaction(Reader& r) {
  ReactionSpec rx;
  r.string("a", rx.a, true);
  r.string("b", rx.b, true);
  r.string("product", rx.product);
  r.number("rate", rx.rate, true);
  r.finish("a, b, rate, product");
  return rx;
}

CellSpec read_cell(Reader& r) {
  CellSpec c;
  r.string("type", c.type, true);
  r.vec3("position_um", c.position_um, true);
  r.vec3("velocity_um_per_s", c.velocity_um_per_s);
  r.number("radius_um", c.radius_um);
  r.finish("type, position_um, velocity_um_per_s, radius_um");
  return c;
}

PopulateSpec read_populate(Reader& r) {
  PopulateSpec p;
  r.string("type", p.type, true);
  const auto shape =
      r.choice("shape", {"sphere_surface", "grid"}, "\"sphere_surface\" or \"grid\"", true);
  if (!shape) return p;
  p.shape = static_cast<PopulateShape>(*shape);
  if (p.shape == PopulateShape::kSphereSurface) {
    r.vec3("center_um", p.center_um);
    r.number("radius_um", p.radius_um, true);
    r.integer("count", p.count);
    r.finish("type, shape, center_um, radius_um, count");
    return p;
  }
  r.vec3("origin_um", p.origin_um);
  r.number("spacing_um", p.spacing_um, true);
  const json* counts = r.get("counts");
  if (!counts || !counts->is_array() || counts->size() != 3) {
    r.fail(r.at("counts"), counts ? "is not 3 integers" : "missing", "[nx, ny, nz] integers >= 1");
  } else {
    for (std::size_t a = 0; a < 3; ++a) {
      if (!(*counts)[a].is_number_integer())
        r.fail(r.at("counts") + "/" + std::to_string(a), "is not an integer >= 1",
               "an integer >= 1");
      else
        p.counts[a] = (*counts)[a].get<long long>();
    }
  }
  r.number("jitter_um", p.jitter_um);
  r.finish("type, shape, origin_um, spacing_um, counts, jitter_um");
  return p;
}

/// A mesh collider's inline "vertices_um" and "triangles" (indices into vertices_um).
void read_inline_mesh(Reader& r, MeshFile& mesh) {
  const json* v = r.array("vertices_um", true);
  const json* t = r.array("triangles", true);
  if (!v || !t) return;
  for (std::size_t i = 0; i < v->size(); ++i) {
    const json& p = (*v)[i];
    if (!p.is_array() || p.size() != 3 || !p[0].is_number() || !p[1].is_number() ||
        !p[2].is_number())
      return r.fail(r.at("vertices_um") + "/" + std::to_string(i), "is not an array of 3 numbers",
                    "[x, y, z] in um");
    mesh.vertices_um.push_back({detail::to_float(p[0].get<double>()),
                                detail::to_float(p[1].get<double>()),
                                detail::to_float(p[2].get<double>())});
  }
  for (std::size_t i = 0; i < t->size(); ++i) {
    const json& tri = (*t)[i];
    const std::string at = r.at("triangles") + "/" + std::to_string(i);
    if (!tri.is_array() || tri.size() != 3)
      return r.fail(at, "is not an array of 3 vertex indices",
                    "[a, b, c] indices into vertices_um");
    std::array<std::uint32_t, 3> abc{};
    for (std::size_t k = 0; k < 3; ++k) {
      // Checked here as the spec holds 32-bit indices (make_collision_mesh checks them again).
      const std::string range =
          "an integer in [0, " + std::to_string(mesh.vertices_um.size()) + ")";
      if (!tri[k].is_number_integer())
        return r.fail(at + "/" + std::to_string(k), "is " + std::string(tri[k].type_name()), range);
      const long long idx = tri[k].get<long long>();
      if (idx < 0 || idx >= static_cast<long long>(mesh.vertices_um.size()))
        return r.fail(at + "/" + std::to_string(k),
                      "vertex index " + std::to_string(idx) + " is out of range", range);
      abc[k] = static_cast<std::uint32_t>(idx);
    }
    mesh.triangles.push_back(abc);
  }
}

/// A mesh collider's triangles: a file ("path") or inline arrays, then "scale", "translate_um".
void read_mesh(Reader& r, ColliderSpec& c) {
  r.boolean("inside", c.inside);
  r.vec3("velocity_um_per_s", c.velocity_um_per_s);
  r.number("band_um", c.band_um);
  if (r.has("path")) {
    if (r.has("vertices_um") || r.has("triangles"))
      r.fail(r.at("path"), "given with vertices_um/triangles", "either path or both inline arrays");
    r.string("path", c.path);
  } else {
    read_inline_mesh(r, c.mesh);
  }
  r.number("scale", c.scale);
  r.vec3("translate_um", c.translate_um);
  r.finish(
      "type, path, vertices_um, triangles, scale, translate_um, inside, velocity_um_per_s, "
      "band_um");
}

/// A sphere or box collider's rigid-body keys.
void read_dynamic(Reader& r, ColliderSpec& c) {
  r.boolean("dynamic", c.dynamic);
  r.number("density_pg_per_um3", c.density_pg_per_um3);
  r.number("mass_pg", c.mass_pg);
}

ColliderSpec read_collider(Reader& r) {
  ColliderSpec c;
  const auto kind = r.choice("type", {"sphere", "plane", "box", "mesh"},
                             "\"sphere\", \"plane\", \"box\" or \"mesh\"", true);
  if (!kind) return c;
  c.kind = static_cast<ColliderKind>(*kind);
  switch (c.kind) {
    case ColliderKind::kSphere:
      r.vec3("center_um", c.center_um);
      r.number("radius_um", c.radius_um, true);
      r.number("volume_rate_um3_per_s", c.volume_rate_um3_per_s);
      r.vec3("velocity_um_per_s", c.velocity_um_per_s);
      r.boolean("inside", c.inside);
      read_dynamic(r, c);
      r.finish(
          "type, center_um, radius_um, volume_rate_um3_per_s, velocity_um_per_s, inside, "
          "dynamic, mass_pg, density_pg_per_um3");
      break;
    case ColliderKind::kPlane:
      r.vec3("normal", c.normal, true);
      r.number("offset_um", c.offset_um);
      r.finish("type, normal, offset_um");
      break;
    case ColliderKind::kBox:
      r.vec3("min_um", c.min_um, true);
      r.vec3("max_um", c.max_um, true);
      r.boolean("inside", c.inside);
      r.vec3("velocity_um_per_s", c.velocity_um_per_s);
      read_dynamic(r, c);
      r.finish(
          "type, min_um, max_um, inside, velocity_um_per_s, dynamic, mass_pg, "
          "density_pg_per_um3");
      break;
    case ColliderKind::kMesh:
      read_mesh(r, c);
      break;
  }
  return c;
}

void read_top(Reader& top, SceneSpec& s) {
  std::int64_t version = 0;
  if (!top.has("boodle_scene")) top.fail("/boodle_scene", "missing", "1 (the schema version)");
  top.integer("boodle_scene", version);
  if (top.has("boodle_scene") && !top.failed() && version != 1)
    top.fail("/boodle_scene", "value " + std::to_string(version) + " is out of range",
             "an integer in [1, 1]");
  top.string("name", s.name);
  top.string("description", s.description);
  top.number("scene_unit_um", s.scene_unit_um);
  top.number("dt_s", s.dt_s);
  top.integer("substeps", s.substeps);
  top.integer("seed", s.seed);
  top.vec3("gravity_um_per_s2", s.gravity_um_per_s2);
  top.number("damping_per_s", s.damping_per_s);
  top.number("max_edge_stiffness_pg_per_s2", s.max_edge_stiffness_pg_per_s2);
  top.number("volume_compliance", s.volume_compliance);
  top.number("cohesion_compliance", s.cohesion_compliance);
  top.number("contact_margin_um", s.contact_margin_um);
  top.number("max_depenetration_um_per_s", s.max_depenetration_um_per_s);
  top.integer("max_cells", s.max_cells);
  top.integer("sort_every_steps", s.sort_every_steps);
}

}  // namespace

Expected<SceneSpec> read_scene_spec(const json& scene, std::string_view where,
                                    const BehaviourRegistry* behaviours) {
  const BehaviourRegistry& registry = behaviours ? *behaviours : BehaviourRegistry::builtin();
  std::optional<Error> error;
  SceneSpec s;
  s.origin = std::string(where);
  Reader top(scene, "", where, error);
  read_top(top, s);
  top.each("fields", false, [&](Reader& r) { s.fields.push_back(read_field(r)); });
  top.each("reactions", false, [&](Reader& r) { s.reactions.push_back(read_reaction(r)); });
  top.each("cell_types", true, [&](Reader& r) { s.cell_types.push_back(read_type(r, registry)); });
  top.each("cells", false, [&](Reader& r) { s.cells.push_back(read_cell(r)); });
  top.each("populate", false, [&](Reader& r) { s.populate.push_back(read_populate(r)); });
  top.each("colliders", false, [&](Reader& r) { s.colliders.push_back(read_collider(r)); });
  top.finish(kTopKeys);
  if (error) return *error;
  return s;
}

Expected<CellTypeSpec> read_cell_type_spec(const json& entry, std::string_view where,
                                           const BehaviourRegistry* behaviours) {
  const BehaviourRegistry& registry = behaviours ? *behaviours : BehaviourRegistry::builtin();
  std::optional<Error> error;
  Reader r(entry, "", where, error);
  CellTypeSpec t = read_type(r, registry);
  if (error) return *error;
  return t;
}

Expected<Model> compile_scene(const json& scene, std::string_view where,
                              const SceneOptions& options) {
  auto spec = read_scene_spec(scene, where, options.behaviours);
  if (!spec) return spec.error();
  return compile(*spec, options);
}

Expected<Model> parse_scene(std::string_view text, std::string_view where,
                            const SceneOptions& options) {
  auto j = parse_json(text, where, "a JSON scene document");
  if (!j) return j.error();
  return compile_scene(*j, where, options);
}

Expected<SceneSpec> read_scene_spec_file(const std::filesystem::path& path, std::string_view where,
                                         const BehaviourRegistry* behaviours) {
  auto text = read_file(path);
  if (!text) return text.error();
  auto j = parse_json(*text, path.string(), "a JSON scene document");
  if (!j) return j.error();
  const std::string origin = where.empty() ? path.string() : std::string(where);
  auto spec = read_scene_spec(*j, origin, behaviours);
  if (!spec) return spec;
  if (auto loaded = load_graph_files(*spec, path.parent_path()); !loaded) return loaded.error();
  return spec;
}

Expected<Model> load_scene(const std::filesystem::path& path, const SceneOptions& options) {
  auto text = read_file(path);
  if (!text) return text.error();
  SceneOptions with_base = options;
  if (with_base.base_dir.empty()) with_base.base_dir = path.parent_path();
  return parse_scene(*text, path.string(), with_base);
}

}  // namespace boodle::sim
