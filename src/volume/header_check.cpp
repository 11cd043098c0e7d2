#include "header_check.hpp"

#include <fmt/format.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <fstream>
#include <map>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "boodle/core/text.hpp"

namespace boodle::volume::detail {
namespace fs = std::filesystem;

namespace {

using text::split_ws;
using text::trim;

/// Headers are short text; a file whose header does not end within this many bytes is not one
/// the readers should be given.
constexpr std::size_t kMaxHeaderBytes = std::size_t{1} << 20;
/// The longest NRRD header line accepted: far beyond any field Teem or ITK writes.
constexpr std::size_t kMaxNrrdLineBytes = 4096;
constexpr const char* kDimensionExpected = "2 or 3 (or 4 with a last axis of length 1)";

std::string lower(std::string_view s) {
  std::string out(s);
  std::transform(out.begin(), out.end(), out.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return out;
}

/// A field's value as shown in an error: a hostile header may hold a megabyte on one line.
std::string shown(std::string_view value) {
  constexpr std::size_t kShown = 40;
  if (value.size() <= kShown) return std::string(value);
  return std::string(value.substr(0, kShown)) + "...";
}

Error field_error(const fs::path& path, std::string_view format, std::string_view field,
                  std::string_view held, std::string expected) {
  return make_error(ErrorCode::kFormat, path.string(),
                    fmt::format("{} header field '{}' is '{}'", format, field, shown(held)),
                    std::move(expected));
}

Error missing_field(const fs::path& path, std::string_view format, std::string_view field,
                    std::string expected) {
  return make_error(ErrorCode::kFormat, path.string(),
                    fmt::format("the {} header has no '{}' field", format, field),
                    std::move(expected));
}

/// The file's first kMaxHeaderBytes bytes (all of a smaller file).
Expected<std::string> read_head(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in)
    return make_error(ErrorCode::kIo, path.string(), "cannot open the file", "a readable file");
  std::string head(kMaxHeaderBytes, '\0');
  in.read(head.data(), static_cast<std::streamsize>(head.size()));
  head.resize(static_cast<std::size_t>(in.gcount()));
  return head;
}

/// One header line: its text (without CR LF) and the offset just past it.
struct HeaderLine {
  std::string_view text;
  std::size_t end = 0;
};

/// The line of `head` that starts at `pos`; nullopt at the end of `head`.
std::optional<HeaderLine> line_at(std::string_view head, std::size_t pos) {
  if (pos >= head.size()) return std::nullopt;
  const std::size_t nl = head.find('\n', pos);
  const std::size_t stop = nl == std::string_view::npos ? head.size() : nl;
  std::string_view text = head.substr(pos, stop - pos);
  if (!text.empty() && text.back() == '\r') text.remove_suffix(1);
  return HeaderLine{text, nl == std::string_view::npos ? head.size() : nl + 1};
}

/// The axis sizes: exactly `dims` counts, each in 1..kMaxAxisVoxels.
Expected<std::vector<std::uint64_t>> parse_sizes(const fs::path& path, std::string_view format,
                                                 std::string_view field, std::string_view value,
                                                 std::uint64_t dims) {
  const auto tokens = split_ws(value);
  if (tokens.size() != dims)
    return field_error(path, format, field, value, fmt::format("{} sizes, one per axis", dims));
  std::vector<std::uint64_t> sizes;
  for (const auto token : tokens) {
    const auto n = parse_count(token);
    if (!n || *n == 0 || *n > kMaxAxisVoxels)
      return field_error(path, format, field, value,
                         fmt::format("whole numbers from 1 to {} voxels per axis", kMaxAxisVoxels));
    sizes.push_back(*n);
  }
  return sizes;
}

/// The spatial axes' sizes as a 3D shape: 2 or 3 axes, or 4 with a last axis of length 1.
Expected<std::array<std::uint64_t, 3>> spatial_shape(const fs::path& path, std::string_view format,
                                                     std::string_view field,
                                                     const std::vector<std::uint64_t>& sizes) {
  const std::size_t n = sizes.size();
  if (n < 2 || n > 4 || (n == 4 && sizes[3] != 1)) {
    std::string held = std::to_string(n) + " axes, sizes";
    for (auto s : sizes) held += " " + std::to_string(s);
    return field_error(path, format, field, held, kDimensionExpected);
  }
  return std::array<std::uint64_t, 3>{sizes[0], sizes[1], n > 2 ? sizes[2] : 1};
}

/// A dimension count field: a whole number, 1..`most` (the format's own limit).
Expected<std::uint64_t> parse_dimension(const fs::path& path, std::string_view format,
                                        std::string_view field, std::string_view value,
                                        std::uint64_t fewest, std::uint64_t most) {
  const auto n = parse_count(trim(value));
  if (!n || *n < fewest || *n > most)
    return field_error(path, format, field, trim(value), kDimensionExpected);
  return *n;
}

/// A header's fields by name, lower-cased.
using HeaderFields = std::map<std::string, std::string, std::less<>>;

const std::string* find_field(const HeaderFields& fields, std::string_view name) {
  const auto it = fields.find(lower(name));
  return it == fields.end() ? nullptr : &it->second;
}

/// A field's value, or "" when the header has none.
std::string field_text(const HeaderFields& fields, std::string_view name) {
  const std::string* value = find_field(fields, name);
  return value == nullptr ? std::string() : *value;
}

/// The dimension count field (`fewest`..`most` axes) and the sizes field, both required: the
/// sizes of every axis the file declares.
Expected<std::vector<std::uint64_t>> declared_sizes(const fs::path& path, std::string_view format,
                                                    const HeaderFields& fields,
                                                    std::string_view dimension_field,
                                                    std::string_view sizes_field,
                                                    std::uint64_t fewest, std::uint64_t most) {
  const std::string* dimension = find_field(fields, dimension_field);
  if (dimension == nullptr) return missing_field(path, format, dimension_field, kDimensionExpected);
  auto dims = parse_dimension(path, format, dimension_field, *dimension, fewest, most);
  if (!dims) return dims.error();
  const std::string* sizes = find_field(fields, sizes_field);
  if (sizes == nullptr)
    return missing_field(path, format, sizes_field, fmt::format("{} sizes, one per axis", *dims));
  return parse_sizes(path, format, sizes_field, *sizes, *dims);
}

/// Spacings: `count` finite positive numbers.
Expected<void> check_spacings(const fs::path& path, std::string_view format, std::string_view field,
                              std::string_view value, std::size_t count) {
  const auto tokens = split_ws(value);
  bool good = tokens.size() == count;
  for (std::size_t i = 0; good && i < tokens.size(); ++i) {
    const auto v = parse_real(tokens[i]);
    good = v && *v > 0.0;
  }
  if (!good)
    return field_error(path, format, field, value,
                       fmt::format("{} finite positive spacings, one per axis", count));
  return ok();
}

// --- MetaImage --------------------------------------------------------------------------------

std::uint64_t meta_type_bytes(std::string_view type) {
  std::string t = lower(type);
  if (t.size() > 6 && t.ends_with("_array")) t.resize(t.size() - 6);
  static const std::map<std::string, std::uint64_t, std::less<>> kBytes = {
      {"met_char", 1},  {"met_uchar", 1},  {"met_short", 2},     {"met_ushort", 2},
      {"met_int", 4},   {"met_uint", 4},   {"met_long", 4},      {"met_ulong", 4},
      {"met_float", 4}, {"met_double", 8}, {"met_long_long", 8}, {"met_ulong_long", 8}};
  const auto it = kBytes.find(t);
  return it == kBytes.end() ? 0 : it->second;
}

/// The "Key = Value" fields of a MetaImage header, up to ElementDataFile (always the last).
struct MetaFields {
  HeaderFields values;
  std::size_t end = 0;  ///< offset just past the ElementDataFile line
};

/// A NUL byte in a header line: MetaIO and NrrdIO read keys and values as C strings, so they
/// would see another field there than this check does (a fuzz finding: "ElementDataFile\0..."
/// read as ElementDataFile by MetaIO only). Headers are text.
Expected<void> no_nul(const fs::path& path, std::string_view format, const HeaderLine& line,
                      std::size_t line_start) {
  const std::size_t at = line.text.find('\0');
  if (at == std::string_view::npos) return ok();
  return make_error(ErrorCode::kFormat, path.string(),
                    fmt::format("the {} header holds a NUL byte (byte {})", format, line_start + at),
                    "a text header");
}

Expected<MetaFields> meta_fields(const fs::path& path, std::string_view head) {
  MetaFields f;
  std::size_t pos = 0;
  while (auto line = line_at(head, pos)) {
    if (auto r = no_nul(path, "MetaImage", *line, pos); !r) return r.error();
    pos = line->end;
    const std::size_t eq = line->text.find('=');
    if (eq == std::string_view::npos) continue;
    const std::string key = lower(trim(line->text.substr(0, eq)));
    f.values[key] = std::string(trim(line->text.substr(eq + 1)));
    if (key == "elementdatafile") {
      f.end = pos;
      return f;
    }
  }
  return missing_field(path, "MetaImage", "ElementDataFile",
                       "a MetaImage header (ending with ElementDataFile) within its first MiB");
}

/// Where a MetaImage's raw voxels are, or nullopt when they are not raw bytes to count
/// (compressed, ASCII, a list or pattern of slice files).
std::optional<RawData> meta_raw_data(const fs::path& path, const MetaFields& f) {
  const auto field = [&](std::string_view key) { return lower(field_text(f.values, key)); };
  if (field("CompressedData") == "true" || field("BinaryData") != "true") return std::nullopt;
  const std::string& file = f.values.at("elementdatafile");
  RawData data;
  if (lower(file) == "local") {
    data = {path, f.end, false};
  } else if (file.find(' ') != std::string::npos || lower(file).starts_with("list")) {
    return std::nullopt;
  } else {
    data = {path.parent_path() / file, 0, false};
  }
  if (const std::string skip = field("HeaderSize"); !skip.empty()) {
    if (skip == "-1")
      data.at_end = true;
    else if (const auto n = parse_count(skip))
      data.offset += *n;
  }
  return data;
}

// --- NRRD -------------------------------------------------------------------------------------

/// Bytes of a NRRD type name (every spelling of the NRRD0005 spec), 0 for others ("block").
std::uint64_t nrrd_type_bytes(std::string_view type) {
  static const std::map<std::string, std::uint64_t, std::less<>> kBytes = {
      {"signed char", 1},
      {"int8", 1},
      {"int8_t", 1},
      {"uchar", 1},
      {"unsigned char", 1},
      {"uint8", 1},
      {"uint8_t", 1},
      {"short", 2},
      {"short int", 2},
      {"signed short", 2},
      {"signed short int", 2},
      {"int16", 2},
      {"int16_t", 2},
      {"ushort", 2},
      {"unsigned short", 2},
      {"unsigned short int", 2},
      {"uint16", 2},
      {"uint16_t", 2},
      {"int", 4},
      {"signed int", 4},
      {"int32", 4},
      {"int32_t", 4},
      {"uint", 4},
      {"unsigned int", 4},
      {"uint32", 4},
      {"uint32_t", 4},
      {"longlong", 8},
      {"long long", 8},
      {"long long int", 8},
      {"signed long long", 8},
      {"signed long long int", 8},
      {"int64", 8},
      {"int64_t", 8},
      {"ulonglong", 8},
      {"unsigned long long", 8},
      {"unsigned long long int", 8},
      {"uint64", 8},
      {"uint64_t", 8},
      {"float", 4},
      {"double", 8}};
  const auto it = kBytes.find(lower(trim(type)));
  return it == kBytes.end() ? 0 : it->second;
}

/// The "field: value" lines of a NRRD header, up to its blank line (the end of an attached
/// header) or the end of the file (a detached .nhdr). Key/value pairs ("key:=value") and
/// comments are passed over.
struct NrrdFields {
  HeaderFields values;  ///< "space directions" as "spacedirections"
  std::size_t end = 0;  ///< offset of the first data byte of an attached header
};

Expected<NrrdFields> nrrd_fields(const fs::path& path, std::string_view head) {
  auto magic = line_at(head, 0);
  if (!magic || !magic->text.starts_with("NRRD000"))
    return make_error(ErrorCode::kFormat, path.string(), "the file does not start with NRRD000",
                      "a NRRD header (first line NRRD0001 ... NRRD0005)");
  NrrdFields f;
  std::size_t pos = magic->end;
  f.end = head.size();
  while (auto line = line_at(head, pos)) {
    if (auto r = no_nul(path, "NRRD", *line, pos); !r) return r.error();
    pos = line->end;
    if (line->text.empty()) {
      f.end = pos;
      break;
    }
    if (line->text.front() == '#') continue;
    // NrrdIO overran a buffer (glibc: "buffer overflow detected") on a megabyte-long line that
    // was neither a field nor a key/value pair (a fuzz finding): such lines are refused here.
    if (line->text.size() > kMaxNrrdLineBytes)
      return field_error(path, "NRRD", "header line", line->text,
                         fmt::format("a header line of at most {} bytes", kMaxNrrdLineBytes));
    const std::size_t colon = line->text.find(": ");
    const std::size_t pair = line->text.find(":=");
    if (colon == std::string_view::npos && pair == std::string_view::npos)
      return field_error(path, "NRRD", "header line", line->text,
                         "'field: value', 'key:=value' or a '#' comment");
    if (colon == std::string_view::npos || (pair != std::string_view::npos && pair < colon))
      continue;
    std::string key = lower(trim(line->text.substr(0, colon)));
    key.erase(std::remove(key.begin(), key.end(), ' '), key.end());  // "data file" = "datafile"
    f.values[key] = std::string(trim(line->text.substr(colon + 2)));
  }
  return f;
}

/// Whether the first axis holds a voxel's components rather than space: its kind is not a
/// domain kind, or its space direction is "none" (as ITK's NRRD reader decides).
bool nrrd_first_axis_is_components(const NrrdFields& f) {
  if (const auto it = f.values.find("kinds"); it != f.values.end()) {
    const auto kinds = split_ws(it->second);
    if (!kinds.empty()) {
      const std::string k = lower(kinds.front());
      if (k != "domain" && k != "space" && k != "time" && k != "???" && k != "none") return true;
    }
  }
  if (const auto it = f.values.find("spacedirections"); it != f.values.end())
    return lower(split_ws(it->second).empty() ? "" : split_ws(it->second).front()) == "none";
  return false;
}

/// "space directions": one vector "(x,y,z)" per spatial axis ("none" for a component axis),
/// each of finite, positive length: that length is the voxel spacing.
Expected<void> check_space_directions(const fs::path& path, std::string_view value,
                                      std::size_t spatial_axes, bool component_axis) {
  std::size_t vectors = 0;
  bool good = true;
  std::string_view rest = value;
  while (good && !(rest = trim(rest)).empty()) {
    if (rest.starts_with("none")) {
      rest.remove_prefix(4);
      good = component_axis && vectors == 0;
      component_axis = false;
      continue;
    }
    const std::size_t close = rest.find(')');
    good = rest.front() == '(' && close != std::string_view::npos;
    if (!good) break;
    std::string inner(rest.substr(1, close - 1));
    std::replace(inner.begin(), inner.end(), ',', ' ');
    double length2 = 0.0;
    for (const auto token : split_ws(inner)) {
      const auto v = parse_real(token);
      good = good && v.has_value();
      if (v) length2 += *v * *v;
    }
    good = good && std::isfinite(length2) && length2 > 0.0;
    ++vectors;
    rest.remove_prefix(close + 1);
  }
  if (!good || vectors != spatial_axes)
    return field_error(path, "NRRD", "space directions", value,
                       fmt::format("{} vectors (x,y,z) of finite, non-zero length, one per "
                                   "spatial axis",
                                   spatial_axes));
  return ok();
}

/// Where a NRRD's data starts: after the header, or in its one detached data file; nullopt for
/// a list or pattern of data files (not checked here).
std::optional<RawData> nrrd_data_start(const fs::path& path, const NrrdFields& f) {
  RawData data{path, f.end, false};
  if (const std::string file = field_text(f.values, "datafile"); !file.empty()) {
    if (file.find(' ') != std::string::npos || file.starts_with("LIST")) return std::nullopt;
    const fs::path p(file);
    data = {p.is_absolute() ? p : path.parent_path() / p, 0, false};
  }
  return data;
}

/// Where a NRRD's raw voxels are, or nullopt when they are not raw bytes to count.
std::optional<RawData> nrrd_raw_data(const fs::path& path, const NrrdFields& f) {
  if (lower(field_text(f.values, "encoding")) != "raw") return std::nullopt;
  auto start = nrrd_data_start(path, f);
  if (!start) return std::nullopt;
  RawData data = *start;
  if (const std::string skip = field_text(f.values, "byteskip"); !skip.empty()) {
    if (trim(skip) == "-1")
      data.at_end = true;
    else if (const auto n = parse_count(trim(skip)))
      data.offset += *n;
  }
  return data;
}

/// dimension, sizes and kinds: the shape, with the components of a non-spatial first axis.
Expected<HeaderFacts> nrrd_shape(const fs::path& path, const NrrdFields& f) {
  constexpr std::string_view kFormat = "NRRD";
  // NRRD allows 16 axes (NRRD_DIM_MAX); one of them may hold the components.
  auto sizes = declared_sizes(path, kFormat, f.values, "dimension", "sizes", 1, 16);
  if (!sizes) return sizes.error();
  HeaderFacts facts;
  if (nrrd_first_axis_is_components(f)) {
    facts.components = sizes->front();
    if (facts.components > kMaxComponents)
      return field_error(path, kFormat, "sizes", f.values.at("sizes"),
                         fmt::format("at most {} components on the first axis", kMaxComponents));
    sizes->erase(sizes->begin());
  }
  auto shape = spatial_shape(path, kFormat, "dimension", *sizes);
  if (!shape) return shape.error();
  facts.size = *shape;
  return facts;
}

/// The header at the start of `path`, parsed into fields by `parse` (meta_fields, nrrd_fields).
template <class Fields>
Expected<Fields> read_fields(const fs::path& path,
                             Expected<Fields> (*parse)(const fs::path&, std::string_view)) {
  auto head = read_head(path);
  if (!head) return head.error();
  return parse(path, *head);
}

}  // namespace

Expected<void> check_raw_size(const fs::path& path, std::string_view format,
                              const HeaderFacts& facts, const RawData& data) {
  std::error_code ec;
  const std::uint64_t have = fs::file_size(data.file, ec);
  if (ec)
    return make_error(ErrorCode::kNotFound, path.string(),
                      "cannot read the size of the data file " + data.file.string(),
                      "the data file beside its header");
  const auto need = facts.data_bytes();
  const std::uint64_t offset = data.at_end ? 0 : data.offset;
  if (!need || have < offset || have - offset < *need) {
    const std::uint64_t held = have < offset ? 0 : have - offset;
    return make_error(
        ErrorCode::kFormat, path.string(),
        fmt::format("the {} header declares {} bytes of raw voxel data ({}x{}x{} voxels of {} "
                    "bytes) but {} holds {}",
                    format, need ? std::to_string(*need) : std::string("more than 2^64"),
                    facts.size[0], facts.size[1], facts.size[2],
                    facts.components * facts.bytes_per_component, data.file.filename().string(),
                    held),
        "a data file as long as its header declares (truncated file?)");
  }
  return ok();
}

Expected<void> check_ascii_tokens(const fs::path& path, std::string_view format,
                                  const RawData& data) {
  std::ifstream in(data.file, std::ios::binary);
  if (!in)
    return make_error(ErrorCode::kNotFound, path.string(),
                      "cannot open the data file " + data.file.string(),
                      "the data file beside its header");
  in.seekg(static_cast<std::streamoff>(data.offset));
  std::vector<char> buffer(std::size_t{1} << 16);
  std::uint64_t at = data.offset, token_start = 0, run = 0;
  while (in) {
    in.read(buffer.data(), static_cast<std::streamsize>(buffer.size()));
    const auto got = static_cast<std::size_t>(in.gcount());
    for (std::size_t i = 0; i < got; ++i, ++at) {
      if (std::isspace(static_cast<unsigned char>(buffer[i])) != 0) {
        run = 0;
        continue;
      }
      if (run++ == 0) token_start = at;
      if (run > kMaxAsciiTokenChars)
        return make_error(ErrorCode::kFormat, path.string(),
                          fmt::format("the {} ASCII data has a token of more than {} characters "
                                      "at byte {} of {}",
                                      format, kMaxAsciiTokenChars, token_start,
                                      data.file.filename().string()),
                          "numbers separated by white space");
    }
  }
  return ok();
}

std::optional<std::uint64_t> HeaderFacts::data_bytes() const {
  std::uint64_t bytes = voxel_count();
  if (__builtin_mul_overflow(bytes, components, &bytes) ||
      __builtin_mul_overflow(bytes, bytes_per_component, &bytes))
    return std::nullopt;
  return bytes;
}

std::optional<std::uint64_t> parse_count(std::string_view token) {
  if (token.empty() || !std::all_of(token.begin(), token.end(), [](char c) {
        return std::isdigit(static_cast<unsigned char>(c)) != 0;
      }))
    return std::nullopt;
  std::uint64_t v = 0;
  const auto [ptr, ec] = std::from_chars(token.data(), token.data() + token.size(), v);
  if (ec != std::errc() || ptr != token.data() + token.size()) return std::nullopt;
  return v;
}

std::optional<double> parse_real(std::string_view token) {
  if (!token.empty() && token.front() == '+') token.remove_prefix(1);
  double v = 0.0;
  const auto [ptr, ec] = std::from_chars(token.data(), token.data() + token.size(), v);
  if (token.empty() || ec != std::errc() || ptr != token.data() + token.size() || !std::isfinite(v))
    return std::nullopt;
  return v;
}

/// MetaIO reads an ElementDataFile that holds a '%' and more than one word as a pattern of
/// slice files, "NAME%03d.raw MIN MAX STEP", and divides by STEP: a pattern without a STEP (or
/// with STEP 0) killed the process with a division by zero (a volume_read fuzz finding).
Expected<void> check_meta_data_file(const fs::path& path, const std::string& value) {
  if (value.find('%') == std::string::npos) return ok();
  std::istringstream in(value);
  std::vector<std::string> words;
  for (std::string w; in >> w;) words.push_back(w);
  if (words.size() <= 1) return ok();  // one file name
  std::optional<std::uint64_t> min, max, step;
  if (words.size() == 4) {
    min = parse_count(words[1]);
    max = parse_count(words[2]);
    step = parse_count(words[3]);
  }
  if (!min || !max || !step || *step == 0 || *min > *max ||
      (*max - *min) / *step >= kMaxAxisVoxels)
    return field_error(path, "MetaImage", "ElementDataFile", value,
                       fmt::format("LOCAL, a file name, LIST, or a slice file pattern 'NAME%03d.raw "
                                   "MIN MAX STEP' with whole numbers MIN <= MAX, STEP >= 1 and at "
                                   "most {} files",
                                   kMaxAxisVoxels));
  return ok();
}

Expected<HeaderFacts> check_meta_header(const fs::path& path) {
  constexpr std::string_view kFormat = "MetaImage";
  auto f = read_fields(path, meta_fields);
  if (!f) return f.error();
  const auto get = [&](std::string_view key) { return find_field(f->values, key); };
  auto sizes = declared_sizes(path, kFormat, f->values, "NDims", "DimSize", 2, 4);
  if (!sizes) return sizes.error();
  auto shape = spatial_shape(path, kFormat, "NDims", *sizes);
  if (!shape) return shape.error();
  HeaderFacts facts;
  facts.size = *shape;
  if (const std::string* channels = get("ElementNumberOfChannels")) {
    const auto n = parse_count(*channels);
    if (!n || *n == 0 || *n > kMaxComponents)
      return field_error(path, kFormat, "ElementNumberOfChannels", *channels,
                         fmt::format("a whole number from 1 to {}", kMaxComponents));
    facts.components = *n;
  }
  const std::string* type = get("ElementType");
  if (type == nullptr)
    return missing_field(path, kFormat, "ElementType", "MET_UCHAR ... MET_DOUBLE");
  facts.bytes_per_component = meta_type_bytes(*type);
  if (facts.bytes_per_component == 0)
    return field_error(path, kFormat, "ElementType", *type,
                       "MET_CHAR, MET_UCHAR, MET_SHORT, MET_USHORT, MET_INT, MET_UINT, MET_LONG, "
                       "MET_ULONG, MET_LONG_LONG, MET_ULONG_LONG, MET_FLOAT or MET_DOUBLE");
  if (const std::string* spacing = get("ElementSpacing"))
    if (auto r = check_spacings(path, kFormat, "ElementSpacing", *spacing, sizes->size()); !r)
      return r.error();
  if (auto r = check_meta_data_file(path, f->values.at("elementdatafile")); !r) return r.error();
  if (const auto raw = meta_raw_data(path, *f))
    if (auto r = check_raw_size(path, kFormat, facts, *raw); !r) return r.error();
  return facts;
}

}  // namespace boodle::volume::detail

namespace boodle::volume::detail {

Expected<HeaderFacts> check_nrrd_header(const fs::path& path) {
  constexpr std::string_view kFormat = "NRRD";
  auto f = read_fields(path, nrrd_fields);
  if (!f) return f.error();
  auto facts = nrrd_shape(path, *f);
  if (!facts) return facts.error();
  const auto type = f->values.find("type");
  if (type == f->values.end())
    return missing_field(path, kFormat, "type", "a scalar type such as uint8, short or float");
  facts->bytes_per_component = nrrd_type_bytes(type->second);
  if (facts->bytes_per_component == 0)
    return field_error(path, kFormat, "type", type->second,
                       "int8, uint8, int16, uint16, int32, uint32, int64, uint64, float or "
                       "double (or another spelling of them)");
  const bool components = nrrd_first_axis_is_components(*f);
  const std::size_t axes = split_ws(f->values.at("sizes")).size();
  const std::size_t spatial = axes - (components ? 1 : 0);
  if (const auto it = f->values.find("spacings"); it != f->values.end()) {
    // A component axis has no spacing ("nan"); check the spatial axes' only.
    auto tokens = split_ws(it->second);
    if (components && !tokens.empty()) tokens.erase(tokens.begin());
    std::string spatial_text;
    for (const auto t : tokens) spatial_text += std::string(t) + " ";
    if (tokens.size() + (components ? 1 : 0) != axes ||
        !check_spacings(path, kFormat, "spacings", spatial_text, spatial))
      return field_error(path, kFormat, "spacings", it->second,
                         fmt::format("{} finite positive spacings, one per axis", axes));
  }
  if (const auto it = f->values.find("spacedirections"); it != f->values.end())
    if (auto r = check_space_directions(path, it->second, spatial, components); !r)
      return r.error();
  const auto encoding = f->values.find("encoding");
  if (encoding == f->values.end())
    return missing_field(path, kFormat, "encoding", "raw, gzip, bzip2, ascii or hex");
  const std::string e = lower(encoding->second);
  if (e != "raw" && e != "gzip" && e != "gz" && e != "bzip2" && e != "bz2" && e != "ascii" &&
      e != "text" && e != "txt" && e != "hex")
    return field_error(path, kFormat, "encoding", encoding->second,
                       "raw, gzip, bzip2, ascii or hex");
  if (const auto raw = nrrd_raw_data(path, *f))
    if (auto r = check_raw_size(path, kFormat, *facts, *raw); !r) return r.error();
  if (e == "ascii" || e == "text" || e == "txt")
    if (const auto data = nrrd_data_start(path, *f))
      if (auto r = check_ascii_tokens(path, kFormat, *data); !r) return r.error();
  return facts;
}

}  // namespace boodle::volume::detail

namespace boodle::volume {

std::uint64_t default_memory_budget_bytes() {
  const long pages = sysconf(_SC_PHYS_PAGES);
  const long page_size = sysconf(_SC_PAGESIZE);
  if (pages <= 0 || page_size <= 0) return kFallbackMemoryBudgetBytes;
  return static_cast<std::uint64_t>(pages) * static_cast<std::uint64_t>(page_size) /
         kMemoryBudgetDivisor;
}

Expected<std::uint64_t> memory_budget_from_gb(double gb) {
  // 1.8e10 GB is 2^64 bytes.
  if (!std::isfinite(gb) || !(gb > 0.0) || gb > 1.8e10)
    return make_error(ErrorCode::kInvalidArgument, "--max-memory",
                      fmt::format("{} GB is not a memory budget", gb),
                      "a positive number of GB, e.g. 48");
  return static_cast<std::uint64_t>(gb * 1e9);
}

namespace detail {

Expected<void> check_memory_budget(const HeaderFacts& facts, const fs::path& path,
                                   const ReadOptions& options) {
  const std::uint64_t budget = options.memory_budget_bytes.value_or(default_memory_budget_bytes());
  // In long double: the product of three bounded axes fits 64 bits, but not always times the
  // bytes per voxel, and an estimate needs no exact integer.
  const long double per_voxel =
      static_cast<long double>(facts.components) * facts.bytes_per_component +
      options.working_bytes_per_voxel;
  const long double need = static_cast<long double>(facts.voxel_count()) * per_voxel;
  if (need <= static_cast<long double>(budget)) return ok();
  constexpr long double kGb = 1e9L;
  return make_error(
      ErrorCode::kUnsupported, path.string(),
      fmt::format("the image needs about {:.1f} GB of memory ({}x{}x{} voxels of {} bytes, plus "
                  "{} bytes per voxel of working copies)",
                  static_cast<double>(need / kGb), facts.size[0], facts.size[1], facts.size[2],
                  facts.components * facts.bytes_per_component, options.working_bytes_per_voxel),
      fmt::format("at most the memory budget of {:.1f} GB{}", static_cast<double>(budget / kGb),
                  options.memory_budget_bytes
                      ? std::string()
                      : fmt::format(" (1/{} of this machine's memory; --max-memory GB raises it)",
                                    kMemoryBudgetDivisor)));
}

}  // namespace detail
}  // namespace boodle::volume
