#include "boodle/server/http.hpp"

namespace boodle::server {

std::optional<std::string_view> Request::param(std::string_view key) const {
  for (const auto& [k, v] : query)
    if (k == key) return std::string_view(v);
  return std::nullopt;
}

Response json_response(const nlohmann::json& value, int status) {
  // Replace invalid UTF-8 rather than throw: names from files are checked where they are parsed,
  // this keeps a response from ever aborting a request.
  return Response{status, "application/json",
                  value.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace)};
}

int http_status(ErrorCode code) {
  switch (code) {
    case ErrorCode::kInvalidArgument:
    case ErrorCode::kFormat:
      return 400;
    case ErrorCode::kUnsupported:
      return 422;
    case ErrorCode::kNotFound:
      return 404;
    case ErrorCode::kConflict:
    case ErrorCode::kCancelled:
      return 409;
    case ErrorCode::kIo:
    case ErrorCode::kInternal:
      return 500;
  }
  return 500;
}

std::string_view error_code_name(ErrorCode code) {
  switch (code) {
    case ErrorCode::kInvalidArgument: return "invalid_argument";
    case ErrorCode::kNotFound: return "not_found";
    case ErrorCode::kIo: return "io";
    case ErrorCode::kFormat: return "format";
    case ErrorCode::kUnsupported: return "unsupported";
    case ErrorCode::kConflict: return "conflict";
    case ErrorCode::kInternal: return "internal";
    case ErrorCode::kCancelled: return "cancelled";
  }
  return "internal";
}

Response error_response(const Error& error) {
  nlohmann::json body = {{"error",
                          {{"code", error_code_name(error.code)},
                           {"where", error.where},
                           {"what", error.what},
                           {"expected", error.expected},
                           {"message", error.message()}}}};
  return json_response(body, http_status(error.code));
}

Expected<nlohmann::json> parse_body(const Request& request) {
  auto value = nlohmann::json::parse(request.body, nullptr, /*allow_exceptions=*/false);
  if (value.is_discarded())
    return make_error(ErrorCode::kInvalidArgument, "request body", "not valid JSON",
                      "a JSON object");
  if (!value.is_object())
    return make_error(ErrorCode::kInvalidArgument, "request body",
                      std::string("a JSON ") + value.type_name(), "a JSON object");
  return value;
}

}  // namespace boodle::server
