#pragma once
/// Convex-hull shape fitness (docs/optimise.md, "Fitness"): the convex hull of a point set
/// (qhull, reentrant C API), M area-weighted random points on each of two hulls, and the
/// symmetric mean closest-point distance d between the two samples (nanoflann), normalised by
/// the target's size L: F = 1 / (1 + d / L), in (0, 1], higher is better.

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>
#include <string_view>
#include <vector>

#include "boodle/core/error.hpp"

namespace boodle::optimize {

using Point3 = std::array<double, 3>;

/// A triangulated convex hull (outward counter-clockwise triangles), um.
struct Hull {
  std::vector<Point3> vertices;
  std::vector<std::array<std::uint32_t, 3>> triangles;
  double area_um2 = 0;
  double volume_um3 = 0;
};

/// The convex hull of `points` (qhull "Qt": triangulated facets). Errors (kInvalidArgument): fewer
/// than 4 points, non-finite coordinates, or points that span no volume (all on a plane, a line
/// or one point), naming `where`; the message carries qhull's exit code and first line. Any other
/// qhull failure (out of memory, an internal error) is kInternal. Vertices are only the hull's
/// own, numbered in input order; triangles are sorted, so the result does not depend on qhull's
/// facet order. Nothing is printed: qhull's messages are kept in memory. Thread-safe (one qhull
/// state per call).
[[nodiscard]] Expected<Hull> convex_hull(std::span<const Point3> points, std::string_view where);

/// `count` points on the hull's surface, uniform by area: a triangle chosen with probability
/// proportional to its area, then a uniform point in it. Deterministic in `seed`.
[[nodiscard]] std::vector<Point3> sample_surface(const Hull& hull, std::size_t count,
                                                 std::uint64_t seed);

/// The target's size L: the radius of the sphere with the hull's volume, (3 V / 4 pi)^(1/3).
[[nodiscard]] double hull_size_um(const Hull& hull);

/// A shortest-distance segment, from a point of one sample to its closest point in the other
/// (Fig. 8's green lines).
struct Segment {
  Point3 from, to;
  double length_um = 0;
};

/// The distance between two hull samples.
struct HullDistance {
  double d_um = 0;          ///< (mean over a of min |a - b| + mean over b of min |b - a|) / 2
  double d_sim_to_target_um = 0;  ///< mean over the simulated sample
  double d_target_to_sim_um = 0;  ///< mean over the target sample
  double size_um = 0;       ///< L
  double f = 0;             ///< 1 / (1 + d / L)
  std::vector<Segment> segments;  ///< from simulated points to the target, evenly chosen
};

/// Compares a simulated sample with a target sample (both non-empty) of a target of size
/// `size_um` (> 0), keeping `segments` shortest-distance segments (from every
/// (|sim| / segments)-th simulated point to its closest target point; 0 keeps none).
[[nodiscard]] HullDistance compare_samples(std::span<const Point3> simulated,
                                           std::span<const Point3> target, double size_um,
                                           std::size_t segments = 64);

}  // namespace boodle::optimize
