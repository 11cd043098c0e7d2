#pragma once
/// Closest point on a CollisionMesh, for particle-mesh collisions. Pure and allocation-free:
/// reads only the (immutable) mesh, so any number of threads may query it at once.
///
/// References:
///  [RTCD]  C. Ericson. "Real-Time Collision Detection". Morgan Kaufmann 2005. Sec. 5.1.5,
///          closest point on a triangle to a point (Voronoi regions of the triangle).
///  [BA05]  J. A. Baerentzen, H. Aanaes. "Signed distance computation using the angle weighted
///          pseudonormal". IEEE TVCG 11(3), 2005. The sign of (p - c) . n, with n the
///          pseudo-normal of the closest feature, is the side of p.

#include <algorithm>
#include <cmath>
#include <cstdint>

#include "boodle/sim/model.hpp"

namespace boodle::sim::kernels {

/// The nearest surface point found by closest_on_mesh.
struct MeshHit {
  float cx, cy, cz;  ///< closest point
  float d2;          ///< squared distance to it
  float nx, ny, nz;  ///< pseudo-normal of the closest feature (unit, outward)
};

/// Voronoi region of a triangle's closest point ([RTCD] 5.1.5).
enum class TriFeature : std::uint8_t { kFace, kA, kB, kC, kAB, kBC, kCA };

/// Closest point on triangle (a, b, c) to p ([RTCD] 5.1.5), and its feature.
inline TriFeature closest_on_triangle(const float* a, const float* b, const float* c,
                                      const float* p, float* q) {
  const float ab[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]};
  const float ac[3] = {c[0] - a[0], c[1] - a[1], c[2] - a[2]};
  auto dot = [](const float* u, const float* v) { return u[0] * v[0] + u[1] * v[1] + u[2] * v[2]; };
  // (ab . (p - v), ac . (p - v)) for a corner v.
  auto project = [&](const float* v, float& along_ab, float& along_ac) {
    const float vp[3] = {p[0] - v[0], p[1] - v[1], p[2] - v[2]};
    along_ab = dot(ab, vp);
    along_ac = dot(ac, vp);
  };
  // q = o + s d, in the region f.
  auto at = [q](const float* o, const float* d, float s, TriFeature f) {
    q[0] = o[0] + s * d[0], q[1] = o[1] + s * d[1], q[2] = o[2] + s * d[2];
    return f;
  };
  float d1, d2, d3, d4, d5, d6;
  project(a, d1, d2);
  if (d1 <= 0.0f && d2 <= 0.0f) return at(a, ab, 0.0f, TriFeature::kA);
  project(b, d3, d4);
  if (d3 >= 0.0f && d4 <= d3) return at(b, ab, 0.0f, TriFeature::kB);
  const float vc = d1 * d4 - d3 * d2;
  if (vc <= 0.0f && d1 >= 0.0f && d3 <= 0.0f) return at(a, ab, d1 / (d1 - d3), TriFeature::kAB);
  project(c, d5, d6);
  if (d6 >= 0.0f && d5 <= d6) return at(c, ab, 0.0f, TriFeature::kC);
  const float vb = d5 * d2 - d1 * d6;
  if (vb <= 0.0f && d2 >= 0.0f && d6 <= 0.0f) return at(a, ac, d2 / (d2 - d6), TriFeature::kCA);
  const float va = d3 * d6 - d5 * d4;
  if (va <= 0.0f && (d4 - d3) >= 0.0f && (d5 - d6) >= 0.0f) {
    const float bc[3] = {c[0] - b[0], c[1] - b[1], c[2] - b[2]};
    return at(b, bc, (d4 - d3) / ((d4 - d3) + (d5 - d6)), TriFeature::kBC);
  }
  const float denom = 1.0f / (va + vb + vc);
  const float v = vb * denom, w = vc * denom;
  q[0] = a[0] + ab[0] * v + ac[0] * w;
  q[1] = a[1] + ab[1] * v + ac[1] * w;
  q[2] = a[2] + ab[2] * v + ac[2] * w;
  return TriFeature::kFace;
}

/// The grid cells [lo, hi] (per axis) that the box of half-width `reach` around p touches;
/// false when it misses the grid (or p is not a number).
inline bool mesh_cell_range(const CollisionMesh& m, const float* p, float reach, int* lo, int* hi) {
  const float inv = 1.0f / m.grid_cell_um;
  for (int a = 0; a < 3; ++a) {
    const float u = (p[a] - m.grid_origin_um[static_cast<std::size_t>(a)]) * inv;
    const float r = reach * inv;
    const float l = std::floor(u - r), h = std::floor(u + r);
    if (!(l <= h)) return false;  // not a number
    const int d = m.grid_dims[static_cast<std::size_t>(a)];
    if (h < 0.0f || l >= static_cast<float>(d)) return false;
    lo[a] = l < 0.0f ? 0 : static_cast<int>(l);
    hi[a] = h >= static_cast<float>(d) ? d - 1 : static_cast<int>(h);
  }
  return true;
}

/// The pseudo-normal ([BA05]) of feature f of triangle t into the hit.
inline void feature_normal(const CollisionMesh& m, std::uint32_t t, TriFeature f, MeshHit& hit) {
  auto vertex = [&](std::uint32_t v) { hit.nx = m.vnx[v], hit.ny = m.vny[v], hit.nz = m.vnz[v]; };
  auto edge = [&](std::uint32_t e) {
    hit.nx = m.enx[3 * t + e], hit.ny = m.eny[3 * t + e], hit.nz = m.enz[3 * t + e];
  };
  switch (f) {
    case TriFeature::kFace:
      hit.nx = m.fnx[t], hit.ny = m.fny[t], hit.nz = m.fnz[t];
      break;
    case TriFeature::kA:
      vertex(m.tri[3 * t]);
      break;
    case TriFeature::kB:
      vertex(m.tri[3 * t + 1]);
      break;
    case TriFeature::kC:
      vertex(m.tri[3 * t + 2]);
      break;
    case TriFeature::kAB:
      edge(0);
      break;
    case TriFeature::kBC:
      edge(1);
      break;
    case TriFeature::kCA:
      edge(2);
      break;
  }
}

/// Nearest point of the mesh to (px, py, pz) among the triangles in the grid cells that the
/// box of half-width `reach` around it touches, if one is within `reach`. The triangles are
/// visited in grid order and the first of equal distances wins, so the result is deterministic.
inline bool closest_on_mesh(const CollisionMesh& m, float px, float py, float pz, float reach,
                            MeshHit& hit) {
  const float p[3] = {px, py, pz};
  int lo[3], hi[3];
  if (!mesh_cell_range(m, p, reach, lo, hi)) return false;
  float best = reach * reach;
  float best_d = reach;  // sqrt(best): triangles whose bounding sphere is farther are skipped
  bool found = false;
  std::uint32_t best_t = 0;
  TriFeature best_f = TriFeature::kFace;
  const std::size_t dx = static_cast<std::size_t>(m.grid_dims[0]);
  const std::size_t dxy = dx * static_cast<std::size_t>(m.grid_dims[1]);
  for (int k = lo[2]; k <= hi[2]; ++k) {
    for (int j = lo[1]; j <= hi[1]; ++j) {
      for (int i = lo[0]; i <= hi[0]; ++i) {
        const std::size_t c = static_cast<std::size_t>(i) + dx * static_cast<std::size_t>(j) +
                              dxy * static_cast<std::size_t>(k);
        for (std::uint32_t s = m.cell_start[c]; s < m.cell_start[c + 1]; ++s) {
          const std::uint32_t t = m.cell_tris[s];
          const float sx = p[0] - m.tcx[t], sy = p[1] - m.tcy[t], sz = p[2] - m.tcz[t];
          const float lim = best_d + m.trad[t];
          if (sx * sx + sy * sy + sz * sz > lim * lim) continue;
          const std::uint32_t ia = m.tri[3 * t], ib = m.tri[3 * t + 1], ic = m.tri[3 * t + 2];
          const float a[3] = {m.vx[ia], m.vy[ia], m.vz[ia]};
          const float b[3] = {m.vx[ib], m.vy[ib], m.vz[ib]};
          const float cc[3] = {m.vx[ic], m.vy[ic], m.vz[ic]};
          float q[3];
          const TriFeature f = closest_on_triangle(a, b, cc, p, q);
          const float ex = p[0] - q[0], ey = p[1] - q[1], ez = p[2] - q[2];
          const float d2 = ex * ex + ey * ey + ez * ez;
          if (d2 < best) {
            best = d2;
            best_d = std::sqrt(d2);
            found = true;
            best_t = t;
            best_f = f;
            hit.cx = q[0], hit.cy = q[1], hit.cz = q[2];
          }
        }
      }
    }
  }
  if (!found) return false;
  hit.d2 = best;
  feature_normal(m, best_t, best_f, hit);
  return true;
}

}  // namespace boodle::sim::kernels
