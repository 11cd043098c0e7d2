#include "boodle/app/json.hpp"
#include "boodle/app/session.hpp"
#include "boodle/core/version.hpp"
#include "decode.hpp"
#include "routes.hpp"

namespace boodle::server {

namespace {

/// POST /api/v1/save's body: none, or {"session"?: object}.
Expected<std::optional<nlohmann::json>> decode_save(const Request& request) {
  auto body = body_or_empty(request);
  if (!body) return body.error();
  const BodyFields fields(*body);
  std::optional<BodyFields> session;
  if (auto r =
          first_error({fields.only({"session"}),
                       fields.read_object("session", "the UI's session, a JSON object", session)});
      !r)
    return r.error();
  if (!session) return std::optional<nlohmann::json>{};
  return std::optional<nlohmann::json>(session->object());
}

/// GET/PUT /api/v1/session and POST /api/v1/save: the UI's saved session (app/session.hpp).
void add_ui_session_routes(Router& router, ApiContext& context) {
  router.add("GET", "/api/v1/session", [&context](const Request&, const RouteArgs&) {
    auto session = app::read_ui_session(context.options.project);
    return session ? json_response(*session) : error_response(session.error());
  });
  router.add("PUT", "/api/v1/session", [&context](const Request& request, const RouteArgs&) {
    auto body = parse_body(request);
    if (!body) return error_response(body.error());
    auto saved = app::save_session(context.options.project, *body);
    return saved ? json_response(app::to_json(*saved)) : error_response(saved.error());
  });
  router.add("POST", "/api/v1/save", [&context](const Request& request, const RouteArgs&) {
    auto session = decode_save(request);
    if (!session) return error_response(session.error());
    auto saved = app::save_session(context.options.project, *session);
    return saved ? json_response(app::to_json(*saved)) : error_response(saved.error());
  });
}

}  // namespace

void add_session_routes(Router& router, ApiContext& context) {
  router.add("GET", "/api/v1/version", [](const Request&, const RouteArgs&) {
    return json_response({{"version", std::string(code_version())}, {"api", 1}});
  });
  router.add("GET", "/api/v1/jobs", [&context](const Request&, const RouteArgs&) {
    return json_response(context.jobs.list());
  });
  router.add("GET", "/api/v1/jobs/{id}", [&context](const Request&, const RouteArgs& args) {
    auto status = context.jobs.status(args.at("id"));
    if (!status)
      return error_response(
          make_error(ErrorCode::kNotFound, "job " + args.at("id"), "no such job"));
    return json_response(*status);
  });
  router.add("POST", "/api/v1/jobs/{id}/cancel", [&context](const Request&, const RouteArgs& args) {
    if (!context.jobs.cancel(args.at("id")))
      return error_response(
          make_error(ErrorCode::kNotFound, "job " + args.at("id"), "no such job"));
    return json_response(*context.jobs.status(args.at("id")), 202);
  });
  add_ui_session_routes(router, context);
}

}  // namespace boodle::server
