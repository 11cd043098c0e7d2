#pragma once
/// Small text helpers shared by the file readers (landmark formats, volume headers).

#include <cctype>
#include <optional>
#include <string_view>
#include <vector>

namespace boodle::text {

/// `s` without leading and trailing whitespace (space, \t, \r, \n, \f, \v). A view into `s`.
[[nodiscard]] inline std::string_view trim(std::string_view s) {
  const auto ws = [](char c) { return std::isspace(static_cast<unsigned char>(c)) != 0; };
  while (!s.empty() && ws(s.front())) s.remove_prefix(1);
  while (!s.empty() && ws(s.back())) s.remove_suffix(1);
  return s;
}

/// The whitespace-separated tokens of `s`, as views into it.
[[nodiscard]] inline std::vector<std::string_view> split_ws(std::string_view s) {
  std::vector<std::string_view> out;
  std::size_t i = 0;
  while (i < s.size()) {
    while (i < s.size() && std::isspace(static_cast<unsigned char>(s[i]))) ++i;
    const std::size_t start = i;
    while (i < s.size() && !std::isspace(static_cast<unsigned char>(s[i]))) ++i;
    if (i > start) out.push_back(s.substr(start, i - start));
  }
  return out;
}

/// The byte offset of the first byte of `s` that is not part of well-formed UTF-8 (RFC 3629: no
/// overlong forms, surrogates or code points above U+10FFFF), or nullopt when `s` is UTF-8.
[[nodiscard]] std::optional<std::size_t> first_invalid_utf8(std::string_view s);

/// Whether `s` is well-formed UTF-8.
[[nodiscard]] inline bool is_utf8(std::string_view s) { return !first_invalid_utf8(s); }

}  // namespace boodle::text
