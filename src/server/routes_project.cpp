// Group A of the API: the project, its states (summary, voxel cloud, mesh, thumbnail), picking,
// the import dialogue's folder browser and import. Each route decodes, calls one boodle::app
// function and encodes (app/json.hpp, binary.hpp).
#include <filesystem>
#include <limits>
#include <vector>

#include "binary.hpp"
#include "boodle/app/json.hpp"
#include "boodle/app/scans.hpp"
#include "boodle/app/view.hpp"
#include "fields.hpp"
#include "routes.hpp"

namespace boodle::server {

namespace {

namespace fs = std::filesystem;
using nlohmann::json;

constexpr const char* kState = "/api/v1/states/{series}/{index}";

/// ApiOptions::allowed_roots, or the project's parent folder when none are given.
std::vector<fs::path> allowed_roots(const ApiOptions& options) {
  if (!options.allowed_roots.empty()) return options.allowed_roots;
  return {fs::absolute(options.project).lexically_normal().parent_path()};
}

template <class T>
Response answer(const Expected<T>& result, int status = 200) {
  return json_or_error(
      result, [](const T& value) { return app::to_json(value); }, status);
}

Response get_state(const ApiContext& context, const RouteArgs& args) {
  auto state = state_from_path(args, context.options.project);
  if (!state) return error_response(state.error());
  return answer(app::state_summary(*state));
}

Response get_cloud(const ApiContext& context, const Request& request, const RouteArgs& args) {
  auto state = state_from_path(args, context.options.project);
  if (!state) return error_response(state.error());
  auto max_points =
      query_integer(request, "max_points", 1'000'000, 1, std::numeric_limits<std::uint32_t>::max());
  if (!max_points) return error_response(max_points.error());
  auto cloud = app::voxel_cloud(*state, static_cast<std::size_t>(*max_points));
  if (!cloud) return error_response(cloud.error());
  return binary_response(encode_cloud(*cloud));
}

Response get_mesh(const ApiContext& context, const RouteArgs& args) {
  auto state = state_from_path(args, context.options.project);
  if (!state) return error_response(state.error());
  auto mesh = app::state_mesh(*state);
  if (!mesh) return error_response(mesh.error());
  return binary_response(encode_mesh(mesh->mesh));
}

Response get_thumbnail(const ApiContext& context, const Request& request, const RouteArgs& args) {
  auto state = state_from_path(args, context.options.project);
  if (!state) return error_response(state.error());
  auto size = query_integer(request, "size", 96, 8, 1024);
  if (!size) return error_response(size.error());
  auto axis = app::parse_view_axis(request.param("axis").value_or("z"), "query ?axis");
  if (!axis) return error_response(axis.error());
  auto image = app::thumbnail({*state, static_cast<std::uint32_t>(*size), *axis});
  if (!image) return error_response(image.error());
  return binary_response(encode_image(*image));
}

Expected<app::PickRequest> decode_pick(const ApiContext& context, const Request& request) {
  auto body = parse_body(request);
  if (!body) return body.error();
  const BodyFields fields(*body);
  if (auto r = fields.only({"state", "origin_um", "direction"}); !r) return r.error();
  auto state = fields.state("state", context.options.project);
  if (!state) return state.error();
  auto origin = fields.vec3("origin_um");
  if (!origin) return origin.error();
  auto direction = fields.vec3("direction");
  if (!direction) return direction.error();
  if (direction->norm() == 0)
    return make_error(ErrorCode::kInvalidArgument, fields.where("direction"), "[0, 0, 0]",
                      "a non-zero direction");
  return app::PickRequest{std::move(*state), *origin, *direction};
}

Response post_pick(const ApiContext& context, const Request& request) {
  auto pick = decode_pick(context, request);
  if (!pick) return error_response(pick.error());
  return answer(app::pick_voxel(*pick));
}

Response get_browse(const ApiContext& context, const Request& request) {
  const fs::path path(std::string(request.param("path").value_or("")));
  return answer(app::browse_folder({path, allowed_roots(context.options)}));
}

// Every field of the import dialogue; pipeline settings beyond the downsampling rate keep the
// CLI's defaults.
Expected<scans::ImportRequest> decode_import(const ApiContext& context, const Request& request) {
  auto body = parse_body(request);
  if (!body) return body.error();
  const BodyFields f(*body);
  if (auto r = f.only({"path", "series", "index", "time_h", "label", "downsample", "replace"}); !r)
    return r.error();
  scans::ImportRequest out;
  auto path = f.string("path");
  if (!path) return path.error();
  auto source = app::resolve_within_roots(*path, allowed_roots(context.options), f.where("path"));
  if (!source) return source.error();
  auto series = f.string("series");
  if (!series) return series.error();
  auto index = f.integer("index", 0, std::numeric_limits<int>::max());
  if (!index) return index.error();
  auto time_h = f.optional_number("time_h", -1e9, 1e9);
  if (!time_h) return time_h.error();
  auto label = f.optional_string("label");
  if (!label) return label.error();
  auto downsample = f.optional_number("downsample", 1.2, 2.2);
  if (!downsample) return downsample.error();
  auto replace = f.optional_bool("replace");
  if (!replace) return replace.error();
  out.source = *source;
  out.project = context.options.project;
  out.series = *series;
  out.index = static_cast<int>(*index);
  out.time_h = *time_h;
  out.label = label->value_or("");
  out.replace = replace->value_or(false);
  out.params.downsample = downsample->value_or(out.params.downsample);
  out.params.threads = context.options.threads;
  return out;
}

Response post_import(ApiContext& context, const Request& request) {
  auto import = decode_import(context, request);
  if (!import) return error_response(import.error());
  const std::string job = context.jobs.start(
      "import", [import = std::move(*import)](Progress& progress) -> Expected<json> {
        auto result = app::import_scan(import, &progress);
        if (!result) return result.error();
        return app::to_json(*result);
      });
  return json_response({{"job", job}}, 202);
}

}  // namespace

void add_project_routes(Router& router, ApiContext& context) {
  router.add("GET", "/api/v1/project", [&context](const Request&, const RouteArgs&) {
    return answer(app::project_overview(context.options.project));
  });
  router.add("GET", kState, [&context](const Request&, const RouteArgs& args) {
    return get_state(context, args);
  });
  router.add(
      "GET", std::string(kState) + "/cloud",
      [&context](const Request& r, const RouteArgs& args) { return get_cloud(context, r, args); });
  router.add("GET", std::string(kState) + "/mesh",
             [&context](const Request&, const RouteArgs& args) { return get_mesh(context, args); });
  router.add("GET", std::string(kState) + "/thumbnail",
             [&context](const Request& r, const RouteArgs& args) {
               return get_thumbnail(context, r, args);
             });
  router.add("POST", "/api/v1/pick",
             [&context](const Request& r, const RouteArgs&) { return post_pick(context, r); });
  router.add("GET", "/api/v1/browse",
             [&context](const Request& r, const RouteArgs&) { return get_browse(context, r); });
  router.add("POST", "/api/v1/import",
             [&context](const Request& r, const RouteArgs&) { return post_import(context, r); });
}

}  // namespace boodle::server
