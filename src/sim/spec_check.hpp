#pragma once
/// Internal: what the scene reader (scene.cpp) and the spec compiler (spec_compile.cpp) share:
/// the error format (origin + "#" + JSON pointer) and the limits of a spec's values.

#include <cmath>
#include <cstddef>
#include <limits>
#include <sstream>
#include <string>

namespace boodle::sim::detail {

/// A number as errors print it ("1e+09", "0.5").
inline std::string fmt_num(double v) {
  std::ostringstream o;
  o << v;
  return o.str();
}

/// A key as a JSON pointer token (RFC 6901: "~" -> "~0", "/" -> "~1").
inline std::string escape_pointer(const std::string& key) {
  std::string out;
  for (char ch : key) {
    if (ch == '~')
      out += "~0";
    else if (ch == '/')
      out += "~1";
    else
      out += ch;
  }
  return out;
}

/// A double as a float without undefined behaviour: beyond float's range it is +-infinity (which
/// compile's range checks then refuse).
inline float to_float(double x) {
  constexpr double kMax = std::numeric_limits<float>::max();
  if (std::abs(x) > kMax)
    return x > 0 ? std::numeric_limits<float>::infinity() : -std::numeric_limits<float>::infinity();
  return static_cast<float>(x);
}

/// Most voxels of one field (2 x 8 bytes each: 4 GiB at the limit).
inline constexpr std::size_t kMaxFieldVoxels = std::size_t{1} << 28;
/// Largest voxel count along one axis of a field.
inline constexpr long long kMaxFieldDim = 1024;
/// Largest magnitude of a vector component (positions, velocities, gravity, normals).
inline constexpr double kMaxCoordinate = 1e9;

}  // namespace boodle::sim::detail
