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
