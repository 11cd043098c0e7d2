// Fuzz target for the experiment file (src/optimize/experiment.cpp): any bytes that parse as
// JSON go through parse_experiment; an experiment that passes gets its genotype over the mock
// experiment's scene (scenes/mock-experiment-scene.json, read once). Nothing may crash, throw
// or trip a sanitizer. See docs/testing.md, "Fuzzing".
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <nlohmann/json.hpp>
#include <string_view>

#include "boodle/optimize/experiment.hpp"
#include "boodle/sim/scene.hpp"

namespace {

constexpr std::size_t kMaxInputBytes = 1 << 20;

template <class T>
void consume(const boodle::Expected<T>& result) {
  if (!result) {
    volatile std::size_t n = result.error().message().size();  // rendering must work too
    (void)n;
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size > kMaxInputBytes) return 0;
  const std::filesystem::path scenes = BOODLE_FUZZ_SCENES_DIR;
  // One per process: the harness, not the library. The scene must read, or the target is broken.
  static const boodle::sim::SceneSpec scene = [&] {
    auto s = boodle::sim::read_scene_spec_file(scenes / "mock-experiment-scene.json");
    if (!s) std::abort();
    return *s;
  }();
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  const nlohmann::json j = nlohmann::json::parse(text, nullptr, false);
  if (j.is_discarded()) return 0;
  auto experiment = boodle::optimize::parse_experiment(j, "fuzz.json", scenes);
  consume(experiment);
  if (experiment) consume(boodle::optimize::make_experiment_genotype(*experiment, scene));
  return 0;
}
