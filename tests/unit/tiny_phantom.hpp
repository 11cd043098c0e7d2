#pragma once
// The tests' small phantom: one 48³ NRRD stage (fast to import), how the tests import it, and
// one such stage imported once per test program for the tests that only read it (the viewer's).

#include <gtest/gtest.h>

#include <filesystem>

#include "boodle/app/phantom.hpp"
#include "boodle/app/scans.hpp"
#include "boodle/app/state.hpp"
#include "test_util.hpp"

namespace boodle::testing {

/// Writes the one-stage 48³ NRRD phantom into `out`.
inline Expected<phantom::PhantomManifest> write_tiny_phantom(const std::filesystem::path& out) {
  app::PhantomRequest request{out, {}};
  request.options.size = 48;
  request.options.stages = 1;
  request.options.format = volume::Format::kNrrd;
  return app::write_phantom(request);
}

/// Its stage 0 into `project` as series "ph": 2 tissue classes, downsampled 1.2, one thread.
inline scans::ImportRequest tiny_import_request(const phantom::PhantomManifest& manifest,
                                                const std::filesystem::path& project,
                                                int index = 0) {
  scans::ImportRequest r;
  r.source = manifest.root / manifest.stages[0].path;
  r.project = project;
  r.series = "ph";
  r.index = index;
  r.params.downsample = 1.2;
  r.params.segment.tissue_classes = 2;
  r.params.threads = 1;
  return r;
}

/// The tiny phantom imported as state "ph #0" of `project`.
struct ImportedPhantom {
  TempDir dir{"view"};
  std::filesystem::path project = dir / "project";
  phantom::PhantomManifest manifest;

  [[nodiscard]] std::filesystem::path source() const {
    return manifest.root / manifest.stages[0].path;
  }
  [[nodiscard]] app::StateRef state() const { return {project, "ph", 0}; }
};

/// Written and imported on first use, removed when the program ends.
inline const ImportedPhantom& imported_phantom() {
  static ImportedPhantom shared;
  static const bool ready = [] {
    auto m = write_tiny_phantom(shared.dir / "phantom");
    EXPECT_TRUE(m) << m.error().message();
    if (!m) return false;
    shared.manifest = *m;
    auto imported = app::import_scan(tiny_import_request(shared.manifest, shared.project));
    EXPECT_TRUE(imported) << imported.error().message();
    return static_cast<bool>(imported);
  }();
  EXPECT_TRUE(ready) << "the shared phantom could not be imported";
  return shared;
}

}  // namespace boodle::testing
