#pragma once
/// Landmark edits as values (command pattern): each edit applies to a LandmarkSet and yields its
/// inverse, so a session can undo and redo, and the store can log edits as JSON and apply them in
/// a transaction.

#include <Eigen/Core>
#include <cstddef>
#include <cstdint>
#include <nlohmann/json_fwd.hpp>
#include <optional>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

#include "boodle/core/error.hpp"
#include "boodle/landmarks/landmark.hpp"

namespace boodle::landmarks {

/// Adds a landmark (id 0: the set's next id) at `index` (default: the end).
struct AddLandmark {
  Landmark landmark;
  std::optional<std::size_t> index;
};
/// Removes a landmark; its id is never reused.
struct RemoveLandmark {
  std::uint64_t id = 0;
};
/// Moves one point of a landmark (control point `point` of a curve) to `to_um` (LPS µm).
struct MoveLandmark {
  std::uint64_t id = 0;
  Eigen::Vector3d to_um{0.0, 0.0, 0.0};
  std::size_t point = 0;
};
struct RenameLandmark {
  std::uint64_t id = 0;
  std::string label;
};
/// Show (true) or hide (false).
struct SetVisibility {
  std::uint64_t id = 0;
  bool visible = true;
};
struct SetDescription {
  std::uint64_t id = 0;
  std::optional<std::string> description;
};

using LandmarkEdit = std::variant<AddLandmark, RemoveLandmark, MoveLandmark, RenameLandmark,
                                  SetVisibility, SetDescription>;

/// An edit as it was applied (ids resolved), and the edit that undoes it.
struct AppliedEdit {
  LandmarkEdit forward;
  LandmarkEdit inverse;
};

/// Applies one edit. On error the set is unchanged (unknown id: kNotFound; duplicate id:
/// kConflict; bad point index or non-finite position: kInvalidArgument).
[[nodiscard]] Expected<AppliedEdit> apply_edit(LandmarkSet& set, const LandmarkEdit& edit);

/// One editing session over one set: every change goes through apply(), which records it for
/// undo/redo. A batch is one undo step (e.g. "hide all"). A new edit clears the redo stack.
class LandmarkSession {
 public:
  explicit LandmarkSession(LandmarkSet set, std::size_t max_undo = 1000);

  [[nodiscard]] const LandmarkSet& set() const { return set_; }

  /// Applies one edit as one undo step. Returns the applied forms (with resolved ids).
  Expected<AppliedEdit> apply(const LandmarkEdit& edit);
  /// Applies edits in order as one undo step, all or nothing.
  Expected<std::vector<AppliedEdit>> apply(const std::vector<LandmarkEdit>& edits);

  [[nodiscard]] bool can_undo() const { return !undo_.empty(); }
  [[nodiscard]] bool can_redo() const { return !redo_.empty(); }
  [[nodiscard]] std::size_t undo_depth() const { return undo_.size(); }
  [[nodiscard]] std::size_t redo_depth() const { return redo_.size(); }
  /// Reverts the last step. kInvalidArgument when there is nothing to undo.
  Expected<void> undo();
  /// Re-applies the last undone step. kInvalidArgument when there is nothing to redo.
  Expected<void> redo();

 private:
  using Step = std::vector<AppliedEdit>;
  LandmarkSet set_;
  std::vector<Step> undo_;
  std::vector<Step> redo_;
  std::size_t max_undo_;
};

// JSON: {"op": "add"|"remove"|"move"|"rename"|"set_visibility"|"set_description", ...fields}.
[[nodiscard]] nlohmann::json to_json(const LandmarkEdit& edit);
[[nodiscard]] Expected<LandmarkEdit> landmark_edit_from_json(const nlohmann::json& j,
                                                             std::string_view where);

}  // namespace boodle::landmarks
