#pragma once
/// What every group of routes shares: the session's options, scan cache, hub and jobs. Each
/// routes_*.cpp adds its routes to the Router with one add_*_routes function, called by api.cpp.

#include <filesystem>
#include <vector>

#include "boodle/app/scan_cache.hpp"
#include "boodle/server/api.hpp"
#include "boodle/server/hub.hpp"
#include "decode.hpp"
#include "jobs.hpp"
#include "router.hpp"

namespace boodle::server {

struct ApiContext {
  explicit ApiContext(ApiOptions o) : options(std::move(o)), jobs(hub) {}
  ApiOptions options;
  app::ScanCache scans;  ///< the processed scans the views of states read, loaded once each
  Hub hub;
  Jobs jobs;  ///< after hub: destroyed (joined) before it
};

/// A decoded (request, preview?) pair of a route that previews or stores (selections,
/// populate): `preview(request)` or `store(request)`, the request reading the session's scan
/// cache; or the decoding's error.
template <class Request, class Preview, class Store>
[[nodiscard]] Response answer_preview_or_store(Expected<std::pair<Request, bool>> decoded,
                                               ApiContext& context, Preview preview, Store store) {
  if (!decoded) return error_response(decoded.error());
  auto& [request, is_preview] = *decoded;
  request.cache = &context.scans;
  return is_preview ? answer(preview(request)) : answer(store(request));
}

/// The folders a request may read files from (the import dialogue, its folder browser, landmark
/// files): ApiOptions::allowed_roots, or the project's parent folder when none are given.
[[nodiscard]] std::vector<std::filesystem::path> allowed_roots(const ApiOptions& options);

/// `file`, the value of the body's field `key`, made canonical when it lies inside
/// allowed_roots(options); else kInvalidArgument at the field's JSON pointer naming the path and
/// the roots (app::resolve_within_roots). Every path a request names is checked so: a session's
/// token must not read any file of the machine (a scene, an experiment, a landmark file, a scan).
[[nodiscard]] Expected<std::filesystem::path> file_within_roots(const BodyFields& body,
                                                                std::string_view key,
                                                                const std::string& file,
                                                                const ApiOptions& options);

/// GET /api/v1/version; GET /api/v1/jobs, /api/v1/jobs/{id}; POST /api/v1/jobs/{id}/cancel;
/// GET/PUT /api/v1/session; POST /api/v1/save.
void add_session_routes(Router& router, ApiContext& context);
/// STATE/landmarks: the sets; get, import, edit, undo and redo one (routes_landmarks.cpp).
void add_landmark_routes(Router& router, ApiContext& context);
/// STATE/selections: list, get, create or preview, delete (routes_selections.cpp).
void add_selection_routes(Router& router, ApiContext& context);
/// STATE/cells, STATE/cell-types, STATE/populate: list, place, remove, populate or preview
/// (routes_cells.cpp).
void add_cell_routes(Router& router, ApiContext& context);
/// /api/v1/simulation and its controls (routes_simulation.cpp).
void add_simulation_routes(Router& router, ApiContext& context);
/// /api/v1/runs: GA runs, ratings, the best phenotype (routes_runs.cpp).
void add_run_routes(Router& router, ApiContext& context);
/// GET /api/v1/project, STATE, STATE/cloud, STATE/mesh, STATE/thumbnail, /api/v1/browse;
/// POST /api/v1/pick, /api/v1/import (routes_project.cpp).
void add_project_routes(Router& router, ApiContext& context);

}  // namespace boodle::server
