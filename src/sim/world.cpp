#include "boodle/sim/world.hpp"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <numbers>
#include <type_traits>

#include "boodle/sim/fields.hpp"
#include "internal.hpp"
#include "kernels/geometry.hpp"

namespace boodle::sim {

namespace detail {

std::uint32_t alloc_slot(World& world) {
  if (!world.free_slots.empty()) {
    const std::uint32_t s = world.free_slots.back();
    world.free_slots.pop_back();
    return s;
  }
  world.slot_generation.push_back(0);
  world.slot_dense.push_back(kNoIndex);
  return static_cast<std::uint32_t>(world.slot_generation.size() - 1);
}

void push_cell_record(const Model& model, World& world, std::uint32_t type, std::uint32_t slot,
                      std::uint32_t begin, std::uint32_t count, float scale_um,
                      float rest_volume_um3) {
  Cells& c = world.cells;
  const auto dense = static_cast<std::uint32_t>(c.size());
  world.slot_dense[slot] = dense;
  for_each_cell_column(c, [&](auto& v, const CellColumn& col) {
    using T = typename std::decay_t<decltype(v)>::value_type;
    v.resize(v.size() + (col.attribute_rows ? model.attribute_stride : 1),
             static_cast<T>(col.initial));
  });
  c.begin[dense] = begin;
  c.count[dense] = count;
  c.type[dense] = type;
  c.slot[dense] = slot;
  c.scale_um[dense] = scale_um;
  c.rest_volume_um3[dense] = rest_volume_um3;
  c.volume_um3[dense] = rest_volume_um3;
  reset_attribute_row(model, world, dense);
}

void reset_attribute_row(const Model& model, World& world, std::uint32_t cell) {
  Cells& c = world.cells;
  const std::size_t row = std::size_t{cell} * model.attribute_stride;
  std::fill_n(c.attributes.begin() + static_cast<std::ptrdiff_t>(row), model.attribute_stride,
              0.0f);
  const CellType& type = model.types[c.type[cell]];
  for (const BehaviourInstance& inst : type.behaviours) {
    const Behaviour& b = model.behaviours[inst.behaviour];
    for (std::size_t k = 0; k < b.attributes.size(); ++k)
      c.attributes[row + inst.attribute_offset + k] = b.attributes[k].initial;
  }
  for (std::size_t k = 0; k < type.graph.states.size(); ++k)
    c.attributes[row + type.graph.state_offset + k] = type.graph.states[k].initial;
}

void split_cell_columns(Cells& c, std::uint32_t a, std::uint32_t b) {
  for_each_cell_column(c, [&](auto& v, const CellColumn& col) {
    using T = typename std::decay_t<decltype(v)>::value_type;
    switch (col.on_division) {
      case ColumnOnDivision::kCopy:
        v[b] = v[a];
        break;
      case ColumnOnDivision::kSplit:
        if constexpr (std::is_floating_point_v<T>) {
          v[a] *= 0.5f;
          v[b] = v[a];
        } else {
          assert(false && "an amount that splits is a float column");
        }
        break;
      case ColumnOnDivision::kResetBoth:
        v[a] = static_cast<T>(col.initial);
        break;
      case ColumnOnDivision::kResetB:      // B's new row holds the initial value
      case ColumnOnDivision::kDivision:    // the division writes it
      case ColumnOnDivision::kBehaviours:  // biology's split_attributes
        break;
    }
  });
}

void push_particle(World& world, float x, float y, float z, float vx, float vy, float vz,
                   float inv_mass, float radius_um, std::uint32_t cell) {
  Particles& p = world.particles;
  p.x.push_back(x), p.y.push_back(y), p.z.push_back(z);
  p.px.push_back(x), p.py.push_back(y), p.pz.push_back(z);  // the substep starts here
  p.vx.push_back(vx), p.vy.push_back(vy), p.vz.push_back(vz);
  p.inv_mass.push_back(inv_mass), p.radius_um.push_back(radius_um);
  p.cell.push_back(cell);
}

}  // namespace detail

namespace {

template <class V>
void reserve_all(std::size_t n, V& v) {
  v.reserve(n);
}
template <class V, class... Rest>
void reserve_all(std::size_t n, V& v, Rest&... rest) {
  v.reserve(n);
  reserve_all(n, rest...);
}

void reserve_world(const Model& model, World& world) {
  int max_n = 1;
  for (const CellType& t : model.types) max_n = std::max(max_n, t.particles);
  const std::size_t cells = std::max<std::size_t>(model.max_cells, model.cells.size());
  const std::size_t parts = cells * static_cast<std::size_t>(max_n);
  for_each_particle_column(world.particles, [parts](auto& v, StateColumn) { v.reserve(parts); });
  for_each_cell_column(world.cells, [&](auto& v, const CellColumn& col) {
    v.reserve(col.attribute_rows ? cells * model.attribute_stride : cells);
  });
  const std::size_t bonds = cells * kMaxBondsPerCell / 2;
  for_each_bond_column(world.bonds, [bonds](auto& v, StateColumn) { v.reserve(bonds); });
  reserve_all(cells, world.slot_generation, world.slot_dense, world.free_slots);
  StepScratch& s = world.scratch;
  reserve_all(parts + 1, s.nbr_start);
  reserve_all(parts, s.dx, s.dy, s.dz);
  reserve_all(parts, s.active_prev, s.active_next);
  s.candidates.reserve(256);
  reserve_all(cells, s.cell_key);
  s.cell_radius.reserve(cells);
  s.cell_sorted_sphere.reserve(4 * cells);
  s.chunk_nbr.reserve(cells / detail::kCellGrain + 1);  // chunks hold >= kCellGrain cells
  reserve_all(parts * 4, s.nbr);
  reserve_all(cells, s.cell_sorted);
  s.cell_bucket_start.reserve(4 * cells + 4097);  // dense grid <= max(4n, 4096) buckets
  s.partner.reserve(cells * kMaxBondsPerCell);
  reserve_all(cells, s.divide, s.remove_flag, s.remap, s.order, s.old_begin, s.new_begin);
  reserve_all(cells, s.graph_cells, s.division_role, s.cell_events, s.neighbour_count,
              s.change_type);
  std::size_t graph_registers = 0;
  for (const CellType& t : model.types)
    graph_registers = std::max<std::size_t>(graph_registers, t.graph.registers);
  s.graph_registers.reserve(cells * graph_registers);
  s.sort_keys.reserve(cells);
  s.tmp_f.reserve(std::max(parts, cells * model.attribute_stride));
  reserve_all(std::max(parts, cells), s.tmp_u, s.tmp_h);
  s.collider_force.reserve(parts);
  s.mesh_skip.reserve(parts);
  const bool dynamic = std::any_of(model.colliders.begin(), model.colliders.end(),
                                   [](const Collider& k) { return k.dynamic; });
  if (dynamic)
    s.body_sums.reserve((parts / detail::kParticleGrain + 1) * model.colliders.size() * 4);
}

/// One body per dynamic collider, at its placement and initial velocity.
void init_bodies(const Model& model, World& world) {
  Bodies& b = world.bodies;
  for (std::size_t k = 0; k < model.colliders.size(); ++k) {
    const Collider& c = model.colliders[k];
    if (!c.dynamic) continue;
    Vec3f at = c.center_um;
    if (c.kind == ColliderKind::kBox) {
      for (std::size_t a = 0; a < 3; ++a) at[a] = 0.5f * (c.min_um[a] + c.max_um[a]);
    }
    b.collider.push_back(static_cast<std::uint32_t>(k));
    b.x.push_back(at[0]), b.y.push_back(at[1]), b.z.push_back(at[2]);
    b.px.push_back(at[0]), b.py.push_back(at[1]), b.pz.push_back(at[2]);
    b.vx.push_back(c.velocity_um_per_s[0]);
    b.vy.push_back(c.velocity_um_per_s[1]);
    b.vz.push_back(c.velocity_um_per_s[2]);
    b.contacts.push_back(0);
  }
}

}  // namespace

World make_world(const Model& model, std::uint64_t seed) {
  World world;
  world.seed = seed;
  reserve_world(model, world);
  init_bodies(model, world);
  world.fields.resize(model.fields.size());
  for (std::size_t f = 0; f < model.fields.size(); ++f)
    init_field(model.fields[f], world.fields[f]);
  for (const InitialCell& c : model.cells) {
    add_cell(model, world, c.type, c.position_um, c.velocity_um_per_s, c.radius_um);
  }
  update_cell_geometry(model, world);
  return world;
}

CellHandle add_cell(const Model& model, World& world, std::uint32_t type_index, Vec3f center,
                    Vec3f velocity, float radius_um) {
  if (world.cells.size() >= model.max_cells || type_index >= model.types.size()) return {};
  const CellType& type = model.types[type_index];
  const ShellTemplate& t = model.shells[type.shell];
  float scale = type.rest_scale_um;
  if (radius_um > 0)
    scale = type.particles == 1 ? radius_um : radius_um / (1.0f + t.particle_radius_unit);
  const float rest_volume =
      static_cast<float>(std::pow(static_cast<double>(scale), 3) * t.volume_unit);
  const float mass = type.density_pg_per_um3 * rest_volume;
  const float inv_mass = static_cast<float>(t.particles) / mass;
  const std::uint32_t slot = detail::alloc_slot(world);
  const auto dense = static_cast<std::uint32_t>(world.cells.size());
  const auto begin = static_cast<std::uint32_t>(world.particles.size());
  for (int i = 0; i < t.particles; ++i) {
    const auto k = static_cast<std::size_t>(i);
    detail::push_particle(world, center[0] + scale * t.ux[k], center[1] + scale * t.uy[k],
                          center[2] + scale * t.uz[k], velocity[0], velocity[1], velocity[2],
                          inv_mass, scale * t.particle_radius_unit, dense);
  }
  detail::push_cell_record(model, world, type_index, slot, begin,
                           static_cast<std::uint32_t>(t.particles), scale, rest_volume);
  world.cells.cx[dense] = center[0];
  world.cells.cy[dense] = center[1];
  world.cells.cz[dense] = center[2];
  return {slot, world.slot_generation[slot]};
}

std::uint32_t dense_index(const World& world, CellHandle h) {
  if (h.index >= world.slot_generation.size()) return kNoIndex;
  if (world.slot_generation[h.index] != h.generation) return kNoIndex;
  return world.slot_dense[h.index];
}

CellHandle handle_of(const World& world, std::uint32_t dense) {
  const std::uint32_t slot = world.cells.slot[dense];
  return {slot, world.slot_generation[slot]};
}

void update_cell_geometry(const Model& model, World& world) {
  Cells& c = world.cells;
  const Particles& p = world.particles;
  for (std::size_t i = 0; i < c.size(); ++i) {
    const std::uint32_t b = c.begin[i];
    const auto o = kernels::cell_centre<kernels::CentreSum::kDouble>(p.x.data(), p.y.data(),
                                                                     p.z.data(), b, c.count[i]);
    c.cx[i] = static_cast<float>(o[0]);
    c.cy[i] = static_cast<float>(o[1]);
    c.cz[i] = static_cast<float>(o[2]);
    const ShellTemplate& t = model.shells[model.types[c.type[i]].shell];
    c.volume_um3[i] = static_cast<float>(kernels::measured_volume_um3(
        t, p.x.data(), p.y.data(), p.z.data(), p.radius_um.data(), b, o[0], o[1], o[2]));
  }
}

std::array<double, 3> linear_momentum(const World& world) {
  const Particles& p = world.particles;
  std::array<double, 3> m{0, 0, 0};
  for (std::size_t i = 0; i < p.size(); ++i) {
    if (p.inv_mass[i] <= 0) continue;
    const double mass = 1.0 / static_cast<double>(p.inv_mass[i]);
    m[0] += mass * p.vx[i];
    m[1] += mass * p.vy[i];
    m[2] += mass * p.vz[i];
  }
  return m;
}

std::array<double, 3> linear_momentum(const Model& model, const World& world) {
  std::array<double, 3> m = linear_momentum(world);
  const Bodies& b = world.bodies;
  for (std::size_t k = 0; k < b.size(); ++k) {
    const double mass = model.colliders[b.collider[k]].mass_pg;
    m[0] += mass * b.vx[k];
    m[1] += mass * b.vy[k];
    m[2] += mass * b.vz[k];
  }
  return m;
}

double kinetic_energy(const World& world) {
  const Particles& p = world.particles;
  double e = 0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    if (p.inv_mass[i] <= 0) continue;
    const double v2 =
        double(p.vx[i]) * p.vx[i] + double(p.vy[i]) * p.vy[i] + double(p.vz[i]) * p.vz[i];
    e += 0.5 * v2 / p.inv_mass[i];
  }
  return e;
}

double elastic_energy(const Model& model, const World& world) {
  const Particles& p = world.particles;
  const Cells& c = world.cells;
  double e = 0;
  for (std::size_t i = 0; i < c.size(); ++i) {
    const CellType& type = model.types[c.type[i]];
    const ShellTemplate& t = model.shells[type.shell];
    const std::uint32_t b = c.begin[i];
    for (std::size_t k = 0; k < t.edge_a.size(); ++k) {
      const std::uint32_t ia = b + t.edge_a[k], ib = b + t.edge_b[k];
      const double dx = p.x[ia] - p.x[ib], dy = p.y[ia] - p.y[ib], dz = p.z[ia] - p.z[ib];
      const double cst = std::sqrt(dx * dx + dy * dy + dz * dz) - t.edge_length[k] * c.scale_um[i];
      e += 0.5 * cst * cst / type.edge_compliance;
    }
  }
  return e;
}

Hash128 state_hash(const World& world) {
  Hasher h;
  auto put = [&h](const auto& v) {
    const std::uint64_t n = v.size();
    h.update_pod(n);
    if (n) h.update(v.data(), n * sizeof(v[0]));
  };
  // Declaration order of each column list (world.hpp), the evolving columns only.
  auto put_hashed = [&put](const auto& v, const auto& col) {
    if (col.hashed) put(v);
  };
  for_each_particle_column(world.particles, put_hashed);
  for_each_cell_column(world.cells, put_hashed);
  for_each_bond_column(world.bonds, put_hashed);
  const Bodies& rb = world.bodies;
  put(rb.x), put(rb.y), put(rb.z), put(rb.vx), put(rb.vy), put(rb.vz), put(rb.contacts);
  for (const FieldState& f : world.fields) put(f.value);
  h.update_pod(world.time_s);
  h.update_pod(world.step_index);
  return h.digest();
}

}  // namespace boodle::sim
