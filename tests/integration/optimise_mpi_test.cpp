// `boodle optimise` on threads and on MPI ranks (docs/optimise.md, "Scale-out (threads and MPI)"):
// the same seed gives the same history with 1 thread, 2 threads and mpirun -np 3 (1 master,
// 2 workers), and a worker that cannot evaluate ends the job instead of hanging it.
#include <gtest/gtest.h>

#include <cstdlib>
#include <fstream>
#include <nlohmann/json.hpp>

#include "cli_util.hpp"
#include "test_util.hpp"
#include "optimise_test_util.hpp"

namespace boodle {
namespace {

using boodle::testing::boodle_cli;
using boodle::testing::run_shell;
using boodle::testing::TempDir;
using json = nlohmann::json;
namespace fs = std::filesystem;

bool have_mpirun() { return std::system("command -v mpirun >/dev/null 2>&1") == 0; }

/// mpirun on this machine as any user (root needs the two flags), on one node without ssh, and
/// never for longer than a minute: a hang fails the test instead of stalling ctest. Under
/// AddressSanitizer (the dev preset) the ranks run without leak checks: Open MPI leaves its
/// components' allocations at MPI_Finalize and unloads them, so the leaks cannot be suppressed by
/// library name (tests/lsan.supp); the thread runs of these tests keep the checks.
std::string mpirun(const std::string& ranks) {
  return "OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 OMPI_MCA_plm=isolated "
         "ASAN_OPTIONS=\"${ASAN_OPTIONS:+$ASAN_OPTIONS:}detect_leaks=0\" "
         "timeout 60 mpirun --oversubscribe " +
         ranks;
}

/// A small demo project and a short experiment on it: targets at 1, 2 and 3 s, 6 genomes, 2
/// generations.
struct SmallExperiment {
  TempDir dir{"optimise-mpi"};
  fs::path project = dir / "demo/project";
  fs::path experiment = dir / "small-experiment.json";

  SmallExperiment() {
    auto demo =
        boodle_cli("demo-project --out " + (dir / "demo").string() + " --size 48", dir.path());
    EXPECT_EQ(demo.exit_code, 0) << demo.err;
    json targets = json::array();
    for (int k = 1; k <= 3; ++k)
      targets.push_back({{"series", "phantom"}, {"index", k}, {"time_s", k}});
    const json e = {
        {"boodle_experiment", 1},
        {"name", "small"},
        {"scene", testing::mock_scene_path()},
        {"initial", {{"series", "phantom"}, {"index", 0}}},
        {"targets", targets},
        {"genome", testing::frozen_morphogen_genome()},
        {"ga", {{"population", 6}, {"generations", 2}, {"seed", 1}}}};
    std::ofstream(experiment) << e.dump(2);
  }

  [[nodiscard]] std::string args(const std::string& run) const {
    return "optimise " + experiment.string() + " --project " + project.string() + " --run " + run +
           " --particles 1";
  }

  /// The run's "generations" without the timing fields.
  [[nodiscard]] json history(const std::string& run) const {
    auto shown =
        boodle_cli("runs show " + run + " --project " + project.string() + " --json", dir.path());
    EXPECT_EQ(shown.exit_code, 0) << shown.err;
    return without_timing(json::parse(shown.out)["generations"]);
  }

  static json without_timing(const json& j) { return testing::without_timing(j); }
};

TEST(OptimiseScaleOut, SameHistoryWithOneThreadTwoThreadsAndMpiRanks) {
  const SmallExperiment x;
  auto one = boodle_cli(x.args("one") + " --threads 1", x.dir.path());
  ASSERT_EQ(one.exit_code, 0) << one.err;
  EXPECT_NE(one.out.find("evaluator: 1 thread\n"), std::string::npos) << one.out;
  auto two = boodle_cli(x.args("two") + " --threads 2", x.dir.path());
  ASSERT_EQ(two.exit_code, 0) << two.err;
  EXPECT_NE(two.out.find("evaluator: 2 threads\n"), std::string::npos) << two.out;
  const json reference = x.history("one");
  ASSERT_EQ(reference.size(), 2u);
  ASSERT_EQ(reference[0]["genomes"].size(), 6u);
  EXPECT_EQ(x.history("two"), reference);
  if (!have_mpirun()) GTEST_SKIP() << "mpirun is not installed (Debian: openmpi-bin)";
#ifndef BOODLE_HAVE_MPI
  // Without MPI, N ranks would each run the whole GA into the same run: refused.
  auto refused = run_shell(mpirun("-np 2 ") + BOODLE_CLI + " " + x.args("refused"), x.dir.path());
  EXPECT_NE(refused.exit_code, 0);
  EXPECT_NE(refused.err.find("built without MPI"), std::string::npos) << refused.err;
  GTEST_SKIP() << "this boodle was built without MPI";
#else
  auto ranks = run_shell(mpirun("-np 3 ") + BOODLE_CLI + " " + x.args("ranks"), x.dir.path());
  ASSERT_EQ(ranks.exit_code, 0) << ranks.err;
  EXPECT_NE(ranks.out.find("evaluator: MPI, 2 workers\n"), std::string::npos) << ranks.out;
  EXPECT_EQ(x.history("ranks"), reference);
  // One rank alone evaluates on threads.
  auto alone = run_shell(mpirun("-np 1 ") + BOODLE_CLI + " " + x.args("alone") + " --threads 2",
                         x.dir.path());
  ASSERT_EQ(alone.exit_code, 0) << alone.err;
  EXPECT_NE(alone.out.find("evaluator: 2 threads\n"), std::string::npos) << alone.out;
  EXPECT_EQ(x.history("alone"), reference);
#endif
}

#if defined(BOODLE_HAVE_MPI) && defined(BOODLE_HAVE_PAGMO)
// pagmo2's NSGA-II evaluates through our evaluators too: its history with 3 ranks (2 workers) is
// the one of a thread run, front included.
TEST(OptimiseScaleOut, Nsga2UnderMpiGivesTheThreadsHistory) {
  if (!have_mpirun()) GTEST_SKIP() << "mpirun is not installed (Debian: openmpi-bin)";
  const SmallExperiment x;
  json e = json::parse(std::ifstream(x.experiment));
  for (json& t : e["targets"]) t["cells"] = 300;
  e["ga"] = {{"algorithm", "nsga2"}, {"population", 8}, {"generations", 2}, {"seed", 2}};
  e["fitness"] = {{"objectives", {"shape", "cell_count"}}};
  const fs::path file = x.dir / "nsga2.json";
  std::ofstream(file) << e.dump(2);
  auto args = [&](const std::string& run) {
    return "optimise " + file.string() + " --project " + x.project.string() + " --run " + run +
           " --particles 1";
  };
  auto one = boodle_cli(args("one") + " --threads 1", x.dir.path());
  ASSERT_EQ(one.exit_code, 0) << one.err;
  auto ranks = run_shell(mpirun("-np 3 ") + BOODLE_CLI + " " + args("ranks"), x.dir.path());
  ASSERT_EQ(ranks.exit_code, 0) << ranks.err;
  EXPECT_NE(ranks.out.find("evaluator: MPI, 2 workers\n"), std::string::npos) << ranks.out;
  const json reference = x.history("one");
  ASSERT_EQ(reference.size(), 2u);
  ASSERT_TRUE(reference[1].contains("front"));
  EXPECT_EQ(x.history("ranks"), reference);
}
#endif

#ifdef BOODLE_HAVE_MPI
TEST(OptimiseScaleOut, AWorkerThatCannotEvaluateEndsTheJob) {
  if (!have_mpirun()) GTEST_SKIP() << "mpirun is not installed (Debian: openmpi-bin)";
  const SmallExperiment x;
  // The workers see another project than the master: they report it and the master ends the
  // job (MPI_Abort) rather than waiting for results that never come.
  const std::string bad = x.args("bad");
  const std::string elsewhere = "optimise " + x.experiment.string() + " --project " +
                                (x.dir / "missing").string() + " --run bad --particles 1";
  auto r = run_shell(
      mpirun("-np 1 ") + BOODLE_CLI + " " + bad + " : -np 2 " + BOODLE_CLI + " " + elsewhere,
      x.dir.path());
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.exit_code, 124) << "timed out: a rank waited forever";
  EXPECT_NE(r.err.find("not a Boodle project"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("cannot evaluate"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("ending the job"), std::string::npos) << r.err;
  // Workers that prepared with other settings are caught by the setup's fingerprint.
  auto other = run_shell(mpirun("-np 1 ") + BOODLE_CLI + " " + x.args("other") + " : -np 2 " +
                             BOODLE_CLI + " " + x.args("other") + " --seed 7",
                         x.dir.path());
  EXPECT_NE(other.exit_code, 0);
  EXPECT_NE(other.exit_code, 124) << "timed out: a rank waited forever";
  EXPECT_NE(other.err.find("prepared another experiment than rank 0"), std::string::npos)
      << other.err;
}

TEST(OptimiseScaleOut, AMasterThatFailsStopsItsWorkers) {
  if (!have_mpirun()) GTEST_SKIP() << "mpirun is not installed (Debian: openmpi-bin)";
  const SmallExperiment x;
  auto first = run_shell(mpirun("-np 3 ") + BOODLE_CLI + " " + x.args("taken"), x.dir.path());
  ASSERT_EQ(first.exit_code, 0) << first.err;
  // The run exists: rank 0 refuses after the workers prepared, and tells them to stop.
  auto again = run_shell(mpirun("-np 3 ") + BOODLE_CLI + " " + x.args("taken"), x.dir.path());
  EXPECT_EQ(again.exit_code, 1) << again.err;
  EXPECT_NE(again.err.find("boodle: rank 0: error: --run taken"), std::string::npos) << again.err;
  EXPECT_EQ(again.err.find("rank 1: error"), std::string::npos) << again.err;
}
#endif

}  // namespace
}  // namespace boodle
