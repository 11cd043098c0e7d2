# Fuzz targets. The plain corpus driver always builds (any compiler) and runs under ctest; the
# libFuzzer binary builds with -DBOODLE_FUZZ=ON on a compiler with -fsanitize=fuzzer (clang).
# Both need only boodle::sim (and boodle::core).

add_library(boodle_scene_fuzz_target OBJECT scene_fuzz.cpp)
target_link_libraries(boodle_scene_fuzz_target PRIVATE boodle::sim)
boodle_target_defaults(boodle_scene_fuzz_target)

add_executable(test_scene_fuzz_corpus scene_fuzz_corpus.cpp)
target_link_libraries(test_scene_fuzz_corpus PRIVATE boodle_scene_fuzz_target boodle::sim
                      nlohmann_json::nlohmann_json)
boodle_target_defaults(test_scene_fuzz_corpus)
target_compile_definitions(test_scene_fuzz_corpus PRIVATE
  BOODLE_SCENE_CORPUS_DIR="${CMAKE_CURRENT_SOURCE_DIR}/corpus/scene")
add_test(NAME scene_fuzz_corpus COMMAND test_scene_fuzz_corpus --mutations 2000)
set_tests_properties(scene_fuzz_corpus PROPERTIES TIMEOUT 600
  ENVIRONMENT "LSAN_OPTIONS=suppressions=${PROJECT_SOURCE_DIR}/tests/lsan.supp")

if(BOODLE_FUZZ)
  add_executable(scene_fuzz $<TARGET_OBJECTS:boodle_scene_fuzz_target>)
  target_link_libraries(scene_fuzz PRIVATE boodle::sim)
  target_link_options(scene_fuzz PRIVATE -fsanitize=fuzzer)
endif()
