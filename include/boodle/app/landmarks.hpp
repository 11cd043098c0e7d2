#pragma once
/// Workflow operations on a state's landmark sets: list, import, edit (add, move, rename,
/// remove, show, hide) with undo/redo across sessions, export and copy to another state.
/// Landmarks outside the state's volume are kept; the results carry a warning for each.

#include <Eigen/Core>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "boodle/app/state.hpp"
#include "boodle/landmarks/io.hpp"

namespace boodle::app {

/// The landmark sets of a state.
struct LandmarkSetList {
  std::string state_name;  ///< "series #index"
  std::vector<store::LandmarkSetInfo> sets;
};
[[nodiscard]] Expected<LandmarkSetList> list_landmark_sets(const StateRef& state);

/// One stored set, as it is now.
[[nodiscard]] Expected<landmarks::LandmarkSet> load_landmark_set(const StateRef& state,
                                                                 const std::string& set);

struct ImportLandmarksRequest {
  StateRef state;
  std::filesystem::path file;      ///< .mrk.json, .fcsv, .pts, .tag, .tps, Morphologika .txt
  landmarks::ReadOptions read;     ///< format, unit and frame overrides
  std::string set;                 ///< the stored name; empty: the file's own name
  bool replace = false;            ///< overwrite a set of the same name
};

/// A set as stored, with warnings: lines of the file read as Latin-1 (not UTF-8), and landmarks
/// outside the volume (they are kept).
struct LandmarkSetResult {
  std::string state_name;
  landmarks::LandmarkSet set;
  std::vector<std::string> warnings;
};
[[nodiscard]] Expected<LandmarkSetResult> import_landmarks(const ImportLandmarksRequest& request);

enum class LandmarkEditKind { kAdd, kMove, kRename, kRemove, kShow, kHide };

/// The edit named "add", "move", "rename", "remove", "show" or "hide" (the CLI's actions and the
/// server's "op"), or none for another name.
[[nodiscard]] std::optional<LandmarkEditKind> landmark_edit_kind(std::string_view name);
/// The edit names, for error messages.
inline constexpr const char* kLandmarkEditNames = "add, move, rename, remove, show or hide";

/// One edit of a set; the landmark is named by id or label (add: `label` is the new label).
struct EditLandmarksRequest {
  StateRef state;
  std::string set;  ///< empty: the state's only set
  LandmarkEditKind kind = LandmarkEditKind::kAdd;
  std::optional<std::uint64_t> id;
  std::string label;
  bool all = false;                           ///< show/hide: every landmark, one undo step
  std::optional<Eigen::Vector3d> position_um; ///< add: where; move: to where (LPS µm)
  std::size_t point = 0;                      ///< move: the control point of a curve
  std::string new_label;                      ///< rename
  std::string description;                    ///< add
};

/// The set after an edit, undo or redo. `changed` is false when there was nothing to edit
/// (show/hide --all of an empty set); `outcome.set` is then the set as loaded.
struct LandmarkEditResult {
  std::string state_name;
  store::LandmarkEditOutcome outcome;
  bool changed = true;
  std::vector<std::string> warnings;
};
/// An add to a named set that does not exist yet creates the set (removed again when the add
/// fails); the other edits need an existing set (kNotFound naming the state's sets).
[[nodiscard]] Expected<LandmarkEditResult> edit_landmarks(const EditLandmarksRequest& request);
/// Undo or redo the last edit of a set (stored: works across sessions). `set` empty: the only set.
[[nodiscard]] Expected<LandmarkEditResult> undo_landmark_edit(const StateRef& state,
                                                              const std::string& set);
[[nodiscard]] Expected<LandmarkEditResult> redo_landmark_edit(const StateRef& state,
                                                              const std::string& set);

struct ExportLandmarksRequest {
  StateRef state;
  std::string set;  ///< empty: the only set
  std::filesystem::path file;
  landmarks::WriteOptions write;
};
struct ExportLandmarksResult {
  std::string set;
  std::size_t landmarks = 0;
  std::filesystem::path file;
};
[[nodiscard]] Expected<ExportLandmarksResult> export_landmarks(
    const ExportLandmarksRequest& request);

/// Copies a set to another state (landmarks keep their LPS positions).
struct CopyLandmarksRequest {
  StateRef from;
  std::string set;     ///< empty: the only set of `from`
  StateRef to;
  std::string to_set;  ///< empty: the same name
  bool replace = false;
};
struct CopyLandmarksResult {
  std::string from_name, to_name, source_set;
  landmarks::LandmarkSet copy;  ///< as stored in the target
  std::vector<std::string> warnings;
};
[[nodiscard]] Expected<CopyLandmarksResult> copy_landmarks(const CopyLandmarksRequest& request);

}  // namespace boodle::app
