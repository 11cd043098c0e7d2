#include "boodle/volume/volume.hpp"

namespace boodle::volume {

bool Geometry::same_grid(const Geometry& other, double tol_um) const {
  return size == other.size && (spacing_um - other.spacing_um).cwiseAbs().maxCoeff() <= tol_um &&
         (origin_um - other.origin_um).cwiseAbs().maxCoeff() <= tol_um &&
         (direction - other.direction).cwiseAbs().maxCoeff() <= 1e-9;
}

const char* to_string(PixelType t) {
  switch (t) {
    case PixelType::kUInt8: return "uint8";
    case PixelType::kInt8: return "int8";
    case PixelType::kUInt16: return "uint16";
    case PixelType::kInt16: return "int16";
    case PixelType::kUInt32: return "uint32";
    case PixelType::kInt32: return "int32";
    case PixelType::kFloat32: return "float32";
    case PixelType::kFloat64: return "float64";
  }
  return "?";
}

}  // namespace boodle::volume
