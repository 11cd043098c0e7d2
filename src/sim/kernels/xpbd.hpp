#pragma once
/// Pure XPBD kernels over flat arrays. No allocation, no globals, no virtual calls: each function
/// reads and writes only the ranges it is given, so callers can run disjoint ranges in parallel
/// and portable backends (CUDA) can reuse the same maths.
///
/// References:
///  [XPBD]  M. Macklin, M. Mueller, N. Chentanez. "XPBD: Position-Based Simulation of Compliant
///          Constrained Dynamics". Motion in Games 2016. Eq. 18 (delta lambda), eq. 17 (delta x).
///  [Small] M. Macklin, K. Storey, M. Lu, P. Terdiman, N. Chentanez, S. Jeschke, M. Mueller.
///          "Small Steps in Physics Simulation". SCA 2019. Algorithm 1: n substeps, one
///          iteration each, lambda reset every substep.
///  [PBD]   M. Mueller et al. "Position Based Dynamics". VRIPHYS 2006. Sec. 4 (prediction and
///          velocity update), constraint averaging for Jacobi contacts (Macklin et al. 2014,
///          "Unified Particle Physics for Real-Time Applications", Sec. 4.2).

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>

#include "boodle/sim/model.hpp"
#include "mesh.hpp"

namespace boodle::sim::kernels {

/// The particle arrays of the kernels (World::Particles' storage), as in Box2D v3's solver
/// contexts. The members are __restrict (the arrays never overlap) and kernels take views by
/// value: GCC then compiles their loops as over separate arrays, as with one __restrict argument
/// per array (it does not apply __restrict to locals copied from a view's plain pointers).
struct ParticleView {
  float* __restrict x, * __restrict y, * __restrict z;     ///< positions
  float* __restrict px, * __restrict py, * __restrict pz;  ///< positions at the substep start
  float* __restrict vx, * __restrict vy, * __restrict vz;  ///< velocities
  const float* __restrict inv_mass;                        ///< 1/pg, 0 for kinematic particles
  const float* __restrict radius_um;                       ///< contact radius
};

/// The Jacobi contact pass's arrays: CSR candidate lists, the per-particle active-contact counts
/// of the previous and of this pass, and the summed corrections.
struct ContactView {
  const std::uint32_t* __restrict nbr_start;  ///< i's candidates: nbr[nbr_start[i] .. [i + 1])
  const std::uint32_t* __restrict nbr;
  const std::uint16_t* __restrict active_prev;
  std::uint16_t* __restrict active_next;
  float* __restrict dx, * __restrict dy, * __restrict dz;
  /// Largest correction of one contact per substep (Model::max_depenetration_um_per_s times h;
  /// +inf: none). Both particles of a contact clamp the same overlap, so momentum is kept.
  float max_push_um;
};

/// [Small] Alg. 1 lines 4-6: p = x, v += h g, x += h v. Static particles (inv_mass 0) keep v.
inline void predict(std::size_t begin, std::size_t end, ParticleView p, Vec3f g, float h) {
  float *x = p.x, *y = p.y, *z = p.z;
  float *px = p.px, *py = p.py, *pz = p.pz;
  float *vx = p.vx, *vy = p.vy, *vz = p.vz;
  const float* inv_mass = p.inv_mass;
  for (std::size_t i = begin; i < end; ++i) {
    const float dyn = inv_mass[i] > 0.0f ? 1.0f : 0.0f;
    vx[i] += dyn * g[0] * h;
    vy[i] += dyn * g[1] * h;
    vz[i] += dyn * g[2] * h;
    px[i] = x[i];
    py[i] = y[i];
    pz[i] = z[i];
    x[i] += h * vx[i];
    y[i] += h * vy[i];
    z[i] += h * vz[i];
  }
}

/// What one shell solve measured, for stress and output.
struct ShellSolveResult {
  float tensile_strain_max = 0;  ///< max over edges of max(0, eps)
  float strain_sum = 0;          ///< sum over edges of eps (negative: compressed)
  float volume_um3 = 0;          ///< volume before the volume projection
  float volume_lambda = 0;       ///< [XPBD] lambda of the volume constraint (pressure * h^2)
};

/// Cells solved together by solve_shell_lanes: one SIMD lane per cell.
inline constexpr int kShellLanes = 8;
/// Largest shell the 8-lane kernel takes (its buffers live on the stack); larger shells run
/// with one lane in the same buffers (kLaneMaxParticles * kShellLanes >= kMaxShellParticles).
inline constexpr int kLaneMaxParticles = 256;
static_assert(kLaneMaxParticles * kShellLanes >= kMaxShellParticles);

/// Per-lane inputs of solve_shell_lanes.
struct ShellLanes {
  float scale_um[kShellLanes];
  float inv_scale[kShellLanes];
  float rest_volume_um3[kShellLanes];
  float w[kShellLanes];
};

/// One Gauss-Seidel pass over the shells of L cells of one type: every edge distance
/// constraint, then the volume constraint C = V - V0 ([XPBD] eq. 18, lambda reset every substep
/// and one iteration as in [Small]). Positions are lane-major (X[k * L + l] is particle k of
/// lane l); g* is scratch of the same size. Each lane does exactly the operations of one cell,
/// in the same order, so a cell's result does not depend on L or on its lane neighbours. The
/// edge strain-equivalent eps = -alpha~ lambda / L0 is the stretch the multiplier's force would
/// cause at equilibrium (alpha f / L0 with f = lambda / h^2).
// Kept whole (85 lines): it is the hot loop of the step, the edge pass and the volume pass share
// the lane registers (strain sums, lane weights) and read top to bottom as [XPBD] eq. 18 applied
// twice; split, the passes would hand eight lanes of state across calls.
template <int L>
[[gnu::always_inline]] inline void solve_shell_lanes(
    const ShellTemplate& t, const ShellLanes& in, float edge_alpha_tilde, float volume_alpha_tilde,
    float* __restrict X, float* __restrict Y, float* __restrict Z, float* __restrict gx,
    float* __restrict gy, float* __restrict gz, ShellSolveResult* __restrict out) {
  static_assert(L >= 1 && L <= kShellLanes);
  float inv_denom[L], strain_sum[L], tmax[L];
  for (int l = 0; l < L; ++l) {
    inv_denom[l] = 1.0f / (2.0f * in.w[l] + edge_alpha_tilde);
    strain_sum[l] = 0.0f;
    tmax[l] = 0.0f;
  }
  const std::size_t edges = t.edge_a.size();
  for (std::size_t e = 0; e < edges; ++e) {
    float* __restrict xa = X + t.edge_a[e] * L;
    float* __restrict ya = Y + t.edge_a[e] * L;
    float* __restrict za = Z + t.edge_a[e] * L;
    float* __restrict xb = X + t.edge_b[e] * L;
    float* __restrict yb = Y + t.edge_b[e] * L;
    float* __restrict zb = Z + t.edge_b[e] * L;
    const float len = t.edge_length[e];
    const float inv_len = t.edge_inv_length[e];
    for (int l = 0; l < L; ++l) {
      const float dx = xa[l] - xb[l], dy = ya[l] - yb[l], dz = za[l] - zb[l];
      const float d2 = dx * dx + dy * dy + dz * dz;
      const float inv_d = 1.0f / std::sqrt(std::max(d2, 1e-24f));
      const float c = d2 * inv_d - len * in.scale_um[l];
      const float dl = -c * inv_denom[l];
      const float s = in.w[l] * dl * inv_d;
      xa[l] += s * dx;
      ya[l] += s * dy;
      za[l] += s * dz;
      xb[l] -= s * dx;
      yb[l] -= s * dy;
      zb[l] -= s * dz;
      const float eps = -edge_alpha_tilde * dl * inv_len * in.inv_scale[l];
      strain_sum[l] += eps;
      tmax[l] = std::max(tmax[l], eps);
    }
  }
  const std::size_t n = t.ux.size();
  for (std::size_t i = 0; i < n * L; ++i) gx[i] = gy[i] = gz[i] = 0.0f;
  float ox[L], oy[L], oz[L], six_v[L];
  for (int l = 0; l < L; ++l) ox[l] = X[l], oy[l] = Y[l], oz[l] = Z[l], six_v[l] = 0.0f;
  const std::size_t tris = t.tri_a.size();
  for (std::size_t k = 0; k < tris; ++k) {
    const std::size_t a = t.tri_a[k] * L, b = t.tri_b[k] * L, c = t.tri_c[k] * L;
    for (int l = 0; l < L; ++l) {
      const float ax = X[a + l] - ox[l], ay = Y[a + l] - oy[l], az = Z[a + l] - oz[l];
      const float bx = X[b + l] - ox[l], by = Y[b + l] - oy[l], bz = Z[b + l] - oz[l];
      const float cx = X[c + l] - ox[l], cy = Y[c + l] - oy[l], cz = Z[c + l] - oz[l];
      const float bcx = by * cz - bz * cy, bcy = bz * cx - bx * cz, bcz = bx * cy - by * cx;
      const float cax = cy * az - cz * ay, cay = cz * ax - cx * az, caz = cx * ay - cy * ax;
      const float abx = ay * bz - az * by, aby = az * bx - ax * bz, abz = ax * by - ay * bx;
      six_v[l] += ax * bcx + ay * bcy + az * bcz;
      gx[a + l] += bcx, gy[a + l] += bcy, gz[a + l] += bcz;
      gx[b + l] += cax, gy[b + l] += cay, gz[b + l] += caz;
      gx[c + l] += abx, gy[c + l] += aby, gz[c + l] += abz;
    }
  }
  float grad2[L];
  for (int l = 0; l < L; ++l) grad2[l] = 0.0f;
  for (std::size_t i = 0; i < n; ++i) {
    for (int l = 0; l < L; ++l) {
      const std::size_t q = i * L + static_cast<std::size_t>(l);
      grad2[l] += gx[q] * gx[q] + gy[q] * gy[q] + gz[q] * gz[q];
    }
  }
  float sv[L];
  for (int l = 0; l < L; ++l) {
    const float volume = six_v[l] / 6.0f;
    const float denom = in.w[l] * grad2[l] * (1.0f / 36.0f) + volume_alpha_tilde;
    // A pinned cell (w = 0) with a hard volume constraint has nothing to move.
    const float dl = denom > 0.0f ? -(volume - in.rest_volume_um3[l]) / denom : 0.0f;
    sv[l] = in.w[l] * dl / 6.0f;
    out[l].volume_um3 = volume;
    out[l].volume_lambda = dl;
    out[l].strain_sum = strain_sum[l];
    out[l].tensile_strain_max = tmax[l];
  }
  for (std::size_t i = 0; i < n; ++i) {
    for (int l = 0; l < L; ++l) {
      const std::size_t q = i * L + static_cast<std::size_t>(l);
      X[q] += sv[l] * gx[q];
      Y[q] += sv[l] * gy[q];
      Z[q] += sv[l] * gz[q];
    }
  }
}

/// The 8-lane kernel, compiled for AVX2 and a baseline; the loader picks one (ifunc). Both
/// give the same bits: no FMA contraction (ISO C++ mode), IEEE sqrt and division. Not under a
/// sanitizer: the ifunc resolver runs while the loader relocates, before the sanitizer's runtime
/// is set up, and its instrumented entry crashes there (ThreadSanitizer: a segfault at start).
#if defined(__GNUC__) && !defined(__clang__) && defined(__x86_64__) && \
    !defined(__SANITIZE_ADDRESS__) && !defined(__SANITIZE_THREAD__)
__attribute__((target_clones("avx2", "default")))
#endif
inline void
solve_shell_x8(const ShellTemplate& t, const ShellLanes& in, float edge_alpha_tilde,
               float volume_alpha_tilde, float* X, float* Y, float* Z, float* gx, float* gy,
               float* gz, ShellSolveResult* out) {
  solve_shell_lanes<kShellLanes>(t, in, edge_alpha_tilde, volume_alpha_tilde, X, Y, Z, gx, gy, gz,
                                 out);
}

/// Jacobi contact pass over particles [begin, end) ([PBD] non-penetration |xi - xj| >= ri + rj
/// between particles of different cells). Constraint averaging (Macklin et al. 2014 Sec. 4.2)
/// divides each pair's correction by max(n_i, n_j), the two particles' active-contact counts of
/// the previous pass: the same factor on both sides keeps the pair's impulses equal and
/// opposite, so linear momentum is conserved. Writes only dx/dy/dz/active_next[i], so any
/// partition gives the same result. Candidates come from the spatial hash (CSR nbr_start/nbr).
inline void gather_contacts(std::size_t begin, std::size_t end, ParticleView p, ContactView c) {
  const std::uint32_t* nbr_start = c.nbr_start;
  const std::uint32_t* nbr = c.nbr;
  const float *x = p.x, *y = p.y, *z = p.z;
  const float* radius = p.radius_um;
  const float* inv_mass = p.inv_mass;
  const std::uint16_t* active_prev = c.active_prev;
  std::uint16_t* active_next = c.active_next;
  float *dx = c.dx, *dy = c.dy, *dz = c.dz;
  for (std::size_t i = begin; i < end; ++i) {
    float sx = 0, sy = 0, sz = 0;
    std::uint16_t active = 0;
    const float xi = x[i], yi = y[i], zi = z[i], ri = radius[i], wi = inv_mass[i];
    const std::uint16_t ni = active_prev[i];
    for (std::uint32_t k = nbr_start[i]; k < nbr_start[i + 1]; ++k) {
      const std::uint32_t j = nbr[k];
      const float ex = xi - x[j], ey = yi - y[j], ez = zi - z[j];
      const float d2 = ex * ex + ey * ey + ez * ez;
      const float rr = ri + radius[j];
      if (d2 >= rr * rr || d2 < 1e-12f) continue;
      const float wsum = wi + inv_mass[j];
      if (wsum <= 0.0f) continue;
      const float d = std::sqrt(d2);
      const std::uint16_t nj = active_prev[j];
      const float avg = 1.0f / static_cast<float>(std::max<std::uint16_t>(1, std::max(ni, nj)));
      const float s = avg * (wi / wsum) * std::min(rr - d, c.max_push_um) / d;
      sx += s * ex;
      sy += s * ey;
      sz += s * ez;
      ++active;
    }
    active_next[i] = active;
    dx[i] = sx;
    dy[i] = sy;
    dz[i] = sz;
  }
}

/// A collider's placement at the current time.
struct ColliderNow {
  ColliderKind kind;
  bool inside;
  bool dynamic;               ///< a rigid body: the correction is shared (mass splitting)
  float cx, cy, cz, radius;   ///< sphere; mesh: (cx, cy, cz) is the mesh's translation
  float nx, ny, nz, offset;   ///< plane
  float lo[3], hi[3];         ///< box
  const CollisionMesh* mesh;  ///< mesh
  float band;                 ///< mesh: search reach beyond the particle radius
  float w_body;               ///< dynamic: the body's inverse mass
  float w_split;              ///< dynamic: w_body times the body's contact count (>= 1)
};

/// Mesh collider ([BA05] side rule, see kernels/mesh.hpp): the closest surface point c within
/// r + band and its pseudo-normal n give the side of p, sign((p - c) . n) (> 0: outside). A
/// particle on its side closer than r, or on the wrong side (it tunnelled through the surface
/// in this substep: sound while a particle moves less than band per substep), goes to c + r u,
/// u the unit direction from c towards its side. Returns false when nothing moved.
inline bool collide_mesh(const ColliderNow& c, float& x, float& y, float& z, float r) {
  const float qx = x - c.cx, qy = y - c.cy, qz = z - c.cz;
  MeshHit hit;
  if (!closest_on_mesh(*c.mesh, qx, qy, qz, r + c.band, hit)) return false;
  const float ex = qx - hit.cx, ey = qy - hit.cy, ez = qz - hit.cz;
  const bool outside = ex * hit.nx + ey * hit.ny + ez * hit.nz > 0.0f;
  const bool right_side = hit.d2 > 1e-12f && outside != c.inside;
  if (right_side && hit.d2 >= r * r) return false;
  float ux, uy, uz;
  if (hit.d2 > 1e-12f) {
    const float s = (right_side ? 1.0f : -1.0f) / std::sqrt(hit.d2);
    ux = ex * s, uy = ey * s, uz = ez * s;
  } else {  // on the surface: leave along the normal
    const float s = c.inside ? -1.0f : 1.0f;
    ux = hit.nx * s, uy = hit.ny * s, uz = hit.nz * s;
  }
  x = c.cx + hit.cx + r * ux;
  y = c.cy + hit.cy + r * uy;
  z = c.cz + hit.cz + r * uz;
  return true;
}

/// Passes over a mesh collider per substep: a particle in a concave corner leaves one face and
/// may still touch the next.
inline constexpr int kMeshPasses = 2;

/// Sphere collider: the particle stays inside (radius - r) or outside (radius + r) of it.
inline bool collide_sphere(const ColliderNow& c, float& x, float& y, float& z, float r) {
  const float ex = x - c.cx, ey = y - c.cy, ez = z - c.cz;
  const float d2 = ex * ex + ey * ey + ez * ez;
  if (d2 < 1e-12f) return false;
  const float d = std::sqrt(d2);
  const float target = c.inside ? c.radius - r : c.radius + r;
  if (!(c.inside ? d > target : d < target)) return false;
  const float s = target / d;
  x = c.cx + ex * s;
  y = c.cy + ey * s;
  z = c.cz + ez * s;
  return true;
}

/// Plane collider: the particle stays on the side the normal points to, r away.
inline bool collide_plane(const ColliderNow& c, float& x, float& y, float& z, float r) {
  const float s = c.nx * x + c.ny * y + c.nz * z - c.offset - r;
  if (!(s < 0.0f)) return false;  // NaN: no move
  x -= s * c.nx;
  y -= s * c.ny;
  z -= s * c.nz;
  return true;
}

/// Box collider: inside, the particle is clamped r inside the faces; outside, a penetrating
/// particle leaves through the face of least penetration.
inline bool collide_box(const ColliderNow& c, float& x, float& y, float& z, float r) {
  float p[3] = {x, y, z};
  bool moved = false;
  if (c.inside) {
    for (int a = 0; a < 3; ++a) {
      const float lo = c.lo[a] + r, hi = c.hi[a] - r;
      p[a] = p[a] < lo ? lo : (p[a] > hi ? hi : p[a]);
    }
    moved = p[0] != x || p[1] != y || p[2] != z;
  } else {
    bool penetrating = true;
    int best_axis = 0;
    float best = 0, best_to = 0;
    for (int a = 0; a < 3 && penetrating; ++a) {
      const float lo = c.lo[a] - r, hi = c.hi[a] + r;
      if (p[a] <= lo || p[a] >= hi) {
        penetrating = false;
        break;
      }
      const float to_lo = p[a] - lo, to_hi = hi - p[a];
      const float pen = to_lo < to_hi ? to_lo : to_hi;
      if (a == 0 || pen < best) {
        best_axis = a;
        best = pen;
        best_to = to_lo < to_hi ? lo : hi;
      }
    }
    if (penetrating) p[best_axis] = best_to;
    moved = penetrating;
  }
  x = p[0];
  y = p[1];
  z = p[2];
  return moved;
}

/// Projects one particle of radius r and inverse mass w out of (or into) every collider ([PBD]
/// Sec. 4.4 collision constraints, solved per particle, so particles are independent).
/// Kinematic colliders move the particle all the way. A dynamic collider is a rigid body of
/// inverse mass w_b: the correction dx splits by the generalised inverse masses, the particle
/// takes w / (w + n w_b) dx and the body -w_b / (w + n w_b) dx, n being the body's contact count
/// of the previous substep ("mass splitting", Tonge, Benevolenski & Voroshilov 2012, "Mass
/// Splitting for Jitter-Free Parallel Rigid Body Simulation", SIGGRAPH): each contact sees 1/n
/// of the body, so the summed body motion stays bounded, and the two sides of every contact
/// have equal and opposite momenta. body_sums (per collider: dx, dy, dz, contacts; nullptr when
/// no collider is dynamic) receives the body side.
inline void collide(const ColliderNow* __restrict colliders, std::size_t count, float& x, float& y,
                    float& z, float r, float w, double* __restrict body_sums,
                    std::uint16_t mesh_skip = 0) {
  for (std::size_t k = 0; k < count; ++k) {
    const ColliderNow& c = colliders[k];
    if (c.kind == ColliderKind::kMesh && ((mesh_skip >> k) & 1u)) continue;  // far: no contact
    const float ox = x, oy = y, oz = z;
    bool moved = false;
    switch (c.kind) {
      case ColliderKind::kSphere:
        moved = collide_sphere(c, x, y, z, r);
        break;
      case ColliderKind::kPlane:
        moved = collide_plane(c, x, y, z, r);
        break;
      case ColliderKind::kBox:
        moved = collide_box(c, x, y, z, r);
        break;
      case ColliderKind::kMesh:
        for (int pass = 0; pass < kMeshPasses && collide_mesh(c, x, y, z, r); ++pass) moved = true;
        break;
    }
    if (moved && c.dynamic) {
      const float ex = x - ox, ey = y - oy, ez = z - oz;
      const float inv = 1.0f / (w + c.w_split);
      const float fp = w * inv, fb = c.w_body * inv;
      x = ox + fp * ex;
      y = oy + fp * ey;
      z = oz + fp * ez;
      double* sum = body_sums + 4 * k;
      sum[0] -= static_cast<double>(fb * ex);
      sum[1] -= static_cast<double>(fb * ey);
      sum[2] -= static_cast<double>(fb * ez);
      sum[3] += 1.0;
    }
  }
}

/// The colliders of one substep, and where the particles' contacts with them are recorded.
struct ColliderPass {
  const ColliderNow* __restrict colliders;
  std::size_t count;
  double* __restrict body_sums;               ///< see collide; nullptr when no collider is dynamic
  const std::uint16_t* __restrict mesh_skip;  ///< per particle (see collide); nullptr: every mesh
  float* __restrict collider_force;           ///< per particle; nullptr: not recorded
};

/// Applies the Jacobi contact deltas, the colliders, and the [Small] Alg. 1 velocity update
/// v = (x - p) / h, damped by the medium (v *= damp). Kinematic particles (inverse mass 0)
/// keep their velocity. When collider_force is given, it receives each particle's collider
/// contact force m |dx_collider| / h^2 (pg um/s^2). body_sums: see collide.
inline void finish_substep(std::size_t begin, std::size_t end, ParticleView p, ContactView c,
                           ColliderPass k, float inv_h, float damp) {
  float *x = p.x, *y = p.y, *z = p.z;
  const float *px = p.px, *py = p.py, *pz = p.pz;
  float *vx = p.vx, *vy = p.vy, *vz = p.vz;
  const float *dx = c.dx, *dy = c.dy, *dz = c.dz;
  const float* radius = p.radius_um;
  const float* inv_mass = p.inv_mass;
  const ColliderNow* colliders = k.colliders;
  const std::size_t collider_count = k.count;
  float* collider_force = k.collider_force;
  double* body_sums = k.body_sums;
  const std::uint16_t* mesh_skip = k.mesh_skip;
  for (std::size_t i = begin; i < end; ++i) {
    float xi = x[i] + dx[i], yi = y[i] + dy[i], zi = z[i] + dz[i];
    if (collider_count > 0 && inv_mass[i] > 0.0f) {
      const float ox = xi, oy = yi, oz = zi;
      collide(colliders, collider_count, xi, yi, zi, radius[i], inv_mass[i], body_sums,
              mesh_skip ? mesh_skip[i] : std::uint16_t{0});
      if (collider_force) {
        const float ex = xi - ox, ey = yi - oy, ez = zi - oz;
        collider_force[i] = std::sqrt(ex * ex + ey * ey + ez * ez) * inv_h * inv_h / inv_mass[i];
      }
    } else if (collider_force) {
      collider_force[i] = 0.0f;
    }
    x[i] = xi;
    y[i] = yi;
    z[i] = zi;
    if (inv_mass[i] <= 0.0f) continue;  // kinematic particles keep their scripted velocity
    vx[i] = (xi - px[i]) * inv_h * damp;
    vy[i] = (yi - py[i]) * inv_h * damp;
    vz[i] = (zi - pz[i]) * inv_h * damp;
  }
}

/// One cohesion bond between particles p and q: a distance constraint with rest length
/// rest_um and compliance alpha~ ([XPBD] eq. 18). Returns lambda (negative when stretched).
inline float solve_bond(float* __restrict x, float* __restrict y, float* __restrict z,
                        const float* __restrict inv_mass, std::uint32_t p, std::uint32_t q,
                        float rest_um, float alpha_tilde) {
  const float ex = x[p] - x[q], ey = y[p] - y[q], ez = z[p] - z[q];
  const float d = std::sqrt(ex * ex + ey * ey + ez * ez);
  const float wp = inv_mass[p], wq = inv_mass[q];
  if (d < 1e-9f || wp + wq <= 0.0f) return 0.0f;
  const float dl = -(d - rest_um) / (wp + wq + alpha_tilde);
  const float s = dl / d;
  x[p] += wp * s * ex;
  y[p] += wp * s * ey;
  z[p] += wp * s * ez;
  x[q] -= wq * s * ex;
  y[q] -= wq * s * ey;
  z[q] -= wq * s * ez;
  return dl;
}

}  // namespace boodle::sim::kernels
