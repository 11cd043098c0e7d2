#include "ply_header.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <fstream>
#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "boodle/core/fs.hpp"
#include "boodle/core/text.hpp"

namespace boodle::io::detail {
namespace fs = std::filesystem;

namespace {

constexpr const char* kExpected =
    "a PLY 1.0 header: 'ply', 'format ascii|binary_little_endian|binary_big_endian 1.0', "
    "'element vertex N' with properties x, y, z, optionally 'element face N' with "
    "'property list uchar int vertex_indices', 'end_header'";
/// More elements than any mesh needs: VTK's reader is given at most 2^31 - 1 of each.
constexpr std::uint64_t kMaxElementCount = (std::uint64_t{1} << 31) - 1;

/// A PLY scalar type: its bytes and how its bits read.
struct PlyType {
  std::uint64_t bytes = 0;
  bool is_signed = false;
  bool is_float = false;
};

struct Property {
  std::string name;
  std::uint64_t bytes = 0;        ///< of the value, or of a list's count
  bool list = false;
  PlyType count;                  ///< a list's count type (or the scalar's type)
  PlyType item;                   ///< a list's item type
};
struct Element {
  std::string name;
  std::uint64_t count = 0;
  std::vector<Property> properties;
};

Error header_error(const fs::path& path, std::size_t line, const std::string& what) {
  return make_error(ErrorCode::kFormat, fmt::format("{}:{}", path.string(), line), what,
                    kExpected);
}

/// A PLY scalar type by name, or nullopt for a name that is none.
std::optional<PlyType> ply_type(std::string_view t) {
  static const std::map<std::string_view, PlyType> kTypes = {
      {"char", {1, true, false}},     {"uchar", {1, false, false}},  {"int8", {1, true, false}},
      {"uint8", {1, false, false}},   {"short", {2, true, false}},   {"ushort", {2, false, false}},
      {"int16", {2, true, false}},    {"uint16", {2, false, false}}, {"int", {4, true, false}},
      {"uint", {4, false, false}},    {"int32", {4, true, false}},   {"uint32", {4, false, false}},
      {"float", {4, true, true}},     {"float32", {4, true, true}},  {"double", {8, true, true}},
      {"float64", {8, true, true}}};
  const auto it = kTypes.find(t);
  if (it == kTypes.end()) return std::nullopt;
  return it->second;
}

std::optional<std::uint64_t> parse_count(std::string_view s) {
  if (s.empty() || s.size() > 19) return std::nullopt;
  std::uint64_t v = 0;
  for (char c : s) {
    if (c < '0' || c > '9') return std::nullopt;
    v = v * 10 + static_cast<std::uint64_t>(c - '0');
  }
  return v;
}

Expected<Property> parse_property(const fs::path& path, std::size_t line,
                                  const std::vector<std::string_view>& w) {
  const bool list = w.size() >= 2 && w[1] == "list";
  if (w.size() != (list ? 5U : 3U)) return header_error(path, line, "a malformed property line");
  const auto type = ply_type(w[list ? 2 : 1]);
  const auto item = list ? ply_type(w[3]) : type;
  if (!type || !item || (list && type->is_float)) {
    return header_error(path, line, fmt::format("unknown property type in '{} ...'",
                                                std::string(w[0]) + " " + std::string(w[1])));
  }
  return Property{std::string(w.back()), type->bytes, list, *type, *item};
}

const Element* find(const std::vector<Element>& elements, std::string_view name) {
  const auto it = std::find_if(elements.begin(), elements.end(),
                               [&](const Element& e) { return e.name == name; });
  return it == elements.end() ? nullptr : &*it;
}

bool has_scalar(const Element& e, std::string_view name) {
  return std::any_of(e.properties.begin(), e.properties.end(),
                     [&](const Property& p) { return !p.list && p.name == name; });
}

/// Whether the data after the header can hold every element: for binary, each row's scalars
/// and list counts; for ASCII, at least one byte per value.
bool fits(const std::vector<Element>& elements, bool binary, std::uint64_t data_bytes) {
  std::uint64_t need = 0;
  for (const Element& e : elements) {
    std::uint64_t row = 0;
    for (const Property& p : e.properties) row += binary ? p.bytes : 1;
    if (row != 0 && e.count > (data_bytes - need) / row) return false;
    need += e.count * row;
  }
  return true;
}

struct Header {
  bool binary = false;
  bool big_endian = false;
  std::vector<Element> elements;
  std::uint64_t end = 0;  ///< bytes up to and including "end_header\n"
};

// One header line into `h`; `done` when it is end_header.
Expected<void> header_line(const fs::path& path, std::size_t number, std::string_view line,
                           Header& h, bool& format_seen, bool& done) {
  const std::vector<std::string_view> w = text::split_ws(line);
  if (w.empty() || w[0] == "comment" || w[0] == "obj_info") return ok();
  if (w[0] == "end_header" && w.size() == 1) {
    done = true;
    return ok();
  }
  if (w[0] == "format") {
    if (format_seen || w.size() != 3 || w[2] != "1.0" ||
        (w[1] != "ascii" && w[1] != "binary_little_endian" && w[1] != "binary_big_endian"))
      return header_error(path, number, "a bad or repeated format line");
    format_seen = true;
    h.binary = w[1] != "ascii";
    h.big_endian = w[1] == "binary_big_endian";
    return ok();
  }
  if (w[0] == "element") {
    const auto count = w.size() == 3 ? parse_count(w[2]) : std::nullopt;
    if (!count || *count > kMaxElementCount || find(h.elements, w[1]) != nullptr)
      return header_error(path, number, "a bad, too large or repeated element count");
    h.elements.push_back({std::string(w[1]), *count, {}});
    return ok();
  }
  if (w[0] == "property" && !h.elements.empty()) {
    auto p = parse_property(path, number, w);
    if (!p) return p.error();
    h.elements.back().properties.push_back(std::move(*p));
    return ok();
  }
  return header_error(path, number, fmt::format("unexpected header line '{}'",
                                                std::string(line.substr(0, 40))));
}

Expected<Header> read_header(const fs::path& path, std::string_view head) {
  Header h;
  bool format_seen = false;
  bool done = false;
  std::size_t pos = 0;
  for (std::size_t number = 1; !done; ++number) {
    const std::size_t nl = head.find('\n', pos);
    if (nl == std::string_view::npos)
      return header_error(path, number, "the header does not end with 'end_header'");
    std::string_view line = head.substr(pos, nl - pos);
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    pos = nl + 1;
    if (number == 1) {
      if (line != "ply") return header_error(path, 1, "not a PLY file");
      continue;
    }
    if (auto r = header_line(path, number, line, h, format_seen, done); !r) return r.error();
  }
  if (!format_seen) return header_error(path, 2, "the header has no format line");
  h.end = pos;
  return h;
}

/// Walks the data after a checked header, row by row, as VTK's reader will: every binary list
/// count and every ASCII row must be there, numbers must be numbers, and face indices must name
/// vertices. VTK trusts all of this (a short ASCII row or a list count past the data segfaults).
class DataWalk {
 public:
  DataWalk(const fs::path& path, std::string_view data, bool big_endian, std::uint64_t vertices)
      : path_(path), data_(data), big_(big_endian), vertices_(vertices) {}

  Expected<void> binary(const std::vector<Element>& elements) {
    for (const Element& e : elements) {
      for (std::uint64_t row = 0; row < e.count; ++row) {
        for (const Property& p : e.properties) {
          if (auto r = binary_property(e, row, p); !r) return r.error();
        }
      }
    }
    return ok();
  }

  Expected<void> ascii(const std::vector<Element>& elements) {
    for (const Element& e : elements) {
      for (std::uint64_t row = 0; row < e.count; ++row) {
        if (auto r = ascii_row(e, row); !r) return r.error();
      }
    }
    return ok();
  }

 private:
  Error row_error(const Element& e, std::uint64_t row, const std::string& what,
                  const char* expected) const {
    return make_error(ErrorCode::kFormat, path_.string(),
                      fmt::format("PLY element '{}' row {}: {}", e.name, row, what), expected);
  }

  static bool is_index_list(const Element& e, const Property& p) {
    return e.name == "face" && p.list;
  }

  /// The integer of `t` at data_[at], in the file's byte order.
  std::int64_t integer(std::uint64_t at, const PlyType& t) const {
    std::uint64_t u = 0;
    for (std::uint64_t k = 0; k < t.bytes; ++k) {
      const auto byte = static_cast<unsigned char>(data_[at + (big_ ? k : t.bytes - 1 - k)]);
      u = (u << 8) | byte;
    }
    if (t.is_signed && t.bytes < 8 && (u >> (8 * t.bytes - 1)) != 0) u |= ~0ULL << (8 * t.bytes);
    return static_cast<std::int64_t>(u);
  }

  Expected<void> binary_property(const Element& e, std::uint64_t row, const Property& p) {
    if (data_.size() - pos_ < p.bytes)
      return row_error(e, row, fmt::format("'{}' runs past the end of the data", p.name),
                       "element counts that match the data (a truncated file?)");
    if (!p.list) {
      pos_ += p.bytes;
      return ok();
    }
    const std::int64_t n = integer(pos_, p.count);
    pos_ += p.bytes;
    if (n < 0 || static_cast<std::uint64_t>(n) > (data_.size() - pos_) / p.item.bytes)
      return row_error(e, row, fmt::format("a list '{}' of {} values runs past the data", p.name, n),
                       "list counts that match the data");
    for (std::int64_t k = 0; k < n; ++k, pos_ += p.item.bytes) {
      if (!is_index_list(e, p)) continue;
      const std::int64_t v = p.item.is_float ? -1 : integer(pos_, p.item);
      if (v < 0 || static_cast<std::uint64_t>(v) >= vertices_)
        return row_error(e, row, fmt::format("the face names vertex {} of {}", v, vertices_),
                         "integer vertex indices below the vertex count");
    }
    return ok();
  }

  /// The next line's words (ASCII rows are one line each in VTK's reader).
  std::vector<std::string_view> next_line() {
    const std::size_t nl = data_.find('\n', pos_);
    const std::size_t end = nl == std::string_view::npos ? data_.size() : nl;
    std::string_view line = data_.substr(pos_, end - pos_);
    pos_ = nl == std::string_view::npos ? data_.size() : nl + 1;
    return text::split_ws(line);
  }

  static std::optional<double> number(std::string_view w) {
    double v = 0;
    const auto [ptr, ec] = std::from_chars(w.data(), w.data() + w.size(), v);
    if (ec != std::errc() || ptr != w.data() + w.size()) return std::nullopt;
    return v;
  }

  Expected<void> ascii_row(const Element& e, std::uint64_t row) {
    if (pos_ >= data_.size())
      return row_error(e, row, "the data ends before this row",
                       "element counts that match the data (a truncated file?)");
    const std::vector<std::string_view> words = next_line();
    std::size_t w = 0;
    for (const Property& p : e.properties) {
      if (w >= words.size())
        return row_error(e, row, fmt::format("no value for '{}'", p.name),
                         "one line per row with a value per property");
      const auto v = number(words[w++]);
      if (!v || !std::isfinite(*v))
        return row_error(e, row, fmt::format("'{}' is not a number", p.name), "numbers");
      if (!p.list) continue;
      if (*v < 0 || *v != std::floor(*v) || *v > static_cast<double>(words.size() - w))
        return row_error(e, row, fmt::format("a list '{}' of {} values on a line of {} words",
                                             p.name, *v, words.size()),
                         "a list count followed by that many values on its line");
      for (auto k = static_cast<std::size_t>(*v); k > 0; --k) {
        const auto item = number(words[w++]);
        if (!item || !std::isfinite(*item))
          return row_error(e, row, fmt::format("a value of '{}' is not a number", p.name),
                           "numbers");
        if (is_index_list(e, p) &&
            (*item < 0 || *item != std::floor(*item) || *item >= static_cast<double>(vertices_)))
          return row_error(e, row, fmt::format("the face names vertex {} of {}", *item, vertices_),
                           "integer vertex indices below the vertex count");
      }
    }
    return ok();
  }

  const fs::path& path_;
  std::string_view data_;
  bool big_;
  std::uint64_t vertices_;
  std::uint64_t pos_ = 0;
};

}  // namespace

Expected<PlyFacts> check_ply(const fs::path& path) {
  auto bytes = read_file(path);
  if (!bytes) return bytes.error();
  const std::string_view file(*bytes);
  auto h = read_header(path, file.substr(0, kMaxPlyHeaderBytes));
  if (!h) return h.error();
  const Element* vertex = find(h->elements, "vertex");
  if (vertex == nullptr || !has_scalar(*vertex, "x") || !has_scalar(*vertex, "y") ||
      !has_scalar(*vertex, "z"))
    return header_error(path, 1, "no 'vertex' element with properties x, y and z");
  const Element* face = find(h->elements, "face");
  if (face != nullptr &&
      (face->properties.size() != 1 || !face->properties[0].list ||
       (face->properties[0].name != "vertex_indices" && face->properties[0].name != "vertex_index")))
    return header_error(path, 1, "the 'face' element is not one list property vertex_indices");
  const std::uint64_t size = file.size();
  if (!fits(h->elements, h->binary, size - std::min<std::uint64_t>(size, h->end))) {
    return make_error(ErrorCode::kFormat, path.string(),
                      "the PLY header declares more elements than the file's " +
                          std::to_string(size) + " bytes hold",
                      "element counts that match the data (a truncated file?)");
  }
  DataWalk walk(path, file.substr(h->end), h->big_endian, vertex->count);
  if (auto r = h->binary ? walk.binary(h->elements) : walk.ascii(h->elements); !r)
    return r.error();
  return PlyFacts{vertex->count, face != nullptr ? face->count : 0};
}

}  // namespace boodle::io::detail
