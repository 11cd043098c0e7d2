// Fuzz target for the scene parser: any bytes go through parse_scene. A scene that compiles is
// built into a world and stepped twice. Nothing may crash, throw, trip a sanitizer or hang.
// Build it with libFuzzer (-DBOODLE_FUZZ=ON, clang), or run the plain corpus driver
// (scene_fuzz_corpus.cpp) that ctest runs in every build. See docs/model.md, "Fuzzing".
#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "boodle/core/parallel.hpp"
#include "boodle/sim/scene.hpp"
#include "boodle/sim/step.hpp"

namespace {

/// Work bounds that keep one input fast. Larger models are valid; they are just not stepped.
constexpr std::size_t kMaxInputBytes = 1 << 20;
constexpr std::size_t kMaxParticles = 20000;  ///< reserved cells x largest shell
constexpr std::size_t kMaxVoxels = 1000000;   ///< all fields together
constexpr std::uint32_t kExtraCells = 8;      ///< room for a few divisions

bool small_enough(boodle::sim::Model& model) {
  int max_n = 1;
  for (const boodle::sim::CellType& t : model.types) max_n = std::max(max_n, t.particles);
  // The world reserves max_cells cells: cap it just above the initial population.
  const std::size_t cells = model.cells.size() + kExtraCells;
  model.max_cells = static_cast<std::uint32_t>(std::min<std::size_t>(model.max_cells, cells));
  if (cells * static_cast<std::size_t>(max_n) > kMaxParticles) return false;
  std::size_t voxels = 0;
  for (const boodle::sim::FieldSpec& f : model.fields) {
    voxels += static_cast<std::size_t>(f.dims[0]) * static_cast<std::size_t>(f.dims[1]) *
              static_cast<std::size_t>(f.dims[2]);
  }
  return voxels <= kMaxVoxels;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size > kMaxInputBytes) return 0;
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  auto model = boodle::sim::parse_scene(text, "fuzz.json");
  if (!model) {
    // Rendering the error must work too.
    volatile std::size_t n = model.error().message().size();
    (void)n;
    return 0;
  }
  if (!small_enough(*model)) return 0;
  static const boodle::ParallelFor pool(1);  // one per process: the harness, not the library
  boodle::sim::World world = boodle::sim::make_world(*model, model->seed);
  boodle::sim::StepContext ctx{&pool};
  for (int s = 0; s < 2; ++s) boodle::sim::step(*model, world, ctx);
  volatile std::uint64_t sink = boodle::sim::state_hash(world).low;
  (void)sink;
  (void)boodle::sim::compute_stats(*model, world);
  return 0;
}
