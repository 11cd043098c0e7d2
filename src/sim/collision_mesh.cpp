/// Triangle soup -> CollisionMesh: validation, degenerate triangles dropped, angle-weighted
/// pseudo-normals (Baerentzen & Aanaes 2005) and a uniform grid of triangle indices (CSR).
/// Runs once, at scene compilation; the step only reads the result (kernels/mesh.hpp).

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "boodle/sim/model.hpp"

namespace boodle::sim {

namespace {

struct D3 {
  double x, y, z;
};
D3 operator-(D3 a, D3 b) { return {a.x - b.x, a.y - b.y, a.z - b.z}; }
D3 operator+(D3 a, D3 b) { return {a.x + b.x, a.y + b.y, a.z + b.z}; }
D3 operator*(double s, D3 a) { return {s * a.x, s * a.y, s * a.z}; }
D3 cross(D3 a, D3 b) {
  return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
}
double dot(D3 a, D3 b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
double norm(D3 a) { return std::sqrt(dot(a, a)); }
D3 unit(D3 a) {
  const double n = norm(a);
  return n > 0 ? (1.0 / n) * a : D3{0, 0, 0};
}
/// Angle between a and b.
double angle(D3 a, D3 b) { return std::atan2(norm(cross(a, b)), dot(a, b)); }

/// Largest grid the builder makes (cells); coarser cells beyond it.
constexpr double kMaxGridCells = 1 << 21;

using Vertices = std::vector<Vec3f>;
using Triangles = std::vector<std::array<std::uint32_t, 3>>;

D3 vertex(const Vertices& v, std::uint32_t i) { return {v[i][0], v[i][1], v[i][2]}; }

/// Finite coordinates and vertex indices in range, else the error naming the first bad value.
Expected<void> check_soup(const Vertices& vertices, const Triangles& triangles) {
  const std::size_t nv = vertices.size();
  for (std::size_t v = 0; v < nv; ++v) {
    for (std::size_t a = 0; a < 3; ++a) {
      if (!std::isfinite(vertices[v][a]))
        return make_error(ErrorCode::kInvalidArgument,
                          "vertices_um/" + std::to_string(v) + "/" + std::to_string(a),
                          "is not a finite number", "finite vertex coordinates in um");
    }
  }
  for (std::size_t t = 0; t < triangles.size(); ++t) {
    for (std::size_t k = 0; k < 3; ++k) {
      if (triangles[t][k] >= nv)
        return make_error(ErrorCode::kInvalidArgument,
                          "triangles/" + std::to_string(t) + "/" + std::to_string(k),
                          "vertex index " + std::to_string(triangles[t][k]) + " is out of range",
                          "an index below " + std::to_string(nv) + " (the vertex count)");
    }
  }
  return {};
}

/// Keeps the triangles of non-zero area (relative to their longest edge) in m.tri, counting the
/// others; returns the kept triangles' unit normals.
std::vector<D3> keep_proper_triangles(const Vertices& vertices, const Triangles& triangles,
                                      CollisionMesh& m) {
  std::vector<D3> fn;
  for (const auto& t : triangles) {
    const D3 a = vertex(vertices, t[0]), b = vertex(vertices, t[1]), c = vertex(vertices, t[2]);
    const D3 n = cross(b - a, c - a);
    const double e2 = std::max({dot(b - a, b - a), dot(c - b, c - b), dot(a - c, a - c)});
    if (t[0] == t[1] || t[1] == t[2] || t[2] == t[0] || !(norm(n) > 1e-6 * e2)) {
      ++m.degenerate_skipped;
      continue;
    }
    m.tri.insert(m.tri.end(), t.begin(), t.end());
    fn.push_back(unit(n));
  }
  return fn;
}

/// Vertex pseudo-normals (weighted by the incident angle) and edge pseudo-normals (the sum of
/// the incident faces' normals; one face at a boundary edge). With the face normals, the sign of
/// (p - closest) . n is the side of p for a closed, outward-oriented surface, whichever feature
/// (face, edge, vertex) is closest (Baerentzen & Aanaes 2005, Theorem 1). Also the enclosed
/// volume; returns the sum of the triangles' edge lengths.
double pseudo_normals(const Vertices& vertices, const std::vector<D3>& fn, CollisionMesh& m) {
  const std::size_t nv = vertices.size(), nt = m.triangles();
  std::vector<D3> vn(nv, D3{0, 0, 0});
  std::vector<std::pair<std::uint64_t, std::uint32_t>> edges;  // (undirected key, 3 t + e)
  edges.reserve(3 * nt);
  double six_v = 0, edge_sum = 0;
  for (std::size_t t = 0; t < nt; ++t) {
    const std::uint32_t* i = &m.tri[3 * t];
    const D3 p[3] = {vertex(vertices, i[0]), vertex(vertices, i[1]), vertex(vertices, i[2])};
    six_v += dot(p[0], cross(p[1], p[2]));
    for (std::size_t k = 0; k < 3; ++k) {
      const D3 to_next = p[(k + 1) % 3] - p[k], to_prev = p[(k + 2) % 3] - p[k];
      vn[i[k]] = vn[i[k]] + angle(to_next, to_prev) * fn[t];
      edge_sum += norm(to_next);
      const std::uint32_t a = i[k], b = i[(k + 1) % 3];
      const std::uint64_t key = (std::uint64_t{std::min(a, b)} << 32) | std::max(a, b);
      edges.emplace_back(key, static_cast<std::uint32_t>(3 * t + k));
    }
  }
  m.enclosed_volume_um3 = six_v / 6.0;
  std::sort(edges.begin(), edges.end());
  m.enx.resize(3 * nt), m.eny.resize(3 * nt), m.enz.resize(3 * nt);
  for (std::size_t e = 0; e < edges.size();) {
    std::size_t end = e;
    D3 sum{0, 0, 0};
    while (end < edges.size() && edges[end].first == edges[e].first)
      sum = sum + fn[edges[end++].second / 3];
    const D3 n = unit(sum);
    for (; e < end; ++e) {
      const std::uint32_t slot = edges[e].second;
      m.enx[slot] = static_cast<float>(n.x);
      m.eny[slot] = static_cast<float>(n.y);
      m.enz[slot] = static_cast<float>(n.z);
    }
  }
  m.fnx.resize(nt), m.fny.resize(nt), m.fnz.resize(nt);
  for (std::size_t t = 0; t < nt; ++t) {
    m.fnx[t] = static_cast<float>(fn[t].x);
    m.fny[t] = static_cast<float>(fn[t].y);
    m.fnz[t] = static_cast<float>(fn[t].z);
  }
  m.vnx.resize(nv), m.vny.resize(nv), m.vnz.resize(nv);
  for (std::size_t v = 0; v < nv; ++v) {
    const D3 n = unit(vn[v]);
    m.vnx[v] = static_cast<float>(n.x);
    m.vny[v] = static_cast<float>(n.y);
    m.vnz[v] = static_cast<float>(n.z);
  }
  return edge_sum;
}

/// Bounding spheres (centroid, farthest vertex) let queries skip far triangles cheaply.
void bounding_spheres(const Vertices& vertices, CollisionMesh& m) {
  const std::size_t nt = m.triangles();
  m.tcx.resize(nt), m.tcy.resize(nt), m.tcz.resize(nt), m.trad.resize(nt);
  for (std::size_t t = 0; t < nt; ++t) {
    const D3 p[3] = {vertex(vertices, m.tri[3 * t]), vertex(vertices, m.tri[3 * t + 1]),
                     vertex(vertices, m.tri[3 * t + 2])};
    const D3 c = (1.0 / 3.0) * (p[0] + p[1] + p[2]);
    m.tcx[t] = static_cast<float>(c.x), m.tcy[t] = static_cast<float>(c.y);
    m.tcz[t] = static_cast<float>(c.z);
    // Rounded up a little so float round-off never rejects a touching triangle.
    m.trad[t] = static_cast<float>(
        std::max({norm(p[0] - c), norm(p[1] - c), norm(p[2] - c)}) * (1.0 + 1e-5) + 1e-4);
  }
}

/// The grid's triangle lists (CSR): two passes (count, fill) over each triangle's bounding box
/// of cells. The origin and cell size are the double values place_grid chose.
void fill_grid(const Vertices& vertices, const D3& origin, double cell, CollisionMesh& m) {
  const std::array<int, 3> dims = m.grid_dims;
  const std::size_t ncells = static_cast<std::size_t>(dims[0]) * dims[1] * dims[2];
  auto cell_of = [&](double v, double o, int d) {
    return std::clamp(static_cast<int>(std::floor((v - o) / cell)), 0, d - 1);
  };
  m.cell_start.assign(ncells + 1, 0);
  for (int pass = 0; pass < 2; ++pass) {
    std::vector<std::uint32_t> fill;
    if (pass == 1) {
      for (std::size_t c = 0; c < ncells; ++c) m.cell_start[c + 1] += m.cell_start[c];
      m.cell_tris.resize(m.cell_start[ncells]);
      fill.assign(m.cell_start.begin(), m.cell_start.end() - 1);
    }
    for (std::size_t t = 0; t < m.triangles(); ++t) {
      const D3 a = vertex(vertices, m.tri[3 * t]), b = vertex(vertices, m.tri[3 * t + 1]),
               c = vertex(vertices, m.tri[3 * t + 2]);
      int r0[3], r1[3];
      const double tl[3] = {std::min({a.x, b.x, c.x}), std::min({a.y, b.y, c.y}),
                            std::min({a.z, b.z, c.z})};
      const double th[3] = {std::max({a.x, b.x, c.x}), std::max({a.y, b.y, c.y}),
                            std::max({a.z, b.z, c.z})};
      const double o[3] = {origin.x, origin.y, origin.z};
      for (std::size_t ax = 0; ax < 3; ++ax) {
        r0[ax] = cell_of(tl[ax], o[ax], dims[ax]);
        r1[ax] = cell_of(th[ax], o[ax], dims[ax]);
      }
      for (int k = r0[2]; k <= r1[2]; ++k) {
        for (int j = r0[1]; j <= r1[1]; ++j) {
          for (int i = r0[0]; i <= r1[0]; ++i) {
            const std::size_t id =
                static_cast<std::size_t>(i) +
                static_cast<std::size_t>(dims[0]) *
                    (static_cast<std::size_t>(j) + static_cast<std::size_t>(dims[1]) * k);
            if (pass == 0)
              ++m.cell_start[id + 1];
            else
              m.cell_tris[fill[id]++] = static_cast<std::uint32_t>(t);
          }
        }
      }
    }
  }
}

/// Bounding box of the used vertices, and the grid over it: cells about twice the mean edge
/// (`edge_sum` over 3 edges per triangle), coarser when the grid would pass kMaxGridCells;
/// then the grid's triangle lists.
void place_grid(const Vertices& vertices, double edge_sum, CollisionMesh& m) {
  D3 lo{1e300, 1e300, 1e300}, hi{-1e300, -1e300, -1e300};
  for (const std::uint32_t i : m.tri) {
    const D3 p = vertex(vertices, i);
    lo = {std::min(lo.x, p.x), std::min(lo.y, p.y), std::min(lo.z, p.z)};
    hi = {std::max(hi.x, p.x), std::max(hi.y, p.y), std::max(hi.z, p.z)};
  }
  m.min_um = {static_cast<float>(lo.x), static_cast<float>(lo.y), static_cast<float>(lo.z)};
  m.max_um = {static_cast<float>(hi.x), static_cast<float>(hi.y), static_cast<float>(hi.z)};
  const D3 ext = hi - lo;
  const double longest = std::max({ext.x, ext.y, ext.z});
  double cell =
      std::max({2.0 * edge_sum / static_cast<double>(3 * m.triangles()), longest / 256.0, 1e-3});
  auto dims_for = [&](double h) {
    return std::array<int, 3>{std::max(1, static_cast<int>(std::ceil(ext.x / h))),
                              std::max(1, static_cast<int>(std::ceil(ext.y / h))),
                              std::max(1, static_cast<int>(std::ceil(ext.z / h)))};
  };
  std::array<int, 3> dims = dims_for(cell);
  while (static_cast<double>(dims[0]) * dims[1] * dims[2] > kMaxGridCells) {
    cell *= 1.25;
    dims = dims_for(cell);
  }
  m.grid_origin_um = m.min_um;
  m.grid_cell_um = static_cast<float>(cell);
  m.grid_dims = dims;
  fill_grid(vertices, lo, cell, m);
}

}  // namespace

Expected<CollisionMesh> make_collision_mesh(std::vector<Vec3f> vertices,
                                            std::vector<std::array<std::uint32_t, 3>> triangles) {
  CollisionMesh m;
  m.triangles_in = triangles.size();
  if (auto checked = check_soup(vertices, triangles); !checked) return checked.error();
  const std::vector<D3> fn = keep_proper_triangles(vertices, triangles, m);
  if (m.triangles() == 0)
    return make_error(ErrorCode::kInvalidArgument, "triangles",
                      "no triangle of non-zero area (" + std::to_string(m.triangles_in) +
                          " given, " + std::to_string(m.degenerate_skipped) + " degenerate)",
                      "at least one triangle with three distinct, non-collinear corners");
  const std::size_t nv = vertices.size();
  m.vx.resize(nv), m.vy.resize(nv), m.vz.resize(nv);
  for (std::size_t v = 0; v < nv; ++v)
    m.vx[v] = vertices[v][0], m.vy[v] = vertices[v][1], m.vz[v] = vertices[v][2];
  const double edge_sum = pseudo_normals(vertices, fn, m);
  bounding_spheres(vertices, m);
  place_grid(vertices, edge_sum, m);
  return m;
}

}  // namespace boodle::sim
