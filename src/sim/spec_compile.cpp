/// compile(SceneSpec) -> Model: the one place a spec's values are checked, whatever the spec
/// came from (a scene file, the optimiser, the server, a test). Errors name the spec's field as
/// a JSON pointer under SceneSpec::origin, as the scene reader's errors do.

#include <algorithm>
#include <cassert>
#include <cmath>
#include <numbers>
#include <optional>
#include <string>

#include "boodle/sim/fields.hpp"
#include "boodle/sim/graph_swap.hpp"
#include "boodle/sim/spec.hpp"
#include "graph_compile.hpp"
#include "kernels/geometry.hpp"
#include "spec_check.hpp"

namespace boodle::sim {

namespace {

using detail::fmt_num;

/// Keeps the first error of a compile; each check returns the value (or, when it fails, a safe
/// one: the stage ends and compile returns the error).
class Checker {
 public:
  explicit Checker(std::string_view origin) : origin_(origin) {}

  void fail(const std::string& pointer, std::string what, std::string expected) {
    if (!error_)
      error_ =
          make_error(ErrorCode::kInvalidArgument, origin_ + "#" + (pointer.empty() ? "/" : pointer),
                     std::move(what), std::move(expected));
  }
  [[nodiscard]] bool failed() const { return error_.has_value(); }
  [[nodiscard]] const Error& error() const { return *error_; }
  [[nodiscard]] const std::string& origin() const { return origin_; }

  double number(const std::string& pointer, double x, double lo, double hi) {
    if (x >= lo && x <= hi) return x;
    fail(pointer, "value " + fmt_num(x) + " is out of range",
         "a number in [" + fmt_num(lo) + ", " + fmt_num(hi) + "]");
    return lo;
  }
  float real(const std::string& pointer, double x, double lo, double hi) {
    return static_cast<float>(number(pointer, x, lo, hi));
  }
  std::int64_t integer(const std::string& pointer, std::int64_t x, std::int64_t lo,
                       std::int64_t hi) {
    if (x >= lo && x <= hi) return x;
    fail(pointer, "value " + std::to_string(x) + " is out of range",
         "an integer in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
    return lo;
  }
  /// A position, velocity or direction: each component within kMaxCoordinate (a float beyond
  /// it overflows, or the simulation's arithmetic does).
  Vec3f vec3(const std::string& pointer, const Vec3d& v) {
    constexpr double kMax = detail::kMaxCoordinate;
    for (std::size_t a = 0; a < 3; ++a) {
      if (!(std::abs(v[a]) <= kMax)) {
        fail(pointer + "/" + std::to_string(a), "value " + fmt_num(v[a]) + " is out of range",
             "a number in [-" + fmt_num(kMax) + ", " + fmt_num(kMax) + "]");
        return {0, 0, 0};
      }
    }
    return {static_cast<float>(v[0]), static_cast<float>(v[1]), static_cast<float>(v[2])};
  }

 private:
  std::string origin_;
  std::optional<Error> error_;
};

std::string at(const std::string& pointer, std::string_view key) {
  return pointer + "/" + detail::escape_pointer(std::string(key));
}
std::string item(std::string_view list, std::size_t i) {
  return "/" + std::string(list) + "/" + std::to_string(i);
}

/// Index of the field named `name` in `fields`, or nullopt.
std::optional<std::uint32_t> field_index(const std::vector<FieldSpec>& fields,
                                         std::string_view name) {
  for (std::size_t f = 0; f < fields.size(); ++f) {
    if (fields[f].name == name) return static_cast<std::uint32_t>(f);
  }
  return std::nullopt;
}

/// The field named at `pointer`, or kNoField (an error).
std::uint32_t resolve_field(Checker& c, const std::string& pointer, const Model& m,
                            const std::string& name) {
  if (auto f = field_index(m.fields, name)) return *f;
  c.fail(pointer, "no field named '" + name + "'", "the name of an entry of /fields");
  return kNoField;
}

void compile_top(Checker& c, const SceneSpec& s, Model& m) {
  m.scene_unit_um = c.real("/scene_unit_um", s.scene_unit_um, 1e-6, 1e6);
  m.dt_s = c.number("/dt_s", s.dt_s, 1e-6, 10);
  m.substeps = static_cast<int>(c.integer("/substeps", s.substeps, 1, 256));
  m.seed = static_cast<std::uint64_t>(c.integer("/seed", s.seed, 0, (1LL << 62)));
  m.gravity_um_per_s2 = c.vec3("/gravity_um_per_s2", s.gravity_um_per_s2);
  m.damping_per_s = c.real("/damping_per_s", s.damping_per_s, 0, 1e6);
  m.max_edge_stiffness =
      c.real("/max_edge_stiffness_pg_per_s2", s.max_edge_stiffness_pg_per_s2, 1e-3, 1e15);
  m.volume_compliance = c.real("/volume_compliance", s.volume_compliance, 0, 1e6);
  m.cohesion_compliance = c.real("/cohesion_compliance", s.cohesion_compliance, 0, 1e6);
  m.contact_margin_um = c.real("/contact_margin_um", s.contact_margin_um, 0, 1e3);
  m.max_depenetration_um_per_s =
      c.real("/max_depenetration_um_per_s", s.max_depenetration_um_per_s, 0, 1e9);
  m.max_cells = static_cast<std::uint32_t>(c.integer("/max_cells", s.max_cells, 1, 10000000));
  m.sort_every_steps =
      static_cast<std::uint32_t>(c.integer("/sort_every_steps", s.sort_every_steps, 0, 1000000));
}

void compile_field(Checker& c, const std::string& ptr, const FieldSpec& f, Model& m) {
  const Vec3d origin{f.origin_um[0], f.origin_um[1], f.origin_um[2]};
  (void)c.vec3(at(ptr, "origin_um"), origin);
  (void)c.number(at(ptr, "spacing_um"), f.spacing_um, 1e-3, 1e6);
  for (std::size_t a = 0; a < 3; ++a)
    (void)c.integer(at(ptr, "dims") + "/" + std::to_string(a), f.dims[a], 1, detail::kMaxFieldDim);
  (void)c.number(at(ptr, "diffusion_um2_per_s"), f.diffusion_um2_per_s, 0, 1e9);
  (void)c.number(at(ptr, "decay_per_s"), f.decay_per_s, 0, 1e6);
  (void)c.number(at(ptr, "production_per_s"), f.production_per_s, 0, 1e9);
  if (c.failed()) return;
  // Explicit diffusion is stable for D dt / h^2 <= kFieldCfl per substep; bound the substeps.
  if (static_cast<double>(f.diffusion_um2_per_s) * m.dt_s /
          (static_cast<double>(f.spacing_um) * f.spacing_um) >
      kFieldCfl * kMaxFieldSubsteps) {
    c.fail(
        at(ptr, "diffusion_um2_per_s"),
        "needs more than " + std::to_string(kMaxFieldSubsteps) +
            " stable substeps per step with this dt_s and spacing_um",
        "diffusion_um2_per_s * dt_s / spacing_um^2 <= " + fmt_num(kFieldCfl * kMaxFieldSubsteps));
  }
  const std::size_t voxels = static_cast<std::size_t>(f.dims[0]) *
                             static_cast<std::size_t>(f.dims[1]) *
                             static_cast<std::size_t>(f.dims[2]);
  if (voxels > detail::kMaxFieldVoxels)
    c.fail(at(ptr, "dims"), std::to_string(voxels) + " voxels",
           "at most " + std::to_string(detail::kMaxFieldVoxels) + " voxels (nx * ny * nz)");
  if (field_index(m.fields, f.name))
    c.fail(at(ptr, "name"), "duplicate field '" + f.name + "'", "a unique name");
  m.fields.push_back(f);
}

/// a + b -> product: the fields resolve, differ, and lie on one grid.
void compile_reaction(Checker& c, const std::string& ptr, const ReactionSpec& s, Model& m) {
  Reaction rx;
  rx.a = resolve_field(c, at(ptr, "a"), m, s.a);
  rx.b = resolve_field(c, at(ptr, "b"), m, s.b);
  if (s.product) rx.product = resolve_field(c, at(ptr, "product"), m, *s.product);
  rx.rate_per_amount_s = c.real(at(ptr, "rate"), s.rate, 0, 1e12);
  if (c.failed()) return;
  if (rx.a == rx.b)
    c.fail(at(ptr, "b"), "is the same field as " + ptr + "/a", "a field other than a");
  if (rx.product != kNoField && (rx.product == rx.a || rx.product == rx.b))
    c.fail(at(ptr, "product"), "is one of the reactants", "a field other than a and b");
  const FieldSpec& ga = m.fields[rx.a];
  auto same_grid = [&](const char* key, std::uint32_t f) {
    const FieldSpec& g = m.fields[f];
    if (g.dims != ga.dims || g.spacing_um != ga.spacing_um || g.origin_um != ga.origin_um) {
      c.fail(at(ptr, key),
             "field '" + g.name + "' is not on the grid of '" + ga.name + "' (/fields/" +
                 std::to_string(rx.a) + ")",
             "a field with the dims, spacing_um and origin_um of /fields/" + std::to_string(rx.a));
    }
  };
  same_grid("b", rx.b);
  if (rx.product != kNoField) same_grid("product", rx.product);
  m.reactions.push_back(rx);
}

std::string names_of(const std::vector<Behaviour>& behaviours) {
  std::string out;
  for (const Behaviour& b : behaviours) out += (out.empty() ? "" : ", ") + b.name;
  return out;
}

/// Adds an instance of the named behaviour to `t` (an error when it is there already).
BehaviourInstance* add_instance(Checker& c, const std::string& pointer, CellType& t,
                                const std::vector<Behaviour>& behaviours, std::string_view name) {
  const auto b = std::find_if(behaviours.begin(), behaviours.end(),
                              [&](const Behaviour& x) { return x.name == name; });
  if (b == behaviours.end()) {
    c.fail(pointer, "no behaviour named '" + std::string(name) + "'",
           "one of: " + names_of(behaviours));
    return nullptr;
  }
  const auto index = static_cast<std::uint32_t>(b - behaviours.begin());
  for (const BehaviourInstance& inst : t.behaviours) {
    if (inst.behaviour == index) {
      c.fail(pointer, "behaviour '" + std::string(name) + "' is enabled twice",
             "each behaviour at most once per cell type (Table 1 keys enable built-ins)");
      return nullptr;
    }
  }
  t.behaviours.push_back(default_instance(*b, index));
  return &t.behaviours.back();
}

/// The value of a Table 1 key that is a parameter of a built-in behaviour: its range is the
/// ParamSpec's (one table for scenes, compile and genes).
float table1_value(Checker& c, const std::string& pointer, const Model& m,
                   std::string_view behaviour, std::size_t param, double value) {
  const auto b = std::find_if(m.behaviours.begin(), m.behaviours.end(),
                              [&](const Behaviour& x) { return x.name == behaviour; });
  assert(b != m.behaviours.end());  // a registry without the built-ins cannot compile Table 1
  const ParamSpec& p = b->params[param];
  return c.real(pointer, value, p.min, p.max);
}

/// Table 1's switches and the extension keys enable built-in behaviours (docs/model.md).
void compile_table1(Checker& c, const std::string& ptr, const CellTypeSpec& s, const Model& m,
                    CellType& t) {
  // Parameters are checked even when their switch is off.
  const float growth = table1_value(c, at(ptr, "growth_rate_per_s"), m, "growth",
                                    param::growth::kRate, s.growth_rate_per_s);
  const float apoptosis = table1_value(c, at(ptr, "apoptosis_rate_per_s"), m, "apoptosis",
                                       param::apoptosis::kRate, s.apoptosis_rate_per_s);
  const float level = table1_value(c, at(ptr, "stress_level"), m, "stress_division",
                                   param::stress_division::kLevel, s.stress_level);
  const float signal =
      table1_value(c, at(ptr, "division_signal_strength"), m, "chemical_division",
                   param::chemical_division::kSignalStrength, s.division_signal_strength);
  const float emission = table1_value(c, at(ptr, "emission_rate"), m, "emission",
                                      param::emission::kRate, s.emission_rate);
  const float accel = table1_value(c, at(ptr, "chemotaxis_accel_um_per_s2"), m, "chemotaxis",
                                   param::chemotaxis::kAccel, s.chemotaxis_accel_um_per_s2);
  const auto field = static_cast<float>(t.field);
  // A graph in "replace" mode stands in for the behaviours these keys enable.
  if (s.graph && s.graph_mode == GraphMode::kReplace) return;
  auto needs_field = [&](const char* key) {
    if (m.fields.empty()) c.fail(at(ptr, key), "needs a morphogen field", "an entry in /fields");
    return !m.fields.empty();
  };
  auto enable = [&](const char* key, std::string_view name) {
    return add_instance(c, at(ptr, key), t, m.behaviours, name);
  };
  if (growth != 0) {
    if (auto* i = enable("growth_rate_per_s", "growth")) i->params[param::growth::kRate] = growth;
  }
  if (apoptosis > 0) {
    if (auto* i = enable("apoptosis_rate_per_s", "apoptosis"))
      i->params[param::apoptosis::kRate] = apoptosis;
  }
  if (s.stress_division) {
    if (auto* i = enable("stress_division", "stress_division"))
      i->params[param::stress_division::kLevel] = level;
  }
  if (s.chemical_division && needs_field("chemical_division")) {
    if (auto* i = enable("chemical_division", "chemical_division")) {
      i->params[param::chemical_division::kSignalStrength] = signal;
      i->params[param::chemical_division::kField] = field;
    }
  }
  if (s.bidirectional_division) (void)enable("bidirectional_division", "bidirectional_division");
  if (s.morphogen_reactivity && needs_field("morphogen_reactivity")) {
    if (auto* i = enable("morphogen_reactivity", "chemotaxis")) {
      const bool attract = s.morphogen_reaction == MorphogenReaction::kAttraction;
      i->params[param::chemotaxis::kAttraction] = attract ? 1.0f : 0.0f;
      i->params[param::chemotaxis::kAccel] = accel;
      i->params[param::chemotaxis::kField] = field;
    }
  }
  if (emission > 0 && needs_field("emission_rate")) {
    if (auto* i = enable("emission_rate", "emission")) {
      i->params[param::emission::kRate] = emission;
      i->params[param::emission::kField] = field;
    }
  }
}

/// The value of parameter `p` of a behaviour entry (`setting` nullptr: its default, or for a
/// field the type's field), checked against the ParamSpec.
float behaviour_param(Checker& c, const std::string& ptr, const ParamSpec& p,
                      const ParamSetting* setting, const Model& m, const CellType& t,
                      const std::string& behaviour) {
  const std::string key = at(ptr, p.name);
  if (p.kind == ParamKind::kField) {
    if (setting) return static_cast<float>(resolve_field(c, key, m, setting->field));
    if (m.fields.empty())
      c.fail(at(ptr, "name"), "behaviour '" + behaviour + "' needs a morphogen field",
             "an entry in /fields");
    return static_cast<float>(t.field);
  }
  const double v = setting ? setting->value : p.default_value;
  switch (p.kind) {
    case ParamKind::kBool:
      if (v != 0 && v != 1)
        c.fail(key, "value " + fmt_num(v) + " is not a switch", "true or false");
      return v != 0 ? 1.0f : 0.0f;
    case ParamKind::kInteger:
      if (!(std::abs(v) < 9e18) || v != std::floor(v)) {
        c.fail(key, "value " + fmt_num(v) + " is not an integer", "an integer");
        return 0;
      }
      return static_cast<float>(c.integer(key, static_cast<std::int64_t>(v),
                                          static_cast<std::int64_t>(p.min),
                                          static_cast<std::int64_t>(p.max)));
    default:
      return c.real(key, v, p.min, p.max);
  }
}

/// One entry of a type's behaviours list.
void compile_behaviour(Checker& c, const std::string& ptr, const BehaviourSpec& s, const Model& m,
                       CellType& t) {
  BehaviourInstance* inst = add_instance(c, at(ptr, "name"), t, m.behaviours, s.name);
  if (!inst) return;
  const Behaviour& b = m.behaviours[inst->behaviour];
  for (std::size_t k = 0; k < b.params.size(); ++k)
    inst->params[k] = behaviour_param(c, ptr, b.params[k], s.find(b.params[k].name), m, t, s.name);
  for (const ParamSetting& p : s.params) {
    if (param_index(b, p.name)) continue;
    std::string known = "name";
    for (const ParamSpec& q : b.params) known += ", " + q.name;
    c.fail(at(ptr, p.name), "unknown key '" + p.name + "'", "one of: " + known);
  }
}

CellType compile_type(Checker& c, const std::string& ptr, const CellTypeSpec& s, const Model& m) {
  CellType t;
  t.name = s.name;
  t.particles =
      static_cast<int>(c.integer(at(ptr, "particles"), s.particles, 1, kMaxShellParticles));
  if (t.particles > 1 && t.particles < 4)
    c.fail(at(ptr, "particles"), "a shell needs 4 particles or more", "1 or 4..1024");
  t.radius_um = c.real(at(ptr, "radius_um"), s.radius_um, 0.01, 1e4);
  t.density_pg_per_um3 = c.real(at(ptr, "density_pg_per_um3"), s.density_pg_per_um3, 1e-6, 1e6);
  // Table 1 ranges.
  t.cohesion_distance = c.real(at(ptr, "cohesion_distance"), s.cohesion_distance, 54, 85);
  t.cohesion_threshold = c.real(at(ptr, "cohesion_threshold"), s.cohesion_threshold, 43, 58);
  t.stiffness = c.real(at(ptr, "stiffness"), s.stiffness, 0.01, 1.0);
  t.max_clusters =
      static_cast<int>(c.integer(at(ptr, "max_clusters"), s.max_clusters, 0, kMaxBondsPerCell));
  t.min_division_interval_s =
      c.real(at(ptr, "min_division_interval_s"), s.min_division_interval_s, 0, 1e6);
  t.shape_model = s.shape_model;
  if (s.shape_model == ShapeModel::kShapeMatching && t.particles < 4)
    c.fail(at(ptr, "shape_model"), "needs a shell", "particles >= 4");
  const std::string field = s.field.value_or(m.fields.empty() ? "" : m.fields[0].name);
  t.field = field_index(m.fields, field).value_or(static_cast<std::uint32_t>(m.fields.size()));
  if (!field.empty() && t.field == m.fields.size())
    c.fail(at(ptr, "field"), "no field named '" + field + "'", "the name of an entry of /fields");
  compile_table1(c, ptr, s, m, t);
  for (std::size_t i = 0; i < s.behaviours.size(); ++i)
    compile_behaviour(c, at(ptr, "behaviours") + "/" + std::to_string(i), s.behaviours[i], m, t);
  return t;
}

/// The index of the cell type named at `pointer` (0 and an error when there is none).
std::uint32_t type_index(Checker& c, const std::string& pointer, const Model& m,
                         const std::string& name) {
  for (std::size_t t = 0; t < m.types.size(); ++t) {
    if (m.types[t].name == name) return static_cast<std::uint32_t>(t);
  }
  c.fail(pointer, "no cell type named '" + name + "'", "the name of an entry of /cell_types");
  return 0;
}

void compile_types(Checker& c, const SceneSpec& s, Model& m) {
  if (s.cell_types.empty()) c.fail("/cell_types", "is empty", "at least one cell type");
  for (std::size_t i = 0; i < s.cell_types.size(); ++i) {
    const std::string ptr = item("cell_types", i);
    CellType t = compile_type(c, ptr, s.cell_types[i], m);
    for (const CellType& other : m.types) {
      if (other.name == t.name)
        c.fail(at(ptr, "name"), "duplicate cell type '" + t.name + "'", "a unique name");
    }
    m.types.push_back(std::move(t));
  }
}

/// The graph of type `i`, read from its file when the spec holds only the path.
std::optional<GraphSpec> graph_of(Checker& c, const std::string& ptr, const GraphSpec& g,
                                  const CompileOptions& options) {
  if (g.loaded) return g;
  std::filesystem::path path = g.path;
  if (path.is_relative() && !options.base_dir.empty()) path = options.base_dir / path;
  auto read = read_graph_file(path);
  if (!read) {
    c.fail(ptr, "cannot read the graph: " + read.error().message(),
           "a behaviour graph file (docs/graphs.md), relative to the scene file's folder");
    return std::nullopt;
  }
  return std::move(*read);
}

/// Each type's graph, compiled once every type and field is known (graphs name them).
void compile_graphs(Checker& c, const SceneSpec& s, const CompileOptions& options, Model& m) {
  for (std::size_t i = 0; i < s.cell_types.size() && !c.failed(); ++i) {
    if (!s.cell_types[i].graph) continue;
    const std::string ptr = item("cell_types", i) + "/graph";
    const std::optional<GraphSpec> g = graph_of(c, ptr, *s.cell_types[i].graph, options);
    if (!g) return;
    auto program = compile_graph_for(m, static_cast<std::uint32_t>(i), *g);
    if (!program) {
      const Error& e = program.error();
      return c.fail(ptr + e.where, e.what, e.expected);
    }
    m.types[i].graph = std::move(*program);
  }
}

void compile_cells(Checker& c, const SceneSpec& s, Model& m) {
  for (std::size_t i = 0; i < s.cells.size(); ++i) {
    const std::string ptr = item("cells", i);
    const CellSpec& cs = s.cells[i];
    InitialCell cell;
    cell.type = type_index(c, at(ptr, "type"), m, cs.type);
    cell.position_um = c.vec3(at(ptr, "position_um"), cs.position_um);
    cell.velocity_um_per_s = c.vec3(at(ptr, "velocity_um_per_s"), cs.velocity_um_per_s);
    cell.radius_um = c.real(at(ptr, "radius_um"), cs.radius_um, 0, 1e4);
    m.cells.push_back(cell);
  }
}

/// Cells evenly over a sphere (Fibonacci spiral): the population of Fig. 3.
void populate_sphere(Checker& c, const std::string& ptr, const PopulateSpec& p, Model& m) {
  const std::uint32_t type = type_index(c, at(ptr, "type"), m, p.type);
  const Vec3f centre = c.vec3(at(ptr, "center_um"), p.center_um);
  const double radius = c.number(at(ptr, "radius_um"), p.radius_um, 0, 1e6);
  const std::int64_t count = c.integer(at(ptr, "count"), p.count, 1, 1000000);
  // Checked before generating (the final max_cells check comes too late).
  const std::size_t total = m.cells.size() + static_cast<std::size_t>(count);
  if (total > m.max_cells)
    c.fail(at(ptr, "count"), "makes " + std::to_string(total) + " cells in all, above max_cells",
           "at most max_cells (" + std::to_string(m.max_cells) + ") cells in all");
  if (c.failed()) return;
  for (std::int64_t k = 0; k < count; ++k) {
    const auto q = kernels::fibonacci_sphere_point(static_cast<std::size_t>(k),
                                                   static_cast<std::size_t>(count), radius);
    InitialCell cell;
    cell.type = type;
    cell.position_um = {static_cast<float>(centre[0] + q[0]), static_cast<float>(centre[1] + q[1]),
                        static_cast<float>(centre[2] + q[2])};
    m.cells.push_back(cell);
  }
}

/// counts[0] x counts[1] x counts[2] cells on a jittered grid.
void populate_grid(Checker& c, const std::string& ptr, const PopulateSpec& p, Model& m) {
  const std::uint32_t type = type_index(c, at(ptr, "type"), m, p.type);
  const Vec3f o = c.vec3(at(ptr, "origin_um"), p.origin_um);
  const double spacing = c.number(at(ptr, "spacing_um"), p.spacing_um, 1e-3, 1e6);
  for (std::size_t a = 0; a < 3; ++a) {
    if (p.counts[a] < 1)
      c.fail(at(ptr, "counts") + "/" + std::to_string(a), "is not an integer >= 1",
             "an integer >= 1");
  }
  if (c.failed()) return;
  const std::array<std::int64_t, 3>& n = p.counts;
  // The product may overflow: check the running count against what max_cells leaves.
  const auto room =
      static_cast<std::int64_t>(m.max_cells) - static_cast<std::int64_t>(m.cells.size());
  if (n[0] > room || n[1] > room || n[2] > room || n[0] * n[1] > room || n[0] * n[1] * n[2] > room)
    c.fail(at(ptr, "counts"), "makes more cells than max_cells allows",
           "at most max_cells (" + std::to_string(m.max_cells) + ") cells in all");
  const double jitter = c.number(at(ptr, "jitter_um"), p.jitter_um, 0, 1e6);
  if (c.failed()) return;
  std::uint64_t k = 0;
  for (std::int64_t z = 0; z < n[2]; ++z) {
    for (std::int64_t y = 0; y < n[1]; ++y) {
      for (std::int64_t x = 0; x < n[0]; ++x, ++k) {
        // Deterministic jitter: a hash of the grid index.
        auto jit = [&](int a) {
          const std::uint64_t h =
              (k * 3 + static_cast<std::uint64_t>(a) + 1) * 0x9e3779b97f4a7c15ULL;
          return jitter * ((static_cast<double>((h ^ (h >> 29)) >> 11) * 0x1.0p-53) * 2 - 1);
        };
        InitialCell cell;
        cell.type = type;
        cell.position_um = {static_cast<float>(o[0] + spacing * x + jit(0)),
                            static_cast<float>(o[1] + spacing * y + jit(1)),
                            static_cast<float>(o[2] + spacing * z + jit(2))};
        m.cells.push_back(cell);
      }
    }
  }
}

/// Dynamic rigid-body values of a sphere or box: a mass, or a density (default 1) times the
/// body's volume.
void compile_dynamic(Checker& c, const std::string& ptr, const ColliderSpec& s, Collider& col,
                     double volume_um3) {
  col.dynamic = s.dynamic;
  if (s.mass_pg && s.density_pg_per_um3)
    c.fail(at(ptr, "mass_pg"), "given with density_pg_per_um3",
           "one of mass_pg, density_pg_per_um3");
  const double density = s.density_pg_per_um3 ? c.number(at(ptr, "density_pg_per_um3"),
                                                         *s.density_pg_per_um3, 1e-9, 1e9)
                                              : 1.0;
  const double mass =
      s.mass_pg ? c.number(at(ptr, "mass_pg"), *s.mass_pg, 1e-9, 1e18) : density * volume_um3;
  if (col.dynamic) col.mass_pg = static_cast<float>(mass);
  if (!col.dynamic && (s.mass_pg || s.density_pg_per_um3))
    c.fail(at(ptr, s.mass_pg ? "mass_pg" : "density_pg_per_um3"), "given for a kinematic collider",
           "\"dynamic\": true with a mass or density");
  if (col.dynamic && !(col.mass_pg > 0))
    c.fail(at(ptr, "mass_pg"), "the body has no mass", "a positive mass (or a non-zero volume)");
}

/// A mesh collider's triangles (a file through the loader, or inline), scaled and translated,
/// built into model.meshes.
void compile_mesh(Checker& c, const std::string& ptr, const ColliderSpec& s,
                  const CompileOptions& options, Collider& col, Model& m) {
  MeshFile mesh;
  const bool from_file = !s.path.empty();
  const std::string source = at(ptr, from_file ? "path" : "triangles");
  if (from_file) {
    if (!s.mesh.vertices_um.empty() || !s.mesh.triangles.empty())
      return c.fail(source, "given with vertices_um/triangles",
                    "either path or both inline arrays");
    std::filesystem::path path = s.path;
    if (path.is_relative() && !options.base_dir.empty()) path = options.base_dir / path;
    if (!options.mesh_loader)
      return c.fail(
          source, "mesh files need a loader (SceneOptions::mesh_loader)",
          "inline vertices_um and triangles, or a loader such as boodle::io::read_mesh_ply");
    auto loaded = options.mesh_loader(path);
    if (!loaded)
      return c.fail(source, "cannot read the mesh: " + loaded.error().message(),
                    "a PLY triangle mesh (the path is relative to the scene file's folder)");
    mesh = std::move(*loaded);
  } else {
    mesh = s.mesh;
  }
  const double scale = c.number(at(ptr, "scale"), s.scale, 1e-9, 1e9);
  const Vec3f shift = c.vec3(at(ptr, "translate_um"), s.translate_um);
  if (c.failed()) return;
  for (Vec3f& p : mesh.vertices_um) {
    for (std::size_t a = 0; a < 3; ++a)
      p[a] = detail::to_float(p[a] * scale + static_cast<double>(shift[a]));
  }
  auto built = make_collision_mesh(std::move(mesh.vertices_um), std::move(mesh.triangles));
  if (!built) {
    const Error& e = built.error();
    // Inline meshes: the builder's location is relative to the collider ("triangles/3/1").
    if (from_file) return c.fail(source, e.where + ": " + e.what, e.expected);
    return c.fail(ptr + "/" + e.where, e.what, e.expected);
  }
  if (col.inside && !(built->enclosed_volume_um3 > 0))
    c.fail(at(ptr, "inside"),
           "the mesh encloses a volume of " + fmt_num(built->enclosed_volume_um3) + " um^3",
           "a closed surface with outward-facing triangles (counter-clockwise seen from "
           "outside, positive enclosed volume)");
  col.mesh = static_cast<std::uint32_t>(m.meshes.size());
  m.meshes.push_back(std::move(*built));
}

void compile_sphere(Checker& c, const std::string& ptr, const ColliderSpec& s, Collider& col) {
  col.center_um = c.vec3(at(ptr, "center_um"), s.center_um);
  col.radius_um = c.real(at(ptr, "radius_um"), s.radius_um, 0, 1e6);
  col.volume_rate_um3_per_s =
      c.real(at(ptr, "volume_rate_um3_per_s"), s.volume_rate_um3_per_s, -1e12, 1e12);
  col.velocity_um_per_s = c.vec3(at(ptr, "velocity_um_per_s"), s.velocity_um_per_s);
  compile_dynamic(c, ptr, s, col,
                  4.0 / 3.0 * std::numbers::pi * std::pow(double{col.radius_um}, 3));
  if (col.dynamic && col.volume_rate_um3_per_s != 0)
    c.fail(at(ptr, "volume_rate_um3_per_s"), "is set on a dynamic sphere",
           "0 (only kinematic spheres grow)");
}

void compile_plane(Checker& c, const std::string& ptr, const ColliderSpec& s, Collider& col) {
  Vec3f n = c.vec3(at(ptr, "normal"), s.normal);
  const float len = std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
  if (len < 1e-6f)
    c.fail(at(ptr, "normal"), "is zero", "a non-zero vector");
  else
    n = {n[0] / len, n[1] / len, n[2] / len};
  col.normal = n;
  col.offset_um = c.real(at(ptr, "offset_um"), s.offset_um, -1e9, 1e9);
}

void compile_box(Checker& c, const std::string& ptr, const ColliderSpec& s, Collider& col) {
  col.min_um = c.vec3(at(ptr, "min_um"), s.min_um);
  col.max_um = c.vec3(at(ptr, "max_um"), s.max_um);
  for (std::size_t a = 0; a < 3; ++a) {
    if (!(col.min_um[a] < col.max_um[a]))
      c.fail(at(ptr, "max_um"), "is not above min_um on every axis", "max_um > min_um");
  }
  col.velocity_um_per_s = c.vec3(at(ptr, "velocity_um_per_s"), s.velocity_um_per_s);
  compile_dynamic(c, ptr, s, col,
                  double{col.max_um[0] - col.min_um[0]} * double{col.max_um[1] - col.min_um[1]} *
                      double{col.max_um[2] - col.min_um[2]});
}

void compile_colliders(Checker& c, const SceneSpec& s, const CompileOptions& options, Model& m) {
  for (std::size_t i = 0; i < s.colliders.size(); ++i) {
    const std::string ptr = item("colliders", i);
    const ColliderSpec& cs = s.colliders[i];
    Collider col;
    col.kind = cs.kind;
    col.inside = cs.kind != ColliderKind::kPlane && cs.inside;
    switch (cs.kind) {
      case ColliderKind::kSphere:
        compile_sphere(c, ptr, cs, col);
        break;
      case ColliderKind::kPlane:
        compile_plane(c, ptr, cs, col);
        break;
      case ColliderKind::kBox:
        compile_box(c, ptr, cs, col);
        break;
      case ColliderKind::kMesh:
        col.velocity_um_per_s = c.vec3(at(ptr, "velocity_um_per_s"), cs.velocity_um_per_s);
        col.band_um = c.real(at(ptr, "band_um"), cs.band_um, 0, 1e4);
        compile_mesh(c, ptr, cs, options, col, m);
        break;
    }
    m.colliders.push_back(col);
  }
  if (m.colliders.size() > kMaxColliders)
    c.fail("/colliders", "has more than " + std::to_string(kMaxColliders) + " entries",
           "at most " + std::to_string(kMaxColliders) + " colliders");
}

/// Whole-model limits: 32-bit indices and the initial population against max_cells.
void check_limits(Checker& c, const Model& m) {
  // Particle and cell indices are 32-bit, and make_world reserves max_cells of the largest.
  std::uint64_t max_n = 1;
  for (const CellType& t : m.types) max_n = std::max<std::uint64_t>(max_n, t.particles);
  if (max_n * m.max_cells > 0xffffffffULL)
    return c.fail("/max_cells",
                  std::to_string(m.max_cells) + " cells of " + std::to_string(max_n) +
                      " particles exceed 32-bit particle indices",
                  "max_cells * the largest cell type's particles <= 4294967295");
  if (m.cells.size() > m.max_cells)
    c.fail("/max_cells",
           "the scene has " + std::to_string(m.cells.size()) + " cells, above max_cells",
           "max_cells >= the initial cell count");
}

}  // namespace

Expected<Model> compile(const SceneSpec& spec, const CompileOptions& options) {
  Checker c(spec.origin);
  Model m;
  if (options.behaviours) m.behaviours = options.behaviours->all();
  // Stage by stage: a stage that fails ends the compile (later stages rely on its values).
  compile_top(c, spec, m);
  for (std::size_t i = 0; i < spec.fields.size() && !c.failed(); ++i)
    compile_field(c, item("fields", i), spec.fields[i], m);
  for (std::size_t i = 0; i < spec.reactions.size() && !c.failed(); ++i)
    compile_reaction(c, item("reactions", i), spec.reactions[i], m);
  if (!c.failed()) compile_types(c, spec, m);
  if (!c.failed()) compile_graphs(c, spec, options, m);
  if (!c.failed()) compile_cells(c, spec, m);
  for (std::size_t i = 0; i < spec.populate.size() && !c.failed(); ++i) {
    const PopulateSpec& p = spec.populate[i];
    if (p.shape == PopulateShape::kSphereSurface)
      populate_sphere(c, item("populate", i), p, m);
    else
      populate_grid(c, item("populate", i), p, m);
  }
  if (!c.failed()) compile_colliders(c, spec, options, m);
  if (!c.failed()) check_limits(c, m);
  if (c.failed()) return c.error();
  if (auto r = compile_model(m); !r) {
    Error e = r.error();
    e.where = spec.origin + ": " + e.where;
    return e;
  }
  return m;
}

}  // namespace boodle::sim
