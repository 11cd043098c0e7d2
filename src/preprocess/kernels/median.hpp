#pragma once
// Exact 3x3x3 median filter. Internal to preprocess.

#include <array>
#include <cstdint>

#include "boodle/core/parallel.hpp"

namespace boodle::preprocess::kernels {

/// out[v] = median of the 27 values around v, with edge voxels replicated beyond the grid (ITK's
/// zero-flux Neumann boundary, so the result equals itk::MedianImageFilter with radius 1).
/// `in` and `out` hold size[0]*size[1]*size[2] values, i fastest, and must not overlap.
void median_3x3x3(const float* in, float* out, const std::array<std::int64_t, 3>& size,
                  const ParallelFor& pool);

}  // namespace boodle::preprocess::kernels
