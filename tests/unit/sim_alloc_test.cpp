// The step allocates nothing after warm-up: this TU replaces the global operator new/delete
// with counting versions (they apply to the whole test executable; counting is off unless a
// test enables it).
#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <cstdlib>
#include <new>
#include <string>

#include "boodle/sim/scene.hpp"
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

// Warm up, then count: contacts, bonds forming, a kinematic sphere, a field with emission,
// with 1 and 2 threads.
TEST(SimAlloc, StepAllocatesNothingAfterWarmUp) {
  auto model = load_scene(std::string(BOODLE_SOURCE_DIR) + "/scenes/fig3-growing-sphere.json");
  ASSERT_TRUE(model.has_value()) << model.error().message();
  model->types[0].stress_division = false;  // a growing population reallocates by design
  model->types[0].emission_rate = 10;
  model->fields.push_back(FieldSpec{"m", {-40, -40, -40}, 5, {17, 17, 17}, 20, 0.1f});
  {  // the counter sees operator new
    g_allocations = 0;
    g_counting = true;
    auto* probe = new std::string(100, 'x');
    g_counting = false;
    delete probe;
    ASSERT_GE(g_allocations.load(), 1u);
  }
  for (int threads : {1, 2}) {
    World world = make_world(*model, 1);
    ParallelFor pool(threads);
    StepContext ctx{&pool};
    for (int s = 0; s < 30; ++s) step(*model, world, ctx);
    g_allocations = 0;
    g_counting = true;
    for (int s = 0; s < 30; ++s) step(*model, world, ctx);
    g_counting = false;
    EXPECT_EQ(g_allocations.load(), 0u) << threads << " thread(s)";
    EXPECT_GT(world.bonds.size(), 0u);
  }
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
  for (int threads : {1, 2}) {
    World world = make_world(*model, 1);
    ParallelFor pool(threads);
    StepContext ctx{&pool};
    for (int s = 0; s < 30; ++s) step(*model, world, ctx);
    g_allocations = 0;
    g_counting = true;
    std::uint32_t contacts = 0;
    for (int s = 0; s < 30; ++s) {
      step(*model, world, ctx);
      contacts = std::max(contacts, world.bodies.contacts[0]);
    }
    g_counting = false;
    EXPECT_EQ(g_allocations.load(), 0u) << threads << " thread(s)";
    EXPECT_GT(contacts, 0u);
  }
}

}  // namespace
}  // namespace boodle::sim
