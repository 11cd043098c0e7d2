#pragma once
/// Internal: what the scene reader (scene.cpp) and the spec compiler (spec_compile.cpp) share:
/// the error format (origin + "#" + JSON pointer) and the limits of a spec's values.

#include <cmath>
#include <cstddef>
#include <limits>
#include <sstream>
#include <string>

#include "boodle/core/json_reader.hpp"

namespace boodle::sim::detail {

/// A number as errors print it ("1e+09", "0.5").
inline std::string fmt_num(double v) {
  std::ostringstream o;
  o << v;
  return o.str();
}

// One home for these: the JSON reader's (boodle/core/json_reader.hpp).
using json_detail::escape_pointer;
using json_detail::to_float;

/// Most voxels of one field (2 x 8 bytes each: 4 GiB at the limit).
inline constexpr std::size_t kMaxFieldVoxels = std::size_t{1} << 28;
/// Largest voxel count along one axis of a field.
inline constexpr long long kMaxFieldDim = 1024;
/// Largest magnitude of a vector component (positions, velocities, gravity, normals).
inline constexpr double kMaxCoordinate = 1e9;

}  // namespace boodle::sim::detail
