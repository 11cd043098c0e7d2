// The plain corpus driver's main for one target (see fuzz_driver.hpp); CMake compiles it once
// per target with the target's name and committed corpus folder.
#include "fuzz_driver.hpp"

int main(int argc, char** argv) {
  return boodle::fuzz::corpus_main(argc, argv, {BOODLE_FUZZ_NAME, BOODLE_FUZZ_CORPUS_DIR});
}
