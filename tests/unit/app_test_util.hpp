#pragma once
// A small real project for the workflow-layer and server tests: a one-stage 48³ NRRD phantom,
// imported on demand with its landmarks.

#include <gtest/gtest.h>

#include "boodle/app/cells.hpp"
#include "boodle/app/landmarks.hpp"
#include "boodle/app/phantom.hpp"
#include "boodle/app/scans.hpp"
#include "boodle/app/selections.hpp"
#include "test_util.hpp"

namespace boodle::testing {

// A one-stage 48³ NRRD phantom (fast to import) and a project folder beside it.
struct Tiny {
  TempDir dir{"app"};
  std::filesystem::path project = dir / "project";
  phantom::PhantomManifest manifest;

  Tiny() {
    app::PhantomRequest request{dir / "phantom", {}};
    request.options.size = 48;
    request.options.stages = 1;
    request.options.format = volume::Format::kNrrd;
    auto m = app::write_phantom(request);
    EXPECT_TRUE(m) << m.error().message();
    manifest = *m;
  }
  [[nodiscard]] scans::ImportRequest import_request(int index = 0) const {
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
  [[nodiscard]] app::StateRef state(int index = 0) const { return {project, "ph", index}; }
  [[nodiscard]] std::filesystem::path landmarks_file() const {
    return manifest.root / manifest.stages[0].landmarks_path;
  }
  // A sphere about every landmark large enough to hold the whole tissue: selection "tissue".
  [[nodiscard]] app::SelectRequest tissue_sphere() const {
    app::SelectRequest r;
    r.state = state();
    r.name = "tissue";
    r.mode = app::SelectionMode::kSphere;
    r.radius_um = 400.0;
    return r;
  }
  // Populating "tissue" with one type of 20 µm cells.
  [[nodiscard]] app::PopulateRequest tissue_population() const {
    app::PopulateRequest r;
    r.state = state();
    r.selection = "tissue";
    r.radius_um = 20.0;
    return r;
  }
  // Imports stage 0 and its landmarks (set "anatomy").
  void import_with_landmarks() const {
    auto imported = app::import_scan(import_request());
    ASSERT_TRUE(imported) << imported.error().message();
    auto set = app::import_landmarks({state(), landmarks_file(), {}, "anatomy", false});
    ASSERT_TRUE(set) << set.error().message();
  }
};

}  // namespace boodle::testing
