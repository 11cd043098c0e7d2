#include "boodle/sim/fields.hpp"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <utility>

#include "internal.hpp"
#include "kernels/diffusion.hpp"
#include "kernels/reaction.hpp"

namespace boodle::sim {

namespace {

std::size_t voxels(const FieldSpec& s) {
  return static_cast<std::size_t>(s.dims[0]) * static_cast<std::size_t>(s.dims[1]) *
         static_cast<std::size_t>(s.dims[2]);
}
std::size_t at(const FieldSpec& s, int i, int j, int k) {
  return (static_cast<std::size_t>(k) * static_cast<std::size_t>(s.dims[1]) +
          static_cast<std::size_t>(j)) *
             static_cast<std::size_t>(s.dims[0]) +
         static_cast<std::size_t>(i);
}

/// Grid coordinates of a position, clamped so the trilinear stencil stays inside.
struct Stencil {
  int i[3];
  float f[3];
};
Stencil stencil(const FieldSpec& s, Vec3f p) {
  Stencil st{};
  for (int a = 0; a < 3; ++a) {
    const float g =
        (p[static_cast<std::size_t>(a)] - s.origin_um[static_cast<std::size_t>(a)]) / s.spacing_um;
    const int n = s.dims[static_cast<std::size_t>(a)];
    // Written so that NaN (a cell that blew up) clamps to voxel 0 instead of indexing anywhere:
    // every comparison with NaN is false.
    const float gc = g > 0.0f ? std::min(g, static_cast<float>(n - 1)) : 0.0f;
    int i0 = std::min(static_cast<int>(std::floor(gc)), std::max(0, n - 2));
    st.i[a] = i0;
    st.f[a] = n > 1 ? gc - static_cast<float>(i0) : 0.0f;
  }
  return st;
}

/// Calls visit(voxel index, trilinear weight) for the 8 voxels around p (clamped to the grid),
/// in a fixed order (x fastest), so deposit and sample see the same stencil.
template <class Visit>
void for_each_corner(const FieldSpec& s, Vec3f p, Visit&& visit) {
  const Stencil st = stencil(s, p);
  for (int dk = 0; dk < 2; ++dk) {
    for (int dj = 0; dj < 2; ++dj) {
      for (int di = 0; di < 2; ++di) {
        const int i = std::min(st.i[0] + di, s.dims[0] - 1);
        const int j = std::min(st.i[1] + dj, s.dims[1] - 1);
        const int k = std::min(st.i[2] + dk, s.dims[2] - 1);
        const double w = (di ? st.f[0] : 1 - st.f[0]) * (dj ? st.f[1] : 1 - st.f[1]) *
                         (dk ? st.f[2] : 1 - st.f[2]);
        visit(at(s, i, j, k), w);
      }
    }
  }
}

}  // namespace

void init_field(const FieldSpec& spec, FieldState& state) {
  state.value.assign(voxels(spec), 0.0);
  state.scratch.assign(voxels(spec), 0.0);
}

int field_substeps(const FieldSpec& spec, double dt_s) {
  const double r = spec.diffusion_um2_per_s * dt_s / (double(spec.spacing_um) * spec.spacing_um);
  // Saturate before the conversion (an out-of-range double -> int is undefined); scenes are
  // limited to kMaxFieldSubsteps by the validator.
  const double n = std::ceil(r / kFieldCfl);
  return n >= 1 ? static_cast<int>(std::min(n, 2147483647.0)) : 1;
}

void advance_field(const FieldSpec& spec, FieldState& state, double dt_s, const ParallelFor& pool) {
  if (state.value.empty()) return;
  const int n = field_substeps(spec, dt_s);
  const double h = dt_s / n;
  const double r = spec.diffusion_um2_per_s * h / (double(spec.spacing_um) * spec.spacing_um);
  const double k = static_cast<double>(spec.decay_per_s);
  const double decay = std::exp(-k * h);
  // Exact zero-order production over the substep, with the decay acting on it meanwhile.
  const double p = static_cast<double>(spec.production_per_s);
  const double source = p == 0 ? 0.0 : k > 0 ? -p * std::expm1(-k * h) / k : p * h;
  const int nx = spec.dims[0], ny = spec.dims[1], nz = spec.dims[2];
  for (int s = 0; s < n; ++s) {
    const double* in = state.value.data();
    double* out = state.scratch.data();
    detail::parallel(pool, static_cast<std::size_t>(nz), 4, [&](std::size_t b, std::size_t e) {
      kernels::diffuse_ftcs(b, e, nx, ny, nz, r, decay, source, in, out);
    });
    std::swap(state.value, state.scratch);
  }
}

void deposit(const FieldSpec& spec, FieldState& state, Vec3f p, double amount) {
  if (state.value.empty()) return;
  for_each_corner(spec, p, [&](std::size_t v, double w) { state.value[v] += w * amount; });
}

float sample(const FieldSpec& spec, const FieldState& state, Vec3f p) {
  if (state.value.empty()) return 0;
  double v = 0;
  for_each_corner(spec, p, [&](std::size_t c, double w) { v += w * state.value[c]; });
  return static_cast<float>(v);
}

Vec3f gradient(const FieldSpec& spec, const FieldState& state, Vec3f p) {
  Vec3f g{0, 0, 0};
  const float h = spec.spacing_um;
  for (std::size_t a = 0; a < 3; ++a) {
    Vec3f lo = p, hi = p;
    lo[a] -= h;
    hi[a] += h;
    g[a] = (sample(spec, state, hi) - sample(spec, state, lo)) / (2 * h);
  }
  return g;
}

void react_fields(const std::vector<Reaction>& reactions, std::vector<FieldState>& fields,
                  double dt_s, const ParallelFor& pool) {
  if (reactions.empty()) return;
  const std::size_t n = fields[reactions[0].a].value.size();
  for (const Reaction& r : reactions) {
    // The scene validator (and compile_model's callers) guarantee one grid per reaction.
    assert(fields[r.a].value.size() == n && fields[r.b].value.size() == n);
    assert(r.product == kNoField || fields[r.product].value.size() == n);
    (void)r;
  }
  // Voxels are independent: chunk by voxel, and run the reactions in order inside each chunk.
  detail::parallel(pool, n, kReactionGrain, [&](std::size_t b, std::size_t e) {
    for (const Reaction& r : reactions) {
      double* product = r.product == kNoField ? nullptr : fields[r.product].value.data();
      kernels::react_mass_action(b, e, static_cast<double>(r.rate_per_amount_s) * dt_s,
                                 fields[r.a].value.data(), fields[r.b].value.data(), product);
    }
  });
}

double field_total(const FieldState& state) {
  double s = 0;
  for (double v : state.value) s += v;
  return s;
}

}  // namespace boodle::sim
