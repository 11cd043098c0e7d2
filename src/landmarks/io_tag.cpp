// MNI tag points (.tag), as MINC tools and mouse-embryo atlases (e.g. MusMorph) write them:
//   MNI Tag Point File
//   Volumes = 1;
//   % a comment
//   Points =
//    -1.5 2 3.25 "nasion"
//    4 5 6 1 1 1 "bregma";
// One row per line: 3 coordinates per volume (Volumes = 1 or 2; the first volume's are used),
// then optionally weight, structure id and patient id, then an optional quoted label. The list
// ends with ';'. Coordinates are MINC world coordinates: RAS, mm.

#include <algorithm>
#include <cctype>

#include "io_detail.hpp"

namespace boodle::landmarks::io_detail {

namespace {

constexpr const char* kRowSyntax =
    "x y z [x2 y2 z2] [weight structure_id patient_id] [\"label\"], the last row ending with ';'";

struct Token {
  std::string text;
  bool quoted = false;
};

/// Tokens of one line: numbers/words, '=', ';', and quoted strings; '%' starts a comment.
std::optional<std::vector<Token>> tokenize(std::string_view line) {
  std::vector<Token> out;
  std::size_t i = 0;
  while (i < line.size()) {
    const char c = line[i];
    if (std::isspace(static_cast<unsigned char>(c))) {
      ++i;
    } else if (c == '%') {
      break;
    } else if (c == '=' || c == ';') {
      out.push_back({std::string(1, c), false});
      ++i;
    } else if (c == '"') {
      const auto end = line.find('"', i + 1);
      if (end == std::string_view::npos) return std::nullopt;
      out.push_back({std::string(line.substr(i + 1, end - i - 1)), true});
      i = end + 1;
    } else {
      const std::size_t start = i;
      while (i < line.size() && !std::isspace(static_cast<unsigned char>(line[i])) &&
             line[i] != '=' && line[i] != ';' && line[i] != '"' && line[i] != '%')
        ++i;
      out.push_back({std::string(line.substr(start, i - start)), false});
    }
  }
  return out;
}

}  // namespace

Expected<std::vector<LandmarkSet>> parse_mni_tag(std::string_view text, std::string_view source,
                                                 const ReadOptions& options) {
  const double unit_um = options.unit_um.value_or(default_unit_um(LandmarkFormat::kMniTag));
  const CoordinateSystem cs =
      options.coordinate_system.value_or(default_coordinate_system(LandmarkFormat::kMniTag));
  const auto lines = split_lines(text);
  std::size_t li = 0;
  while (li < lines.size() && trim(lines[li].text).empty()) ++li;
  if (li == lines.size() || trim(lines[li].text) != "MNI Tag Point File")
    return syntax_error(source, li < lines.size() ? lines[li].number : 1,
                        "missing the tag file header", "MNI Tag Point File");
  ++li;

  LandmarkSet set;
  set.name = std::string(source);
  long long volumes = 1;
  enum class State { kTop, kAssignment, kPoints, kDone } state = State::kTop;
  std::string key;
  for (; li < lines.size(); ++li) {
    const auto& line = lines[li];
    auto tokens = tokenize(line.text);
    if (!tokens) return syntax_error(source, line.number, "unterminated quote", "\"label\"");
    if (tokens->empty()) continue;
    std::size_t t = 0;
    if (state == State::kDone)
      return syntax_error(source, line.number, "text after the point list",
                          "nothing after the ';' that ends Points");
    if (state == State::kTop) {
      if (tokens->size() < 2 || (*tokens)[1].text != "=" || (*tokens)[0].quoted)
        return syntax_error(source, line.number, fmt::format("'{}'", std::string(trim(line.text))),
                            "Volumes = 1; or Points =");
      key = (*tokens)[0].text;
      t = 2;
      if (key == "Points") {
        state = State::kPoints;
      } else {
        state = State::kAssignment;
        if (key == "Volumes") {
          const auto v = t < tokens->size() ? parse_int((*tokens)[t].text) : std::nullopt;
          if (!v || (*v != 1 && *v != 2))
            return syntax_error(source, line.number, "bad volume count", "Volumes = 1; or 2;");
          volumes = *v;
          ++t;
        }
      }
    }
    if (state == State::kAssignment) {
      // Other header assignments (e.g. a volume file name) carry nothing Boodle needs.
      for (; t < tokens->size(); ++t)
        if ((*tokens)[t].text == ";" && !(*tokens)[t].quoted) {
          state = State::kTop;
          ++t;
          break;
        }
      if (t < tokens->size())
        return syntax_error(source, line.number, "text after ';'", "one assignment per line");
      continue;
    }
    if (state == State::kPoints) {
      std::vector<double> numbers;
      std::optional<std::string> label;
      bool end = false;
      for (; t < tokens->size(); ++t) {
        const Token& tok = (*tokens)[t];
        if (!tok.quoted && tok.text == ";") {
          end = true;
          ++t;
          break;
        }
        if (tok.quoted) {
          if (label) return syntax_error(source, line.number, "two labels in one row", kRowSyntax);
          label = tok.text;
          continue;
        }
        if (label) return syntax_error(source, line.number, "a number after the label", kRowSyntax);
        auto v = parse_double(tok.text);
        if (!v)
          return syntax_error(source, line.number, fmt::format("'{}' is not a number", tok.text),
                              kRowSyntax);
        numbers.push_back(*v);
      }
      if (t < tokens->size())
        return syntax_error(source, line.number, "text after the ';' that ends Points",
                            "nothing after the final ';'");
      if (!numbers.empty() || label) {
        const std::size_t coords = static_cast<std::size_t>(3 * volumes);
        if (numbers.size() != coords && numbers.size() != coords + 3)
          return syntax_error(
              source, line.number,
              fmt::format("{} numbers in a row for {} volume(s)", numbers.size(), volumes),
              kRowSyntax);
        const Eigen::Vector3d file{numbers[0], numbers[1], numbers[2]};
        set.append(make_point(label.value_or(std::to_string(set.landmarks.size() + 1)),
                              to_world(file, unit_um, cs)));
      }
      if (end) state = State::kDone;
    }
  }
  if (state != State::kDone)
    return syntax_error(
        source, lines.empty() ? 1 : lines.back().number,
        state == State::kPoints ? "the point list does not end with ';'" : "no point list",
        "Points = rows ... ;");
  return std::vector<LandmarkSet>{std::move(set)};
}

Expected<std::string> write_mni_tag(const LandmarkSet& set, const WriteOptions& options) {
  if (auto p = require_points_only(std::span<const LandmarkSet>(&set, 1), LandmarkFormat::kMniTag);
      !p)
    return p.error();
  const double unit_um = options.unit_um.value_or(default_unit_um(LandmarkFormat::kMniTag));
  const CoordinateSystem cs =
      options.coordinate_system.value_or(default_coordinate_system(LandmarkFormat::kMniTag));
  std::string out = "MNI Tag Point File\nVolumes = 1;\n";
  out += fmt::format("% Boodle landmark set: {}\n\nPoints =", set.name);
  for (const auto& l : set.landmarks) {
    const Eigen::Vector3d f = from_world(l.points_um[0], unit_um, cs);
    std::string label = l.label;
    std::replace(label.begin(), label.end(), '"', '\'');
    out += fmt::format("\n {} {} {} \"{}\"", format_double(f.x()), format_double(f.y()),
                       format_double(f.z()), label);
  }
  out += ";\n";
  return out;
}

}  // namespace boodle::landmarks::io_detail
