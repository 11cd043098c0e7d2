#include "boodle/app/phantom.hpp"

namespace boodle::app {

Expected<phantom::PhantomManifest> write_phantom(const PhantomRequest& request,
                                                 Progress* progress) {
  if (auto valid = phantom::validate(request.options); !valid) return valid.error();
  return phantom::write_phantom(request.out, request.options, progress);
}

}  // namespace boodle::app
