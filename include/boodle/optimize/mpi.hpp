#pragma once
/// Evaluation on MPI ranks (docs/optimise.md, "Scale-out (threads and MPI)"): under
/// `mpirun -np N boodle optimise ...`, rank 0 is the GA master and does not evaluate; ranks
/// 1..N-1 are workers, each evaluating one genome at a time on one thread. Load balancing is
/// dynamic: the master hands one genome to each idle worker and the next as soon as a result
/// comes back, because genomes differ in cost by orders of magnitude. Results land at their
/// genome's index, so the history does not depend on which rank evaluated what; results travel
/// bit-exactly (evaluation_codec.hpp), so it is byte-identical to the thread evaluator's.
///
/// Failures: the master tells every worker to stop when the run ends, normally or on an error
/// (MpiEvaluator::stop_workers, also its destructor), so no worker waits forever. A worker that
/// cannot evaluate (its preparation failed, or an exception escaped an evaluation) answers the
/// master with its error, and the master ends the job with MPI_Abort(1). A rank that dies
/// (killed, crashed) makes mpirun end the whole job.
///
/// Only started_by_mpirun() is always built; the rest exists where BOODLE_HAVE_MPI is defined
/// (CMake BOODLE_WITH_MPI and an MPI found). Only src/optimize/mpi.cpp includes mpi.h.

#include <cstdint>
#include <functional>
#include <span>
#include <string>
#include <vector>

#include "boodle/core/error.hpp"
#include "boodle/optimize/evaluate.hpp"
#include "boodle/optimize/run.hpp"

namespace boodle::optimize {

/// What mpirun says through the environment, read without MPI: a process it started has
/// OMPI_COMM_WORLD_SIZE (Open MPI) or PMIX_RANK (PMIx) set. Nothing calls MPI_Init otherwise, so
/// a plain `boodle` never initialises MPI.
struct MpirunEnvironment {
  bool started = false;
  int rank = 0;  ///< OMPI_COMM_WORLD_RANK, else PMIX_RANK (0 when unknown)
  int size = 1;  ///< OMPI_COMM_WORLD_SIZE (1 when unknown)
};
[[nodiscard]] MpirunEnvironment mpirun_environment();

/// MPI for the life of a command: MPI_Init when made, MPI_Finalize when destroyed. If it is
/// destroyed while an exception unwinds, it calls MPI_Abort(1) instead, since the other ranks
/// may wait on this one. One per process, made only under mpirun.
class MpiSession {
 public:
  MpiSession();
  ~MpiSession();
  MpiSession(const MpiSession&) = delete;
  MpiSession& operator=(const MpiSession&) = delete;

  [[nodiscard]] int rank() const { return rank_; }
  [[nodiscard]] int size() const { return size_; }
  /// Ends every rank of the job with exit code `code` (MPI_Abort). For failures only.
  [[noreturn]] void abort(int code) const;

 private:
  int rank_ = 0, size_ = 1;
};

/// The master's evaluator (rank 0 of a session of 2 or more ranks). `done(i)` is called on the
/// master per result, in the order results arrive. A worker's failure ends the job (see above)
/// after the master writes "boodle: rank 0: error: rank K ..." to stderr.
class MpiEvaluator final : public Evaluator {
 public:
  explicit MpiEvaluator(const MpiSession& session);
  /// Stops the workers (stop_workers).
  ~MpiEvaluator() override;
  MpiEvaluator(const MpiEvaluator&) = delete;
  MpiEvaluator& operator=(const MpiEvaluator&) = delete;

  std::vector<Evaluation> evaluate(const EvalSetup& setup, std::span<const Bits> genomes,
                                   const std::function<void(std::size_t)>& done) override;
  [[nodiscard]] int workers() const { return session_.size() - 1; }
  /// Tells every worker that the run has ended, after collecting (and dropping) any result still
  /// on its way, so they leave run_mpi_worker. Idempotent; evaluate must not be called after.
  void stop_workers();

 private:
  const MpiSession& session_;
  std::vector<bool> busy_;  ///< per rank: a genome is out there
  bool stopped_ = false;
};

/// A worker's loop (ranks 1..N-1): receives a genome, evaluates it with optimize::evaluate on
/// `setup` (which must equal the master's: app::prepare_run of the same request) and sends the
/// result, until the master says stop. Errors (kInternal): an exception escaped an evaluation;
/// the master has been told (it ends the job) and the caller should report the error.
[[nodiscard]] Expected<void> run_mpi_worker(const MpiSession& session, const EvalSetup& setup);

/// A worker that cannot evaluate (its preparation failed with `why`): answers each genome the
/// master sends with `why`, so the master ends the job, and returns when the master says stop
/// instead (when the master failed too). The caller reports `why` itself, first.
void refuse_mpi_work(const MpiSession& session, const std::string& why);

}  // namespace boodle::optimize
