#pragma once
// A small imported phantom shared by the viewer's tests (app_view_test.cpp,
// server_project_test.cpp): one 48³ NRRD stage written and imported once per test program.

#include <gtest/gtest.h>

#include <filesystem>

#include "boodle/app/phantom.hpp"
#include "boodle/app/scans.hpp"
#include "boodle/app/state.hpp"
#include "test_util.hpp"

namespace boodle::testing {

struct ImportedPhantom {
  TempDir dir{"view"};
  std::filesystem::path project = dir / "project";
  phantom::PhantomManifest manifest;

  /// The stage's file as an import reads it.
  [[nodiscard]] std::filesystem::path source() const {
    return manifest.root / manifest.stages[0].path;
  }
  /// Series "ph", 2 tissue classes, downsampled 1.2, one thread: fast and deterministic.
  [[nodiscard]] scans::ImportRequest import_request(int index = 0) const {
    scans::ImportRequest r;
    r.source = source();
    r.project = project;
    r.series = "ph";
    r.index = index;
    r.params.downsample = 1.2;
    r.params.segment.tissue_classes = 2;
    r.params.threads = 1;
    return r;
  }
  [[nodiscard]] app::StateRef state() const { return {project, "ph", 0}; }
};

/// Written and imported (state "ph #0") on first use, removed when the program ends.
inline const ImportedPhantom& imported_phantom() {
  static ImportedPhantom shared;
  static const bool ready = [] {
    app::PhantomRequest request{shared.dir / "phantom", {}};
    request.options.size = 48;
    request.options.stages = 1;
    request.options.format = volume::Format::kNrrd;
    auto m = app::write_phantom(request);
    EXPECT_TRUE(m) << m.error().message();
    if (!m) return false;
    shared.manifest = *m;
    auto imported = app::import_scan(shared.import_request());
    EXPECT_TRUE(imported) << imported.error().message();
    return static_cast<bool>(imported);
  }();
  EXPECT_TRUE(ready) << "the shared phantom could not be imported";
  return shared;
}

}  // namespace boodle::testing
