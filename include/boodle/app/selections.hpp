#pragma once
/// Workflow operations on a state's voxel selections: make one from landmarks (sphere, k nearest,
/// polygon) or from two stored ones (union, intersection, difference), list, load and delete.

#include <Eigen/Core>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "boodle/app/scan_cache.hpp"
#include "boodle/app/state.hpp"
#include "boodle/landmarks/selection.hpp"

namespace boodle::app {

using SelectionMode = landmarks::SelectionSpec::Mode;

/// The mode named "sphere", "knn", "polygon", "union", "intersection" or "difference" (as a
/// stored spec's "mode" and the server's requests name it), or none for another name.
[[nodiscard]] std::optional<SelectionMode> selection_mode(std::string_view name);
/// Union, intersection or difference: a mode of two stored selections.
[[nodiscard]] bool is_combination(SelectionMode mode);
/// The mode names, for error messages.
inline constexpr const char* kSelectionModeNames =
    "sphere, knn, polygon, union, intersection or difference";

/// A new stored selection. Which fields count depends on `mode`:
///   kSphere: landmarks (default all), radius_um, curve_step_um;  kKnn: landmarks, k;
///   kPolygon: pins_um, or landmarks as pins (or one closed curve), view_dir, depth, slice;
///   kUnion / kIntersection / kDifference: the stored selections `a` and `b`.
struct SelectRequest {
  StateRef state;
  std::string name;
  SelectionMode mode = SelectionMode::kSphere;
  std::string set;                     ///< landmark set; empty: the state's only set
  std::vector<std::string> landmarks;  ///< labels or ids, in order
  std::optional<double> radius_um, curve_step_um;
  std::size_t k = 0;
  std::vector<Eigen::Vector3d> pins_um;
  std::optional<Eigen::Vector3d> view_dir;
  std::optional<double> depth_min_um, depth_max_um, slice_thickness_um;
  std::string a, b;
  bool replace = false;        ///< overwrite a selection of the same name
  ScanCache* cache = nullptr;  ///< where the state's scan is read from (not owned); null: loaded
};

/// A selection as stored (without its voxels).
struct SelectionResult {
  std::string state_name;
  store::SelectionInfo info;
};

/// Evaluates and stores a selection; an empty result is an error and stores nothing.
[[nodiscard]] Expected<SelectionResult> make_selection(const SelectRequest& request);

struct SelectionList {
  std::string state_name;
  std::vector<store::SelectionInfo> selections;
};
[[nodiscard]] Expected<SelectionList> list_selections(const StateRef& state);

/// One stored selection with its voxels.
struct LoadedSelection {
  std::string state_name;
  store::StoredSelection selection;
};
[[nodiscard]] Expected<LoadedSelection> load_selection(const StateRef& state,
                                                       const std::string& name);

/// Evaluates a selection as make_selection does but stores nothing (the UI's live preview): the
/// selection with its name as requested (may be empty; no updated_utc) and its voxels. An empty
/// result is a preview of 0 voxels, not an error.
[[nodiscard]] Expected<LoadedSelection> preview_selection(const SelectRequest& request);

[[nodiscard]] Expected<void> delete_selection(const StateRef& state, const std::string& name);

}  // namespace boodle::app
