/// The biology stage, once per step after the physics: the types' behaviours (behaviour.hpp) in
/// phase order, with the engine executing their division and death requests in between. Random
/// draws are keyed by (seed, step, cell slot, purpose), so results do not depend on threads or on
/// cell order.

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cassert>
#include <cmath>
#include <numbers>

#include "boodle/core/rng.hpp"
#include "boodle/sim/fields.hpp"
#include "internal.hpp"
#include "kernels/geometry.hpp"

namespace boodle::sim::detail {

namespace {

enum RngPurpose : std::uint64_t { kDivisionAxis = 2 };

Vec3f random_unit(std::uint64_t seed, std::uint64_t step, std::uint64_t slot) {
  CounterRng rng(seed, step, hash_key(slot, kDivisionAxis));
  const double z = rng.uniform(-1.0, 1.0);
  const double phi = rng.uniform(0.0, 2.0 * std::numbers::pi);
  const double r = std::sqrt(std::max(0.0, 1.0 - z * z));
  return {static_cast<float>(r * std::cos(phi)), static_cast<float>(r * std::sin(phi)),
          static_cast<float>(z)};
}

/// The division axis: the cell's longest principal axis (a cell stretched by tension elongates
/// along it: "the stress axis"), or a random axis when the shape is nearly isotropic.
Vec3f division_axis(const World& world, std::uint32_t cell) {
  const Cells& c = world.cells;
  const Particles& p = world.particles;
  const std::uint32_t b = c.begin[cell], n = c.count[cell];
  if (n >= 4) {
    Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
    for (std::uint32_t k = b; k < b + n; ++k) {
      const Eigen::Vector3d d(p.x[k] - c.cx[cell], p.y[k] - c.cy[cell], p.z[k] - c.cz[cell]);
      cov += d * d.transpose();
    }
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(cov);
    const Eigen::Vector3d ev = es.eigenvalues();  // ascending
    if (ev[2] > 1.02 * ev[1]) {
      Eigen::Vector3d a = es.eigenvectors().col(2);
      // Fix the sign so the result does not depend on the solver's choice.
      const int big = std::abs(a[0]) >= std::abs(a[1]) && std::abs(a[0]) >= std::abs(a[2])
                          ? 0
                          : (std::abs(a[1]) >= std::abs(a[2]) ? 1 : 2);
      if (a[big] < 0) a = -a;
      return {static_cast<float>(a[0]), static_cast<float>(a[1]), static_cast<float>(a[2])};
    }
  } else {
    // Centre-based cell: along its most tense bond (to a cell at a distinct centre).
    auto to = [&](std::uint32_t o) {
      return Vec3f{c.cx[o] - c.cx[cell], c.cy[o] - c.cy[cell], c.cz[o] - c.cz[cell]};
    };
    auto length = [](Vec3f d) { return std::sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]); };
    const std::uint32_t k =
        most_tense_bond(world.bonds, cell, [&](std::uint32_t o) { return !(length(to(o)) <= 0); });
    if (k != kNoIndex) {
      const Bonds& bonds = world.bonds;
      const Vec3f d = to(bonds.cell_a[k] == cell ? bonds.cell_b[k] : bonds.cell_a[k]);
      const float len = length(d);
      return {d[0] / len, d[1] / len, d[2] / len};
    }
  }
  return random_unit(world.seed, world.step_index, c.slot[cell]);
}

/// The axis a division request asks for: a random one, the gradient of a field (the stress axis
/// where it vanishes), or the stress axis (division_axis).
Vec3f requested_axis(const Model& model, const World& world, std::uint32_t cell) {
  const std::uint32_t request = world.scratch.divide[cell];
  const Cells& c = world.cells;
  if (request & kDivisionRandomAxis) return random_unit(world.seed, world.step_index, c.slot[cell]);
  const std::uint32_t f = request >> 16;
  if ((request & kDivisionGradientAxis) && f < model.fields.size()) {
    const Vec3f g = gradient(model.fields[f], world.fields[f], {c.cx[cell], c.cy[cell], c.cz[cell]});
    const float len = std::sqrt(g[0] * g[0] + g[1] * g[1] + g[2] * g[2]);
    if (len > 1e-12f) return {g[0] / len, g[1] / len, g[2] / len};
  }
  return division_axis(world, cell);
}

/// Daughter B's attribute row: the mother's, then each behaviour's OnDivision rule.
void split_attributes(const Model& model, World& world, std::uint32_t a, std::uint32_t b) {
  const std::size_t stride = model.attribute_stride;
  std::vector<float>& v = world.cells.attributes;  // B's row exists (push_cell_record)
  for (std::size_t k = 0; k < stride; ++k) v[b * stride + k] = v[a * stride + k];
  for (const BehaviourInstance& inst : model.types[world.cells.type[a]].behaviours) {
    const Behaviour& beh = model.behaviours[inst.behaviour];
    for (std::size_t k = 0; k < beh.attributes.size(); ++k) {
      const std::size_t ka = a * stride + inst.attribute_offset + k;
      const std::size_t kb = b * stride + inst.attribute_offset + k;
      switch (beh.attributes[k].on_division) {
        case OnDivision::kCopy:
          break;
        case OnDivision::kSplit:
          v[ka] *= 0.5f;
          v[kb] = v[ka];
          break;
        case OnDivision::kReset:
          v[kb] = beh.attributes[k].initial;
          break;
      }
    }
  }
  const GraphProgram& graph = model.types[world.cells.type[a]].graph;
  for (std::size_t k = 0; k < graph.states.size(); ++k) {
    if (graph.states[k].reset_on_division)
      v[b * stride + graph.state_offset + k] = graph.states[k].initial;
  }
}

/// Splits `cell` into daughter A (in place, keeps the handle) and daughter B (appended).
/// Shells: the daughters start as the two halves of the mother, ellipsoids with semi-axes
/// (R, R, R/2) along the axis, each an affine image of the template with determinant R^3/2,
/// so their measured volumes sum to the mother's exactly; the shell constraints then round them
/// up. Each daughter particle k takes the mother's particle k velocity at half the mass, so the
/// linear momentum is conserved to round-off. Rest volume halves; type and parameters inherit.
bool divide_cell(const Model& model, World& world, std::uint32_t cell) {
  if (world.cells.size() >= model.max_cells) return false;
  Cells& c = world.cells;
  Particles& p = world.particles;
  const std::uint32_t type_index = c.type[cell];
  const CellType& type = model.types[type_index];
  const ShellTemplate& t = model.shells[type.shell];
  const Vec3f a = requested_axis(model, world, cell);
  const std::uint32_t b = c.begin[cell], n = c.count[cell];
  const float cx = c.cx[cell], cy = c.cy[cell], cz = c.cz[cell];
  const float rest_volume = 0.5f * c.rest_volume_um3[cell];
  const float scale = static_cast<float>(std::cbrt(rest_volume / t.volume_unit));
  const float radius = scale * t.particle_radius_unit;
  const std::uint32_t slot = alloc_slot(world);
  const auto dense_b = static_cast<std::uint32_t>(c.size());
  const auto begin_b = static_cast<std::uint32_t>(p.size());
  if (n == 1) {
    // The daughters (radius r_d = scale) just touch: placed closer, their overlap would be
    // resolved by the contact projection within one substep, and v = (x - p) / h would turn
    // that jump into a speed of r_d / h (thousands of um/s), scattering the tissue.
    const float off = scale;
    push_particle(world, cx - a[0] * off, cy - a[1] * off, cz - a[2] * off, p.vx[b], p.vy[b],
                  p.vz[b], p.inv_mass[b] * 2.0f, radius, dense_b);
    p.x[b] = cx + a[0] * off;
    p.y[b] = cy + a[1] * off;
    p.z[b] = cz + a[2] * off;
    p.inv_mass[b] *= 2.0f;
    p.radius_um[b] = radius;
  } else {
    const double vol =
        std::max(1e-9, kernels::measured_volume_um3(t, p.x.data(), p.y.data(), p.z.data(),
                                                    p.radius_um.data(), b, cx, cy, cz));
    const auto big_r = static_cast<float>(std::cbrt(vol / t.volume_unit));
    for (std::uint32_t k = 0; k < n; ++k) {
      const float ux = t.ux[k], uy = t.uy[k], uz = t.uz[k];
      const float ua = ux * a[0] + uy * a[1] + uz * a[2];
      const float px_ = ux - ua * a[0], py_ = uy - ua * a[1], pz_ = uz - ua * a[2];
      const float sb = -big_r * 0.5f * (1.0f - ua);
      const std::uint32_t q = b + k;
      push_particle(world, cx + big_r * px_ + sb * a[0], cy + big_r * py_ + sb * a[1],
                    cz + big_r * pz_ + sb * a[2], p.vx[q], p.vy[q], p.vz[q], p.inv_mass[q] * 2.0f,
                    radius, dense_b);
      const float sa = big_r * 0.5f * (1.0f + ua);
      p.x[q] = cx + big_r * px_ + sa * a[0];
      p.y[q] = cy + big_r * py_ + sa * a[1];
      p.z[q] = cz + big_r * pz_ + sa * a[2];
      p.px[q] = p.x[q];
      p.py[q] = p.y[q];
      p.pz[q] = p.z[q];
      p.inv_mass[q] *= 2.0f;
      p.radius_um[q] = radius;
    }
  }
  // Centres of the daughters (the next step recomputes them exactly), from the mother's volume.
  const float shift =
      n == 1 ? scale : 0.5f * static_cast<float>(std::cbrt(c.volume_um3[cell] / t.volume_unit));
  push_cell_record(model, world, type_index, slot, begin_b, n, scale, rest_volume);
  split_cell_columns(c, cell, dense_b);
  split_attributes(model, world, cell, dense_b);
  c.scale_um[cell] = scale;
  c.rest_volume_um3[cell] = rest_volume;
  c.last_division_s[cell] = c.last_division_s[dense_b] = static_cast<float>(world.time_s);
  c.cx[dense_b] = cx - a[0] * shift;
  c.cy[dense_b] = cy - a[1] * shift;
  c.cz[dense_b] = cz - a[2] * shift;
  c.cx[cell] = cx + a[0] * shift;
  c.cy[cell] = cy + a[1] * shift;
  c.cz[cell] = cz + a[2] * shift;
  return true;
}

/// Removes flagged cells, keeping the others' order, particle contiguity and handles (bonds to
/// removed cells go too).
void compact(World& world, std::size_t stride) {
  StepScratch& s = world.scratch;
  s.order.clear();
  for (std::uint32_t i = 0; i < world.cells.size(); ++i) {
    if (!s.remove_flag[i]) {
      s.order.push_back(i);
      continue;
    }
    const std::uint32_t slot = world.cells.slot[i];
    world.slot_generation[slot] += 1;
    world.slot_dense[slot] = kNoIndex;
    world.free_slots.push_back(slot);
  }
  reorder_cells(world, stride, s.order.data(), s.order.size());
}

/// Runs every behaviour of `phase`, in registry order, over the cells whose type has it.
void run_phase(const Model& model, World& world, Phase phase) {
  Cells& c = world.cells;
  const std::size_t nb = model.behaviours.size();
  const std::size_t stride = model.attribute_stride;
  assert(model.behaviour_slot.size() == model.types.size() * nb && "call compile_model");
  for (std::size_t b = 0; b < nb; ++b) {
    const Behaviour& beh = model.behaviours[b];
    if (beh.phase != phase) continue;
    BehaviourContext ctx{model, world, model.dt_s, {}, {}, static_cast<std::uint32_t>(b)};
    for (std::uint32_t i = 0; i < c.size(); ++i) {
      const std::int32_t slot = model.behaviour_slot[c.type[i] * nb + b];
      if (slot < 0) continue;
      const BehaviourInstance& inst =
          model.types[c.type[i]].behaviours[static_cast<std::size_t>(slot)];
      ctx.params = std::span<const float>(inst.params.data(), beh.params.size());
      ctx.attributes = std::span<float>(c.attributes.data() + i * stride + inst.attribute_offset,
                                        beh.attributes.size());
      beh.run(ctx, i);
    }
  }
  run_graph_phase(model, world, phase);
}

/// Each cell's role in this step's divisions (World::scratch.division_role), for the graphs'
/// division events: set as the engine divides, then, with the graphs' other per-cell step
/// values, carried through the death compaction. Daughter B has no bond events of its own and
/// the mother's neighbours.
void mark_division(World& world, std::uint32_t mother) {
  StepScratch& s = world.scratch;
  const std::size_t n = world.cells.size();
  s.division_role.resize(n, 0);
  s.division_role[mother] = 1;
  s.division_role.back() = 2;
  s.cell_events.resize(n, 0);
  s.neighbour_count.resize(n, s.neighbour_count[mother]);
}
template <class T>
void compact_step_column(std::vector<T>& v, const std::vector<std::uint32_t>& order) {
  for (std::size_t k = 0; k < order.size(); ++k) v[k] = v[order[k]];
  v.resize(order.size());
}
void compact_step_columns(World& world) {
  StepScratch& s = world.scratch;
  const std::vector<std::uint32_t>& order = s.order;  // kept cells, ascending
  compact_step_column(s.division_role, order);
  compact_step_column(s.cell_events, order);
  compact_step_column(s.neighbour_count, order);
}

/// The graphs' change_type requests of this step (StepScratch::change_type): the cell takes
/// the new type's parameters, and its attribute row restarts at the new type's initial values
/// (its behaviours' and graph's state). Its shell, size and bonds stay (compile allows only a
/// type of the same particle count).
void apply_type_changes(const Model& model, World& world) {
  Cells& c = world.cells;
  const std::vector<std::uint32_t>& to = world.scratch.change_type;
  for (std::uint32_t i = 0; i < c.size(); ++i) {
    if (to[i] == kNoIndex || to[i] == c.type[i]) continue;
    c.type[i] = to[i];
    reset_attribute_row(model, world, i);
  }
}

}  // namespace

void run_biology(const Model& model, World& world, StepContext& ctx) {
  Cells& c = world.cells;
  StepScratch& s = world.scratch;
  const std::size_t n = c.size();

  // Cells sample their type's field at the centre (output, and what behaviours may read).
  for (std::size_t i = 0; i < n; ++i) {
    const CellType& type = model.types[c.type[i]];
    if (type.field < model.fields.size()) {
      c.field_value[i] =
          sample(model.fields[type.field], world.fields[type.field], {c.cx[i], c.cy[i], c.cz[i]});
    }
  }

  // Growth, then division and death requests (behaviour.hpp's phases).
  s.remove_flag.assign(n, 0);
  s.divide.assign(n, 0);
  run_phase(model, world, Phase::kGrow);
  run_phase(model, world, Phase::kDecide);
  run_phase(model, world, Phase::kPropagate);

  // The engine executes the requests in dense order (so deterministically).
  bool any_division = false, any_death = false;
  for (std::uint32_t i = 0; i < n; ++i) any_death = any_death || s.remove_flag[i] != 0;
  s.division_role.assign(n, 0);
  for (std::uint32_t i = 0; i < n; ++i) {
    if (!s.divide[i]) continue;
    if (!divide_cell(model, world, i)) break;
    mark_division(world, i);
    any_division = true;
    ++ctx.divisions;
  }
  // Divided mothers lose their bonds (they re-form next step within the cohesion distance).
  if (any_division) {
    const Bonds& b = world.bonds;
    auto divided = [&](std::uint32_t cell) { return cell < n && s.divide[cell] != 0; };
    compact_bonds(world.bonds,
                  [&](std::size_t k) { return !divided(b.cell_a[k]) && !divided(b.cell_b[k]); });
  }
  if (any_death) {
    s.remove_flag.resize(c.size(), 0);
    for (std::uint32_t f : s.remove_flag) ctx.deaths += f ? 1 : 0;
    compact(world, model.attribute_stride);
    compact_step_columns(world);
  }
  s.division_role.resize(c.size(), 0);
  s.change_type.assign(c.size(), kNoIndex);

  // Forces and emission on the new population; requests made now are ignored.
  s.divide.assign(c.size(), 0);
  s.remove_flag.assign(c.size(), 0);
  run_phase(model, world, Phase::kAct);
  apply_type_changes(model, world);
}

}  // namespace boodle::sim::detail
