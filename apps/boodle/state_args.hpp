#pragma once
// Shared by the commands that work on one simulation state (landmarks, select, populate, cells):
// the state is addressed as in `boodle import`, with --project, --series and --index.

#include <CLI/CLI.hpp>
#include <Eigen/Core>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "boodle/core/error.hpp"
#include "boodle/core/units.hpp"
#include "boodle/store/project.hpp"

namespace boodle::cli {

struct StateArgs {
  std::string project;
  std::string series = "default";
  int index = -1;
};

inline void add_state_options(CLI::App* cmd, StateArgs& a) {
  cmd->add_option("--project", a.project, "project folder");
  cmd->add_option("--series", a.series, "series name")->capture_default_str();
  cmd->add_option("--index", a.index, "the state's index in its series");
}

/// An open project and one of its states.
struct OpenState {
  store::Project project;
  store::StateRecord state;
  std::string name;  ///< "series #index"
};

inline Expected<OpenState> open_state(const StateArgs& a) {
  if (a.project.empty())
    return make_error(ErrorCode::kInvalidArgument, "--project", "missing", "a project folder");
  if (a.index < 0)
    return make_error(ErrorCode::kInvalidArgument, "--index", "missing or negative",
                      "the state's order in its series: 0, 1, ...");
  auto project = store::Project::open(a.project, store::OpenMode::kOpenExisting);
  if (!project) return project.error();
  auto state = project->find_state(a.series, a.index);
  if (!state) return state.error();
  if (!*state)
    return make_error(ErrorCode::kNotFound, a.project,
                      "no state " + a.series + " #" + std::to_string(a.index),
                      "a state made by 'boodle import' (see boodle info)");
  std::string name = a.series + " #" + std::to_string(a.index);
  return OpenState{std::move(*project), std::move(**state), std::move(name)};
}

/// Splits "a,b,c" (or with `sep`) into trimmed, non-empty parts.
inline std::vector<std::string> split_list(const std::string& text, char sep = ',') {
  std::vector<std::string> parts;
  std::stringstream ss(text);
  std::string item;
  while (std::getline(ss, item, sep)) {
    const auto b = item.find_first_not_of(" \t");
    const auto e = item.find_last_not_of(" \t");
    if (b != std::string::npos) parts.push_back(item.substr(b, e - b + 1));
  }
  return parts;
}

/// "x,y,z" of lengths (each with an optional unit; bare numbers are µm) → LPS µm.
inline Expected<Eigen::Vector3d> parse_point_um(const std::string& text, std::string_view flag) {
  const auto parts = split_list(text);
  if (parts.size() != 3)
    return make_error(ErrorCode::kInvalidArgument, std::string(flag),
                      "'" + text + "' is not three lengths", "x,y,z, e.g. 120,80.5,40 or 0.12mm,80um,40");
  Eigen::Vector3d p;
  for (int i = 0; i < 3; ++i) {
    auto v = parse_length_um(parts[static_cast<std::size_t>(i)], flag);
    if (!v) return v.error();
    p[i] = *v;
  }
  return p;
}

/// A plain number (a direction component); errors name the flag.
inline Expected<double> parse_number(const std::string& text, std::string_view flag) {
  try {
    std::size_t used = 0;
    const double v = std::stod(text, &used);
    if (used == text.size()) return v;
  } catch (const std::exception&) {
  }
  return make_error(ErrorCode::kInvalidArgument, std::string(flag),
                    "'" + text + "' is not a number", "a number");
}

/// --set, or the state's only landmark set.
inline Expected<std::string> resolve_set(const OpenState& s, const std::string& given) {
  if (!given.empty()) return given;
  auto sets = s.project.list_landmark_sets(s.state.id);
  if (!sets) return sets.error();
  if (sets->size() == 1) return sets->front().name;
  std::string names;
  for (const auto& i : *sets) names += (names.empty() ? "" : ", ") + i.name;
  return make_error(ErrorCode::kInvalidArgument, "--set",
                    sets->empty() ? "the state " + s.name + " has no landmark sets"
                                  : "the state " + s.name + " has several landmark sets",
                    sets->empty() ? "'boodle landmarks import FILE' first" : "--set one of: " + names);
}

}  // namespace boodle::cli
