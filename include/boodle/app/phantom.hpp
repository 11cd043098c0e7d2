#pragma once
/// The demo data as a workflow: a deterministic synthetic micro-CT series and its ground truth.

#include <filesystem>

#include "boodle/core/progress.hpp"
#include "boodle/phantom/phantom.hpp"

namespace boodle::app {

struct PhantomRequest {
  std::filesystem::path out;  ///< folder, created when missing
  phantom::PhantomOptions options;
};

/// Validates the options and writes the phantom; the manifest lists what was written.
[[nodiscard]] Expected<phantom::PhantomManifest> write_phantom(const PhantomRequest& request,
                                                               Progress* progress = nullptr);

}  // namespace boodle::app
