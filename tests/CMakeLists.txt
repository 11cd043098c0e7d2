find_package(GTest REQUIRED)
include(GoogleTest)

set(BOODLE_REAL_DATA_DIR "${PROJECT_SOURCE_DIR}/../shared/data/real" CACHE PATH
    "Real scanner and landmark files used by the tests")

# boodle_add_test(NAME [CLI] SOURCES a.cpp b.cpp LIBS boodle::volume ...)
function(boodle_add_test name)
  cmake_parse_arguments(T "CLI" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${T_SOURCES})
  target_link_libraries(${name} PRIVATE ${T_LIBS} GTest::gtest_main GTest::gmock)
  boodle_target_defaults(${name})
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR}/tests)
  target_compile_definitions(${name} PRIVATE
    BOODLE_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    BOODLE_REAL_DATA_DIR="${BOODLE_REAL_DATA_DIR}"
    BOODLE_CLI="$<TARGET_FILE:boodle>")
  # Only tests that run the CLI need it built first: pass CLI.
  if(T_CLI)
    add_dependencies(${name} boodle)
  endif()
  gtest_discover_tests(${name} DISCOVERY_MODE PRE_TEST DISCOVERY_TIMEOUT 120
                       PROPERTIES TIMEOUT 900)
endfunction()

# The HTTP/WebSocket test client of the server's tests (Beast: one translation unit, built once).
add_library(boodle_server_client STATIC server_client.cpp)
target_link_libraries(boodle_server_client PUBLIC nlohmann_json::nlohmann_json
                      PRIVATE Boost::headers Threads::Threads)
target_include_directories(boodle_server_client PUBLIC ${PROJECT_SOURCE_DIR}/tests
                           PRIVATE ${PROJECT_SOURCE_DIR}/src/server)
boodle_target_defaults(boodle_server_client)
if(BOODLE_TSAN)
  target_compile_options(boodle_server_client PRIVATE -Wno-tsan)  # see src/server/CMakeLists.txt
endif()

add_subdirectory(unit)
add_subdirectory(integration)
add_subdirectory(fuzz)
