#pragma once
/// The UI's saved session (which state, menu, camera, colour mode, ... a reload restores): one
/// JSON object that the UI owns and the workflow stores, atomically, as ui-session.json in the
/// project folder, beside the project's store. The workflow never looks inside it.

#include <cstddef>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <optional>

#include "boodle/core/error.hpp"

namespace boodle::app {

/// The session file's name inside the project folder.
inline constexpr const char* kUiSessionFile = "ui-session.json";

/// The stored session, or {} when none was stored. Errors: a file that cannot be read (kIo) or
/// is not a JSON object (kFormat, naming the file).
[[nodiscard]] Expected<nlohmann::json> read_ui_session(const std::filesystem::path& project);

/// Stores `session` (a JSON object; kInvalidArgument otherwise) atomically, creating the project
/// folder when missing: readers see the old session or the whole new one.
[[nodiscard]] Expected<void> write_ui_session(const std::filesystem::path& project,
                                              const nlohmann::json& session);

/// What a save reports: where everything is stored and how much.
struct SaveResult {
  std::filesystem::path project;
  std::filesystem::path session_file;  ///< empty when no session was ever stored
  std::size_t series = 0, states = 0, runs = 0;
};

/// The UI's Save: stores `session` when given (write_ui_session), then reports what the project
/// holds (every edit was stored when it was made). A project folder without a store yet reports
/// zero states. Errors: write_ui_session's, a store that cannot be read.
[[nodiscard]] Expected<SaveResult> save_session(const std::filesystem::path& project,
                                                const std::optional<nlohmann::json>& session);

}  // namespace boodle::app
