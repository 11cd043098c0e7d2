/// The MPI master and workers (mpi.hpp). The only file that includes mpi.h.
///
/// Messages, all MPI_BYTE on MPI_COMM_WORLD, sized by MPI_Iprobe:
///   master -> worker  kTagGenome  u64 index, u64 setup fingerprint, a byte per bit
///   master -> worker  kTagStop    empty: the run has ended, leave the loop
///   worker -> master  kTagResult  u64 index, the Evaluation (evaluation_codec.hpp)
///   worker -> master  kTagFailed  the worker's error, one line
/// Integers are little-endian, as in the codec.

// mpi.h of Open MPI 4.1 pulls in its deprecated C++ bindings in C++ (which need libmpi_cxx);
// the C API is all this uses.
#define OMPI_SKIP_MPICXX 1
#define MPICH_SKIP_MPICXX 1
#include "boodle/optimize/mpi.hpp"

#include <mpi.h>

#include <cassert>
#include <chrono>
#include <climits>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <string>
#include <thread>

#include "boodle/core/hash.hpp"
#include "boodle/optimize/evaluation_codec.hpp"

namespace boodle::optimize {

namespace {

constexpr int kMaster = 0;
constexpr int kTagGenome = 1, kTagStop = 2, kTagResult = 3, kTagFailed = 4;

struct Message {
  int source = 0, tag = 0;
  std::string bytes;
};

/// How long a rank waiting for a message sleeps between polls.
constexpr auto kPollInterval = std::chrono::microseconds(200);

/// The next message from `source` (MPI_ANY_SOURCE: from anyone), whatever its size. It polls
/// and sleeps rather than calling MPI_Probe, which Open MPI implements as a busy loop: a waiting
/// master, or a worker idle at the end of a generation, would otherwise take a core from the
/// workers still evaluating on the same node (and `mpirun -np cores + 1` would be slower than
/// threads). The sleep adds at most kPollInterval to a genome that takes milliseconds or more.
Message receive(int source) {
  MPI_Status status;
  for (int arrived = 0;;) {
    MPI_Iprobe(source, MPI_ANY_TAG, MPI_COMM_WORLD, &arrived, &status);
    if (arrived) break;
    std::this_thread::sleep_for(kPollInterval);
  }
  int size = 0;
  MPI_Get_count(&status, MPI_BYTE, &size);
  Message m{status.MPI_SOURCE, status.MPI_TAG, std::string(static_cast<std::size_t>(size), '\0')};
  MPI_Recv(m.bytes.data(), size, MPI_BYTE, m.source, m.tag, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
  return m;
}

void send(int destination, int tag, const std::string& bytes) {
  assert(bytes.size() <= static_cast<std::size_t>(INT_MAX));
  MPI_Send(bytes.data(), static_cast<int>(bytes.size()), MPI_BYTE, destination, tag,
           MPI_COMM_WORLD);
}

void put_u64(std::string& out, std::uint64_t v) {
  for (int i = 0; i < 8; ++i) out.push_back(static_cast<char>((v >> (8 * i)) & 0xff));
}

/// The u64 at `at` of `bytes` (which the caller checked is long enough).
std::uint64_t get_u64(std::string_view bytes, std::size_t at) {
  std::uint64_t v = 0;
  for (int i = 0; i < 8; ++i)
    v |= static_cast<std::uint64_t>(static_cast<unsigned char>(bytes[at + i])) << (8 * i);
  return v;
}

template <class T>
void hash_value(Hasher& h, const T& v) {
  h.update_pod(v);
}

/// What the master and a worker must agree on, beyond the genome: a worker that prepared
/// another project or experiment (another node's copy of the files) would score differently,
/// so each genome carries the master's fingerprint and a worker checks it against its own.
/// It covers the initial cells, the scene's clock and seed, the genotype's layout, the fitness
/// settings and every target's sample and size.
std::uint64_t setup_fingerprint(const EvalSetup& s) {
  Hasher h;
  hash_value(h, s.seed);
  hash_value(h, s.initial_cells);
  hash_value(h, s.particles.value_or(0));
  hash_value(h, s.scene.dt_s);
  hash_value(h, s.scene.substeps);
  hash_value(h, s.scene.seed);
  for (const sim::CellSpec& c : s.scene.cells)
    for (int k = 0; k < 3; ++k) hash_value(h, static_cast<double>(c.position_um[k]));
  for (const Gene& g : s.genotype.genes()) {
    h.update(g.path);
    hash_value(h, g.min), hash_value(h, g.max), hash_value(h, g.bits);
    hash_value(h, g.frozen.value_or(-1.0));
  }
  hash_value(h, s.fitness.samples), hash_value(h, s.fitness.segments);
  hash_value(h, s.fitness.divergence_factor), hash_value(h, s.fitness.aggregation);
  for (Objective o : s.fitness.objectives) hash_value(h, o);
  for (const PreparedTarget& t : s.targets) {
    hash_value(h, t.time_s), hash_value(h, t.weight), hash_value(h, t.expected_cells);
    hash_value(h, t.size_um);
    for (const Point3& p : t.sample) h.update(p.data(), sizeof(p));
  }
  return h.digest().low;
}

std::string genome_message(std::size_t index, std::uint64_t fingerprint, const Bits& bits) {
  std::string out;
  put_u64(out, index);
  put_u64(out, fingerprint);
  out.append(bits.begin(), bits.end());
  return out;
}

}  // namespace

MpiSession::MpiSession() {
  // Only this thread calls MPI (the master's thread pool and progress do not).
  int provided = 0;
  MPI_Init_thread(nullptr, nullptr, MPI_THREAD_FUNNELED, &provided);
  MPI_Comm_rank(MPI_COMM_WORLD, &rank_);
  MPI_Comm_size(MPI_COMM_WORLD, &size_);
}

MpiSession::~MpiSession() {
  // MPI_Finalize waits for every rank; a rank unwinding an exception may have left another
  // waiting for its message, so it ends the job instead.
  if (std::uncaught_exceptions() > 0) abort(1);
  MPI_Finalize();
}

void MpiSession::abort(int code) const {
  std::fflush(stdout);
  std::fflush(stderr);
  MPI_Abort(MPI_COMM_WORLD, code);
  std::abort();  // MPI_Abort does not return; this tells the compiler so
}

MpiEvaluator::MpiEvaluator(const MpiSession& session)
    : session_(session), busy_(static_cast<std::size_t>(session.size()), false) {
  assert(session.rank() == kMaster && session.size() >= 2);
}

MpiEvaluator::~MpiEvaluator() { stop_workers(); }

std::vector<Evaluation> MpiEvaluator::evaluate(const EvalSetup& setup,
                                               std::span<const Bits> genomes,
                                               const std::function<void(std::size_t)>& done) {
  assert(!stopped_);
  const std::uint64_t fingerprint = setup_fingerprint(setup);
  std::vector<Evaluation> out(genomes.size());
  std::vector<bool> have(genomes.size(), false);
  std::size_t next = 0, outstanding = 0;
  auto hand_out = [&](int worker) {
    send(worker, kTagGenome, genome_message(next, fingerprint, genomes[next]));
    busy_[static_cast<std::size_t>(worker)] = true;
    ++next, ++outstanding;
  };
  for (int w = 1; w < session_.size() && next < genomes.size(); ++w) hand_out(w);
  while (outstanding > 0) {
    Message m = receive(MPI_ANY_SOURCE);
    busy_[static_cast<std::size_t>(m.source)] = false;
    --outstanding;
    auto fail = [&](const std::string& what) {
      std::fprintf(stderr, "boodle: rank 0: error: rank %d %s; ending the job\n", m.source,
                   what.c_str());
      session_.abort(1);
    };
    if (m.tag == kTagFailed) fail("cannot evaluate: " + m.bytes);
    const std::size_t index = m.bytes.size() >= 8 ? get_u64(m.bytes, 0) : genomes.size();
    if (m.tag != kTagResult || index >= genomes.size() || have[index])
      fail("sent an unexpected message (tag " + std::to_string(m.tag) + ")");
    auto e = decode_evaluation(std::string_view(m.bytes).substr(8),
                               "the result from rank " + std::to_string(m.source));
    if (!e) fail("sent a result that does not decode: " + e.error().message());
    out[index] = std::move(*e);
    have[index] = true;
    if (done) done(index);
    if (next < genomes.size()) hand_out(m.source);
  }
  return out;
}

void MpiEvaluator::stop_workers() {
  if (stopped_) return;
  stopped_ = true;
  // A result still on its way (evaluate left by an exception) would block its worker's send.
  for (int w = 1; w < session_.size(); ++w)
    if (busy_[static_cast<std::size_t>(w)]) (void)receive(w);
  for (int w = 1; w < session_.size(); ++w) send(w, kTagStop, {});
}

Expected<void> run_mpi_worker(const MpiSession& session, const EvalSetup& setup) {
  assert(session.rank() != kMaster);
  (void)session;
  const std::uint64_t fingerprint = setup_fingerprint(setup);
  const auto bit_count = static_cast<std::size_t>(setup.genotype.bit_count());
  for (;;) {
    Message m = receive(kMaster);
    if (m.tag == kTagStop) return {};
    std::string why;
    if (m.tag != kTagGenome || m.bytes.size() != 16 + bit_count)
      why = "received an unexpected message (tag " + std::to_string(m.tag) + ", " +
            std::to_string(m.bytes.size()) + " bytes; a genome of " + std::to_string(bit_count) +
            " bits expected)";
    else if (get_u64(m.bytes, 8) != fingerprint)
      why =
          "prepared another experiment than rank 0 (the project, experiment and scene files "
          "must be the same on every node)";
    if (why.empty()) {
      try {
        const Bits bits(m.bytes.begin() + 16, m.bytes.end());
        std::string result;
        put_u64(result, get_u64(m.bytes, 0));
        encode_evaluation(evaluate(setup, bits), result);
        send(kMaster, kTagResult, result);
        continue;
      } catch (const std::exception& e) {
        why = std::string("an evaluation failed: ") + e.what();
      }
    }
    send(kMaster, kTagFailed, why);
    return make_error(ErrorCode::kInternal, "", why);
  }
}

void refuse_mpi_work(const MpiSession& session, const std::string& why) {
  assert(session.rank() != kMaster);
  (void)session;
  for (;;) {
    const Message m = receive(kMaster);
    if (m.tag == kTagStop) return;
    send(kMaster, kTagFailed, why);
  }
}

}  // namespace boodle::optimize
