#include "boodle/core/version.hpp"
#include "routes.hpp"

namespace boodle::server {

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
      return error_response(make_error(ErrorCode::kNotFound, "job " + args.at("id"), "no such job"));
    return json_response(*status);
  });
  router.add("POST", "/api/v1/jobs/{id}/cancel", [&context](const Request&, const RouteArgs& args) {
    if (!context.jobs.cancel(args.at("id")))
      return error_response(make_error(ErrorCode::kNotFound, "job " + args.at("id"), "no such job"));
    return json_response(*context.jobs.status(args.at("id")), 202);
  });
}

}  // namespace boodle::server
