/// mpirun's environment (mpi.hpp), read without MPI: built with or without it.

#include <cstdlib>
#include <optional>

#include "boodle/optimize/mpi.hpp"

namespace boodle::optimize {

MpirunEnvironment mpirun_environment() {
  auto number = [](const char* name) -> std::optional<int> {
    const char* v = std::getenv(name);
    if (v == nullptr || *v == '\0') return std::nullopt;
    return std::atoi(v);
  };
  MpirunEnvironment e;
  const auto size = number("OMPI_COMM_WORLD_SIZE");
  const auto rank = number("OMPI_COMM_WORLD_RANK");
  const auto pmix = number("PMIX_RANK");
  e.started = size || pmix;
  e.size = size.value_or(1);
  e.rank = rank ? *rank : pmix.value_or(0);
  return e;
}

}  // namespace boodle::optimize
