// Cell order: the periodic spatial sort (Model::sort_every_steps) moves cells in memory, and
// must change nothing else: handles, particles, attributes and bonds follow their cells.
#include <gtest/gtest.h>

#include <algorithm>
#include <nlohmann/json.hpp>
#include <utility>
#include <vector>

#include "boodle/sim/scene.hpp"
#include "boodle/sim/step.hpp"
#include "sim_test_util.hpp"

namespace boodle::sim {
namespace {

using nlohmann::json;

// 4096 bonded pairs of centre-based cells (8192 particles, the sort's threshold) on a grid
// 40 um apart, listed in reverse spatial order so that the first sort reorders them all. Each
// pair is independent of the others (no contacts or bonds between pairs), so the physics of a
// cell does not depend on where its pair sits in memory; migration adds per-cell attributes
// and random draws (keyed by handle slot).
Model pairs_scene(std::uint32_t sort_every) {
  json j = json::parse(R"({
    "boodle_scene": 1, "damping_per_s": 5, "substeps": 2, "max_cells": 8200,
    "cell_types": [{"name": "a", "particles": 1, "radius_um": 2, "max_clusters": 1,
                    "cohesion_distance": 60, "cohesion_threshold": 43,
                    "behaviours": [{"name": "migration", "speed_um_per_s": 0.5}]}]
  })");
  j["sort_every_steps"] = sort_every;
  json cells = json::array();
  for (int k = 15; k >= 0; --k)
    for (int jy = 15; jy >= 0; --jy)
      for (int i = 15; i >= 0; --i)
        for (const double dx : {3.0, -3.0}) {
          const double v = 0.1 * ((i * 7 + jy * 3 + k) % 5) - 0.2;
          cells.push_back({{"type", "a"},
                           {"position_um", {40.0 * i + dx, 40.0 * jy, 40.0 * k}},
                           {"velocity_um_per_s", {v, -v, 0.5 * v}}});
        }
  j["cells"] = cells;
  return test_util::compile(j);
}

World run(const Model& model, int threads, int steps) {
  World world = make_world(model, 3);
  ParallelFor pool(threads);
  StepContext ctx{&pool};
  for (int s = 0; s < steps; ++s) step(model, world, ctx);
  return world;
}

std::vector<std::pair<std::uint32_t, std::uint32_t>> bond_slots(const World& w) {
  std::vector<std::pair<std::uint32_t, std::uint32_t>> out;
  for (std::size_t k = 0; k < w.bonds.size(); ++k) {
    std::uint32_t a = w.cells.slot[w.bonds.cell_a[k]], b = w.cells.slot[w.bonds.cell_b[k]];
    if (a > b) std::swap(a, b);
    out.emplace_back(a, b);
  }
  std::sort(out.begin(), out.end());
  return out;
}

TEST(SimOrder, SpatialSortOnlyRelabelsCells) {
  const Model unsorted = pairs_scene(0), sorted = pairs_scene(1);
  ASSERT_GE(unsorted.cells.size(), kSortMinParticles);
  const int steps = 20;
  const World a = run(unsorted, 2, steps);
  const World b = run(sorted, 2, steps);
  ASSERT_EQ(a.cells.size(), b.cells.size());
  ASSERT_EQ(a.bonds.size(), unsorted.cells.size() / 2);  // every pair bonded
  const std::size_t stride = sorted.attribute_stride;
  ASSERT_GT(stride, 0u);
  std::size_t moved = 0;
  for (std::uint32_t slot = 0; slot < a.slot_dense.size(); ++slot) {
    const std::uint32_t ia = a.slot_dense[slot], ib = b.slot_dense[slot];
    ASSERT_NE(ib, kNoIndex);
    moved += ia != ib;
    ASSERT_EQ(b.cells.slot[ib], slot);
    ASSERT_EQ(b.particles.cell[b.cells.begin[ib]], ib);
    // Bit-identical state, cell by cell.
    ASSERT_EQ(a.cells.cx[ia], b.cells.cx[ib]) << "slot " << slot;
    ASSERT_EQ(a.cells.cy[ia], b.cells.cy[ib]);
    ASSERT_EQ(a.cells.cz[ia], b.cells.cz[ib]);
    ASSERT_EQ(a.cells.tensile_stress[ia], b.cells.tensile_stress[ib]);
    ASSERT_EQ(a.cells.bond_count[ia], b.cells.bond_count[ib]);
    const std::uint32_t pa = a.cells.begin[ia], pb = b.cells.begin[ib];
    ASSERT_EQ(a.particles.vx[pa], b.particles.vx[pb]);
    ASSERT_EQ(a.particles.pz[pa], b.particles.pz[pb]);
    ASSERT_EQ(a.scratch.active_prev[pa], b.scratch.active_prev[pb]);
    for (std::size_t k = 0; k < stride; ++k)
      ASSERT_EQ(a.cells.attributes[ia * stride + k], b.cells.attributes[ib * stride + k]);
  }
  EXPECT_GT(moved, a.cells.size() / 2);  // the sort did reorder the cells
  EXPECT_EQ(bond_slots(a), bond_slots(b));
  for (std::size_t k = 0; k < b.bonds.size(); ++k) EXPECT_LT(b.bonds.cell_a[k], b.bonds.cell_b[k]);
  // Sorted: the cells' z never decreases by more than a grid cell along the dense order.
  for (std::size_t i = 1; i < b.cells.size(); ++i)
    ASSERT_GE(b.cells.cz[i], b.cells.cz[i - 1] - 5.0f) << i;
  // Deterministic: the same hash with one thread.
  EXPECT_EQ(state_hash(run(sorted, 1, steps)), state_hash(b));
}

// Two types mixed in space: the sort groups each type's cells together (the shell solver batches
// runs of same-type cells into its lanes), each run in spatial order.
TEST(SimOrder, SortGroupsTypesThenSpace) {
  json j = json::parse(R"({
    "boodle_scene": 1, "substeps": 1, "sort_every_steps": 1, "max_cells": 8200,
    "cell_types": [{"name": "a", "particles": 1, "radius_um": 2, "max_clusters": 0},
                   {"name": "b", "particles": 1, "radius_um": 2, "max_clusters": 0}]
  })");
  json cells = json::array();
  for (int k = 0; k < 16; ++k)
    for (int jy = 0; jy < 16; ++jy)
      for (int i = 0; i < 32; ++i)
        cells.push_back({{"type", (i + jy + k) % 2 ? "b" : "a"},
                         {"position_um", {5.0 * i, 5.0 * jy, 5.0 * (15 - k)}}});
  j["cells"] = cells;
  const Model model = test_util::compile(j);
  const World w = run(model, 2, 1);
  const Cells& c = w.cells;
  std::size_t changes = 0;
  for (std::size_t i = 1; i < c.size(); ++i) {
    ASSERT_LE(c.type[i - 1], c.type[i]) << i;
    if (c.type[i - 1] != c.type[i]) {
      ++changes;
      continue;
    }
    ASSERT_GE(c.cz[i], c.cz[i - 1] - 0.5f) << i;  // z-major within a type (listed z-descending)
  }
  EXPECT_EQ(changes, 1u);
}

// Below the threshold, nothing moves: small scenes keep their cell order.
TEST(SimOrder, SmallWorldsKeepTheirOrder) {
  const Model model = test_util::scene(R"({
    "boodle_scene": 1, "sort_every_steps": 1,
    "cell_types": [{"name": "a", "particles": 1, "radius_um": 2}],
    "cells": [{"type": "a", "position_um": [30, 0, 0]}, {"type": "a", "position_um": [0, 0, 0]}]
  })");
  const World w = run(model, 1, 3);
  EXPECT_EQ(w.slot_dense[0], 0u);
  EXPECT_GT(w.cells.cx[0], w.cells.cx[1]);
}

}  // namespace
}  // namespace boodle::sim
