// Group A of the API: the project, its states (summary, voxel cloud, mesh, thumbnail), picking,
// the import dialogue's folder browser and import. Each route decodes, calls one boodle::app
// function and encodes (app/json.hpp, binary.hpp).
#include <algorithm>
#include <filesystem>
#include <functional>
#include <limits>
#include <vector>

#include "binary.hpp"
#include "boodle/app/json.hpp"
#include "boodle/app/scans.hpp"
#include "boodle/app/view.hpp"
#include "decode.hpp"
#include "routes.hpp"

namespace boodle::server {

namespace {

namespace fs = std::filesystem;
using nlohmann::json;

constexpr const char* kState = "/api/v1/states/{series}/{index}";

// The state's voxel cloud, at most ?max_points of them.
Response get_cloud(ApiContext& context, const StateRequest& on) {
  auto max_points = query_integer(on.request, "max_points", 1'000'000, 1,
                                  std::numeric_limits<std::uint32_t>::max());
  if (!max_points) return error_response(max_points.error());
  auto cloud = app::voxel_cloud(on.state, static_cast<std::size_t>(*max_points), &context.scans);
  if (!cloud) return error_response(cloud.error());
  return binary_response(encode_cloud(*cloud));
}

Response get_mesh(ApiContext& context, const StateRequest& on) {
  auto mesh = app::state_mesh(on.state, &context.scans);
  if (!mesh) return error_response(mesh.error());
  return binary_response(encode_mesh(mesh->mesh));
}

// A ?size-pixel thumbnail along ?axis.
Response get_thumbnail(ApiContext& context, const StateRequest& on) {
  auto size = query_integer(on.request, "size", 96, 8, 1024);
  if (!size) return error_response(size.error());
  auto axis = app::parse_view_axis(on.request.param("axis").value_or("z"), "query ?axis");
  if (!axis) return error_response(axis.error());
  auto image = app::thumbnail({on.state, static_cast<std::uint32_t>(*size), *axis}, &context.scans);
  if (!image) return error_response(image.error());
  return binary_response(encode_image(*image));
}

Expected<app::PickRequest> decode_pick(const ApiContext& context, const Request& request) {
  auto body = parse_body(request);
  if (!body) return body.error();
  const BodyFields f(*body);
  if (auto r = f.only({"state", "origin_um", "direction"}); !r) return r.error();
  auto state = f.required_state("state", context.options.project);
  if (!state) return state.error();
  std::optional<Eigen::Vector3d> origin, direction;
  if (auto r = first_error({f.require("origin_um", "the ray's origin [x, y, z] in LPS µm"),
                            f.read_vec3("origin_um", origin),
                            f.require("direction", "the ray's direction [x, y, z]"),
                            f.read_vec3("direction", direction)});
      !r)
    return r.error();
  if (direction->norm() == 0) return f.error("direction", "[0, 0, 0]", "a non-zero direction");
  return app::PickRequest{std::move(*state), *origin, *direction};
}

Response get_browse(const ApiContext& context, const Request& request) {
  const fs::path path(std::string(request.param("path").value_or("")));
  return answer(app::browse_folder({path, allowed_roots(context.options)}));
}

// The dialogue's segmentation settings (the CLI's --filter, --classes, --thresholds,
// --min-component); what is left out keeps the CLI's default.
Expected<void> decode_segmentation(const BodyFields& f, preprocess::PipelineParams& p) {
  std::string filter;
  std::optional<std::int64_t> classes, min_component;
  if (auto r = first_error({f.read_string("filter", filter),
                            f.read_integer("tissue_classes", 1, 4, classes),
                            f.read_number_list("thresholds", p.segment.thresholds),
                            f.read_integer("min_component_voxels", 0,
                                           std::numeric_limits<std::int32_t>::max(),
                                           min_component)});
      !r)
    return r.error();
  if (!filter.empty()) {
    auto kind = app::parse_noise_filter(filter);
    if (!kind) return f.error("filter", "'" + filter + "'", "median, curvature-flow or none");
    p.filter.kind = *kind;
  }
  if (classes) p.segment.tissue_classes = static_cast<int>(*classes);
  if (!p.segment.thresholds.empty()) {
    if (!std::is_sorted(p.segment.thresholds.begin(), p.segment.thresholds.end(),
                        std::less_equal<>()))
      return f.error("thresholds", "not strictly ascending", "ascending grey values: [900, 1900]");
    p.segment.method = preprocess::SegmentMethod::kThresholds;
  }
  if (min_component) p.components.min_voxels = *min_component;
  return ok();
}

// Every field of the import dialogue; pipeline settings it does not show keep the CLI's
// defaults.
Expected<scans::ImportRequest> decode_import(const ApiContext& context, const Request& request) {
  auto body = parse_body(request);
  if (!body) return body.error();
  const BodyFields f(*body);
  if (auto r = f.only({"path", "series", "index", "time_h", "label", "downsample", "replace",
                       "filter", "tissue_classes", "thresholds", "min_component_voxels"});
      !r)
    return r.error();
  auto path = f.required_string("path", "the scan's file or folder");
  if (!path) return path.error();
  auto source = app::resolve_within_roots(*path, allowed_roots(context.options), f.where("path"));
  if (!source) return source.error();
  scans::ImportRequest out;
  out.source = *source;
  out.project = context.options.project;
  out.params.threads = context.options.threads;
  auto series = f.required_string("series", "the series' name");
  if (!series) return series.error();
  out.series = *series;
  std::optional<std::int64_t> index;
  std::optional<double> downsample;
  if (auto r = first_error(
          {f.require("index", "the state's index in its series: 0, 1, ..."),
           f.read_integer("index", 0, std::numeric_limits<int>::max(), index),
           f.read_number("time_h", -1e9, 1e9, out.time_h), f.read_string("label", out.label),
           f.read_number("downsample", 1.2, 2.2, downsample), f.read_bool("replace", out.replace)});
      !r)
    return r.error();
  out.index = static_cast<int>(*index);
  out.params.downsample = downsample.value_or(out.params.downsample);
  if (auto r = decode_segmentation(f, out.params); !r) return r.error();
  return out;
}

Response post_import(ApiContext& context, const Request& request) {
  auto import = decode_import(context, request);
  if (!import) return error_response(import.error());
  const std::string job = context.jobs.start(
      "import", [&context, import = std::move(*import)](Progress& progress) -> Expected<json> {
        auto result = app::import_scan(import, &progress);
        // The state may point at another scan now; its cached one would only take memory.
        context.scans.invalidate({import.project, import.series, import.index});
        if (!result) return result.error();
        return app::to_json(*result);
      });
  return json_response({{"job", job}}, 202);
}

}  // namespace

std::vector<fs::path> allowed_roots(const ApiOptions& options) {
  if (!options.allowed_roots.empty()) return options.allowed_roots;
  return {fs::absolute(options.project).lexically_normal().parent_path()};
}

Expected<fs::path> file_within_roots(const BodyFields& body, std::string_view key,
                                     const std::string& file, const ApiOptions& options) {
  return app::resolve_within_roots(file, allowed_roots(options), body.where(key));
}

void add_project_routes(Router& router, ApiContext& context) {
  router.add("GET", "/api/v1/project", [&context](const Request&, const RouteArgs&) {
    return answer(app::project_overview(context.options.project));
  });
  const auto& project = context.options.project;
  router.add("GET", kState, state_route(project, Body::kNone, [&context](const StateRequest& on) {
               return answer(app::state_summary(on.state, &context.scans));
             }));
  // The views of a state share the session's scan cache (ApiContext::scans).
  const auto with_context = [&context](Response (*view)(ApiContext&, const StateRequest&)) {
    return [&context, view](const StateRequest& on) { return view(context, on); };
  };
  router.add("GET", std::string(kState) + "/cloud",
             state_route(project, Body::kNone, with_context(get_cloud)));
  router.add("GET", std::string(kState) + "/mesh",
             state_route(project, Body::kNone, with_context(get_mesh)));
  router.add("GET", std::string(kState) + "/thumbnail",
             state_route(project, Body::kNone, with_context(get_thumbnail)));
  router.add("POST", "/api/v1/pick", [&context](const Request& r, const RouteArgs&) {
    return answer_decoded(decode_pick(context, r), [&context](const app::PickRequest& pick) {
      return app::pick_voxel(pick, &context.scans);
    });
  });
  router.add("GET", "/api/v1/browse",
             [&context](const Request& r, const RouteArgs&) { return get_browse(context, r); });
  router.add("POST", "/api/v1/import",
             [&context](const Request& r, const RouteArgs&) { return post_import(context, r); });
}

}  // namespace boodle::server
