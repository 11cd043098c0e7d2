#include "ply_header.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <fstream>
#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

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

struct Property {
  std::string name;
  std::uint64_t bytes = 0;        ///< of the value, or of a list's count
  bool list = false;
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

/// The bytes of a PLY scalar type, or nullopt for a name that is none.
std::optional<std::uint64_t> type_bytes(std::string_view t) {
  static const std::map<std::string_view, std::uint64_t> kTypes = {
      {"char", 1},   {"uchar", 1},   {"int8", 1},    {"uint8", 1},  {"short", 2},
      {"ushort", 2}, {"int16", 2},   {"uint16", 2},  {"int", 4},    {"uint", 4},
      {"int32", 4},  {"uint32", 4},  {"float", 4},   {"float32", 4}, {"double", 8},
      {"float64", 8}};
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
  const auto bytes = type_bytes(w[list ? 2 : 1]);
  if (!bytes || (list && !type_bytes(w[3]))) {
    return header_error(path, line, fmt::format("unknown property type in '{} ...'",
                                                std::string(w[0]) + " " + std::string(w[1])));
  }
  return Property{std::string(w.back()), *bytes, list};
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

}  // namespace

Expected<PlyFacts> check_ply_header(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return make_error(ErrorCode::kIo, path.string(), "cannot open");
  std::string head(kMaxPlyHeaderBytes, '\0');
  in.read(head.data(), static_cast<std::streamsize>(head.size()));
  head.resize(static_cast<std::size_t>(in.gcount()));
  std::error_code ec;
  const std::uint64_t size = fs::file_size(path, ec);
  if (ec) return make_error(ErrorCode::kIo, path.string(), "cannot stat: " + ec.message());
  auto h = read_header(path, head);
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
  if (!fits(h->elements, h->binary, size - std::min<std::uint64_t>(size, h->end))) {
    return make_error(ErrorCode::kFormat, path.string(),
                      "the PLY header declares more elements than the file's " +
                          std::to_string(size) + " bytes hold",
                      "element counts that match the data (a truncated file?)");
  }
  return PlyFacts{vertex->count, face != nullptr ? face->count : 0};
}

}  // namespace boodle::io::detail
