#pragma once
/// Selections of voxels from landmarks: the paper's three modes (sphere, k nearest, polygon),
/// each with a single user parameter, and their union, intersection and difference. A selection
/// is a sorted list of indices into one VoxelCloud, plus the voxels each source landmark
/// contributed, so it can report the count per source.

#include <Eigen/Core>
#include <cstdint>
#include <nlohmann/json_fwd.hpp>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "boodle/core/error.hpp"
#include "boodle/landmarks/landmark.hpp"
#include "boodle/landmarks/voxel_index.hpp"

namespace boodle {
class ParallelFor;
}

namespace boodle::landmarks {

/// The voxels one source (a landmark, or a polygon) contributed; sorted ascending, unique.
struct SelectionSource {
  std::uint64_t landmark_id = 0;  ///< 0 for a polygon drawn from free pins
  std::string label;
  std::vector<std::uint32_t> voxels;

  friend bool operator==(const SelectionSource&, const SelectionSource&) = default;
};

struct Selection {
  std::vector<std::uint32_t> voxels;  ///< indices into the cloud, sorted ascending, unique
  std::vector<SelectionSource> sources;

  [[nodiscard]] std::size_t size() const { return voxels.size(); }
  [[nodiscard]] bool empty() const { return voxels.empty(); }

  friend bool operator==(const Selection&, const Selection&) = default;
};

struct SourceCount {
  std::uint64_t landmark_id = 0;
  std::string label;
  std::size_t voxel_count = 0;
};

/// What a selection reports.
struct SelectionStats {
  std::size_t voxel_count = 0;
  double mean_grey = 0.0;  ///< 0 for an empty selection
  std::vector<SourceCount> per_source;
};

[[nodiscard]] SelectionStats selection_stats(const Selection& selection,
                                             const preprocess::VoxelCloud& cloud);

/// Points along a curve landmark's polyline (closing segment included for a closed curve), at most
/// `step_um` apart, control points included. A point landmark gives its position.
[[nodiscard]] std::vector<Eigen::Vector3d> sample_curve(const Landmark& landmark, double step_um);

struct SphereOptions {
  double radius_um = 0.0;  ///< the user parameter
  /// Spacing of sphere centres along curves; nullopt: radius/2, so the union of spheres covers
  /// every voxel within 0.968·r of the curve and none farther than r.
  std::optional<double> curve_step_um;
};

/// All voxels within radius of each landmark (points), or of the curve samples (curves: the
/// union of spheres lifts a 1D landmark into 3D).
[[nodiscard]] Expected<Selection> select_sphere(const VoxelIndex& index,
                                                std::span<const Landmark> landmarks,
                                                const SphereOptions& options,
                                                const ParallelFor* pool = nullptr);

/// Exactly min(k, cloud size) nearest voxels to each landmark; for a curve, to each of its
/// control points.
[[nodiscard]] Expected<Selection> select_knn(const VoxelIndex& index,
                                             std::span<const Landmark> landmarks, std::size_t k,
                                             const ParallelFor* pool = nullptr);

/// Polygon selection. Pins are closed (last → first); a repeated first pin at the end is dropped.
/// Voxel p is selected when its projection along the view direction d falls inside the polygon
/// (the pins projected the same way; even-odd rule) and its depth dot(p − c, d̂) lies in the
/// depth range, where c is the pins' centroid (the polygon's plane is the plane through c normal
/// to d).
struct PolygonOptions {
  /// Camera direction (from the eye into the scene), any length. nullopt: the normal of the
  /// pins' best-fit plane (a polygon drawn on a slice).
  std::optional<Eigen::Vector3d> view_dir;
  std::optional<double> depth_min_um;  ///< nullopt: unbounded in front
  std::optional<double> depth_max_um;  ///< nullopt: unbounded behind
  /// A polygon on a slice: the depth range becomes [−t/2, t/2] about the polygon's plane, and
  /// it may not be combined with depth_min/max.
  std::optional<double> slice_thickness_um;
  std::uint64_t source_id = 0;  ///< recorded in the selection's source (e.g. a closed curve's id)
  std::string source_label = "polygon";
};

[[nodiscard]] Expected<Selection> select_polygon(const preprocess::VoxelCloud& cloud,
                                                 std::span<const Eigen::Vector3d> pins_um,
                                                 const PolygonOptions& options,
                                                 const ParallelFor* pool = nullptr);

/// Pins picked one after another; picking the first pin again (within `close_tolerance_um`,
/// with at least three pins placed) closes the polygon.
class PinSequence {
 public:
  explicit PinSequence(double close_tolerance_um) : tolerance_um_(close_tolerance_um) {}
  /// Adds a pin, or closes the polygon. Returns true when this pick closed it. Picks after
  /// closing are ignored.
  bool pick(const Eigen::Vector3d& p_um);
  [[nodiscard]] bool closed() const { return closed_; }
  [[nodiscard]] const std::vector<Eigen::Vector3d>& pins() const { return pins_; }

 private:
  double tolerance_um_;
  std::vector<Eigen::Vector3d> pins_;
  bool closed_ = false;
};

/// Set operations. Sources are carried over restricted to the result's voxels (sources with the
/// same landmark id and label merge; a difference keeps only the left operand's sources).
[[nodiscard]] Selection selection_union(const Selection& a, const Selection& b);
[[nodiscard]] Selection selection_intersection(const Selection& a, const Selection& b);
[[nodiscard]] Selection selection_difference(const Selection& a, const Selection& b);

/// A selection as data, to store with its result and re-evaluate (e.g. on another state).
/// JSON: {"mode": "sphere", "radius_um": r, "landmarks": [ids]?, "curve_step_um"?}
///       {"mode": "knn", "k": k, "landmarks": [ids]?}
///       {"mode": "polygon", "pins_um": [[x,y,z],...] | "landmark": id, "view_dir"?: [x,y,z],
///        "depth_um"?: [min|null, max|null], "slice_thickness_um"?}
///       {"mode": "union"|"intersection"|"difference", "of": [spec, spec]}
/// "landmarks" absent: every landmark of the set.
struct SelectionSpec {
  enum class Mode { kSphere, kKnn, kPolygon, kUnion, kIntersection, kDifference };
  Mode mode = Mode::kSphere;
  std::vector<std::uint64_t> landmark_ids;  ///< sphere/knn; empty: all
  double radius_um = 0.0;
  std::optional<double> curve_step_um;
  std::size_t k = 0;
  std::vector<Eigen::Vector3d> pins_um;           ///< polygon from free pins, or
  std::optional<std::uint64_t> polygon_landmark;  ///< from a closed curve's control points
  std::optional<Eigen::Vector3d> view_dir;
  std::optional<double> depth_min_um, depth_max_um, slice_thickness_um;
  std::vector<SelectionSpec> operands;  ///< set operations: exactly two
};

[[nodiscard]] nlohmann::json to_json(const SelectionSpec& spec);
[[nodiscard]] Expected<SelectionSpec> selection_spec_from_json(const nlohmann::json& j,
                                                               std::string_view where);
/// Evaluates a spec against a cloud (through its index) and a landmark set. Unknown landmark
/// ids are kNotFound.
[[nodiscard]] Expected<Selection> evaluate(const SelectionSpec& spec, const VoxelIndex& index,
                                           const LandmarkSet& set,
                                           const ParallelFor* pool = nullptr);

/// JSON of a result: {"voxels": [...], "sources": [{"landmark_id", "label", "voxels"}]}.
[[nodiscard]] nlohmann::json to_json(const Selection& selection);
/// Checks sortedness and, when `cloud_size` is given, that every index is below it.
[[nodiscard]] Expected<Selection> selection_from_json(const nlohmann::json& j,
                                                      std::string_view where,
                                                      std::optional<std::size_t> cloud_size = {});

}  // namespace boodle::landmarks
