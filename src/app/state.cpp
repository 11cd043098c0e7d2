#include "boodle/app/state.hpp"

namespace boodle::app {

Expected<OpenState> open_state(const StateRef& ref) {
  if (ref.project.empty())
    return make_error(ErrorCode::kInvalidArgument, "--project", "missing", "a project folder");
  if (ref.index < 0)
    return make_error(ErrorCode::kInvalidArgument, "--index", "missing or negative",
                      "the state's order in its series: 0, 1, ...");
  auto project = store::Project::open(ref.project, store::OpenMode::kOpenExisting);
  if (!project) return project.error();
  auto state = project->find_state(ref.series, ref.index);
  if (!state) return state.error();
  if (!*state)
    return make_error(ErrorCode::kNotFound, ref.project.string(), "no state " + ref.name(),
                      "a state made by 'boodle import' (see boodle info)");
  return OpenState{std::move(*project), std::move(**state), ref.name()};
}

Expected<std::string> resolve_set(const OpenState& s, const std::string& given) {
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

Expected<store::Catalogue> project_info(const std::filesystem::path& project) {
  auto opened = store::Project::open(project, store::OpenMode::kOpenExisting);
  if (!opened) return opened.error();
  return opened->list();
}

}  // namespace boodle::app
