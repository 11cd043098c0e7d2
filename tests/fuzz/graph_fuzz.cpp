// Fuzz target for behaviour graphs (docs/graphs.md): any bytes that parse as JSON go through the
// graph reader; a graph that reads is put inline into a small scene (two centre-based types, a
// field, a few cells) as type "a"'s graph, once beside the built-ins and once replacing them,
// and compiled; a scene that compiles is stepped a few times, so the executor runs every program
// the compiler accepts. Nothing may crash, throw, trip a sanitizer or hang. Run by scripts/fuzz
// (libFuzzer) and, in every build, by the plain corpus driver (ctest graph_fuzz_corpus).
#include <cstddef>
#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>
#include <string_view>

#include "boodle/core/parallel.hpp"
#include "boodle/sim/graph.hpp"
#include "boodle/sim/scene.hpp"
#include "boodle/sim/step.hpp"

namespace {

constexpr std::size_t kMaxInputBytes = 1 << 20;
constexpr int kSteps = 4;

/// The scene the graph runs in: type "b" is there for change_type, the field "m" for morphogen
/// and emit nodes; max_cells bounds the divisions a graph can ask for.
const char* const kScene = R"({"boodle_scene": 1, "damping_per_s": 5, "seed": 3, "max_cells": 24,
  "fields": [{"name": "m", "origin_um": [-20, -20, -20], "spacing_um": 5, "dims": [12, 12, 12],
              "diffusion_um2_per_s": 10}],
  "cell_types": [{"name": "a", "particles": 1, "max_clusters": 2},
                 {"name": "b", "particles": 1, "max_clusters": 0}],
  "cells": [{"type": "a", "position_um": [0, 0, 0]}, {"type": "a", "position_um": [9, 0, 0]},
            {"type": "b", "position_um": [0, 9, 0]}, {"type": "a", "position_um": [0, 0, 9]}]})";

void render(const boodle::Error& e) {
  volatile std::size_t n = e.message().size();
  (void)n;
}

void run_in_scene(const nlohmann::json& graph, const char* mode) {
  nlohmann::json scene = nlohmann::json::parse(kScene);
  scene["cell_types"][0]["graph"] = graph;
  scene["cell_types"][0]["graph_mode"] = mode;
  auto model = boodle::sim::parse_scene(scene.dump(), "fuzz-scene.json");
  if (!model) return render(model.error());
  static const boodle::ParallelFor pool(1);  // one per process: the harness, not the library
  boodle::sim::World world = boodle::sim::make_world(*model, model->seed);
  boodle::sim::StepContext ctx{&pool};
  for (int s = 0; s < kSteps; ++s) boodle::sim::step(*model, world, ctx);
  volatile std::uint64_t sink = boodle::sim::state_hash(world).low;
  (void)sink;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size > kMaxInputBytes) return 0;
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  // Invalid JSON and invalid UTF-8 are the JSON library's to refuse, without throwing.
  const nlohmann::json j = nlohmann::json::parse(text, nullptr, /*allow_exceptions=*/false);
  if (j.is_discarded()) return 0;
  auto graph = boodle::sim::read_graph(j, "fuzz.json");
  if (!graph) {
    render(graph.error());
    return 0;
  }
  run_in_scene(j, "add");
  run_in_scene(j, "replace");
  return 0;
}
