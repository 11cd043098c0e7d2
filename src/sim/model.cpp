#include "boodle/sim/model.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include "kernels/geometry.hpp"

namespace boodle::sim {

namespace {

struct P3 {
  double x, y, z;
};
P3 sub(P3 a, P3 b) { return {a.x - b.x, a.y - b.y, a.z - b.z}; }
P3 cross(P3 a, P3 b) {
  return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
}
double dot(P3 a, P3 b) { return a.x * b.x + a.y * b.y + a.z * b.z; }

/// Appends the triangle f to the hull if every other point lies below its plane (a convex hull
/// of points on a sphere), outward (counter-clockwise seen from outside); `faces` holds the
/// sorted index triples already found.
void add_if_hull_face(const std::vector<P3>& p, std::array<int, 3> f,
                      std::set<std::array<int, 3>>& faces, ShellTemplate& t) {
  std::sort(f.begin(), f.end());
  if (faces.count(f)) return;
  const P3 pa = p[static_cast<std::size_t>(f[0])], pb = p[static_cast<std::size_t>(f[1])],
           pc = p[static_cast<std::size_t>(f[2])];
  P3 nrm = cross(sub(pb, pa), sub(pc, pa));
  const double len = std::sqrt(dot(nrm, nrm));
  if (len < 1e-12) return;
  nrm = {nrm.x / len, nrm.y / len, nrm.z / len};
  double off = dot(nrm, pa);
  if (off < 0) {
    nrm = {-nrm.x, -nrm.y, -nrm.z};
    off = -off;
    std::swap(f[1], f[2]);
  }
  const int n = static_cast<int>(p.size());
  for (int m = 0; m < n; ++m) {
    if (m == f[0] || m == f[1] || m == f[2]) continue;
    if (dot(nrm, p[static_cast<std::size_t>(m)]) > off + 1e-12) return;
  }
  std::array<int, 3> key = f;
  std::sort(key.begin(), key.end());
  faces.insert(key);
  t.tri_a.push_back(static_cast<std::uint16_t>(f[0]));
  t.tri_b.push_back(static_cast<std::uint16_t>(f[1]));
  t.tri_c.push_back(static_cast<std::uint16_t>(f[2]));
}

/// The hull's triangles into t: candidate triangles come from each point's 14 nearest
/// neighbours.
void triangulate_hull(const std::vector<P3>& p, ShellTemplate& t) {
  const int n = static_cast<int>(p.size());
  const int k = std::min(n - 1, 14);
  std::set<std::array<int, 3>> faces;
  std::vector<std::pair<double, int>> near(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < n; ++j) {
      const P3 d = sub(p[static_cast<std::size_t>(i)], p[static_cast<std::size_t>(j)]);
      near[static_cast<std::size_t>(j)] = {dot(d, d), j};
    }
    std::sort(near.begin(), near.end());
    for (int a = 1; a <= k; ++a) {
      for (int b = a + 1; b <= k; ++b) {
        add_if_hull_face(
            p,
            {i, near[static_cast<std::size_t>(a)].second, near[static_cast<std::size_t>(b)].second},
            faces, t);
      }
    }
  }
}

/// The shell's edges in greedy colour order: consecutive edges of one colour share no
/// particle, so the Gauss-Seidel sweep has independent updates in flight instead of one
/// dependency chain.
std::vector<std::pair<int, int>> coloured_edges(const ShellTemplate& t) {
  std::set<std::pair<int, int>> edges;
  for (std::size_t f = 0; f < t.tri_a.size(); ++f) {
    const int v[3] = {t.tri_a[f], t.tri_b[f], t.tri_c[f]};
    for (int e = 0; e < 3; ++e) {
      const int a = v[e], b = v[(e + 1) % 3];
      edges.insert({std::min(a, b), std::max(a, b)});
    }
  }
  std::vector<std::pair<int, int>> ordered;
  std::vector<std::pair<int, int>> left(edges.begin(), edges.end());
  while (!left.empty()) {
    std::vector<char> used(static_cast<std::size_t>(t.particles), 0);
    std::vector<std::pair<int, int>> rest;
    for (const auto& e : left) {
      if (used[static_cast<std::size_t>(e.first)] || used[static_cast<std::size_t>(e.second)]) {
        rest.push_back(e);
        continue;
      }
      used[static_cast<std::size_t>(e.first)] = used[static_cast<std::size_t>(e.second)] = 1;
      ordered.push_back(e);
    }
    left.swap(rest);
  }
  return ordered;
}

}  // namespace

Expected<ShellTemplate> make_shell_template(int n) {
  if (n != 1 && (n < 4 || n > kMaxShellParticles)) {
    return make_error(ErrorCode::kInvalidArgument, "particles", "shell size " + std::to_string(n),
                      "1 or 4.." + std::to_string(kMaxShellParticles));
  }
  ShellTemplate t;
  t.particles = n;
  if (n == 1) {
    t.ux = {0};
    t.uy = {0};
    t.uz = {0};
    t.volume_unit = 4.0 / 3.0 * std::numbers::pi;
    t.particle_radius_unit = 1;
    return t;
  }
  std::vector<P3> p(static_cast<std::size_t>(n));
  for (std::size_t i = 0; i < p.size(); ++i) {
    const std::array<double, 3> q = kernels::fibonacci_sphere_point(i, p.size());
    p[i] = {q[0], q[1], q[2]};
  }
  triangulate_hull(p, t);
  if (static_cast<int>(t.tri_a.size()) != 2 * n - 4) {
    return make_error(ErrorCode::kUnsupported, "particles",
                      "the Fibonacci shell of " + std::to_string(n) +
                          " particles did not triangulate cleanly (" +
                          std::to_string(t.tri_a.size()) + " faces)",
                      std::to_string(2 * n - 4) + " faces; try a neighbouring particle count");
  }
  const std::vector<std::pair<int, int>> edges = coloured_edges(t);
  double edge_sum = 0;
  for (const auto& [a, b] : edges) {
    const P3 d = sub(p[static_cast<std::size_t>(a)], p[static_cast<std::size_t>(b)]);
    const double len = std::sqrt(dot(d, d));
    t.edge_a.push_back(static_cast<std::uint16_t>(a));
    t.edge_b.push_back(static_cast<std::uint16_t>(b));
    t.edge_length.push_back(static_cast<float>(len));
    t.edge_inv_length.push_back(static_cast<float>(1.0 / len));
    edge_sum += len;
  }
  double six_v = 0;
  for (std::size_t f = 0; f < t.tri_a.size(); ++f) {
    six_v += dot(p[t.tri_a[f]], cross(p[t.tri_b[f]], p[t.tri_c[f]]));
  }
  t.volume_unit = six_v / 6.0;
  t.mean_edge_unit = static_cast<float>(edge_sum / static_cast<double>(edges.size()));
  // Neighbouring particles just touch along a mean edge, which seals the shell for contacts.
  t.particle_radius_unit = 0.5f * t.mean_edge_unit;
  for (const P3& q : p) {
    t.ux.push_back(static_cast<float>(q.x));
    t.uy.push_back(static_cast<float>(q.y));
    t.uz.push_back(static_cast<float>(q.z));
  }
  return t;
}

float GreyVolume::sample(Vec3f p_um) const {
  if (dims[0] < 1 || dims[1] < 1 || dims[2] < 1 ||
      value.size() != std::size_t(dims[0]) * std::size_t(dims[1]) * std::size_t(dims[2]))
    return 0;
  float u[3];
  int i0[3];
  for (int a = 0; a < 3; ++a) {
    u[a] = (p_um[a] - origin_um[a]) / spacing_um[a];
    // Beyond the faces of the volume (or NaN): nothing was scanned there.
    if (!(u[a] >= -0.5f && u[a] <= static_cast<float>(dims[a]) - 0.5f)) return 0;
    u[a] = std::clamp(u[a], 0.0f, static_cast<float>(dims[a] - 1));
    i0[a] = std::min(static_cast<int>(u[a]), std::max(0, dims[a] - 2));
    u[a] -= static_cast<float>(i0[a]);
  }
  auto at = [&](int di, int dj, int dk) {
    const int i = std::min(i0[0] + di, dims[0] - 1), j = std::min(i0[1] + dj, dims[1] - 1),
              k = std::min(i0[2] + dk, dims[2] - 1);
    return value[static_cast<std::size_t>(i) +
                 static_cast<std::size_t>(dims[0]) *
                     (static_cast<std::size_t>(j) + static_cast<std::size_t>(dims[1]) * k)];
  };
  auto lerp = [](float a, float b, float t) { return a + (b - a) * t; };
  const float x00 = lerp(at(0, 0, 0), at(1, 0, 0), u[0]), x10 = lerp(at(0, 1, 0), at(1, 1, 0), u[0]);
  const float x01 = lerp(at(0, 0, 1), at(1, 0, 1), u[0]), x11 = lerp(at(0, 1, 1), at(1, 1, 1), u[0]);
  return lerp(lerp(x00, x10, u[1]), lerp(x01, x11, u[1]), u[2]);
}

float Collider::sphere_radius_at(double t_s) const {
  const double v0 = 4.0 / 3.0 * std::numbers::pi * std::pow(static_cast<double>(radius_um), 3);
  const double v = std::max(0.0, v0 + static_cast<double>(volume_rate_um3_per_s) * t_s);
  return static_cast<float>(std::cbrt(v * 3.0 / (4.0 * std::numbers::pi)));
}

namespace {

/// Places the graph's state registers after the behaviours' attributes; returns their count.
std::uint32_t graph_state_row(CellType& type) {
  type.graph.state_offset = type.attribute_count;
  return static_cast<std::uint32_t>(type.graph.states.size());
}

}  // namespace

Expected<void> compile_model(Model& model) {
  if (model.colliders.size() > kMaxColliders)
    return make_error(ErrorCode::kInvalidArgument, "colliders",
                      "has " + std::to_string(model.colliders.size()) + " entries",
                      "at most " + std::to_string(kMaxColliders) + " colliders");
  model.shells.clear();
  std::vector<int> shell_sizes;
  for (CellType& type : model.types) {
    auto it = std::find(shell_sizes.begin(), shell_sizes.end(), type.particles);
    if (it == shell_sizes.end()) {
      auto shell = make_shell_template(type.particles);
      if (!shell) {
        Error e = shell.error();
        e.where = "cell type '" + type.name + "': " + e.where;
        return e;
      }
      shell_sizes.push_back(type.particles);
      model.shells.push_back(std::move(shell).value());
      it = shell_sizes.end() - 1;
    }
    type.shell = static_cast<std::uint32_t>(it - shell_sizes.begin());
    const ShellTemplate& t = model.shells[type.shell];
    type.cohesion_distance_um = type.cohesion_distance * model.scene_unit_um;
    type.cohesion_threshold_um = type.cohesion_threshold * model.scene_unit_um;
    // Table 1 stiffness s in [0.01, 1] -> edge spring constant k = s^2 k_max; alpha = 1/k
    // ([XPBD] compliance). Quadratic, so the range spans four decades of stiffness.
    const float k = type.stiffness * type.stiffness * model.max_edge_stiffness;
    type.edge_compliance = 1.0f / k;
    type.volume_compliance = model.volume_compliance;
    // Shape matching: each particle is tied to its goal by a spring of the edges' stiffness.
    type.shape_compliance = type.edge_compliance;
    type.rest_scale_um = type.radius_um / (1.0f + t.particle_radius_unit);
    if (type.particles == 1) type.rest_scale_um = type.radius_um;
  }
  // Behaviours: one instance per behaviour and type, attribute rows, the dispatch table.
  const std::size_t nb = model.behaviours.size();
  model.behaviour_slot.assign(model.types.size() * nb, -1);
  model.attribute_stride = 0;
  for (std::size_t ti = 0; ti < model.types.size(); ++ti) {
    CellType& type = model.types[ti];
    type.attribute_count = 0;
    for (std::size_t i = 0; i < type.behaviours.size(); ++i) {
      BehaviourInstance& inst = type.behaviours[i];
      const std::string where = "cell type '" + type.name + "' behaviour " + std::to_string(i);
      if (inst.behaviour >= nb)
        return make_error(ErrorCode::kInvalidArgument, where, "unknown behaviour index",
                          "an index into Model::behaviours");
      const Behaviour& b = model.behaviours[inst.behaviour];
      std::int32_t& slot = model.behaviour_slot[ti * nb + inst.behaviour];
      if (slot >= 0)
        return make_error(ErrorCode::kInvalidArgument, where,
                          "behaviour '" + b.name + "' is enabled twice", "one instance per type");
      slot = static_cast<std::int32_t>(i);
      for (std::size_t k = 0; k < b.params.size(); ++k) {
        const ParamSpec& p = b.params[k];
        const float v = inst.params[k];
        const bool in_range = p.kind == ParamKind::kField
                                  ? v >= 0 && v < static_cast<float>(model.fields.size())
                                  : v >= static_cast<float>(p.min) && v <= static_cast<float>(p.max);
        if (!in_range)
          return make_error(ErrorCode::kInvalidArgument, where + " (" + b.name + ")",
                            "parameter '" + p.name + "' = " + std::to_string(v) + " is invalid",
                            p.kind == ParamKind::kField
                                ? "the index of a field"
                                : "a value in [" + std::to_string(p.min) + ", " +
                                      std::to_string(p.max) + "]");
      }
      // Migration's speed is a terminal speed against the medium's drag.
      if (b.name == "migration" && !(model.damping_per_s > 0))
        return make_error(ErrorCode::kInvalidArgument, where + " (migration)",
                          "needs drag from the medium, but damping_per_s is 0",
                          "damping_per_s > 0 (e.g. 5)");
      inst.attribute_offset = type.attribute_count;
      type.attribute_count += static_cast<std::uint32_t>(b.attributes.size());
    }
    type.attribute_count += graph_state_row(type);
    model.attribute_stride = std::max(model.attribute_stride, type.attribute_count);
  }
  return ok();
}

const BehaviourInstance* Model::instance(std::uint32_t type, std::string_view name) const {
  for (const BehaviourInstance& inst : types[type].behaviours) {
    if (behaviours[inst.behaviour].name == name) return &inst;
  }
  return nullptr;
}

BehaviourInstance* Model::instance(std::uint32_t type, std::string_view name) {
  return const_cast<BehaviourInstance*>(std::as_const(*this).instance(type, name));
}

BehaviourInstance* enable_behaviour(Model& model, std::uint32_t type, std::string_view name) {
  if (BehaviourInstance* inst = model.instance(type, name)) return inst;
  for (std::size_t b = 0; b < model.behaviours.size(); ++b) {
    if (model.behaviours[b].name != name) continue;
    model.types[type].behaviours.push_back(
        default_instance(model.behaviours[b], static_cast<std::uint32_t>(b)));
    return &model.types[type].behaviours.back();
  }
  return nullptr;
}

}  // namespace boodle::sim
