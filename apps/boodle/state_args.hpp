#pragma once
// Shared by the commands that work on one simulation state (landmarks, select, populate, cells):
// the state is addressed as in `boodle import`, with --project, --series and --index. Also the
// parsers of the flags' text forms (lists, points, lengths) and the printers every command uses.

#include <CLI/CLI.hpp>
#include <Eigen/Core>
#include <cstdio>
#include <iostream>
#include <nlohmann/json.hpp>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "boodle/app/state.hpp"
#include "boodle/core/error.hpp"
#include "boodle/core/units.hpp"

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

inline app::StateRef state_ref(const StateArgs& a) { return {a.project, a.series, a.index}; }

/// Prints a result's JSON (2-space indent) to stdout.
inline void print_json(const nlohmann::json& j) { std::cout << j.dump(2) << "\n"; }

/// Prints each warning as "boodle: warning: ..." to stderr.
inline void print_warnings(const std::vector<std::string>& warnings) {
  for (const auto& w : warnings) std::fprintf(stderr, "boodle: warning: %s\n", w.c_str());
}

/// "" → nullopt, else the length in µm; errors name the flag.
inline Expected<std::optional<double>> optional_length(const std::string& text,
                                                       std::string_view flag) {
  if (text.empty()) return std::optional<double>();
  auto v = parse_length_um(text, flag);
  if (!v) return v.error();
  return std::optional<double>(*v);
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

}  // namespace boodle::cli
