#pragma once
// Naming rules of the blob store, shared by put_blob, commit_import and collect_garbage.

#include <string_view>

namespace boodle::store::blob_names {

/// Temp files live in blobs/tmp/; content-addressed files in blobs/<2 hex>/.
inline constexpr std::string_view kTempFolder = "tmp";
inline constexpr std::size_t kHashHexLength = 32;
inline constexpr std::size_t kMaxExtensionLength = 16;

inline bool is_hex(char c) { return (c >= '0' && c <= '9') || (c >= 'a' && c <= 'f'); }

inline bool is_hash_hex(std::string_view s) {
  if (s.size() != kHashHexLength) return false;
  for (char c : s) {
    if (!is_hex(c)) return false;
  }
  return true;
}

/// A shard folder name: two lowercase hex digits.
inline bool is_shard_name(std::string_view s) {
  return s.size() == 2 && is_hex(s[0]) && is_hex(s[1]);
}

/// "" or "." followed by letters, digits, '.', '-', '_' (e.g. ".nrrd", ".nii.gz"); no "..".
inline bool is_valid_extension(std::string_view ext) {
  if (ext.empty()) return true;
  if (ext.size() < 2 || ext.size() > kMaxExtensionLength || ext[0] != '.') return false;
  if (ext.back() == '.' || ext.find("..") != std::string_view::npos) return false;
  for (char c : ext) {
    const bool ok = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') ||
                    c == '.' || c == '-' || c == '_';
    if (!ok) return false;
  }
  return true;
}

/// "blobs/<2 hex>/<32 hex><ext>" where the shard is the hash's first two digits.
inline bool is_blob_relative_path(std::string_view path) {
  constexpr std::string_view kPrefix = "blobs/";
  if (path.substr(0, kPrefix.size()) != kPrefix) return false;
  path.remove_prefix(kPrefix.size());
  if (path.size() < 3 + kHashHexLength || path[2] != '/') return false;
  const std::string_view shard = path.substr(0, 2);
  const std::string_view file = path.substr(3);
  const std::string_view hash = file.substr(0, kHashHexLength);
  return is_shard_name(shard) && is_hash_hex(hash) && hash.substr(0, 2) == shard &&
         is_valid_extension(file.substr(kHashHexLength));
}

}  // namespace boodle::store::blob_names
