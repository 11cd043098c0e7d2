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

namespace {

/// Each section's content lines (comments and blanks dropped), and the line of its header.
struct Sections {
  std::map<std::string, std::vector<Line>> content;
  std::map<std::string, std::size_t> header_line;

  [[nodiscard]] const std::vector<Line>* find(const std::string& name) const {
    auto it = content.find(name);
    return it == content.end() ? nullptr : &it->second;
  }
};

Expected<Sections> read_sections(std::string_view text, std::string_view source) {
  Sections sections;
  std::string current;
  LineCursor lines(text, '\'');
  while (const Line* line = lines.next()) {
    const std::string_view t = trim(line->text);
    if (t.front() == '[') {
      if (t.back() != ']')
        return syntax_error(source, line->number, "unterminated section header", kSections);
      std::string name(t.substr(1, t.size() - 2));
      for (char& c : name) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
      static constexpr std::string_view kKnown[] = {
          "individuals", "landmarks",   "dimensions", "names",     "rawpoints",
          "labels",      "labelvalues", "groups",     "wireframe", "polygons"};
      if (std::find(std::begin(kKnown), std::end(kKnown), name) == std::end(kKnown))
        return syntax_error(source, line->number, "unknown section '[" + name + "]'", kSections);
      if (sections.content.count(name))
        return syntax_error(source, line->number, "section '[" + name + "]' appears twice",
                            "each section once");
      current = name;
      sections.content[name];
      sections.header_line[name] = line->number;
      continue;
    }
    if (current.empty())
      return syntax_error(source, line->number, "text before the first section", "[individuals]");
    sections.content[current].push_back(*line);
  }
  return sections;
}

/// The one integer of section [name] ([individuals], [landmarks], [dimensions]).
Expected<long long> section_count(const Sections& sections, const std::string& name,
                                  std::string_view source) {
  const auto* lines = sections.find(name);
  if (!lines) return syntax_error(source, 1, "missing section [" + name + "]", kSections);
  if (lines->size() != 1)
    return syntax_error(source, sections.header_line.at(name),
                        fmt::format("[{}] holds {} lines", name, lines->size()),
                        "[" + name + "] followed by one integer");
  const Line& line = (*lines)[0];
  const auto v = parse_int(line.text);
  if (!v || *v < 0)
    return syntax_error(source, line.number,
                        fmt::format("'{}' is not a count", std::string(trim(line.text))),
                        "a non-negative integer");
  return *v;
}

/// The header sections' counts, checked against each other.
struct Shape {
  long long individuals = 0;
  long long landmarks = 0;
};

Expected<Shape> read_shape(const Sections& sections, std::string_view source) {
  auto individuals = section_count(sections, "individuals", source);
  if (!individuals) return individuals.error();
  auto landmarks = section_count(sections, "landmarks", source);
  if (!landmarks) return landmarks.error();
  auto dimensions = section_count(sections, "dimensions", source);
  if (!dimensions) return dimensions.error();
  if (*dimensions != 3)
    return make_error(ErrorCode::kUnsupported,
                      fmt::format("{}:{}", source, (*sections.find("dimensions"))[0].number),
                      fmt::format("{} dimensions", *dimensions), "[dimensions] 3");
  const auto* names = sections.find("names");
  if (names && !names->empty() && names->size() != static_cast<std::size_t>(*individuals))
    return syntax_error(source, sections.header_line.at("names"),
                        fmt::format("{} names for {} individuals", names->size(), *individuals),
                        "one name line per individual");
  const auto* raw = sections.find("rawpoints");
  if (!raw) return syntax_error(source, 1, "missing section [rawpoints]", kSections);
  const std::size_t expected_lines =
      static_cast<std::size_t>(*individuals) * static_cast<std::size_t>(*landmarks);
  if (raw->size() != expected_lines)
    return syntax_error(source,
                        raw->size() > expected_lines ? (*raw)[expected_lines].number
                                                     : sections.header_line.at("rawpoints"),
                        fmt::format("[rawpoints] holds {} coordinate lines", raw->size()),
                        fmt::format("{} individuals × {} landmarks = {} lines of x y z",
                                    *individuals, *landmarks, expected_lines));
  return Shape{*individuals, *landmarks};
}

}  // namespace

Expected<std::vector<LandmarkSet>> parse_morphologika(std::string_view text,
                                                      std::string_view source,
                                                      const ReadOptions& options) {
  const FileFrame frame = file_frame(LandmarkFormat::kMorphologika, options);
  auto sections = read_sections(text, source);
  if (!sections) return sections.error();
  auto shape = read_shape(*sections, source);
  if (!shape) return shape.error();
  const auto* names = sections->find("names");
  const auto& raw = *sections->find("rawpoints");
  std::vector<LandmarkSet> sets;
  std::size_t r = 0;
  for (long long s = 0; s < shape->individuals; ++s) {
    LandmarkSet set;
    set.name = !names || names->empty()
                   ? std::string(source)
                   : std::string(trim((*names)[static_cast<std::size_t>(s)].text));
    for (long long k = 0; k < shape->landmarks; ++k, ++r) {
      const auto tok = split_ws(raw[r].text);
      if (tok.size() != 3)
        return syntax_error(source, raw[r].number, fmt::format("{} numbers", tok.size()),
                            "x y z (three numbers)");
      auto p = parse_xyz(tok, source, raw[r].number, "x y z (three numbers)");
      if (!p) return p.error();
      set.append(make_point(std::to_string(k + 1), to_world(*p, frame)));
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
  const FileFrame frame = file_frame(LandmarkFormat::kMorphologika, options);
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
      const Eigen::Vector3d f = from_world(l.points_um[0], frame);
      out += fmt::format("{} {} {}\n", format_double(f.x()), format_double(f.y()),
                         format_double(f.z()));
    }
  }
  return out;
}

}  // namespace boodle::landmarks::io_detail
