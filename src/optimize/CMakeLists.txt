# module optimize: the genotype codec, the binary GA, convex-hull fitness and genome evaluation.
add_library(boodle_optimize STATIC genome.cpp ga.cpp fitness.cpp experiment.cpp evaluate.cpp run.cpp)
add_library(boodle::optimize ALIAS boodle_optimize)
target_link_libraries(boodle_optimize PUBLIC boodle::core boodle::sim
  PRIVATE Qhull::qhull_r nanoflann::nanoflann)
boodle_target_defaults(boodle_optimize)
