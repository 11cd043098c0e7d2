#pragma once
/// The workflow layer: the operations a user performs, for every front end (the CLI, the server,
/// the tests). Each takes a request struct and returns Expected<result struct>; none prints.
/// This header: addressing a simulation state, opening it, and the project's catalogue.

#include <filesystem>
#include <string>
#include <utility>

#include "boodle/core/error.hpp"
#include "boodle/store/project.hpp"

namespace boodle::app {

/// A simulation state as the user names it: project folder, series and index (as in import).
struct StateRef {
  std::filesystem::path project;
  std::string series = "default";
  int index = -1;

  /// "series #index", as messages name the state.
  [[nodiscard]] std::string name() const { return series + " #" + std::to_string(index); }
};

/// An open project and one of its states. Owns the project handle.
struct OpenState {
  store::Project project;
  store::StateRecord state;
  std::string name;  ///< "series #index"
};

/// Opens an existing project and finds the state; errors name --project / --index.
[[nodiscard]] Expected<OpenState> open_state(const StateRef& ref);

/// Opens the state, runs `read(open_state)` (returning Expected<T>) and wraps its value with the
/// state's name as `Result{name, value}`: the shape of every listing of a state.
template <class Result, class Read>
[[nodiscard]] Expected<Result> on_state(const StateRef& ref, Read&& read) {
  auto s = open_state(ref);
  if (!s) return s.error();
  auto value = read(*s);
  if (!value) return value.error();
  return Result{s->name, std::move(*value)};
}

/// `given`, or the state's only landmark set when `given` is empty (an error names the choices).
[[nodiscard]] Expected<std::string> resolve_set(const OpenState& state, const std::string& given);

/// The catalogue of an existing project: its series, states and their blobs (`boodle info`).
[[nodiscard]] Expected<store::Catalogue> project_info(const std::filesystem::path& project);

}  // namespace boodle::app
