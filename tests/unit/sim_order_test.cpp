// Cell order: the periodic spatial sort (Model::sort_every_steps) moves cells in memory, and
// must change nothing else: handles, particles, attributes and bonds follow their cells.
#include <gtest/gtest.h>

#include <algorithm>
#include <nlohmann/json.hpp>
#include <type_traits>
#include <utility>
#include <vector>

#include "boodle/sim/scene.hpp"
#include "boodle/sim/step.hpp"
#include "internal.hpp"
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

// The column lists of world.hpp name every column: a per-cell, per-particle or per-bond array
// declared but not listed would be left behind by division, deaths and the spatial sort.
template <class S, class Visit>
std::size_t listed_bytes(S& s, Visit visit) {
  std::size_t bytes = 0;
  visit(s, [&](auto& v, const auto&) { bytes += sizeof(v); });
  return bytes;
}

TEST(SimColumns, EveryColumnIsListed) {
  Cells c;
  Particles p;
  Bonds b;
  EXPECT_EQ(listed_bytes(c, [](auto& s, auto f) { for_each_cell_column(s, f); }), sizeof(Cells));
  EXPECT_EQ(listed_bytes(p, [](auto& s, auto f) { for_each_particle_column(s, f); }),
            sizeof(Particles));
  EXPECT_EQ(listed_bytes(b, [](auto& s, auto f) { for_each_bond_column(s, f); }), sizeof(Bonds));
}

// The structure columns (begin, count, slot) keep the world consistent: they are not tagged.
bool structural(const Cells& c, const void* column) {
  return column == &c.begin || column == &c.count || column == &c.slot;
}

// A value per (slot, column, entry) that no other cell's column holds.
float tag(std::uint32_t slot, int column, std::size_t entry) {
  return static_cast<float>(slot * 1000 + static_cast<std::uint32_t>(column) * 20 + entry % 20);
}

// Tags every cell column but the structure (begin, count, slot) and every particle column but
// the cell index with tag(slot, column, entry); bond tension with its cells' slots.
void tag_world(World& w, std::size_t stride) {
  Cells& c = w.cells;
  for (std::uint32_t i = 0; i < c.size(); ++i) {
    int column = 0;
    for_each_cell_column(c, [&](auto& v, const CellColumn& col) {
      using T = typename std::decay_t<decltype(v)>::value_type;
      const std::size_t width = col.attribute_rows ? stride : 1;
      if (!structural(c, &v)) {
        for (std::size_t k = 0; k < width; ++k)
          v[i * width + k] = static_cast<T>(tag(c.slot[i], column, k));
      }
      ++column;
    });
    for (std::uint32_t q = c.begin[i]; q < c.begin[i] + c.count[i]; ++q) {
      int pc = 0;
      for_each_particle_column(w.particles, [&](auto& v, StateColumn) {
        using T = typename std::decay_t<decltype(v)>::value_type;
        if (static_cast<const void*>(&v) != &w.particles.cell)
          v[q] = static_cast<T>(tag(c.slot[i], pc, q - c.begin[i]));
        ++pc;
      });
    }
  }
  for (std::size_t k = 0; k < w.bonds.size(); ++k)
    w.bonds.tension[k] =
        tag(c.slot[w.bonds.cell_a[k]], 0, 0) + tag(c.slot[w.bonds.cell_b[k]], 0, 0);
}

// Checks that every tagged column of every live cell holds its own slot's tags.
void expect_tags_follow(const World& w, std::size_t stride) {
  const Cells& c = w.cells;
  for (std::uint32_t i = 0; i < c.size(); ++i) {
    const std::uint32_t slot = c.slot[i];
    ASSERT_EQ(w.slot_dense[slot], i);
    int column = 0;
    for_each_cell_column(c, [&](const auto& v, const CellColumn& col) {
      using T = typename std::decay_t<decltype(v)>::value_type;
      const std::size_t width = col.attribute_rows ? stride : 1;
      if (!structural(c, &v)) {
        for (std::size_t k = 0; k < width; ++k)
          EXPECT_EQ(v[i * width + k], static_cast<T>(tag(slot, column, k)))
              << "cell column " << column << " of slot " << slot;
      }
      ++column;
    });
    if (i > 0) {
      EXPECT_EQ(c.begin[i], c.begin[i - 1] + c.count[i - 1]);
    }
    for (std::uint32_t q = c.begin[i]; q < c.begin[i] + c.count[i]; ++q) {
      EXPECT_EQ(w.particles.cell[q], i);
      int pc = 0;
      for_each_particle_column(w.particles, [&](const auto& v, StateColumn) {
        using T = typename std::decay_t<decltype(v)>::value_type;
        if (static_cast<const void*>(&v) != &w.particles.cell) {
          EXPECT_EQ(v[q], static_cast<T>(tag(slot, pc, q - c.begin[i])))
              << "particle column " << pc << " of slot " << slot;
        }
        ++pc;
      });
    }
  }
  for (std::size_t k = 0; k < w.bonds.size(); ++k) {
    EXPECT_LT(w.bonds.cell_a[k], w.bonds.cell_b[k]);
    EXPECT_EQ(w.bonds.tension[k],
              tag(c.slot[w.bonds.cell_a[k]], 0, 0) + tag(c.slot[w.bonds.cell_b[k]], 0, 0));
  }
}

// Shells and centre-based cells with behaviour attributes, bonded in a chain.
Model mixed_scene() {
  json j = json::parse(R"({
    "boodle_scene": 1, "max_cells": 64,
    "cell_types": [{"name": "a", "particles": 1, "radius_um": 2, "max_clusters": 2,
                    "cohesion_distance": 60,
                    "behaviours": [{"name": "migration", "speed_um_per_s": 0.5}]},
                   {"name": "b", "particles": 64, "radius_um": 2, "max_clusters": 2,
                    "cohesion_distance": 60}]
  })");
  json cells = json::array();
  for (int i = 0; i < 12; ++i)
    cells.push_back({{"type", i % 3 ? "a" : "b"}, {"position_um", {6.0 * i, 0.0, 0.0}}});
  j["cells"] = cells;
  return test_util::compile(j);
}

// The spatial reorder and death compaction (detail::reorder_cells) move every listed column
// with its cell, and drop the dropped cells' bonds.
TEST(SimColumns, ReorderMovesEveryColumnWithItsCell) {
  const Model model = mixed_scene();
  World w = make_world(model, 1);
  ParallelFor pool(1);
  StepContext ctx{&pool};
  step(model, w, ctx);  // forms the bonds
  ASSERT_GT(w.bonds.size(), 4u);
  const std::size_t stride = model.attribute_stride;
  ASSERT_GT(stride, 0u);
  tag_world(w, stride);
  // Reversed, without cells 3 and 8 (their slots freed as deaths do).
  std::vector<std::uint32_t> order;
  for (std::uint32_t i = static_cast<std::uint32_t>(w.cells.size()); i-- > 0;)
    if (i != 3 && i != 8) order.push_back(i);
  for (const std::uint32_t dead : {3u, 8u}) {
    const std::uint32_t slot = w.cells.slot[dead];
    w.slot_generation[slot] += 1;
    w.slot_dense[slot] = kNoIndex;
  }
  std::size_t bonds_kept = 0;
  for (std::size_t k = 0; k < w.bonds.size(); ++k) {
    const std::uint32_t x = w.bonds.cell_a[k], y = w.bonds.cell_b[k];
    bonds_kept += x != 3 && x != 8 && y != 3 && y != 8;
  }
  detail::reorder_cells(w, stride, order.data(), order.size());
  ASSERT_EQ(w.cells.size(), 10u);
  EXPECT_EQ(w.bonds.size(), bonds_kept);
  expect_tags_follow(w, stride);
}

// Division: each column takes its ColumnOnDivision rule (daughter B made as a new cell first).
TEST(SimColumns, DivisionAppliesEachColumnsRule) {
  const Model model = mixed_scene();
  World w = make_world(model, 1);
  const std::uint32_t a = 1, b = static_cast<std::uint32_t>(w.cells.size());
  const std::uint32_t type = w.cells.type[a];
  tag_world(w, model.attribute_stride);
  const Cells before = w.cells;
  detail::push_cell_record(model, w, type, detail::alloc_slot(w), 0, 1, 1, 1);
  detail::split_cell_columns(w.cells, a, b);
  int column = 0;
  for_each_cell_column(w.cells, [&](const auto& v, const CellColumn& col) {
    using V = std::decay_t<decltype(v)>;
    using T = typename V::value_type;
    int other = 0;
    for_each_cell_column(before, [&](const auto& was, const CellColumn&) {
      if (other++ != column || col.attribute_rows) return;
      if constexpr (std::is_same_v<V, std::decay_t<decltype(was)>>) {
        const auto init = static_cast<T>(col.initial);
        switch (col.on_division) {
          case ColumnOnDivision::kCopy:
            EXPECT_EQ(v[a], was[a]) << column;
            EXPECT_EQ(v[b], was[a]) << column;
            break;
          case ColumnOnDivision::kSplit:
            EXPECT_EQ(v[a], static_cast<T>(was[a] * 0.5f)) << column;
            EXPECT_EQ(v[b], v[a]) << column;
            break;
          case ColumnOnDivision::kResetB:
            EXPECT_EQ(v[a], was[a]) << column;
            EXPECT_EQ(v[b], init) << column;
            break;
          case ColumnOnDivision::kResetBoth:
            EXPECT_EQ(v[a], init) << column;
            EXPECT_EQ(v[b], init) << column;
            break;
          case ColumnOnDivision::kDivision:  // the division's own business
          case ColumnOnDivision::kBehaviours:
            EXPECT_EQ(v[a], was[a]) << column;
            break;
        }
      }
    });
    ++column;
  });
}

// compact_bonds keeps the chosen bonds, in order, with all their columns.
TEST(SimColumns, CompactBondsKeepsOrderAndColumns) {
  Bonds b;
  for (std::uint32_t k = 0; k < 6; ++k) {
    b.cell_a.push_back(k), b.cell_b.push_back(k + 10);
    b.local_a.push_back(static_cast<std::uint16_t>(k)),
        b.local_b.push_back(static_cast<std::uint16_t>(k + 1));
    b.tension.push_back(0.5f * static_cast<float>(k));
  }
  EXPECT_EQ(detail::compact_bonds(b, [](std::size_t k) { return k % 2 == 1; }), 3u);
  ASSERT_EQ(b.size(), 3u);
  for (std::size_t k = 0; k < 3; ++k) {
    const auto was = static_cast<std::uint32_t>(2 * k + 1);
    EXPECT_EQ(b.cell_a[k], was);
    EXPECT_EQ(b.cell_b[k], was + 10);
    EXPECT_EQ(b.local_a[k], was);
    EXPECT_EQ(b.local_b[k], was + 1);
    EXPECT_EQ(b.tension[k], 0.5f * static_cast<float>(was));
  }
  EXPECT_EQ(b.local_b.size(), 3u);
  EXPECT_EQ(b.tension.size(), 3u);
}

// most_tense_bond: the largest positive tension among the cell's usable bonds, first of equals.
TEST(SimColumns, MostTenseBond) {
  Bonds b;
  auto add = [&](std::uint32_t x, std::uint32_t y, float t) {
    b.cell_a.push_back(x), b.cell_b.push_back(y), b.local_a.push_back(0), b.local_b.push_back(0);
    b.tension.push_back(t);
  };
  add(0, 1, 2.0f), add(1, 2, 5.0f), add(1, 3, 5.0f), add(0, 2, 9.0f), add(1, 4, -7.0f);
  EXPECT_EQ(detail::most_tense_bond(b, 1), 1u);
  EXPECT_EQ(detail::most_tense_bond(b, 1, [](std::uint32_t o) { return o != 2; }), 2u);
  EXPECT_EQ(detail::most_tense_bond(b, 4), kNoIndex);  // compressed only
  EXPECT_EQ(detail::most_tense_bond(b, 0), 3u);
}

}  // namespace
}  // namespace boodle::sim
