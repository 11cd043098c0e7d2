// Text from landmark files as UTF-8: what the store's JSON and every other consumer require.

#include <fmt/format.h>

#include "boodle/core/text.hpp"
#include "io_detail.hpp"

namespace boodle::landmarks::io_detail {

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
  if (boodle::text::is_utf8(text)) return std::nullopt;
  std::string out;
  out.reserve(text.size() + text.size() / 8);
  std::size_t number = 1;
  while (!text.empty()) {
    const std::size_t end = text.find('\n');
    const std::string_view line = text.substr(0, end);
    if (boodle::text::is_utf8(line)) {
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
