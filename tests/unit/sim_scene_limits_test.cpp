// Scene limits found by the scene fuzzer (tests/fuzz): each input used to crash, throw, run out
// of memory or do unbounded work; now it is an error naming the pointer and the expected value.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <string>

#include "boodle/sim/fields.hpp"
#include "boodle/sim/scene.hpp"
#include "boodle/sim/step.hpp"

namespace boodle::sim {
namespace {

Error scene_error(const std::string& text) {
  auto m = parse_scene(text, "s.json");
  EXPECT_FALSE(m.has_value());
  return m ? Error{} : m.error();
}

// A number literal beyond double threw json::out_of_range (not a parse_error) out of
// parse_scene, which terminated the program.
TEST(SimSceneLimits, NumberOverflowIsAFormatError) {
  const Error e = scene_error(R"({"boodle_scene": 1, "cell_types": [{"name": "a", "radius_um": 1e999}]})");
  EXPECT_EQ(e.code, ErrorCode::kFormat);
  EXPECT_NE(e.what.find("number overflow"), std::string::npos) << e.message();
}

// populate generated every cell before the max_cells check: [1e5, 1e5, 1e5] ran out of memory.
TEST(SimSceneLimits, PopulateIsBoundedBeforeGenerating) {
  Error e = scene_error(R"({"boodle_scene": 1, "max_cells": 10, "cell_types": [{"name": "a"}],
      "populate": [{"type": "a", "shape": "grid", "spacing_um": 1,
                    "counts": [100000, 100000, 100000]}]})");
  EXPECT_EQ(e.where, "s.json#/populate/0/counts");
  EXPECT_EQ(e.expected, "at most max_cells (10) cells in all");
  e = scene_error(R"({"boodle_scene": 1, "cell_types": [{"name": "a"}],
      "populate": [{"type": "a", "shape": "grid", "spacing_um": 1,
                    "counts": [3, 4611686018427387904, 4]}]})");  // the product overflows
  EXPECT_EQ(e.where, "s.json#/populate/0/counts");
  e = scene_error(R"({"boodle_scene": 1, "max_cells": 10, "cell_types": [{"name": "a"}],
      "cells": [{"type": "a", "position_um": [0, 0, 0]}],
      "populate": [{"type": "a", "shape": "sphere_surface", "radius_um": 10, "count": 10}]})");
  EXPECT_EQ(e.where, "s.json#/populate/0/count");
  auto ok = parse_scene(R"({"boodle_scene": 1, "max_cells": 10, "cell_types": [{"name": "a"}],
      "populate": [{"type": "a", "shape": "grid", "spacing_um": 20, "counts": [2, 5, 1]}]})",
                        "s.json");
  ASSERT_TRUE(ok.has_value()) << ok.error().message();
  EXPECT_EQ(ok->cells.size(), 10u);
}

// Coordinates beyond float became inf, the cells NaN, and the field stencil then indexed far
// outside the grid (a segfault in sample/deposit).
TEST(SimSceneLimits, VectorsMustBeFinite) {
  const Error e = scene_error(R"({"boodle_scene": 1, "cell_types": [{"name": "a"}],
      "cells": [{"type": "a", "position_um": [0, 1e300, 0]}]})");
  EXPECT_EQ(e.where, "s.json#/cells/0/position_um/1");
  EXPECT_EQ(e.expected, "a number in [-1e+09, 1e+09]");
}

// A cell that blows up to NaN (or inf) still samples and deposits inside the grid: the stencil
// clamps NaN to voxel 0 and +inf to the last voxel.
TEST(SimSceneLimits, FieldStencilClampsNonFinitePositions) {
  FieldSpec f;
  f.dims = {4, 4, 4};
  FieldState s;
  init_field(f, s);
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const float inf = std::numeric_limits<float>::infinity();
  deposit(f, s, {nan, nan, nan}, 1.0);
  EXPECT_DOUBLE_EQ(s.value[0], 1.0);
  deposit(f, s, {inf, inf, inf}, 2.0);
  EXPECT_DOUBLE_EQ(s.value.back(), 2.0);
  EXPECT_FLOAT_EQ(sample(f, s, {nan, -inf, nan}), 1.0f);
  (void)gradient(f, s, {nan, inf, 0});
  EXPECT_DOUBLE_EQ(field_total(s), 3.0);
}

// A huge D dt / h^2 asked for billions of diffusion substeps per step (or overflowed the int
// count); a grid of 1024^3 voxels asked for 16 GiB.
TEST(SimSceneLimits, FieldWorkIsBounded) {
  Error e = scene_error(R"({"boodle_scene": 1, "dt_s": 1, "cell_types": [{"name": "a"}],
      "fields": [{"name": "m", "spacing_um": 1, "diffusion_um2_per_s": 1e7}]})");
  EXPECT_EQ(e.where, "s.json#/fields/0/diffusion_um2_per_s");
  EXPECT_EQ(e.expected, "diffusion_um2_per_s * dt_s / spacing_um^2 <= 1500");
  e = scene_error(R"({"boodle_scene": 1, "cell_types": [{"name": "a"}],
      "fields": [{"name": "m", "dims": [1024, 1024, 1024], "diffusion_um2_per_s": 0}]})");
  EXPECT_EQ(e.where, "s.json#/fields/0/dims");
  FieldSpec f;
  f.spacing_um = 1e-3f;
  f.diffusion_um2_per_s = 1e9f;
  EXPECT_EQ(field_substeps(f, 10.0), 2147483647);  // saturates instead of overflowing
}

// max_cells x the largest shell must fit the 32-bit particle indices.
TEST(SimSceneLimits, ReservedParticlesFitTheIndices) {
  const Error e = scene_error(R"({"boodle_scene": 1, "max_cells": 10000000,
      "cell_types": [{"name": "a", "particles": 1024}]})");
  EXPECT_EQ(e.where, "s.json#/max_cells");
  EXPECT_EQ(e.expected, "max_cells * the largest cell type's particles <= 4294967295");
}

}  // namespace
}  // namespace boodle::sim
