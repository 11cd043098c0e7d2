// The step allocates nothing after warm-up: this TU replaces the global operator new/delete
// with counting versions (they apply to the whole test executable; counting is off unless a
// test enables it).
#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <cstdlib>
#include <new>
#include <random>
#include <string>

#include "boodle/sim/graph.hpp"
#include "boodle/sim/scene.hpp"
#include "boodle/sim/spec.hpp"
#include "boodle/sim/step.hpp"

namespace {
std::atomic<bool> g_counting{false};
std::atomic<std::uint64_t> g_allocations{0};
void* counted(std::size_t n) {
  if (g_counting.load(std::memory_order_relaxed))
    g_allocations.fetch_add(1, std::memory_order_relaxed);
  if (void* p = std::malloc(n ? n : 1)) return p;
  throw std::bad_alloc();
}
void* counted_aligned(std::size_t n, std::align_val_t a) {
  if (g_counting.load(std::memory_order_relaxed))
    g_allocations.fetch_add(1, std::memory_order_relaxed);
  const std::size_t al = static_cast<std::size_t>(a);
  if (void* p = std::aligned_alloc(al, (n + al - 1) / al * al)) return p;
  throw std::bad_alloc();
}
}  // namespace

void* operator new(std::size_t n) { return counted(n); }
void* operator new[](std::size_t n) { return counted(n); }
void* operator new(std::size_t n, std::align_val_t a) { return counted_aligned(n, a); }
void* operator new[](std::size_t n, std::align_val_t a) { return counted_aligned(n, a); }
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }
void operator delete(void* p, std::align_val_t) noexcept { std::free(p); }
void operator delete[](void* p, std::align_val_t) noexcept { std::free(p); }
void operator delete(void* p, std::size_t, std::align_val_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t, std::align_val_t) noexcept { std::free(p); }

namespace boodle::sim {
namespace {

/// Steps `warm` times, then returns how often operator new ran during `counted` more steps;
/// after_step(world) runs after each counted step.
template <class AfterStep>
std::uint64_t allocations_after_warm_up(const Model& model, World& world, StepContext& ctx,
                                        int warm, int counted, AfterStep after_step) {
  for (int s = 0; s < warm; ++s) step(model, world, ctx);
  g_allocations = 0;
  g_counting = true;
  for (int s = 0; s < counted; ++s) {
    step(model, world, ctx);
    after_step(world);
  }
  g_counting = false;
  return g_allocations.load();
}
std::uint64_t allocations_after_warm_up(const Model& model, World& world, StepContext& ctx,
                                        int warm, int counted) {
  return allocations_after_warm_up(model, world, ctx, warm, counted, [](const World&) {});
}

/// check(world, ctx, threads) on a fresh world (seed 1), with 1 and then 2 threads.
template <class Check>
void with_1_and_2_threads(const Model& model, Check check) {
  for (int threads : {1, 2}) {
    World world = make_world(model, 1);
    ParallelFor pool(threads);
    StepContext ctx{&pool};
    check(world, ctx, threads);
  }
}

// Warm up, then count: contacts, bonds forming, a kinematic sphere, a field with emission,
// with 1 and 2 threads.
TEST(SimAlloc, StepAllocatesNothingAfterWarmUp) {
  auto model = load_scene(std::string(BOODLE_SOURCE_DIR) + "/scenes/fig3-growing-sphere.json");
  ASSERT_TRUE(model.has_value()) << model.error().message();
  // A growing population reallocates by design: no stress division; instead emission into a
  // field and migration (a behaviour with per-cell attributes).
  auto& behaviours = model->types[0].behaviours;
  std::erase_if(behaviours, [&](const BehaviourInstance& i) {
    return model->behaviours[i.behaviour].name == "stress_division";
  });
  model->fields.push_back(FieldSpec{"m", {-40, -40, -40}, 5, {17, 17, 17}, 20, 0.1f});
  enable_behaviour(*model, 0, "emission")->params[0] = 10;
  enable_behaviour(*model, 0, "migration")->params[0] = 0.5f;
  ASSERT_TRUE(compile_model(*model).has_value());
  ASSERT_GT(model->attribute_stride, 0u);
  {  // the counter sees operator new
    g_allocations = 0;
    g_counting = true;
    auto* probe = new std::string(100, 'x');
    g_counting = false;
    delete probe;
    ASSERT_GE(g_allocations.load(), 1u);
  }
  with_1_and_2_threads(*model, [&](World& world, StepContext& ctx, int threads) {
    EXPECT_EQ(allocations_after_warm_up(*model, world, ctx, 30, 30), 0u) << threads << " thread(s)";
    EXPECT_GT(world.bonds.size(), 0u);
  });
}

// Behaviour graphs run in reserved registers: the Table 1 graph in place of the built-ins, with
// emission into a field, chemotaxis and random draws (apoptosis at rate 0), no division.
TEST(SimAlloc, GraphStepAllocatesNothingAfterWarmUp) {
  const std::string scenes = std::string(BOODLE_SOURCE_DIR) + "/scenes/";
  auto spec = read_scene_spec_file(scenes + "fig3-growing-sphere.json");
  ASSERT_TRUE(spec.has_value()) << spec.error().message();
  auto graph = read_graph_file(scenes + "graphs/table1.json");
  ASSERT_TRUE(graph.has_value()) << graph.error().message();
  spec->fields.push_back(FieldSpec{"m", {-40, -40, -40}, 5, {17, 17, 17}, 20, 0.1f});
  spec->cell_types[0].graph = *graph;
  spec->cell_types[0].graph_mode = GraphMode::kReplace;
  const std::string base = "cell_types/epithelial/graph/";
  ASSERT_TRUE(set_parameter(*spec, base + "emission_rate/value", 10).has_value());
  ASSERT_TRUE(set_parameter(*spec, base + "morphogen_reactivity/value", 1).has_value());
  auto model = compile(*spec);
  ASSERT_TRUE(model.has_value()) << model.error().message();
  ASSERT_GT(model->types[0].graph.instructions(), 0u);
  with_1_and_2_threads(*model, [&](World& world, StepContext& ctx, int threads) {
    EXPECT_EQ(allocations_after_warm_up(*model, world, ctx, 30, 30), 0u) << threads << " thread(s)";
  });
}

// A world past the spatial sort's threshold, its cells shuffled in memory (as after many
// divisions) and re-sorted every 4 steps: cells in contact, bonds, migration attributes; the
// reordering runs in reserved scratch.
TEST(SimAlloc, SpatialSortAllocatesNothing) {
  auto model = parse_scene(R"({
    "boodle_scene": 1, "substeps": 2, "damping_per_s": 5, "sort_every_steps": 4,
    "max_cells": 8400,
    "cell_types": [{"name": "a", "particles": 1, "radius_um": 5, "max_clusters": 2,
                    "behaviours": [{"name": "migration", "speed_um_per_s": 1}]}],
    "populate": [{"type": "a", "shape": "grid", "origin_um": [0, 0, 0], "spacing_um": 10,
                  "counts": [21, 20, 20], "jitter_um": 0.3}]
  })",
                           "alloc");
  ASSERT_TRUE(model.has_value()) << model.error().message();
  ASSERT_GE(model->cells.size(), kSortMinParticles);
  std::mt19937 rng(5);
  std::shuffle(model->cells.begin(), model->cells.end(), rng);
  with_1_and_2_threads(*model, [&](World& world, StepContext& ctx, int threads) {
    EXPECT_EQ(allocations_after_warm_up(*model, world, ctx, 10, 20), 0u) << threads << " thread(s)";
    EXPECT_GT(world.bonds.size(), 0u);
    EXPECT_GT(ctx.contact_candidates, 0u);
  });
}

// Fields with production, decay and two reactions on one grid: diffusion substeps and the
// per-voxel reactions run in place, so stepping allocates nothing either.
TEST(SimAlloc, FieldReactionsAllocateNothing) {
  auto model = parse_scene(R"({
    "boodle_scene": 1,
    "fields": [{"name": "a", "origin_um": [-20, -20, -20], "spacing_um": 2, "dims": [21, 21, 21],
                "diffusion_um2_per_s": 30, "decay_per_s": 0.1},
               {"name": "b", "origin_um": [-20, -20, -20], "spacing_um": 2, "dims": [21, 21, 21],
                "diffusion_um2_per_s": 100, "production_per_s": 1},
               {"name": "c", "origin_um": [-20, -20, -20], "spacing_um": 2, "dims": [21, 21, 21]}],
    "reactions": [{"a": "a", "b": "b", "rate": 0.2, "product": "c"}, {"a": "c", "b": "b", "rate": 1}],
    "cell_types": [{"name": "src", "particles": 1, "emission_rate": 20, "field": "a",
                    "max_clusters": 0}],
    "cells": [{"type": "src", "position_um": [0, 0, 0]}, {"type": "src", "position_um": [5, 1, 2]}]
  })",
                           "alloc");
  ASSERT_TRUE(model.has_value()) << model.error().message();
  ASSERT_EQ(model->reactions.size(), 2u);
  with_1_and_2_threads(*model, [&](World& world, StepContext& ctx, int threads) {
    EXPECT_EQ(allocations_after_warm_up(*model, world, ctx, 10, 20), 0u) << threads << " thread(s)";
    double c = 0;
    for (double v : world.fields[2].value) c += v;
    EXPECT_GT(c, 0);
  });
}

// The same with a triangle-mesh container (a closed box of 12 triangles) and a dynamic rigid
// sphere falling onto the cells under gravity: mesh queries and body sums allocate nothing.
TEST(SimAlloc, MeshAndRigidBodyStepAllocatesNothingAfterWarmUp) {
  auto model = parse_scene(R"({
    "boodle_scene": 1, "gravity_um_per_s2": [0, 0, -300],
    "cell_types": [{"name": "a", "max_clusters": 2}],
    "populate": [{"type": "a", "shape": "grid", "origin_um": [-11, -11, -20], "spacing_um": 11,
                  "counts": [3, 3, 2]}],
    "colliders": [
      {"type": "sphere", "center_um": [0, 0, 6], "radius_um": 5, "dynamic": true},
      {"type": "mesh", "inside": true,
       "vertices_um": [[-25, -25, -25], [25, -25, -25], [-25, 25, -25], [25, 25, -25],
                       [-25, -25, 25], [25, -25, 25], [-25, 25, 25], [25, 25, 25]],
       "triangles": [[0, 2, 3], [0, 3, 1], [4, 5, 7], [4, 7, 6], [0, 1, 5], [0, 5, 4],
                     [2, 6, 7], [2, 7, 3], [0, 4, 6], [0, 6, 2], [1, 3, 7], [1, 7, 5]]}]
  })",
                           "alloc");
  ASSERT_TRUE(model.has_value()) << model.error().message();
  with_1_and_2_threads(*model, [&](World& world, StepContext& ctx, int threads) {
    std::uint32_t contacts = 0;
    EXPECT_EQ(allocations_after_warm_up(
                  *model, world, ctx, 30, 30,
                  [&](const World& w) { contacts = std::max(contacts, w.bodies.contacts[0]); }),
              0u)
        << threads << " thread(s)";
    EXPECT_GT(contacts, 0u);
  });
}

}  // namespace
}  // namespace boodle::sim
