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

/// The tag file after its header line: assignments ("Volumes = 1;"), then "Points =" and the
/// point rows up to the ';' that ends the list. One line at a time, as a small state machine.
class TagReader {
 public:
  TagReader(std::string_view source, const FileFrame& frame) : source_(source), frame_(frame) {
    set_.name = std::string(source);
  }

  Expected<void> read_line(const Line& line) {
    auto tokens = tokenize(line.text);
    if (!tokens) return syntax_error(source_, line.number, "unterminated quote", "\"label\"");
    if (tokens->empty()) return ok();
    if (state_ == State::kDone)
      return syntax_error(source_, line.number, "text after the point list",
                          "nothing after the ';' that ends Points");
    std::size_t t = 0;
    if (state_ == State::kTop) {
      auto after_key = read_key(line, *tokens);
      if (!after_key) return after_key.error();
      t = *after_key;
    }
    if (state_ == State::kAssignment) return skip_assignment(line, *tokens, t);
    if (state_ == State::kPoints) return read_row(line, *tokens, t);
    return ok();
  }

  /// The set, once every line is read; `last_line` is where an unfinished list is reported.
  Expected<std::vector<LandmarkSet>> finish(std::size_t last_line) {
    if (state_ != State::kDone)
      return syntax_error(
          source_, last_line,
          state_ == State::kPoints ? "the point list does not end with ';'" : "no point list",
          "Points = rows ... ;");
    return std::vector<LandmarkSet>{std::move(set_)};
  }

 private:
  enum class State { kTop, kAssignment, kPoints, kDone };

  /// "KEY =" at the top level; returns the index of the first token after it (and after the
  /// volume count of "Volumes =").
  Expected<std::size_t> read_key(const Line& line, const std::vector<Token>& tokens) {
    if (tokens.size() < 2 || tokens[1].text != "=" || tokens[0].quoted)
      return syntax_error(source_, line.number, fmt::format("'{}'", std::string(trim(line.text))),
                          "Volumes = 1; or Points =");
    const std::string& key = tokens[0].text;
    std::size_t t = 2;
    if (key == "Points") {
      state_ = State::kPoints;
      return t;
    }
    state_ = State::kAssignment;
    if (key == "Volumes") {
      const auto v = t < tokens.size() ? parse_int(tokens[t].text) : std::nullopt;
      if (!v || (*v != 1 && *v != 2))
        return syntax_error(source_, line.number, "bad volume count", "Volumes = 1; or 2;");
      volumes_ = *v;
      ++t;
    }
    return t;
  }

  /// The rest of a header assignment up to its ';'. Other assignments (e.g. a volume file name)
  /// carry nothing Boodle needs.
  Expected<void> skip_assignment(const Line& line, const std::vector<Token>& tokens,
                                 std::size_t t) {
    for (; t < tokens.size(); ++t)
      if (tokens[t].text == ";" && !tokens[t].quoted) {
        state_ = State::kTop;
        ++t;
        break;
      }
    if (t < tokens.size())
      return syntax_error(source_, line.number, "text after ';'", "one assignment per line");
    return ok();
  }

  /// One point row: numbers, an optional quoted label, and the list's final ';' on the last row.
  Expected<void> read_row(const Line& line, const std::vector<Token>& tokens, std::size_t t) {
    std::vector<double> numbers;
    std::optional<std::string> label;
    bool end = false;
    for (; t < tokens.size(); ++t) {
      const Token& tok = tokens[t];
      if (!tok.quoted && tok.text == ";") {
        end = true;
        ++t;
        break;
      }
      if (tok.quoted) {
        if (label) return syntax_error(source_, line.number, "two labels in one row", kRowSyntax);
        label = tok.text;
        continue;
      }
      if (label) return syntax_error(source_, line.number, "a number after the label", kRowSyntax);
      auto v = parse_double(tok.text);
      if (!v)
        return syntax_error(source_, line.number, fmt::format("'{}' is not a number", tok.text),
                            kRowSyntax);
      numbers.push_back(*v);
    }
    if (t < tokens.size())
      return syntax_error(source_, line.number, "text after the ';' that ends Points",
                          "nothing after the final ';'");
    if (!numbers.empty() || label) {
      const std::size_t coords = static_cast<std::size_t>(3 * volumes_);
      if (numbers.size() != coords && numbers.size() != coords + 3)
        return syntax_error(
            source_, line.number,
            fmt::format("{} numbers in a row for {} volume(s)", numbers.size(), volumes_),
            kRowSyntax);
      // The first volume's coordinates are the landmark; a second volume's are not used.
      const Eigen::Vector3d file{numbers[0], numbers[1], numbers[2]};
      set_.append(make_point(label.value_or(std::to_string(set_.landmarks.size() + 1)),
                             to_world(file, frame_)));
    }
    if (end) state_ = State::kDone;
    return ok();
  }

  std::string_view source_;
  FileFrame frame_;
  LandmarkSet set_;
  long long volumes_ = 1;
  State state_ = State::kTop;
};

}  // namespace

Expected<std::vector<LandmarkSet>> parse_mni_tag(std::string_view text, std::string_view source,
                                                 const ReadOptions& options) {
  LineCursor lines(text);
  const Line* header = lines.next();
  if (!header || trim(header->text) != "MNI Tag Point File")
    return syntax_error(source, header ? header->number : 1, "missing the tag file header",
                        "MNI Tag Point File");
  TagReader reader(source, file_frame(LandmarkFormat::kMniTag, options));
  while (const Line* line = lines.next())
    if (auto r = reader.read_line(*line); !r) return r.error();
  return reader.finish(lines.last_number());
}

Expected<std::string> write_mni_tag(const LandmarkSet& set, const WriteOptions& options) {
  if (auto p = require_points_only(std::span<const LandmarkSet>(&set, 1), LandmarkFormat::kMniTag);
      !p)
    return p.error();
  const FileFrame frame = file_frame(LandmarkFormat::kMniTag, options);
  std::string out = "MNI Tag Point File\nVolumes = 1;\n";
  out += fmt::format("% Boodle landmark set: {}\n\nPoints =", set.name);
  for (const auto& l : set.landmarks) {
    const Eigen::Vector3d f = from_world(l.points_um[0], frame);
    std::string label = l.label;
    std::replace(label.begin(), label.end(), '"', '\'');
    out += fmt::format("\n {} {} {} \"{}\"", format_double(f.x()), format_double(f.y()),
                       format_double(f.z()), label);
  }
  out += ";\n";
  return out;
}

}  // namespace boodle::landmarks::io_detail
