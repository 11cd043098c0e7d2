#pragma once
/// Crash-safe file writes: write a temp file in the target folder, fsync, rename, fsync the folder.

#include <filesystem>
#include <functional>
#include <string_view>

#include "boodle/core/error.hpp"

namespace boodle {

/// Writes `bytes` to `path` atomically: readers see the old file or the whole new one.
[[nodiscard]] Expected<void> write_file_atomic(const std::filesystem::path& path,
                                               std::string_view bytes);
/// fsyncs a file that another writer (e.g. ITK) produced.
[[nodiscard]] Expected<void> fsync_file(const std::filesystem::path& path);
/// fsyncs a directory, so a rename into it survives a crash.
[[nodiscard]] Expected<void> fsync_dir(const std::filesystem::path& dir);
/// A unique temp path beside `target` ("<dir>/.tmp-<name>-<pid>-<n><ext>").
[[nodiscard]] std::filesystem::path temp_path_beside(const std::filesystem::path& target);
/// Reads a whole file. Errors name the path.
[[nodiscard]] Expected<std::string> read_file(const std::filesystem::path& path);

}  // namespace boodle
