#pragma once
/// The demo project as a workflow: phantom → import → landmarks → selections → stage 0 cells.

#include "boodle/core/progress.hpp"
#include "boodle/demo/demo.hpp"

namespace boodle::app {

/// Writes the phantom to out/phantom (reused when phantom.json matches the options), imports
/// every stage into out/project (series "phantom", cached on reruns), imports each stage's
/// landmarks as set "anatomy", stores the selections and populates stage 0. Reruns replace the
/// landmark sets, selections and automatic cells with identical ones. `progress` reports each
/// step and can stop the build between steps (kCancelled).
[[nodiscard]] Expected<demo::DemoResult> build_demo_project(const demo::DemoOptions& options,
                                                            Progress* progress = nullptr);

}  // namespace boodle::app
