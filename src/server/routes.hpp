#pragma once
/// What every group of routes shares: the session's options, hub and jobs. Each routes_*.cpp adds
/// its routes to the Router with one add_*_routes function, called by api.cpp.

#include "boodle/server/api.hpp"
#include "boodle/server/hub.hpp"
#include "jobs.hpp"
#include "router.hpp"

namespace boodle::server {

struct ApiContext {
  explicit ApiContext(ApiOptions o) : options(std::move(o)), jobs(hub) {}
  ApiOptions options;
  Hub hub;
  Jobs jobs;  ///< after hub: destroyed (joined) before it
};

/// GET /api/v1/version; GET /api/v1/jobs, /api/v1/jobs/{id}; POST /api/v1/jobs/{id}/cancel.
void add_session_routes(Router& router, ApiContext& context);
/// GET /api/v1/project, STATE, STATE/cloud, STATE/mesh, STATE/thumbnail, /api/v1/browse;
/// POST /api/v1/pick, /api/v1/import (routes_project.cpp).
void add_project_routes(Router& router, ApiContext& context);

}  // namespace boodle::server
