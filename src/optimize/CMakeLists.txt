# module optimize: the genotype codec, the binary GA, convex-hull fitness and genome evaluation.
add_library(boodle_optimize STATIC genome.cpp ga.cpp fitness.cpp experiment.cpp evaluate.cpp run.cpp
  evaluation_codec.cpp mpi_environment.cpp search.cpp pagmo_adapter.cpp)
add_library(boodle::optimize ALIAS boodle_optimize)
target_link_libraries(boodle_optimize PUBLIC boodle::core boodle::sim
  PRIVATE Qhull::qhull_r nanoflann::nanoflann)
# The MPI evaluator (mpi.hpp); BOODLE_HAVE_MPI tells its users (the CLI, the tests) it exists.
if(BOODLE_HAVE_MPI)
  target_sources(boodle_optimize PRIVATE mpi.cpp)
  target_link_libraries(boodle_optimize PRIVATE MPI::MPI_C)
  target_compile_definitions(boodle_optimize PUBLIC BOODLE_HAVE_MPI=1)
endif()
# pagmo2 (pagmo_adapter.hpp); BOODLE_HAVE_PAGMO tells its users the algorithms exist.
if(BOODLE_HAVE_PAGMO)
  target_link_libraries(boodle_optimize PRIVATE Pagmo::pagmo)
  target_compile_definitions(boodle_optimize PUBLIC BOODLE_HAVE_PAGMO=1)
endif()
boodle_target_defaults(boodle_optimize)
