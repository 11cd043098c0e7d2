/// The behaviour registry and the built-in behaviours: Table 1's switches and Boodle's
/// extensions (growth, apoptosis, migration). Each is a stateless function of (context, cell).

#include "boodle/sim/behaviour.hpp"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <numbers>

#include "boodle/sim/fields.hpp"
#include "boodle/sim/model.hpp"
#include "boodle/sim/world.hpp"
#include "internal.hpp"

namespace boodle::sim {

CounterRng BehaviourContext::rng(std::uint32_t cell, std::uint64_t purpose) const {
  // 0x100 + behaviour keeps these streams apart from the engine's own (division axis, ...).
  return CounterRng(world.seed, world.step_index,
                    hash_key(world.cells.slot[cell], 0x100 + behaviour, purpose));
}

bool request_division(const BehaviourContext& ctx, std::uint32_t cell, std::uint32_t cause) {
  World& w = ctx.world;
  StepScratch& s = w.scratch;
  if (s.divide[cell] != kNoDivision || s.remove_flag[cell]) return false;
  const CellType& type = ctx.model.types[w.cells.type[cell]];
  if (w.time_s - static_cast<double>(w.cells.last_division_s[cell]) <
      static_cast<double>(type.min_division_interval_s))
    return false;
  s.divide[cell] = cause;
  return true;
}

DivisionCause division_request(const BehaviourContext& ctx, std::uint32_t cell) {
  return static_cast<DivisionCause>(ctx.world.scratch.divide[cell] & kDivisionCauseMask);
}

void request_removal(const BehaviourContext& ctx, std::uint32_t cell) {
  ctx.world.scratch.remove_flag[cell] = 1;
  ctx.world.scratch.divide[cell] = kNoDivision;
}

namespace {

using Ctx = BehaviourContext;

Vec3f centre(const World& w, std::uint32_t i) {
  return {w.cells.cx[i], w.cells.cy[i], w.cells.cz[i]};
}

/// Adds a velocity change to every particle of a cell (an active force F = m dv / dt).
void add_velocity(World& w, std::uint32_t cell, float dvx, float dvy, float dvz) {
  Particles& p = w.particles;
  const std::uint32_t b = w.cells.begin[cell], e = b + w.cells.count[cell];
  for (std::uint32_t k = b; k < e; ++k) {
    p.vx[k] += dvx;
    p.vy[k] += dvy;
    p.vz[k] += dvz;
  }
}

bool field_ok(const Ctx& ctx, float field) {
  return field >= 0 && static_cast<std::size_t>(field) < ctx.model.fields.size();
}

// ---- growth: the rest volume rises; rest lengths and radii follow (scale ~ V0^(1/3)); the
// density stays, so the mass grows with the volume.
void run_growth(const Ctx& ctx, std::uint32_t i) {
  detail::grow_cell(ctx.model, ctx.world, i, ctx.params[param::growth::kRate], ctx.dt_s);
}

// ---- apoptosis: removal with probability rate * dt per step.
void run_apoptosis(const Ctx& ctx, std::uint32_t i) {
  const float rate = ctx.params[param::apoptosis::kRate];
  if (rate <= 0) return;
  CounterRng rng = ctx.rng(i);
  if (rng.uniform() < static_cast<double>(rate) * ctx.dt_s) request_removal(ctx, i);
}

// ---- stress division: the tensile stress passes the stress level.
void run_stress_division(const Ctx& ctx, std::uint32_t i) {
  if (ctx.world.cells.tensile_stress[i] >= ctx.params[param::stress_division::kLevel])
    request_division(ctx, i, kDivisionByStress);
}

// ---- chemical division: the morphogen at the centre passes the division signal strength.
void run_chemical_division(const Ctx& ctx, std::uint32_t i) {
  namespace p = param::chemical_division;
  if (!field_ok(ctx, ctx.params[p::kField])) return;
  const auto f = static_cast<std::size_t>(ctx.params[p::kField]);
  const float v = sample(ctx.model.fields[f], ctx.world.fields[f], centre(ctx.world, i));
  if (v >= ctx.params[p::kSignalStrength]) request_division(ctx, i, kDivisionBySignal);
}

// ---- bi-directional division: a cell dividing by stress takes the partner across its most
// tense bond with it.
void run_bidirectional_division(const Ctx& ctx, std::uint32_t i) {
  detail::divide_bond_partner(ctx, i);
}

// ---- chemotaxis: an active acceleration along (attraction) or against (repulsion) the
// gradient of the field at the centre.
void run_chemotaxis(const Ctx& ctx, std::uint32_t i) {
  namespace p = param::chemotaxis;
  if (!field_ok(ctx, ctx.params[p::kField])) return;
  detail::chemotaxis_cell(ctx.model, ctx.world, i, static_cast<std::size_t>(ctx.params[p::kField]),
                          ctx.params[p::kAttraction] != 0, ctx.params[p::kAccel], ctx.dt_s);
}

// ---- migration: a persistent random walk with a bias. The cell pulls itself along its
// direction d with the acceleration that gives `speed` against the medium's drag at steady
// state; d is redrawn at rate 1 / persistence as normalize(bias b + (1 - bias) u), u uniform on
// the sphere, b the bias direction. Direction correlation decays as exp(-t / persistence), so
// for t >> persistence the mean squared displacement is 2 speed^2 persistence t.
void run_migration(const Ctx& ctx, std::uint32_t i) {
  namespace p = param::migration;
  const float speed = ctx.params[p::kSpeed], persistence = ctx.params[p::kPersistence],
              bias = ctx.params[p::kBias];
  float* d = ctx.attributes.data();
  CounterRng rng = ctx.rng(i);
  const bool none = d[0] == 0 && d[1] == 0 && d[2] == 0;
  if (none || rng.uniform() < 1.0 - std::exp(-ctx.dt_s / static_cast<double>(persistence))) {
    const double z = rng.uniform(-1.0, 1.0), phi = rng.uniform(0.0, 2.0 * std::numbers::pi);
    const double r = std::sqrt(std::max(0.0, 1.0 - z * z));
    double u[3] = {r * std::cos(phi), r * std::sin(phi), z};
    double bv[3] = {ctx.params[p::kBiasX], ctx.params[p::kBiasX + 1], ctx.params[p::kBiasX + 2]};
    const double bl = std::sqrt(bv[0] * bv[0] + bv[1] * bv[1] + bv[2] * bv[2]);
    double len2 = 0;
    for (int a = 0; a < 3; ++a) {
      u[a] = (1.0 - bias) * u[a] + (bl > 0 ? bias * bv[a] / bl : 0.0);
      len2 += u[a] * u[a];
    }
    const double len = std::sqrt(len2);
    for (int a = 0; a < 3; ++a) d[a] = static_cast<float>(len > 1e-12 ? u[a] / len : 0.0);
  }
  detail::migrate_cell(ctx.model, ctx.world, i, d, speed);
}

// ---- emission: the cell adds its rate per tick at its centre.
void run_emission(const Ctx& ctx, std::uint32_t i) {
  namespace p = param::emission;
  if (!field_ok(ctx, ctx.params[p::kField])) return;
  detail::emit_cell(ctx.model, ctx.world, i, static_cast<std::size_t>(ctx.params[p::kField]),
                    ctx.params[p::kRate]);
}

}  // namespace

// The actions the built-in behaviours and behaviour graphs share (internal.hpp): one home for
// their arithmetic, so a graph reproduces a built-in bit for bit.
namespace detail {

void grow_cell(const Model& model, World& w, std::uint32_t i, float rate, double dt_s) {
  if (rate == 0) return;
  Cells& c = w.cells;
  Particles& p = w.particles;
  const CellType& type = model.types[c.type[i]];
  const ShellTemplate& t = model.shells[type.shell];
  c.rest_volume_um3[i] *= static_cast<float>(std::exp(static_cast<double>(rate) * dt_s));
  c.scale_um[i] = static_cast<float>(std::cbrt(c.rest_volume_um3[i] / t.volume_unit));
  const float radius = c.scale_um[i] * t.particle_radius_unit;
  const float inv_mass =
      static_cast<float>(t.particles) / (type.density_pg_per_um3 * c.rest_volume_um3[i]);
  for (std::uint32_t k = c.begin[i]; k < c.begin[i] + c.count[i]; ++k) {
    p.radius_um[k] = radius;
    p.inv_mass[k] = inv_mass;
  }
}

void divide_bond_partner(const BehaviourContext& ctx, std::uint32_t i) {
  if (division_request(ctx, i) != kDivisionByStress) return;
  const Bonds& b = ctx.world.bonds;
  const std::uint32_t k = most_tense_bond(b, i);
  if (k != kNoIndex)
    request_division(ctx, b.cell_a[k] == i ? b.cell_b[k] : b.cell_a[k], kDivisionByPartner);
}

void chemotaxis_cell(const Model& model, World& w, std::uint32_t i, std::size_t f,
                     bool attraction, float accel, double dt_s) {
  const Vec3f g = gradient(model.fields[f], w.fields[f], centre(w, i));
  const float len = std::sqrt(g[0] * g[0] + g[1] * g[1] + g[2] * g[2]);
  if (len < 1e-12f) return;
  const float dv = (attraction ? 1.0f : -1.0f) * accel * static_cast<float>(dt_s) / len;
  add_velocity(w, i, dv * g[0], dv * g[1], dv * g[2]);
}

void migrate_cell(const Model& model, World& w, std::uint32_t i, const float d[3], float speed) {
  // Each substep of length h scales the velocity by exp(-c h) and moves the cell by h v, so an
  // impulse dv per step moves a free cell, at steady state, h dv / (1 - exp(-c h)) per step.
  // dv = speed n (1 - exp(-c h)) makes that speed * dt: the free cell's speed is exactly `speed`.
  const int n = std::max(1, model.substeps);
  const double h = model.dt_s / n;
  const float dv = static_cast<float>(speed * n * (1.0 - std::exp(-model.damping_per_s * h)));
  add_velocity(w, i, dv * d[0], dv * d[1], dv * d[2]);
}

void emit_cell(const Model& model, World& w, std::uint32_t i, std::size_t f, float rate) {
  if (rate <= 0) return;
  deposit(model.fields[f], w.fields[f], centre(w, i), rate);
}

}  // namespace detail

namespace {

ParamSpec real(std::string name, double lo, double hi, double def, std::string unit,
               std::string doc) {
  return {std::move(name), ParamKind::kReal, lo, hi, def, std::move(unit), std::move(doc), true};
}
ParamSpec field_param(std::string doc) {
  return {"field", ParamKind::kField, 0, 255, 0, "", std::move(doc), false};
}

/// The named positions of behaviour.hpp's `param` namespace are those of the tables below.
void check_param_names(const BehaviourRegistry& r) {
  const struct {
    const char* behaviour;
    std::size_t index;
    const char* name;
  } expected[] = {
      {"growth", param::growth::kRate, "rate_per_s"},
      {"apoptosis", param::apoptosis::kRate, "rate_per_s"},
      {"stress_division", param::stress_division::kLevel, "stress_level"},
      {"chemical_division", param::chemical_division::kSignalStrength, "signal_strength"},
      {"chemical_division", param::chemical_division::kField, "field"},
      {"chemotaxis", param::chemotaxis::kAttraction, "attraction"},
      {"chemotaxis", param::chemotaxis::kAccel, "accel_um_per_s2"},
      {"chemotaxis", param::chemotaxis::kField, "field"},
      {"migration", param::migration::kSpeed, "speed_um_per_s"},
      {"migration", param::migration::kPersistence, "persistence_s"},
      {"migration", param::migration::kBias, "bias"},
      {"migration", param::migration::kBiasX, "bias_x"},
      {"migration", param::migration::kBiasX + 1, "bias_y"},
      {"migration", param::migration::kBiasX + 2, "bias_z"},
      {"emission", param::emission::kRate, "rate"},
      {"emission", param::emission::kField, "field"},
  };
  for (const auto& e : expected) {
    const Behaviour* b = r.find(e.behaviour);
    if (!b || param_index(*b, e.name) != e.index) std::abort();  // behaviour.hpp is out of date
  }
}

BehaviourRegistry make_builtin() {
  BehaviourRegistry r;
  auto must = [&r](Behaviour b) {
    if (!r.add(std::move(b))) std::abort();  // a built-in that does not validate is a bug
  };
  // Registry order is the order within a phase.
  must({"growth", "Rest volume grows exponentially: dV0/dt = rate V0 (radius and mass follow).",
        Phase::kGrow, kAccessRestShape, kAccessRestShape,
        {real("rate_per_s", -10, 10, 0, "1/s", "relative rest-volume growth rate")},
        {},
        run_growth});
  must({"apoptosis", "The cell is removed with probability rate * dt per step.", Phase::kDecide,
        0, kAccessDeath,
        {real("rate_per_s", 0, 100, 0, "1/s", "probability of removal per second")},
        {},
        run_apoptosis});
  must({"stress_division",
        "Table 1 'stress division': the cell divides when its tensile stress (equivalent "
        "stretch, 1 = rest) reaches the stress level.",
        Phase::kDecide, kAccessStress, kAccessDivision,
        {real("stress_level", 1.2, 1.5, 1.3, "", "Table 1 stress level")},
        {},
        run_stress_division});
  must({"chemical_division",
        "Table 1 'chemical division': the cell divides when the morphogen at its centre "
        "reaches the division signal strength.",
        Phase::kDecide, kAccessMorphogen | kAccessPosition, kAccessDivision,
        {real("signal_strength", 5, 36, 10, "amount/voxel", "Table 1 division signal strength"),
         field_param("the field sampled")},
        {},
        run_chemical_division});
  must({"bidirectional_division",
        "Table 1 'bi-directional division': a cell dividing by stress makes the partner across "
        "its most tense bond divide too.",
        Phase::kPropagate, kAccessDivision | kAccessBonds, kAccessDivision,
        {},
        {},
        run_bidirectional_division});
  must({"chemotaxis",
        "Table 1 'morphogen reactivity' and 'morphogen reaction': an active acceleration along "
        "(attraction) or against (repulsion) the field gradient.",
        Phase::kAct, kAccessMorphogen | kAccessPosition, kAccessVelocity,
        {{"attraction", ParamKind::kBool, 0, 1, 1, "", "1 attraction, 0 repulsion", true},
         real("accel_um_per_s2", 0, 1e6, 50, "um/s^2", "acceleration along the gradient"),
         field_param("the field followed")},
        {},
        run_chemotaxis});
  must({"migration",
        "Active migration: a persistent random walk at `speed` (against the medium's drag), "
        "direction redrawn at rate 1/persistence, biased toward `bias_direction`.",
        Phase::kAct, kAccessAttributes, kAccessVelocity | kAccessAttributes,
        {real("speed_um_per_s", 0, 1000, 1, "um/s", "steady speed of a free cell"),
         real("persistence_s", 1e-3, 1e6, 10, "s", "mean time between direction changes"),
         real("bias", 0, 1, 0, "", "0 random walk, 1 straight along the bias direction"),
         {"bias_x", ParamKind::kReal, -1, 1, 1, "", "bias direction x", false},
         {"bias_y", ParamKind::kReal, -1, 1, 0, "", "bias direction y", false},
         {"bias_z", ParamKind::kReal, -1, 1, 0, "", "bias direction z", false}},
        {{"direction_x", 0, OnDivision::kReset, "current direction (0: not drawn yet)"},
         {"direction_y", 0, OnDivision::kReset, ""},
         {"direction_z", 0, OnDivision::kReset, ""}},
        run_migration});
  must({"emission", "Table 1 'emission rate': amount added at the cell centre per step (tick).",
        Phase::kAct, kAccessPosition, kAccessMorphogen,
        {real("rate", 0, 127, 0, "amount/step", "Table 1 emission rate"),
         field_param("the field emitted into")},
        {},
        run_emission});
  check_param_names(r);
  return r;
}

}  // namespace

const BehaviourRegistry& BehaviourRegistry::builtin() {
  static const BehaviourRegistry registry = make_builtin();
  return registry;
}

Expected<void> BehaviourRegistry::add(Behaviour b) {
  auto bad = [&](std::string what, std::string expected) -> Expected<void> {
    return make_error(ErrorCode::kInvalidArgument, "behaviour '" + b.name + "'", std::move(what),
                      std::move(expected));
  };
  if (b.name.empty()) return bad("has no name", "a non-empty name");
  if (find(b.name)) return bad("is already registered", "a unique name");
  if (!b.run) return bad("has no function", "a BehaviourFn");
  if (b.params.size() > kMaxBehaviourParams)
    return bad("has " + std::to_string(b.params.size()) + " parameters",
               "at most " + std::to_string(kMaxBehaviourParams));
  if (b.attributes.size() > kMaxBehaviourAttributes)
    return bad("has " + std::to_string(b.attributes.size()) + " attributes",
               "at most " + std::to_string(kMaxBehaviourAttributes));
  for (const ParamSpec& p : b.params) {
    if (p.name.empty() || !(p.min <= p.default_value && p.default_value <= p.max))
      return bad("parameter '" + p.name + "' has default outside [min, max]",
                 "a named parameter with min <= default <= max");
    if (std::count_if(b.params.begin(), b.params.end(),
                      [&](const ParamSpec& q) { return q.name == p.name; }) > 1)
      return bad("parameter '" + p.name + "' is declared twice", "unique parameter names");
  }
  // The access flags are a contract the engine relies on, so they are checked here.
  const std::uint32_t access = b.reads | b.writes;
  if ((b.writes & (kAccessDivision | kAccessDeath)) && b.phase == Phase::kAct)
    return bad("requests divisions or removals in Phase::kAct",
               "an earlier phase (requests are executed between kPropagate and kAct; later "
               "ones are dropped)");
  const bool has_field = std::any_of(b.params.begin(), b.params.end(), [](const ParamSpec& p) {
    return p.kind == ParamKind::kField;
  });
  if (has_field && !(access & kAccessMorphogen))
    return bad("has a field parameter but does not declare kAccessMorphogen",
               "kAccessMorphogen in reads or writes");
  if (!b.attributes.empty() && !(access & kAccessAttributes))
    return bad("keeps attributes but does not declare kAccessAttributes",
               "kAccessAttributes in reads or writes");
  behaviours_.push_back(std::move(b));
  return ok();
}

const Behaviour* BehaviourRegistry::find(std::string_view name) const {
  for (const Behaviour& b : behaviours_) {
    if (b.name == name) return &b;
  }
  return nullptr;
}

BehaviourInstance default_instance(const Behaviour& b, std::uint32_t index) {
  BehaviourInstance inst;
  inst.behaviour = index;
  for (std::size_t k = 0; k < b.params.size(); ++k)
    inst.params[k] = static_cast<float>(b.params[k].default_value);
  return inst;
}

std::optional<std::size_t> param_index(const Behaviour& b, std::string_view name) {
  for (std::size_t k = 0; k < b.params.size(); ++k) {
    if (b.params[k].name == name) return k;
  }
  return std::nullopt;
}

bool is_gene(const ParamSpec& p) { return p.gene && p.kind != ParamKind::kField; }

std::vector<Gene> behaviour_genes(const Model& model) {
  std::vector<Gene> genes;
  for (std::size_t t = 0; t < model.types.size(); ++t) {
    const CellType& type = model.types[t];
    for (std::size_t i = 0; i < type.behaviours.size(); ++i) {
      const BehaviourInstance& inst = type.behaviours[i];
      const Behaviour& b = model.behaviours[inst.behaviour];
      for (std::size_t k = 0; k < b.params.size(); ++k) {
        const ParamSpec& p = b.params[k];
        if (!is_gene(p)) continue;
        genes.push_back({static_cast<std::uint32_t>(t), static_cast<std::uint32_t>(i),
                         static_cast<std::uint32_t>(k), type.name + "/" + b.name + "/" + p.name,
                         p.kind, p.min, p.max, inst.params[k]});
      }
    }
  }
  return genes;
}

}  // namespace boodle::sim
