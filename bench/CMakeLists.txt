find_package(benchmark REQUIRED)

# Import pipeline scenario table (issue: foundation and CT import).
add_executable(bench_import import_scenario.cpp)
target_link_libraries(bench_import PRIVATE boodle::preprocess boodle::volume)
boodle_target_defaults(bench_import)
add_executable(bench_landmarks landmarks_bench.cpp)
target_link_libraries(bench_landmarks PRIVATE boodle::population benchmark::benchmark)
boodle_target_defaults(bench_landmarks)
add_executable(bench_sim sim_bench.cpp)
target_link_libraries(bench_sim PRIVATE boodle::sim benchmark::benchmark)
boodle_target_defaults(bench_sim)
add_executable(bench_median median_bench.cpp)
target_link_libraries(bench_median PRIVATE boodle::preprocess boodle_itk benchmark::benchmark)
target_include_directories(bench_median PRIVATE ${PROJECT_SOURCE_DIR}/src)
boodle_target_defaults(bench_median)
# The biology stage with the Table 1 graph against the built-in behaviours (issue 12).
add_executable(bench_graph graph_bench.cpp)
target_link_libraries(bench_graph PRIVATE boodle::sim benchmark::benchmark)
target_include_directories(bench_graph PRIVATE ${PROJECT_SOURCE_DIR}/src)
target_compile_definitions(bench_graph PRIVATE BOODLE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
boodle_target_defaults(bench_graph)
# N = 1 (or shell) cost per cell against population size: interleaved, same state age.
add_executable(bench_sim_scaling sim_scaling.cpp)
target_link_libraries(bench_sim_scaling PRIVATE boodle::sim)
boodle_target_defaults(bench_sim_scaling)
# Convex-hull fitness: the hull of a phenotype's particles, and sample + compare per target.
add_executable(bench_optimize optimize_bench.cpp)
target_link_libraries(bench_optimize PRIVATE boodle::optimize boodle::store benchmark::benchmark)
boodle_target_defaults(bench_optimize)

# bench/serve_perf.sh's streaming half: the real server in-process and the tests' WebSocket
# client (tests/server_client), so it needs the tests' targets.
if(TARGET boodle_server_client)
  add_executable(bench_serve serve_bench.cpp)
  target_link_libraries(bench_serve PRIVATE boodle::server boodle::server_net boodle_server_client)
  boodle_target_defaults(bench_serve)
endif()
