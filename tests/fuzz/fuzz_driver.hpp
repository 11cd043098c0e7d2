#pragma once
// The plain corpus driver shared by every fuzz target (no libFuzzer needed, so it builds with
// GCC): runs the target's LLVMFuzzerTestOneInput over its seeds, then over a fixed-seed series
// of mutations of them. ctest runs it in every preset; in the dev preset ASan/UBSan check every
// input, and a crash or a sanitizer report fails the test.
//
//   test_NAME_fuzz_corpus [SEED_DIR_OR_FILE ...] [--mutations N] [--seed S] [--save DIR]
//                         [--max-seed-bytes B] [--verbose]
//
// Seeds: the target's committed corpus (tests/fuzz/corpus/NAME, compiled in) plus every file or
// folder named on the command line (ctest adds ../shared/data/real/... where it exists; a path
// that is missing is skipped with a note). --save writes every generated input, to replay one
// under a debugger or to seed libFuzzer. Given only files and --mutations 0, it replays them.

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace boodle::fuzz {

/// splitmix64: a tiny deterministic generator, the same sequence on every platform.
struct Rng {
  std::uint64_t s;
  std::uint64_t next() {
    std::uint64_t z = (s += 0x9e3779b97f4a7c15ULL);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
    return z ^ (z >> 31);
  }
  std::size_t below(std::size_t n) { return n ? static_cast<std::size_t>(next() % n) : 0; }
  bool coin() { return next() & 1; }
};

/// What the driver knows of one target.
struct Target {
  const char* name;       ///< printed in the summary line
  const char* corpus_dir; ///< the committed seeds
};

/// The driver's main: parses the arguments above and runs the target. 0 when every input ran.
int corpus_main(int argc, char** argv, const Target& target);

}  // namespace boodle::fuzz
