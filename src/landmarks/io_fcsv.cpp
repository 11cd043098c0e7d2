// Legacy 3D Slicer fiducial CSV (.fcsv), versions 4.x and 5.x:
//   # Markups fiducial file version = 4.11
//   # CoordinateSystem = 0            (0 or RAS: RAS; 1 or LPS: LPS; RAS when absent)
//   # columns = id,x,y,z,ow,ox,oy,oz,vis,sel,lock,label,desc,associatedNodeID
//   vtkMRMLMarkupsFiducialNode_0,1.5,2,3,0,0,0,1,1,1,0,F-1,,
// Coordinates are in mm. Columns are found by name from the "# columns" line (the layout above
// when it is absent). Real files carry extra trailing fields and stray carriage returns; both
// are tolerated. Fields may be double-quoted ("a, b" with "" for a quote), as Slicer 4.11+ writes
// labels containing commas.

#include <fmt/ranges.h>

#include <algorithm>
#include <map>

#include "boodle/core/units.hpp"
#include "io_detail.hpp"

namespace boodle::landmarks::io_detail {

namespace {

constexpr std::string_view kDefaultColumns =
    "id,x,y,z,ow,ox,oy,oz,vis,sel,lock,label,desc,associatedNodeID";

/// Splits one CSV line; nullopt on an unterminated quote.
std::optional<std::vector<std::string>> split_csv(std::string_view line) {
  std::vector<std::string> fields;
  std::string field;
  bool quoted = false;
  for (std::size_t i = 0; i < line.size(); ++i) {
    const char c = line[i];
    if (quoted) {
      if (c == '"' && i + 1 < line.size() && line[i + 1] == '"') {
        field.push_back('"');
        ++i;
      } else if (c == '"') {
        quoted = false;
      } else {
        field.push_back(c);
      }
    } else if (c == '"' && field.empty()) {
      quoted = true;
    } else if (c == ',') {
      fields.push_back(std::move(field));
      field.clear();
    } else {
      field.push_back(c);
    }
  }
  if (quoted) return std::nullopt;
  fields.push_back(std::move(field));
  return fields;
}

std::string csv_field(const std::string& s) {
  if (s.find_first_of(",\"\n") == std::string::npos) return s;
  std::string out = "\"";
  for (char c : s) {
    if (c == '"')
      out += "\"\"";
    else if (c != '\n')
      out.push_back(c);
  }
  return out + "\"";
}

/// The file's column layout: the names in order, and each name's index.
struct Columns {
  std::vector<std::string> names;
  std::map<std::string, std::size_t> index;

  void set(std::vector<std::string> columns) {
    names = std::move(columns);
    index.clear();
    for (std::size_t i = 0; i < names.size(); ++i) index.emplace(std::string(trim(names[i])), i);
  }
};

/// What the header comments set: the columns and the file's frame.
struct Header {
  Columns columns;
  CoordinateSystem cs = CoordinateSystem::kRas;  // files before Slicer 4.11 were RAS
};

/// A "# key = value" line; free comments, the version and other keys change nothing.
Expected<void> read_header_line(std::string_view body, const Line& line, std::string_view source,
                                Header& header) {
  const auto eq = body.find('=');
  if (eq == std::string_view::npos) return ok();  // a free comment
  const std::string_view key = trim(body.substr(0, eq));
  const std::string_view value = trim(body.substr(eq + 1));
  if (iequals(key, "CoordinateSystem")) {
    if (value == "0" || iequals(value, "RAS"))
      header.cs = CoordinateSystem::kRas;
    else if (value == "1" || iequals(value, "LPS"))
      header.cs = CoordinateSystem::kLps;
    else
      return syntax_error(source, line.number,
                          "unknown coordinate system '" + std::string(value) + "'",
                          "# CoordinateSystem = 0, 1, RAS or LPS");
  } else if (iequals(key, "columns")) {
    auto c = split_csv(value);
    if (!c)
      return syntax_error(source, line.number, "unterminated quote in columns",
                          "# columns = id,x,y,z,...");
    header.columns.set(std::move(*c));
    for (const char* need : {"x", "y", "z"})
      if (!header.columns.index.count(need))
        return syntax_error(source, line.number,
                            std::string("the columns line has no '") + need + "' column",
                            "# columns = id,x,y,z,...");
  }
  return ok();
}

/// One control point row, its fields found through the columns.
Expected<Landmark> read_point_row(const Line& line, std::string_view source, Columns& columns,
                                  const FileFrame& frame) {
  auto fields = split_csv(line.text);
  if (!fields)
    return syntax_error(source, line.number, "unterminated double quote",
                        "comma-separated fields, quoted as \"a, b\"");
  auto& col = columns.index;
  const std::size_t needed = std::max({col["x"], col["y"], col["z"]}) + 1;
  if (fields->size() < needed)
    return syntax_error(source, line.number,
                        fmt::format("{} fields, too few for x, y, z", fields->size()),
                        fmt::format("{} comma-separated fields: {}", columns.names.size(),
                                    fmt::join(columns.names, ",")));
  Eigen::Vector3d file;
  const char* axis[3] = {"x", "y", "z"};
  for (int a = 0; a < 3; ++a) {
    auto v = parse_double((*fields)[col[axis[a]]]);
    if (!v)
      return syntax_error(source, line.number,
                          fmt::format("{} '{}' is not a number", axis[a], (*fields)[col[axis[a]]]),
                          "a decimal number in mm");
    file[a] = *v;
  }
  Landmark l;
  l.points_um = {to_world(file, frame)};
  auto field = [&](const char* name) -> std::optional<std::string> {
    auto it = col.find(name);
    if (it == col.end() || it->second >= fields->size()) return std::nullopt;
    return (*fields)[it->second];
  };
  l.label = field("label").value_or("");
  if (auto d = field("desc"); d && !d->empty()) l.description = *d;
  if (auto v = field("vis"); v && !trim(*v).empty()) {
    const auto n = parse_int(*v);
    if (!n || (*n != 0 && *n != 1))
      return syntax_error(source, line.number, "vis '" + *v + "' is not 0 or 1", "vis = 0 or 1");
    l.visible = *n == 1;
  }
  return l;
}

}  // namespace

Expected<std::vector<LandmarkSet>> parse_fcsv(std::string_view text, std::string_view source,
                                              const ReadOptions& options) {
  Header header;
  header.columns.set(*split_csv(kDefaultColumns));
  const double unit_um = options.unit_um.value_or(kUmPerMm);
  LandmarkSet set;
  set.name = std::string(source);
  for (const auto& line : split_lines(text)) {
    const std::string_view t = trim(line.text);
    if (t.empty()) continue;
    if (t.front() == '#') {
      if (auto r = read_header_line(trim(t.substr(1)), line, source, header); !r) return r.error();
      continue;
    }
    const FileFrame frame{unit_um, options.coordinate_system.value_or(header.cs)};
    auto l = read_point_row(line, source, header.columns, frame);
    if (!l) return l.error();
    set.append(std::move(*l));
  }
  return std::vector<LandmarkSet>{std::move(set)};
}

Expected<std::string> write_fcsv(const LandmarkSet& set, const WriteOptions& options) {
  if (auto p = require_points_only(std::span<const LandmarkSet>(&set, 1), LandmarkFormat::kFcsv);
      !p)
    return p.error();
  const double unit_um = options.unit_um.value_or(kUmPerMm);
  const CoordinateSystem cs = options.coordinate_system.value_or(CoordinateSystem::kLps);
  std::string out = "# Markups fiducial file version = 4.11\n";
  out += fmt::format("# CoordinateSystem = {}\n", to_string(cs));
  out += fmt::format("# columns = {}\n", kDefaultColumns);
  for (const auto& l : set.landmarks) {
    const Eigen::Vector3d f = from_world(l.points_um[0], unit_um, cs);
    out += fmt::format("{},{},{},{},0,0,0,1,{},1,0,{},{},\n", l.id, format_double(f.x()),
                       format_double(f.y()), format_double(f.z()), l.visible ? 1 : 0,
                       csv_field(l.label), csv_field(l.description.value_or("")));
  }
  return out;
}

}  // namespace boodle::landmarks::io_detail
