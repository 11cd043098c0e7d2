# Compile flags for project targets. Third-party headers are included as SYSTEM,
# so -Werror applies to our code only.
set(BOODLE_SANITIZER_FLAGS "")
if(BOODLE_SANITIZE)
  # vptr is off: ITK/VTK objects cross shared-library boundaries and trip it falsely.
  set(BOODLE_SANITIZER_FLAGS -fsanitize=address,undefined -fno-sanitize=vptr
      -fno-sanitize-recover=undefined -fno-omit-frame-pointer)
  # Eigen's Memory.h turns EIGEN_MALLOC_ALREADY_ALIGNED off when __SANITIZE_ADDRESS__ is set, so
  # our Eigen code would over-allocate and offset its heap blocks (handmade_aligned_malloc), while
  # Debian's libpagmo, built without ASan, frees the CMA-ES members' blocks with plain free():
  # "attempting free on address which was not malloc()-ed". glibc's malloc is 16-byte aligned on
  # x86-64 and under ASan too (Eigen's own reason for the default; its aligned_malloc asserts it in
  # the dev preset, which keeps assertions), so agree with the libraries we link.
  add_compile_definitions(EIGEN_MALLOC_ALREADY_ALIGNED=1)
elseif(BOODLE_TSAN)
  set(BOODLE_SANITIZER_FLAGS -fsanitize=thread -fno-omit-frame-pointer)
endif()
if(BOODLE_SANITIZER_FLAGS)
  add_compile_options(${BOODLE_SANITIZER_FLAGS})
  add_link_options(${BOODLE_SANITIZER_FLAGS})
endif()

function(boodle_target_defaults target)
  # -Wrestrict: GCC 12 false positives inside std::string at -O3 (GCC bug 105329).
  target_compile_options(${target} PRIVATE -Wall -Wextra -Werror -Wno-missing-field-initializers
                         $<$<CXX_COMPILER_ID:GNU>:-Wno-restrict>)
  # -Wmaybe-uninitialized under ThreadSanitizer: GCC 12's flow analysis with -fsanitize=thread
  # takes the members of a moved std::variant / std::optional for uninitialised (false
  # positives in app/landmarks.cpp's edit history, found by a clean tsan build).
  if(BOODLE_TSAN AND CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
    target_compile_options(${target} PRIVATE -Wno-maybe-uninitialized)
  endif()
endfunction()

# Version string stored with every scan, so cached results know which code made them.
execute_process(COMMAND git rev-parse --short HEAD
  WORKING_DIRECTORY ${CMAKE_SOURCE_DIR} OUTPUT_VARIABLE BOODLE_GIT_HASH
  OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET)
if(NOT BOODLE_GIT_HASH)
  set(BOODLE_GIT_HASH "unknown")
endif()

# libFuzzer: coverage instrumentation for every project target; the fuzz executables link the
# fuzzer's main (tests/fuzz). Needs a compiler with -fsanitize=fuzzer (clang).
if(BOODLE_FUZZ)
  include(CheckCXXSourceCompiles)
  set(CMAKE_REQUIRED_LINK_OPTIONS -fsanitize=fuzzer)
  check_cxx_source_compiles([[
    #include <cstddef>
    #include <cstdint>
    extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t*, std::size_t) { return 0; }
  ]] BOODLE_HAS_LIBFUZZER)
  unset(CMAKE_REQUIRED_LINK_OPTIONS)
  if(NOT BOODLE_HAS_LIBFUZZER)
    message(FATAL_ERROR "BOODLE_FUZZ needs a compiler with -fsanitize=fuzzer (clang++)")
  endif()
  add_compile_options(-fsanitize=fuzzer-no-link)
endif()
