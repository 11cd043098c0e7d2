// The content-addressed blob files of a project: temp paths, put_blob, garbage collection.

#include <unistd.h>

#include <array>
#include <cassert>
#include <cstdio>
#include <set>
#include <string>
#include <system_error>

#include "access.hpp"
#include "blob_names.hpp"
#include "boodle/core/fs.hpp"
#include "boodle/core/hash.hpp"
#include "boodle/store/project.hpp"
#include "sqlite.hpp"

namespace fs = std::filesystem;

namespace boodle::store {

using detail::ProjectAccess;
using sql::Statement;
using sql::Transaction;

namespace {

Error fs_error(const fs::path& path, const std::string& what, const std::error_code& ec) {
  return make_error(ErrorCode::kIo, path.string(), what + ": " + ec.message());
}

}  // namespace

fs::path Project::temp_blob_path(std::string_view extension) {
  assert(blob_names::is_valid_extension(extension) && "extension like \".nrrd\"");
  std::array<char, 64> name{};
  std::snprintf(name.data(), name.size(), "%ld-%016llx-%llu", static_cast<long>(::getpid()),
                static_cast<unsigned long long>(temp_salt_),
                static_cast<unsigned long long>(temp_counter_++));
  return dir_ / kBlobFolderName / blob_names::kTempFolder /
         (std::string(name.data()) + std::string(extension));
}

fs::path Project::blob_path(const BlobRef& blob) const { return dir_ / blob.relative_path; }

Expected<BlobRef> Project::put_blob(const fs::path& produced_file, std::string_view extension,
                                    std::string_view media_type) {
  if (!blob_names::is_valid_extension(extension)) {
    return make_error(ErrorCode::kInvalidArgument, "extension",
                      "'" + std::string(extension) + "' is not a file extension",
                      "\"\" or '.' followed by letters, digits, '.', '-' or '_' (e.g. .nrrd)");
  }
  std::error_code ec;
  if (!fs::is_regular_file(produced_file, ec)) {
    return make_error(ErrorCode::kNotFound, produced_file.string(), "no such file to store",
                      "a file its producer has finished writing");
  }
  const auto size = fs::file_size(produced_file, ec);
  if (ec) return fs_error(produced_file, "cannot read file size", ec);
  auto hash = hash_file(produced_file);
  if (!hash) return hash.error();
  // Its bytes must be on disk before a name that promises them is.
  if (auto r = fsync_file(produced_file); !r) return r.error();

  const std::string hex = hash->hex();
  const std::string shard = hex.substr(0, 2);
  const std::string relative =
      std::string(kBlobFolderName) + "/" + shard + "/" + hex + std::string(extension);
  const fs::path blobs_dir = dir_ / kBlobFolderName;
  const fs::path shard_dir = blobs_dir / shard;
  const fs::path target = dir_ / relative;

  const bool created = fs::create_directories(shard_dir, ec);
  if (ec) return fs_error(shard_dir, "cannot create blob folder", ec);
  if (created) {
    if (auto r = fsync_dir(blobs_dir); !r) return r.error();
  }

  if (fs::equivalent(produced_file, target, ec)) {  // handed the stored file itself: keep it
    return BlobRef{hex, relative, static_cast<std::int64_t>(size), std::string(media_type)};
  }
  const auto existing_size = fs::file_size(target, ec);
  if (!ec && existing_size == size) {
    // Same name, same size: the same content. Keep the stored file and refresh its age, so a
    // concurrent collect_garbage() does not take it for a stale orphan before we commit.
    fs::remove(produced_file, ec);
    if (ec) return fs_error(produced_file, "cannot remove duplicate blob file", ec);
    fs::last_write_time(target, fs::file_time_type::clock::now(), ec);
  } else {
    fs::rename(produced_file, target, ec);
    if (ec == std::errc::cross_device_link) {
      // Produced on another file system: copy beside the target first so the rename is atomic.
      const fs::path temp = temp_blob_path(extension);
      fs::copy_file(produced_file, temp, fs::copy_options::overwrite_existing, ec);
      if (ec) return fs_error(temp, "cannot copy blob into the project", ec);
      if (auto r = fsync_file(temp); !r) return r.error();
      fs::rename(temp, target, ec);
      if (ec) return fs_error(target, "cannot move blob into place", ec);
      fs::remove(produced_file, ec);
    } else if (ec) {
      return fs_error(target, "cannot move blob into place", ec);
    }
  }
  if (auto r = fsync_dir(shard_dir); !r) return r.error();
  return BlobRef{hex, relative, static_cast<std::int64_t>(size), std::string(media_type)};
}

Expected<GcResult> Project::collect_garbage(const GcOptions& options) {
  sqlite3* db = ProjectAccess::db(*this);
  const std::string where = catalogue_path().string();
  {
    auto tx = Transaction::begin(db, Transaction::Kind::kWrite, where);
    if (!tx) return tx.error();
    if (auto r = sql::exec(db, "DELETE FROM blobs WHERE id NOT IN (SELECT blob_id FROM scan_blobs)",
                           where);
        !r) {
      return r.error();
    }
    if (auto r = tx->commit(); !r) return r.error();
  }

  // Hold the write lock while deleting: an import cannot commit a reference to a file we are about
  // to remove (commit_import checks its files under the same lock).
  auto tx = Transaction::begin(db, Transaction::Kind::kWrite, where);
  if (!tx) return tx.error();
  std::set<std::string> referenced;
  {
    auto stmt = Statement::prepare(db, "SELECT relative_path FROM blobs", where);
    if (!stmt) return stmt.error();
    auto r = stmt->for_each_row([&] { referenced.insert(stmt->column_text(0)); });
    if (!r) return r.error();
  }

  GcResult result;
  const auto cutoff = fs::file_time_type::clock::now() - options.min_age;
  auto remove_if_stale = [&](const fs::directory_entry& file) -> Expected<void> {
    std::error_code fec;
    if (!file.is_regular_file(fec)) return ok();
    if (file.last_write_time(fec) > cutoff || fec) return ok();
    const auto size = file.file_size(fec);
    if (!fs::remove(file.path(), fec) || fec) {
      if (fec) return fs_error(file.path(), "cannot delete", fec);
      return ok();
    }
    ++result.removed_files;
    result.removed_bytes += static_cast<std::int64_t>(size);
    return ok();
  };

  const fs::path blobs_dir = dir_ / kBlobFolderName;
  std::error_code ec;
  fs::directory_iterator folders(blobs_dir, ec);
  for (; !ec && folders != fs::directory_iterator(); folders.increment(ec)) {
    const fs::directory_entry& folder = *folders;
    const std::string name = folder.path().filename().string();
    std::error_code fec;
    if (!folder.is_directory(fec)) continue;
    const bool is_temp = name == blob_names::kTempFolder;
    if (!is_temp && !blob_names::is_shard_name(name)) continue;  // not ours: leave it
    fs::directory_iterator files(folder.path(), fec);
    for (; !fec && files != fs::directory_iterator(); files.increment(fec)) {
      const fs::directory_entry& file = *files;
      const std::string relative =
          std::string(kBlobFolderName) + "/" + name + "/" + file.path().filename().string();
      if (!is_temp && referenced.count(relative) != 0) continue;
      if (auto r = remove_if_stale(file); !r) return r.error();
    }
    if (fec) return fs_error(folder.path(), "cannot list folder", fec);
  }
  if (ec) return fs_error(blobs_dir, "cannot list folder", ec);
  if (auto r = tx->commit(); !r) return r.error();
  return result;
}

}  // namespace boodle::store
