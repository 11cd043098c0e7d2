#pragma once
/// Content hashes (XXH3-128): cache keys, blob names, state hashes. Not cryptographic; it only has
/// to tell different inputs apart.

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <span>
#include <string>
#include <string_view>

#include "boodle/core/error.hpp"

namespace boodle {

struct Hash128 {
  std::uint64_t high = 0;
  std::uint64_t low = 0;
  /// 32 lowercase hex digits.
  [[nodiscard]] std::string hex() const;
  friend bool operator==(const Hash128&, const Hash128&) = default;
};

/// Streaming hasher. Feed bytes in any chunking; the digest only depends on the byte sequence.
class Hasher {
 public:
  Hasher();
  ~Hasher();
  Hasher(Hasher&&) noexcept;
  Hasher& operator=(Hasher&&) noexcept;
  Hasher(const Hasher&) = delete;
  Hasher& operator=(const Hasher&) = delete;

  void update(const void* data, std::size_t size);
  void update(std::string_view text) { update(text.data(), text.size()); }
  template <class T>
  void update_pod(const T& value) {
    update(&value, sizeof(T));
  }
  [[nodiscard]] Hash128 digest() const;

 private:
  struct State;
  std::unique_ptr<State> state_;
};

[[nodiscard]] Hash128 hash_bytes(const void* data, std::size_t size);
/// Hashes a file's bytes. Errors name the path.
[[nodiscard]] Expected<Hash128> hash_file(const std::filesystem::path& path);
/// Adds a file's bytes to a running hash.
[[nodiscard]] Expected<void> hash_file_into(Hasher& hasher, const std::filesystem::path& path);

}  // namespace boodle
