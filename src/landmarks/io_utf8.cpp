// Text from landmark files as UTF-8: what the store's JSON and every other consumer require.

#include <fmt/format.h>

#include "io_detail.hpp"

namespace boodle::landmarks::io_detail {

namespace {
/// The length of the well-formed UTF-8 sequence at the start of `s` (RFC 3629, table 3-7 of
/// the Unicode standard: no overlong forms, no surrogates, nothing above U+10FFFF), or 0.
std::size_t utf8_sequence_length(std::string_view s) {
  const auto byte = [&](std::size_t i) { return static_cast<unsigned char>(s[i]); };
  const unsigned char b0 = byte(0);
  if (b0 < 0x80) return 1;
  std::size_t n = 0;
  unsigned char lo = 0x80, hi = 0xBF;  // the allowed range of the second byte
  if (b0 >= 0xC2 && b0 <= 0xDF)
    n = 2;
  else if (b0 >= 0xE0 && b0 <= 0xEF) {
    n = 3;
    if (b0 == 0xE0) lo = 0xA0;  // overlong
    if (b0 == 0xED) hi = 0x9F;  // surrogates
  } else if (b0 >= 0xF0 && b0 <= 0xF4) {
    n = 4;
    if (b0 == 0xF0) lo = 0x90;  // overlong
    if (b0 == 0xF4) hi = 0x8F;  // above U+10FFFF
  } else {
    return 0;
  }
  if (s.size() < n || byte(1) < lo || byte(1) > hi) return 0;
  for (std::size_t i = 2; i < n; ++i)
    if (byte(i) < 0x80 || byte(i) > 0xBF) return 0;
  return n;
}
}  // namespace

bool is_utf8(std::string_view s) {
  while (!s.empty()) {
    const std::size_t n = utf8_sequence_length(s);
    if (n == 0) return false;
    s.remove_prefix(n);
  }
  return true;
}

std::string latin1_to_utf8(std::string_view s) {
  std::string out;
  out.reserve(s.size() + s.size() / 4);
  for (char c : s) {
    const auto b = static_cast<unsigned char>(c);
    if (b < 0x80) {
      out.push_back(c);
    } else {  // U+0080..U+00FF: two bytes, 110000xx 10xxxxxx
      out.push_back(static_cast<char>(0xC0 | (b >> 6)));
      out.push_back(static_cast<char>(0x80 | (b & 0x3F)));
    }
  }
  return out;
}

std::optional<std::string> decode_non_utf8_lines(std::string_view text, std::string_view source,
                                                 std::vector<std::string>* warnings) {
  if (is_utf8(text)) return std::nullopt;
  std::string out;
  out.reserve(text.size() + text.size() / 8);
  std::size_t number = 1;
  while (!text.empty()) {
    const std::size_t end = text.find('\n');
    const std::string_view line = text.substr(0, end);
    if (is_utf8(line)) {
      out += line;
    } else {
      // A whole line at a time: a line with one non-UTF-8 byte came from a Latin-1 writer, so
      // its other bytes are Latin-1 too, even where they happen to form a UTF-8 sequence.
      out += latin1_to_utf8(line);
      if (warnings != nullptr)
        warnings->push_back(fmt::format(
            "{}:{}: text that is not valid UTF-8, read as Latin-1 (ISO 8859-1)", source, number));
    }
    if (end == std::string_view::npos) break;
    out.push_back('\n');
    text.remove_prefix(end + 1);
    ++number;
  }
  return out;
}

}  // namespace boodle::landmarks::io_detail
