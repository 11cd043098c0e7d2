// Exact 3x3x3 median by forgetful selection (Paeth 1990, "Median finding on a 3x3 grid";
// generalised: keep floor(n/2)+2 candidates, repeatedly drop the minimum and the maximum and take
// in one new value). 27 values need 13 rounds of min/max passes; every operation is a
// branch-free compare-exchange done on W voxels of a row at once, which the compiler
// vectorises. Several times faster than itk::MedianImageFilter (docs/benchmarks.md), and
// bit-identical to it.
#include "median.hpp"

#include <algorithm>

namespace boodle::preprocess::kernels {
namespace {

constexpr int kLanes = 32;  // voxels of a row processed together (32 measured best)
using Lanes = float[kLanes];

// a and b are always different rows: __restrict lets the compiler use packed min/max.
inline void compare_exchange(float* __restrict a, float* __restrict b) {
  for (int l = 0; l < kLanes; ++l) {
    const float x = a[l], y = b[l];
    a[l] = std::min(x, y);
    b[l] = std::max(x, y);
  }
}

// v[0..27) hold the 27 neighbourhoods of kLanes voxels; returns the medians in `out`.
inline void median_of_27(Lanes (&v)[27], float* out, int count) {
  int lo = 0, hi = 15, next = 15;
  while (true) {
    for (int i = lo + 1; i < hi; ++i) compare_exchange(v[lo], v[i]);       // min to lo
    for (int i = lo + 1; i < hi - 1; ++i) compare_exchange(v[i], v[hi - 1]);  // max to hi-1
    ++lo;
    if (next < 27) {
      std::copy(v[next], v[next] + kLanes, v[hi - 1]);  // the max leaves, a new value enters
      ++next;
    } else {
      --hi;
    }
    if (hi - lo == 1) break;
  }
  std::copy(v[lo], v[lo] + count, out);
}

}  // namespace

void median_3x3x3(const float* in, float* out, const std::array<std::int64_t, 3>& size,
                  const ParallelFor& pool) {
  const std::int64_t nx = size[0], ny = size[1], nz = size[2];
  const auto rows = static_cast<std::size_t>(ny * nz);
  pool.run(rows, 8, [&](std::size_t begin, std::size_t end) {
    Lanes v[27];
    for (std::size_t row = begin; row < end; ++row) {
      const auto j = static_cast<std::int64_t>(row) % ny;
      const auto k = static_cast<std::int64_t>(row) / ny;
      const float* neighbours[9];
      int n = 0;
      for (int dz = -1; dz <= 1; ++dz) {
        const std::int64_t kk = std::clamp<std::int64_t>(k + dz, 0, nz - 1);
        for (int dy = -1; dy <= 1; ++dy) {
          const std::int64_t jj = std::clamp<std::int64_t>(j + dy, 0, ny - 1);
          neighbours[n++] = in + nx * (jj + ny * kk);
        }
      }
      float* dst = out + nx * (j + ny * k);
      for (std::int64_t x = 0; x < nx; x += kLanes) {
        const int count = static_cast<int>(std::min<std::int64_t>(kLanes, nx - x));
        const bool interior = x >= 1 && x + kLanes + 1 <= nx;
        int slot = 0;
        for (const float* r : neighbours) {
          for (int dx = -1; dx <= 1; ++dx, ++slot) {
            if (interior) {
              std::copy(r + x + dx, r + x + dx + kLanes, v[slot]);
            } else {
              for (int l = 0; l < kLanes; ++l) {
                const std::int64_t xi =
                    std::clamp<std::int64_t>(x + std::min(l, count - 1) + dx, 0, nx - 1);
                v[slot][l] = r[xi];
              }
            }
          }
        }
        median_of_27(v, dst + x, count);
      }
    }
  });
}

}  // namespace boodle::preprocess::kernels
