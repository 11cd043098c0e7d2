/// The step of the cell world, read top to bottom like the algorithm:
/// XPBD substeps (Macklin, Mueller & Chentanez 2016; Macklin et al. 2019 "Small Steps"), then
/// stress from the constraint multipliers, bond breaking, biology and the morphogen fields.

#include "boodle/sim/step.hpp"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <limits>
#include <utility>

#include "boodle/sim/fields.hpp"
#include "internal.hpp"
#include "kernels/geometry.hpp"
#include "kernels/shape_matching.hpp"
#include "kernels/xpbd.hpp"

namespace boodle::sim {

namespace {

using detail::kCellGrain;
using detail::kParticleGrain;
using detail::parallel;

std::size_t colliders_now(const Model& model, const World& world, double t,
                          kernels::ColliderNow* out) {
  const std::size_t n = std::min(model.colliders.size(), kMaxColliders);
  std::size_t body = 0;
  for (std::size_t k = 0; k < n; ++k) {
    const Collider& c = model.colliders[k];
    kernels::ColliderNow& o = out[k];
    o.kind = c.kind;
    o.inside = c.inside;
    o.dynamic = false;
    assert(c.kind != ColliderKind::kMesh || c.mesh < model.meshes.size());
    assert(!c.dynamic || c.mass_pg > 0);
    o.mesh = c.kind == ColliderKind::kMesh ? &model.meshes[c.mesh] : nullptr;
    o.band = c.band_um;
    o.w_body = o.w_split = 0;
    const float tt = static_cast<float>(t);
    o.cx = c.center_um[0] + c.velocity_um_per_s[0] * tt;
    o.cy = c.center_um[1] + c.velocity_um_per_s[1] * tt;
    o.cz = c.center_um[2] + c.velocity_um_per_s[2] * tt;
    o.radius = c.sphere_radius_at(t);
    o.nx = c.normal[0];
    o.ny = c.normal[1];
    o.nz = c.normal[2];
    o.offset = c.offset_um;
    for (std::size_t a = 0; a < 3; ++a) {
      o.lo[a] = c.min_um[a] + c.velocity_um_per_s[a] * tt;
      o.hi[a] = c.max_um[a] + c.velocity_um_per_s[a] * tt;
    }
    if (c.dynamic) {  // a rigid body: placed where the World has it
      const Bodies& b = world.bodies;
      const float at[3] = {b.x[body], b.y[body], b.z[body]};
      o.dynamic = true;
      o.cx = at[0], o.cy = at[1], o.cz = at[2];
      o.radius = c.radius_um;
      for (std::size_t a = 0; a < 3; ++a) {
        const float half = 0.5f * (c.max_um[a] - c.min_um[a]);
        o.lo[a] = at[a] - half;
        o.hi[a] = at[a] + half;
      }
      o.w_body = 1.0f / c.mass_pg;
      o.w_split = o.w_body * static_cast<float>(std::max<std::uint32_t>(1, b.contacts[body]));
      ++body;
    }
  }
  return n;
}

/// Stage: predict the rigid bodies, p = x, v += h g, x += h v ([Small] Alg. 1, as particles).
void predict_bodies(const Model& model, World& world, float h) {
  Bodies& b = world.bodies;
  const Vec3f g = model.gravity_um_per_s2;
  for (std::size_t k = 0; k < b.size(); ++k) {
    b.vx[k] += g[0] * h, b.vy[k] += g[1] * h, b.vz[k] += g[2] * h;
    b.px[k] = b.x[k], b.py[k] = b.y[k], b.pz[k] = b.z[k];
    b.x[k] += h * b.vx[k], b.y[k] += h * b.vy[k], b.z[k] += h * b.vz[k];
  }
}

/// Keeps body k (collider `col`) clear of the kinematic colliders, which are infinitely heavy: a
/// sphere body as a particle of its radius ([PBD] Sec. 4.4, kernels::collide); a box body from
/// planes only, through its support point along the normal.
void collide_body(const Model& model, World& world, std::size_t k, std::size_t col,
                  const kernels::ColliderNow* colliders, std::size_t ncol) {
  Bodies& b = world.bodies;
  const Collider& body = model.colliders[col];
  for (std::size_t j = 0; j < ncol; ++j) {
    const kernels::ColliderNow& c = colliders[j];
    if (c.dynamic) continue;  // body-body contacts are not modelled
    if (body.kind == ColliderKind::kSphere) {
      kernels::collide(&c, 1, b.x[k], b.y[k], b.z[k], body.radius_um, 1.0f / body.mass_pg,
                       nullptr);
    } else if (c.kind == ColliderKind::kPlane) {
      const float support = 0.5f * (std::abs(c.nx) * (body.max_um[0] - body.min_um[0]) +
                                    std::abs(c.ny) * (body.max_um[1] - body.min_um[1]) +
                                    std::abs(c.nz) * (body.max_um[2] - body.min_um[2]));
      const float gap = c.nx * b.x[k] + c.ny * b.y[k] + c.nz * b.z[k] - c.offset - support;
      if (gap < 0.0f) b.x[k] -= gap * c.nx, b.y[k] -= gap * c.ny, b.z[k] -= gap * c.nz;
    }
  }
}

/// Stage: each body takes the sum of its contacts' corrections, added chunk by chunk in chunk
/// order (the chunks do not depend on the thread count), is kept clear of the kinematic
/// colliders, then v = (x - p) / h, damped.
void finish_bodies(const Model& model, World& world, std::size_t chunks, float h, float damp,
                   const kernels::ColliderNow* colliders, std::size_t ncol) {
  Bodies& b = world.bodies;
  const double* sums = world.scratch.body_sums.data();
  const std::size_t nk = std::min(model.colliders.size(), kMaxColliders);
  const float inv_h = 1.0f / h;
  for (std::size_t k = 0; k < b.size(); ++k) {
    const std::size_t col = b.collider[k];
    double sx = 0, sy = 0, sz = 0, n = 0;
    for (std::size_t c = 0; c < chunks; ++c) {
      const double* s = sums + 4 * (c * nk + col);
      sx += s[0], sy += s[1], sz += s[2], n += s[3];
    }
    b.x[k] += static_cast<float>(sx);
    b.y[k] += static_cast<float>(sy);
    b.z[k] += static_cast<float>(sz);
    b.contacts[k] = static_cast<std::uint32_t>(n);
    collide_body(model, world, k, col, colliders, ncol);
    b.vx[k] = (b.x[k] - b.px[k]) * inv_h * damp;
    b.vy[k] = (b.y[k] - b.py[k]) * inv_h * damp;
    b.vz[k] = (b.z[k] - b.pz[k]) * inv_h * damp;
  }
}

/// The kernels' view of the particle arrays.
kernels::ParticleView view_of(Particles& p) {
  return {p.x.data(),  p.y.data(),  p.z.data(),  p.px.data(),       p.py.data(),       p.pz.data(),
          p.vx.data(), p.vy.data(), p.vz.data(), p.inv_mass.data(), p.radius_um.data()};
}

/// Lane-major copies of up to kShellLanes shells (X[k * width + l]: particle k of lane l) and the
/// solver's gradient scratch, on the stack of each chunk.
struct ShellBuffers {
  static constexpr std::size_t kSize =
      static_cast<std::size_t>(kernels::kLaneMaxParticles) * kernels::kShellLanes;
  alignas(64) float X[kSize], Y[kSize], Z[kSize], GX[kSize], GY[kSize], GZ[kSize];
};

/// A shell solve's measurements into the cell's stress, pressure and volume.
void record_shell(Cells& c, std::size_t i, const ShellTemplate& t,
                  const kernels::ShellSolveResult& r, float inv_h2) {
  c.stress[i] = 1.0f + r.strain_sum / static_cast<float>(t.edge_a.size());
  c.tensile_stress[i] = 1.0f + r.tensile_strain_max;
  // lambda_V / h^2 is the pressure ([XPBD]: force = lambda grad C / h^2).
  c.pressure[i] = r.volume_lambda * inv_h2;
  c.volume_um3[i] = r.volume_um3;
}

/// Projects the shells of the cells [i, i + lanes) of one type, n particles each, through the
/// `width`-lane kernel (unused lanes repeat the first cell), then shape matching where the type
/// uses it.
void solve_shell_run(const Model& model, World& world, std::size_t i, std::size_t lanes,
                     std::size_t width, float inv_h2, bool record_stress, ShellBuffers& buf) {
  Particles& p = world.particles;
  Cells& c = world.cells;
  const CellType& type = model.types[c.type[i]];
  const ShellTemplate& t = model.shells[type.shell];
  const bool matching = type.shape_model == ShapeModel::kShapeMatching;
  const float edge_at = type.edge_compliance * inv_h2;
  // Shape-matched cells have no volume constraint (infinite compliance: lambda = 0).
  const float vol_at =
      matching ? std::numeric_limits<float>::infinity() : type.volume_compliance * inv_h2;
  const std::size_t n = static_cast<std::size_t>(t.particles);
  kernels::ShellLanes in;
  for (std::size_t l = 0; l < width; ++l) {
    const std::size_t cell = i + (l < lanes ? l : 0);
    const std::uint32_t pb = c.begin[cell];
    in.scale_um[l] = c.scale_um[cell];
    in.inv_scale[l] = 1.0f / c.scale_um[cell];
    in.rest_volume_um3[l] = c.rest_volume_um3[cell];
    in.w[l] = p.inv_mass[pb];
    for (std::size_t k = 0; k < n; ++k) {
      buf.X[k * width + l] = p.x[pb + k];
      buf.Y[k * width + l] = p.y[pb + k];
      buf.Z[k * width + l] = p.z[pb + k];
    }
  }
  kernels::ShellSolveResult out[kernels::kShellLanes];
  if (width == kernels::kShellLanes) {
    kernels::solve_shell_x8(t, in, edge_at, vol_at, buf.X, buf.Y, buf.Z, buf.GX, buf.GY, buf.GZ,
                            out);
  } else {
    kernels::solve_shell_lanes<1>(t, in, edge_at, vol_at, buf.X, buf.Y, buf.Z, buf.GX, buf.GY,
                                  buf.GZ, out);
  }
  for (std::size_t l = 0; l < lanes; ++l) {
    const std::size_t cell = i + l;
    const std::uint32_t pb = c.begin[cell];
    for (std::size_t k = 0; k < n; ++k) {
      p.x[pb + k] = buf.X[k * width + l];
      p.y[pb + k] = buf.Y[k * width + l];
      p.z[pb + k] = buf.Z[k * width + l];
    }
    if (matching) {
      kernels::shape_match(t, c.scale_um[cell], p.inv_mass[pb], type.shape_compliance * inv_h2, pb,
                           c.count[cell], p.x.data(), p.y.data(), p.z.data());
    }
    if (record_stress) record_shell(c, cell, t, out[l], inv_h2);
  }
}

/// Stage: predict every particle and project every cell's shell (edges + volume). Cells own
/// disjoint particle ranges, so the per-cell Gauss-Seidel is deterministic under threads.
/// Runs of up to kShellLanes cells of one type go through the SIMD lane kernel together.
void predict_and_solve_shells(const Model& model, World& world, float h, bool record_stress,
                              const ParallelFor& pool) {
  Particles& p = world.particles;
  const Cells& c = world.cells;
  const float inv_h2 = 1.0f / (h * h);
  static_assert(kCellGrain % kernels::kShellLanes == 0);
  parallel(pool, c.size(), kCellGrain, [&](std::size_t b, std::size_t e) {
    ShellBuffers buf;
    const kernels::ParticleView view = view_of(p);
    for (std::size_t i = b; i < e; ++i)
      kernels::predict(c.begin[i], c.begin[i] + c.count[i], view, model.gravity_um_per_s2, h);
    std::size_t i = b;
    while (i < e) {
      const ShellTemplate& t = model.shells[model.types[c.type[i]].shell];
      if (t.edge_a.empty()) {
        ++i;
        continue;
      }
      // A run of same-type cells: 8 lanes when at least 4 are available, else one at a time
      // (identical per-cell maths either way).
      std::size_t run = 0;
      while (run < kernels::kShellLanes && i + run < e && c.type[i + run] == c.type[i]) ++run;
      const bool wide = t.particles <= kernels::kLaneMaxParticles && run >= 4;
      const std::size_t lanes = wide ? run : 1;
      solve_shell_run(model, world, i, lanes, wide ? kernels::kShellLanes : 1, inv_h2,
                      record_stress, buf);
      i += lanes;
    }
  });
}

/// Stage: cohesion bonds, Gauss-Seidel in bond order (serial: bonds couple cells).
void solve_bonds(const Model& model, World& world, float h) {
  Particles& p = world.particles;
  Bonds& b = world.bonds;
  const Cells& c = world.cells;
  const float alpha = model.cohesion_compliance / (h * h);
  const float inv_h2 = 1.0f / (h * h);
  for (std::size_t k = 0; k < b.size(); ++k) {
    const std::uint32_t pa = c.begin[b.cell_a[k]] + b.local_a[k];
    const std::uint32_t pb = c.begin[b.cell_b[k]] + b.local_b[k];
    const float dl = kernels::solve_bond(p.x.data(), p.y.data(), p.z.data(), p.inv_mass.data(), pa,
                                         pb, p.radius_um[pa] + p.radius_um[pb], alpha);
    b.tension[k] = -dl * inv_h2;
  }
}

/// Stage: Jacobi contacts, then colliders and the velocity update, per particle. Rigid-body
/// corrections go to per-chunk slots of scratch.body_sums; returns the chunk count.
/// record_force: keep each particle's collider force (the last substep).
std::size_t solve_contacts_and_finish(World& world, float h, float damp, float max_push,
                                      const kernels::ColliderNow* colliders, std::size_t ncol,
                                      bool record_force, const ParallelFor& pool) {
  Particles& p = world.particles;
  StepScratch& s = world.scratch;
  const float inv_h = 1.0f / h;
  const std::size_t chunks = (p.size() + kParticleGrain - 1) / kParticleGrain;
  const bool bodies = world.bodies.size() > 0;
  if (bodies) s.body_sums.resize(std::max(s.body_sums.size(), chunks * ncol * 4));
  if (record_force) s.collider_force.resize(p.size());
  const kernels::ParticleView view = view_of(p);
  const kernels::ContactView contacts{s.nbr_start.data(),   s.nbr.data(), s.active_prev.data(),
                                      s.active_next.data(), s.dx.data(),  s.dy.data(),
                                      s.dz.data(),        max_push};
  parallel(pool, p.size(), kParticleGrain,
           [&](std::size_t b, std::size_t e) { kernels::gather_contacts(b, e, view, contacts); });
  std::swap(s.active_prev, s.active_next);
  parallel(pool, p.size(), kParticleGrain, [&](std::size_t b, std::size_t e) {
    kernels::ColliderPass pass{colliders, ncol, nullptr,
                               s.mesh_skip.empty() ? nullptr : s.mesh_skip.data(),
                               record_force ? s.collider_force.data() : nullptr};
    if (bodies) {
      pass.body_sums = s.body_sums.data() + (b / kParticleGrain) * ncol * 4;
      std::fill(pass.body_sums, pass.body_sums + ncol * 4, 0.0);
    }
    kernels::finish_substep(b, e, view, contacts, pass, inv_h, damp);
  });
  return chunks;
}

/// Once per step: the cells too far from a mesh collider to reach it in this step skip its
/// per-particle queries (bit k of scratch.mesh_skip: collider k). A particle is tested only
/// within r + band of the surface, and moves less than band per substep (the mesh side rule's
/// assumption), so a cell whose bounding sphere stays farther than band * substeps, plus the
/// mesh's own travel, from the surface cannot touch it: the result is the same as testing.
void mark_far_from_meshes(const Model& model, World& world, const ParallelFor& pool) {
  StepScratch& s = world.scratch;
  const std::size_t ncol = std::min(model.colliders.size(), kMaxColliders);
  bool any = false;
  for (std::size_t k = 0; k < ncol; ++k) any = any || model.colliders[k].kind == ColliderKind::kMesh;
  if (!any) {
    s.mesh_skip.clear();
    return;
  }
  const Cells& c = world.cells;
  s.mesh_skip.resize(world.particles.size());
  const auto substeps = static_cast<float>(std::max(1, model.substeps));
  const auto t = static_cast<float>(world.time_s);
  const auto dt = static_cast<float>(model.dt_s);
  parallel(pool, c.size(), kCellGrain, [&](std::size_t b, std::size_t e) {
    for (std::size_t i = b; i < e; ++i) {
      std::uint16_t mask = 0;
      for (std::size_t k = 0; k < ncol; ++k) {
        const Collider& col = model.colliders[k];
        if (col.kind != ColliderKind::kMesh) continue;
        const Vec3f& v = col.velocity_um_per_s;
        const float travel = std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]) * dt;
        const float reach = s.cell_radius[i] + col.band_um * substeps + travel;
        kernels::MeshHit hit;
        if (!kernels::closest_on_mesh(model.meshes[col.mesh], c.cx[i] - col.center_um[0] - v[0] * t,
                                      c.cy[i] - col.center_um[1] - v[1] * t,
                                      c.cz[i] - col.center_um[2] - v[2] * t, reach, hit))
          mask = static_cast<std::uint16_t>(mask | (1u << k));
      }
      std::fill_n(s.mesh_skip.begin() + c.begin[i], c.count[i], mask);
    }
  });
}

/// Per cell, the sum of its particles' collider forces (Cells::collider_force), before the
/// biology stage, so behaviours can read it; divisions split it between the daughters.
void gather_collider_force(World& world, const ParallelFor& pool) {
  Cells& c = world.cells;
  const float* f = world.scratch.collider_force.data();
  parallel(pool, c.size(), kCellGrain * 4, [&](std::size_t b, std::size_t e) {
    for (std::size_t i = b; i < e; ++i) {
      float sum = 0;
      for (std::uint32_t k = c.begin[i]; k < c.begin[i] + c.count[i]; ++k) sum += f[k];
      c.collider_force[i] = sum;
    }
  });
}

/// Cell centres (and N = 1 volumes), per cell.
void update_centres(const Model& model, World& world, const ParallelFor& pool) {
  Cells& c = world.cells;
  const Particles& p = world.particles;
  parallel(pool, c.size(), kCellGrain * 4, [&](std::size_t b, std::size_t e) {
    for (std::size_t i = b; i < e; ++i) {
      const std::uint32_t pb = c.begin[i];
      const auto o = kernels::cell_centre<kernels::CentreSum::kFromFirst>(
          p.x.data(), p.y.data(), p.z.data(), pb, c.count[i]);
      c.cx[i] = o[0];
      c.cy[i] = o[1];
      c.cz[i] = o[2];
      const ShellTemplate& t = model.shells[model.types[c.type[i]].shell];
      if (t.tri_a.empty()) {
        const float r = p.radius_um[pb];
        c.volume_um3[i] = static_cast<float>(t.volume_unit) * r * r * r;
      }
    }
  });
}

/// N = 1 cells have no shell: their tensile stress comes from their bonds' multipliers,
/// eps = alpha * f / r (the stretch the bond force would cause in the cell's own compliance).
void centre_cell_stress(const Model& model, World& world) {
  Cells& c = world.cells;
  const Bonds& b = world.bonds;
  for (std::size_t i = 0; i < c.size(); ++i) {
    if (model.shells[model.types[c.type[i]].shell].edge_a.empty())
      c.tensile_stress[i] = c.stress[i] = 1;
  }
  const Particles& p = world.particles;
  for (std::size_t k = 0; k < b.size(); ++k) {
    for (const std::uint32_t cell : {b.cell_a[k], b.cell_b[k]}) {
      const CellType& type = model.types[c.type[cell]];
      if (!model.shells[type.shell].edge_a.empty()) continue;
      const float eps = type.edge_compliance * b.tension[k] / p.radius_um[c.begin[cell]];
      c.stress[cell] += eps;
      c.tensile_stress[cell] += std::max(0.0f, eps);
    }
  }
}

}  // namespace

void step(const Model& model, World& world, StepContext& ctx) {
  const ParallelFor& pool = *ctx.pool;
  // compile_model refuses more (kMaxColliders: the stack array below and the 16-bit mesh mask).
  assert(model.colliders.size() <= kMaxColliders);
  ctx.divisions = ctx.deaths = ctx.bonds_formed = ctx.bonds_broken = 0;
  const int substeps = std::max(1, model.substeps);
  const float h = static_cast<float>(model.dt_s / substeps);
  const float damp = std::exp(-model.damping_per_s * h);
  const float max_push = model.max_depenetration_um_per_s > 0
                             ? model.max_depenetration_um_per_s * h
                             : std::numeric_limits<float>::infinity();

  // Every sort_every_steps steps, large worlds are re-sorted in space (memory locality).
  if (model.sort_every_steps > 0 && world.step_index % model.sort_every_steps == 0 &&
      world.particles.size() >= kSortMinParticles)
    detail::sort_cells_spatially(model, world);
  // Once per step: neighbour candidates (with a margin) and new cohesion bonds.
  ctx.contact_candidates = detail::build_contacts(model, world, pool);
  ctx.bonds_formed = detail::form_bonds(model, world);
  mark_far_from_meshes(model, world, pool);

  kernels::ColliderNow colliders[kMaxColliders];
  for (int s = 0; s < substeps; ++s) {
    const double t = world.time_s + (s + 1) * static_cast<double>(h);
    const bool last = s == substeps - 1;
    predict_bodies(model, world, h);                                   // rigid bodies
    const std::size_t ncol = colliders_now(model, world, t, colliders);
    predict_and_solve_shells(model, world, h, last, pool);             // shape
    solve_bonds(model, world, h);                                      // adhesion
    const std::size_t chunks =                                         // no overlap, rigid
        solve_contacts_and_finish(world, h, damp, max_push, colliders, ncol, last, pool);
    finish_bodies(model, world, chunks, h, damp, colliders, ncol);     // bodies take the rest
  }
  update_centres(model, world, pool);
  gather_collider_force(world, pool);
  centre_cell_stress(model, world);
  ctx.bonds_broken = detail::break_bonds(model, world);
  world.time_s += model.dt_s;
  detail::run_biology(model, world, ctx);  // growth, apoptosis, division, chemotaxis, emission
  for (std::size_t f = 0; f < model.fields.size(); ++f) {
    advance_field(model.fields[f], world.fields[f], model.dt_s, pool);
  }
  react_fields(model.reactions, world.fields, model.dt_s, pool);  // operator split after diffusion
  world.step_index += 1;
  world.divisions += ctx.divisions;
  world.deaths += ctx.deaths;
  world.bonds_formed += ctx.bonds_formed;
  world.bonds_broken += ctx.bonds_broken;
}

void compute_stats(const Model& model, const World& world, StepStats& s) {
  std::vector<double> totals = std::move(s.field_total);
  s = StepStats{};
  s.field_total = std::move(totals);
  s.step = world.step_index;
  s.time_s = world.time_s;
  s.cells = static_cast<std::uint32_t>(world.cells.size());
  s.particles = world.particles.size();
  for (std::size_t i = 0; i < world.cells.size(); ++i) {
    const double st = world.cells.tensile_stress[i];
    s.mean_stress += st;
    s.max_stress = std::max(s.max_stress, st);
    s.total_volume_um3 += world.cells.volume_um3[i];
  }
  if (s.cells) s.mean_stress /= s.cells;
  s.bonds = world.bonds.size();
  s.kinetic_energy = kinetic_energy(world);
  s.elastic_energy = elastic_energy(model, world);
  s.field_total.resize(world.fields.size());
  for (std::size_t f = 0; f < world.fields.size(); ++f)
    s.field_total[f] = field_total(world.fields[f]);
}

StepStats compute_stats(const Model& model, const World& world) {
  StepStats s;
  compute_stats(model, world, s);
  return s;
}

}  // namespace boodle::sim
