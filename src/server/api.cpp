#include "boodle/server/api.hpp"

#include <exception>

#include "routes.hpp"

namespace boodle::server {

struct Api::Impl {
  explicit Impl(ApiOptions options) : context(std::move(options)) {}
  ApiContext context;
  Router router;
};

Api::Api(ApiOptions options) : impl_(std::make_unique<Impl>(std::move(options))) {
  add_session_routes(impl_->router, impl_->context);
  add_landmark_routes(impl_->router, impl_->context);
  add_selection_routes(impl_->router, impl_->context);
  add_cell_routes(impl_->router, impl_->context);
  add_simulation_routes(impl_->router, impl_->context);
  add_run_routes(impl_->router, impl_->context);
  add_project_routes(impl_->router, impl_->context);
}

Api::~Api() = default;

Response Api::handle(const Request& request) {
  // A route that throws (a dependency's bug) answers 500 instead of taking the server down.
  try {
    return impl_->router.dispatch(request);
  } catch (const std::exception& e) {
    return error_response(make_error(ErrorCode::kInternal, request.path,
                                     std::string("internal error: ") + e.what(),
                                     "no exception; please report this with the request"));
  }
}

Hub& Api::hub() { return impl_->context.hub; }

}  // namespace boodle::server
