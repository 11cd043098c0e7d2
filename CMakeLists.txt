cmake_minimum_required(VERSION 3.25)
# C is needed: ITK's HDF5 module runs a C try_compile.
project(boodle VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

option(BOODLE_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(BOODLE_TSAN "Build with ThreadSanitizer" OFF)
option(BOODLE_BUILD_TESTS "Build the tests" ON)
option(BOODLE_BUILD_BENCH "Build the benchmarks" ON)
option(BOODLE_FUZZ "Build the libFuzzer targets (clang: -fsanitize=fuzzer); see docs/model.md" OFF)

include(cmake/BoodleOptions.cmake)
include(cmake/BoodleDependencies.cmake)

add_subdirectory(src)
add_subdirectory(apps/boodle)

if(BOODLE_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(BOODLE_BUILD_BENCH)
  add_subdirectory(bench)
endif()
