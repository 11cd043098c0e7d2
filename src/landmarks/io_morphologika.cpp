// Morphologika text files:
//   [individuals]
//   2
//   [landmarks]
//   3
//   [dimensions]
//   3
//   [names]
//   specimen_a
//   specimen_b
//   [rawpoints]
//   '#1
//   1.0 2.0 3.0
//   ...            (individuals × landmarks lines of `dimensions` numbers)
// Lines starting with ' are comments (the '#n specimen markers included). The optional sections
// [labels], [labelvalues], [groups], [wireframe] and [polygons] carry nothing Boodle uses and are
// skipped; any other section is an error. Only 3 dimensions are supported.

#include <algorithm>
#include <cctype>
#include <map>

#include "io_detail.hpp"

namespace boodle::landmarks::io_detail {

namespace {
constexpr const char* kSections =
    "[individuals], [landmarks], [dimensions], [names], [rawpoints] (or the optional [labels], "
    "[labelvalues], [groups], [wireframe], [polygons])";
}

Expected<std::vector<LandmarkSet>> parse_morphologika(std::string_view text,
                                                      std::string_view source,
                                                      const ReadOptions& options) {
  const double unit_um = options.unit_um.value_or(default_unit_um(LandmarkFormat::kMorphologika));
  const CoordinateSystem cs =
      options.coordinate_system.value_or(default_coordinate_system(LandmarkFormat::kMorphologika));
  // Collect each section's content lines (comments and blanks dropped).
  std::map<std::string, std::vector<Line>> sections;
  std::map<std::string, std::size_t> header_line;
  std::string current;
  for (const auto& line : split_lines(text)) {
    const std::string_view t = trim(line.text);
    if (t.empty() || t.front() == '\'') continue;
    if (t.front() == '[') {
      if (t.back() != ']')
        return syntax_error(source, line.number, "unterminated section header", kSections);
      std::string name(t.substr(1, t.size() - 2));
      for (char& c : name) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
      static constexpr std::string_view kKnown[] = {
          "individuals", "landmarks",   "dimensions", "names",     "rawpoints",
          "labels",      "labelvalues", "groups",     "wireframe", "polygons"};
      if (std::find(std::begin(kKnown), std::end(kKnown), name) == std::end(kKnown))
        return syntax_error(source, line.number, "unknown section '[" + name + "]'", kSections);
      if (sections.count(name))
        return syntax_error(source, line.number, "section '[" + name + "]' appears twice",
                            "each section once");
      current = name;
      sections[name];
      header_line[name] = line.number;
      continue;
    }
    if (current.empty())
      return syntax_error(source, line.number, "text before the first section", "[individuals]");
    sections[current].push_back(line);
  }
  auto scalar = [&](const char* name) -> Expected<long long> {
    auto it = sections.find(name);
    if (it == sections.end())
      return syntax_error(source, 1, std::string("missing section [") + name + "]", kSections);
    if (it->second.size() != 1)
      return syntax_error(source, header_line[name],
                          fmt::format("[{}] holds {} lines", name, it->second.size()),
                          std::string("[") + name + "] followed by one integer");
    const auto v = parse_int(it->second[0].text);
    if (!v || *v < 0)
      return syntax_error(source, it->second[0].number,
                          fmt::format("'{}' is not a count", std::string(trim(it->second[0].text))),
                          "a non-negative integer");
    return *v;
  };
  auto individuals = scalar("individuals");
  if (!individuals) return individuals.error();
  auto landmarks = scalar("landmarks");
  if (!landmarks) return landmarks.error();
  auto dimensions = scalar("dimensions");
  if (!dimensions) return dimensions.error();
  if (*dimensions != 3)
    return make_error(ErrorCode::kUnsupported,
                      fmt::format("{}:{}", source, sections["dimensions"][0].number),
                      fmt::format("{} dimensions", *dimensions), "[dimensions] 3");
  const auto& names = sections["names"];
  if (sections.count("names") && !names.empty() &&
      names.size() != static_cast<std::size_t>(*individuals))
    return syntax_error(source, header_line["names"],
                        fmt::format("{} names for {} individuals", names.size(), *individuals),
                        "one name line per individual");
  if (!sections.count("rawpoints"))
    return syntax_error(source, 1, "missing section [rawpoints]", kSections);
  const auto& raw = sections["rawpoints"];
  const std::size_t expected_lines =
      static_cast<std::size_t>(*individuals) * static_cast<std::size_t>(*landmarks);
  if (raw.size() != expected_lines)
    return syntax_error(
        source, raw.size() > expected_lines ? raw[expected_lines].number : header_line["rawpoints"],
        fmt::format("[rawpoints] holds {} coordinate lines", raw.size()),
        fmt::format("{} individuals × {} landmarks = {} lines of x y z", *individuals, *landmarks,
                    expected_lines));
  std::vector<LandmarkSet> sets;
  std::size_t r = 0;
  for (long long s = 0; s < *individuals; ++s) {
    LandmarkSet set;
    set.name = names.empty() ? std::string(source)
                             : std::string(trim(names[static_cast<std::size_t>(s)].text));
    for (long long k = 0; k < *landmarks; ++k, ++r) {
      const auto tok = split_ws(raw[r].text);
      if (tok.size() != 3)
        return syntax_error(source, raw[r].number, fmt::format("{} numbers", tok.size()),
                            "x y z (three numbers)");
      Eigen::Vector3d p;
      for (int a = 0; a < 3; ++a) {
        auto v = parse_double(tok[static_cast<std::size_t>(a)]);
        if (!v)
          return syntax_error(
              source, raw[r].number,
              fmt::format("'{}' is not a number", std::string(tok[static_cast<std::size_t>(a)])),
              "x y z (three numbers)");
        p[a] = *v;
      }
      set.append(make_point(std::to_string(k + 1), to_world(p, unit_um, cs)));
    }
    sets.push_back(std::move(set));
  }
  return sets;
}

Expected<std::string> write_morphologika(std::span<const LandmarkSet> sets,
                                         const WriteOptions& options) {
  if (auto p = require_points_only(sets, LandmarkFormat::kMorphologika); !p) return p.error();
  const std::size_t m = sets[0].landmarks.size();
  for (const auto& s : sets)
    if (s.landmarks.size() != m)
      return make_error(
          ErrorCode::kInvalidArgument, "landmark set '" + s.name + "'",
          fmt::format("{} landmarks where the first set has {}", s.landmarks.size(), m),
          "the same landmark count in every specimen");
  const double unit_um = options.unit_um.value_or(default_unit_um(LandmarkFormat::kMorphologika));
  const CoordinateSystem cs =
      options.coordinate_system.value_or(default_coordinate_system(LandmarkFormat::kMorphologika));
  std::string out =
      fmt::format("[individuals]\n{}\n[landmarks]\n{}\n[dimensions]\n3\n[names]\n", sets.size(), m);
  for (const auto& s : sets) {
    std::string name = s.name.empty() ? "specimen" : s.name;
    for (char& c : name)
      if (c == '\n' || c == '\r') c = ' ';
    out += name + "\n";
  }
  out += "[rawpoints]\n";
  for (std::size_t i = 0; i < sets.size(); ++i) {
    out += fmt::format("'#{}\n", i + 1);
    for (const auto& l : sets[i].landmarks) {
      const Eigen::Vector3d f = from_world(l.points_um[0], unit_um, cs);
      out += fmt::format("{} {} {}\n", format_double(f.x()), format_double(f.y()),
                         format_double(f.z()));
    }
  }
  return out;
}

}  // namespace boodle::landmarks::io_detail
