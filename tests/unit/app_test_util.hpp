#pragma once
// A small real project for the workflow-layer and server tests: the tiny phantom (tiny_phantom.hpp)
// in a folder of its own, imported on demand with its landmarks.

#include <gtest/gtest.h>

#include "boodle/app/cells.hpp"
#include "boodle/app/landmarks.hpp"
#include "boodle/app/phantom.hpp"
#include "boodle/app/scans.hpp"
#include "boodle/app/selections.hpp"
#include "test_util.hpp"
#include "tiny_phantom.hpp"

namespace boodle::testing {

// A one-stage 48³ NRRD phantom (fast to import) and a project folder beside it.
struct Tiny {
  TempDir dir{"app"};
  std::filesystem::path project = dir / "project";
  phantom::PhantomManifest manifest;

  Tiny() {
    auto m = write_tiny_phantom(dir / "phantom");
    EXPECT_TRUE(m) << m.error().message();
    manifest = *m;
  }
  [[nodiscard]] scans::ImportRequest import_request(int index = 0) const {
    return tiny_import_request(manifest, project, index);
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
