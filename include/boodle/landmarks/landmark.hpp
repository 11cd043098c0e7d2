#pragma once
/// Landmarks and landmark sets. Positions are micrometres in the LPS world frame (the frame of
/// ITK, DICOM and the volume); readers convert from the file's frame and unit on import.

#include <Eigen/Core>
#include <cstdint>
#include <nlohmann/json_fwd.hpp>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "boodle/core/error.hpp"

namespace boodle::volume {
struct Geometry;
}

namespace boodle::landmarks {

/// The world frame a file's coordinates are in. Boodle's frame is LPS; RAS → LPS negates x and y.
enum class CoordinateSystem { kLps, kRas };

[[nodiscard]] const char* to_string(CoordinateSystem cs);

/// Converts a position between LPS and RAS (the map is its own inverse).
[[nodiscard]] inline Eigen::Vector3d convert(const Eigen::Vector3d& p, CoordinateSystem from,
                                             CoordinateSystem to) {
  if (from == to) return p;
  return {-p.x(), -p.y(), p.z()};
}

/// What a landmark marks: a point (0D), an open curve or a closed curve (1D, its control points;
/// a closed curve on a slice is how a 2D outline is stored).
enum class LandmarkKind { kPoint, kCurve, kClosedCurve };

[[nodiscard]] const char* to_string(LandmarkKind kind);

/// One landmark. `points_um` holds one position for a point, the ordered control points for a
/// curve (a closed curve's last point connects back to the first).
struct Landmark {
  std::uint64_t id = 0;  ///< unique in its set, stable across edits and copies (0 = unassigned)
  std::string label;
  LandmarkKind kind = LandmarkKind::kPoint;
  std::vector<Eigen::Vector3d> points_um;  ///< LPS µm
  bool visible = true;
  std::optional<std::string> description;

  /// The point's position, or a curve's first control point.
  [[nodiscard]] const Eigen::Vector3d& position_um() const { return points_um.front(); }

  friend bool operator==(const Landmark&, const Landmark&) = default;
};

/// Makes a point landmark.
[[nodiscard]] Landmark make_point(std::string label, const Eigen::Vector3d& position_um,
                                  std::uint64_t id = 0);

/// A named, ordered set of landmarks; ids are unique and never reused within the set.
struct LandmarkSet {
  std::string name;
  std::vector<Landmark> landmarks;
  std::uint64_t next_id = 1;  ///< the id the next added landmark gets

  [[nodiscard]] std::size_t size() const { return landmarks.size(); }
  [[nodiscard]] bool empty() const { return landmarks.empty(); }
  /// The landmark with this id, or nullptr.
  [[nodiscard]] const Landmark* find(std::uint64_t id) const;
  [[nodiscard]] Landmark* find(std::uint64_t id);
  /// The first landmark with this label, or nullptr.
  [[nodiscard]] const Landmark* find_label(std::string_view label) const;
  /// Appends a landmark, giving it the next id when its id is 0. Returns its id.
  std::uint64_t append(Landmark landmark);

  friend bool operator==(const LandmarkSet&, const LandmarkSet&) = default;
};

/// Checks the set's invariants: unique non-zero ids below next_id, finite positions, one point
/// for a point landmark, at least two control points for a curve and three for a closed curve.
[[nodiscard]] Expected<void> validate(const LandmarkSet& set);

/// Copies a set for the next simulation state (landmarks are traced over time): ids, labels and
/// positions stay, so a landmark keeps its identity across states.
[[nodiscard]] LandmarkSet copy_landmark_set(const LandmarkSet& source, std::string name);

/// An axis-aligned box in LPS µm.
struct Bounds {
  Eigen::Vector3d min_um{0.0, 0.0, 0.0};
  Eigen::Vector3d max_um{0.0, 0.0, 0.0};
  [[nodiscard]] bool contains(const Eigen::Vector3d& p, double tol_um = 0.0) const {
    return (p.array() >= min_um.array() - tol_um).all() &&
           (p.array() <= max_um.array() + tol_um).all();
  }
};

/// The world-space box around a volume's voxels (voxel extents, not centres), for any direction.
[[nodiscard]] Bounds bounds_of(const volume::Geometry& geometry);

/// A problem worth telling the user that does not stop the work (the landmark is kept).
struct LandmarkWarning {
  std::uint64_t landmark_id = 0;
  std::string label;
  std::string message;
};

/// One warning per landmark with a point outside `bounds` (e.g. the volume's). Nothing is removed.
[[nodiscard]] std::vector<LandmarkWarning> check_inside(const LandmarkSet& set,
                                                        const Bounds& bounds);

// JSON, Boodle's own storage schema (not a Slicer file):
// {"name": s, "next_id": n, "landmarks": [{"id", "label", "kind": "point"|"curve"|"closed_curve",
//  "points_um": [[x,y,z], ...], "visible", "description"?}]}. Unknown keys are errors.
[[nodiscard]] nlohmann::json to_json(const LandmarkSet& set);
[[nodiscard]] nlohmann::json to_json(const Landmark& landmark);
/// `where` names the source (a file or store key) for errors, which add a JSON pointer.
[[nodiscard]] Expected<LandmarkSet> landmark_set_from_json(const nlohmann::json& j,
                                                           std::string_view where);
[[nodiscard]] Expected<Landmark> landmark_from_json(const nlohmann::json& j,
                                                    std::string_view where);

}  // namespace boodle::landmarks
