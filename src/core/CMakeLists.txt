configure_file(version.cpp.in ${CMAKE_CURRENT_BINARY_DIR}/version.cpp @ONLY)
add_library(boodle_core STATIC
  hash.cpp parallel.cpp progress.cpp units.cpp fs.cpp text.cpp ${CMAKE_CURRENT_BINARY_DIR}/version.cpp)
add_library(boodle::core ALIAS boodle_core)
target_include_directories(boodle_core PUBLIC ${PROJECT_SOURCE_DIR}/include)
target_link_libraries(boodle_core PUBLIC Eigen3::Eigen TBB::tbb fmt::fmt spdlog::spdlog
  nlohmann_json::nlohmann_json PRIVATE boodle_xxhash)
boodle_target_defaults(boodle_core)
