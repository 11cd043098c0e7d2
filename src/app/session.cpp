#include "boodle/app/session.hpp"

#include <system_error>

#include "boodle/core/fs.hpp"
#include "boodle/store/project.hpp"

namespace boodle::app {

Expected<nlohmann::json> read_ui_session(const std::filesystem::path& project) {
  const auto path = project / kUiSessionFile;
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) return nlohmann::json::object();
  auto text = read_file(path);
  if (!text) return text.error();
  auto value = nlohmann::json::parse(*text, nullptr, /*allow_exceptions=*/false);
  if (value.is_discarded() || !value.is_object())
    return make_error(ErrorCode::kFormat, path.string(), "not a JSON object",
                      "the UI's session object (PUT /api/v1/session)");
  return value;
}

Expected<void> write_ui_session(const std::filesystem::path& project,
                                const nlohmann::json& session) {
  if (!session.is_object())
    return make_error(ErrorCode::kInvalidArgument, "session",
                      std::string("a JSON ") + session.type_name(), "a JSON object");
  std::error_code ec;
  std::filesystem::create_directories(project, ec);
  if (ec)
    return make_error(ErrorCode::kIo, project.string(),
                      "cannot create the project folder: " + ec.message());
  return write_file_atomic(project / kUiSessionFile,
                           session.dump(2, ' ', false, nlohmann::json::error_handler_t::replace));
}

Expected<SaveResult> save_session(const std::filesystem::path& project,
                                  const std::optional<nlohmann::json>& session) {
  if (session)
    if (auto ok = write_ui_session(project, *session); !ok) return ok.error();
  SaveResult result;
  result.project = project;
  std::error_code ec;
  if (std::filesystem::exists(project / kUiSessionFile, ec))
    result.session_file = project / kUiSessionFile;
  if (!std::filesystem::exists(project / store::kCatalogueFileName, ec))
    return result;  // nothing imported
  auto opened = store::Project::open(project, store::OpenMode::kOpenExisting);
  if (!opened) return opened.error();
  auto catalogue = opened->list();
  if (!catalogue) return catalogue.error();
  result.series = catalogue->series.size();
  for (const auto& s : catalogue->series) result.states += s.states.size();
  auto runs = opened->list_runs();
  if (!runs) return runs.error();
  result.runs = runs->size();
  return result;
}

}  // namespace boodle::app
