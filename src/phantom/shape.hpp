#pragma once
/// The phantom's body: a metaball field of ellipsoids in normalised grid units (the grid spans
/// [-0.5, 0.5) on each axis), its rasterisation, and the exact Euclidean distance transform that
/// splits the tissue into an outer layer and a core. Internal to boodle_phantom.

#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <vector>

namespace boodle::phantom::detail {

/// One metaball: an ellipsoid with semi-axes along the columns of `rotation`.
struct Ellipsoid {
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();
  Eigen::Vector3d semi_axes = Eigen::Vector3d::Ones();
};

struct NamedPoint {
  std::string name;
  Eigen::Vector3d position = Eigen::Vector3d::Zero();
};

/// The body at developmental time `tau` (stage index, may be fractional), unscaled.
struct BodyShape {
  std::vector<Ellipsoid> parts;
  std::vector<NamedPoint> landmarks;  ///< tied to the parts; inside the body for any scale
};

/// Metaball sharpness β of F(p) = Σ exp(-β (q_i(p)² - 1)), q_i the ellipsoid's normalised radius.
/// The tissue is F >= 1; a lone ellipsoid gives exactly its own interior.
constexpr double kMetaballBeta = 3.0;

/// Trunk (three metaballs on a spine that elongates and bends ventrally), two lateral buds that
/// grow out, and a dorsal ridge.
[[nodiscard]] BodyShape body_shape(double tau);

/// Rasterises the body scaled by `scale` about the grid centre onto an n³ grid (voxel centres,
/// i fastest). Returns the number of tissue voxels; writes 1/0 into `mask` when it is not null.
std::int64_t rasterise(const BodyShape& shape, double scale, int n,
                       std::vector<std::uint8_t>* mask);

/// The scale whose rasterisation has `target_voxels` tissue voxels (to within 0.05 %), found by
/// cube-root secant steps with a bisection safeguard. Deterministic.
[[nodiscard]] double calibrate_scale(const BodyShape& shape, int n, double target_voxels);

/// Squared Euclidean distance (voxel units) from every voxel with mask != 0 to the nearest voxel
/// with mask == 0; 0 for the latter (Felzenszwalb & Huttenlocher 2012, separable lower
/// envelopes of parabolas).
[[nodiscard]] std::vector<float> squared_distance_to_background(
    const std::vector<std::uint8_t>& mask, int n);

}  // namespace boodle::phantom::detail
