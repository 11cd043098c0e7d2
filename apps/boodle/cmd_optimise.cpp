/// `boodle optimise` (a GA run of an experiment on a project) and `boodle runs list|show`.

#include <fmt/format.h>

#include <cstdio>
#include <exception>
#include <memory>
#include <string>

#include "boodle/app/optimise.hpp"
#include "boodle/core/progress.hpp"
#include "boodle/optimize/mpi.hpp"
#include "commands.hpp"
#include "state_args.hpp"

namespace boodle::cli {

namespace {

struct OptimiseArgs {
  std::string experiment;
  std::string project;
  std::string run;
  std::string resume;
  std::string algorithm;  ///< "" : the experiment's
  bool replace = false;
  int generations = -1, population = -1, threads = 0;
  long long seed = -1, particles = -1;
};

/// One row of the generation table: generation, best and mean F, the best genome's cells at each
/// target, genomes per second.
void print_generation(const optimize::GenerationReport& r, const app::PreparedExperiment& p,
                      bool header) {
  if (header) {
    std::printf("%4s %8s %8s", "gen", "best", "mean");
    for (const auto& t : p.setup.targets)
      std::printf(" %9s", fmt::format("cells@{:g}s", t.time_s).c_str());
    std::printf(" %9s %10s\n", "genomes/s", "diverged");
  }
  const optimize::Evaluation& best = r.evaluations[r.best];
  std::printf("%4lld %8.4f %8.4f", static_cast<long long>(r.generation), r.best_fitness,
              r.mean_fitness);
  for (const auto& t : best.targets) std::printf(" %9lld", static_cast<long long>(t.cells));
  std::size_t diverged = 0;
  for (const auto& e : r.evaluations) diverged += e.diverged.empty() ? 0 : 1;
  std::printf(" %9.2f %6zu/%zu\n", static_cast<double>(r.genomes.size()) / std::max(r.wall_s, 1e-9),
              diverged, r.genomes.size());
  std::fflush(stdout);
}

Expected<app::OptimiseRequest> make_request(const OptimiseArgs& a) {
  app::OptimiseRequest request;
  request.resume = !a.resume.empty();
  if (!request.resume && a.experiment.empty())
    return make_error(ErrorCode::kInvalidArgument, "optimise", "no experiment file",
                      "boodle optimise EXPERIMENT --project DIR, or --resume NAME");
  request.experiment = a.experiment;
  request.project = a.project;
  request.run = request.resume ? a.resume : a.run;
  request.replace = a.replace;
  if (a.algorithm == "binary") request.overrides.algorithm = optimize::Algorithm::kBinary;
  if (a.algorithm == "nsga2") request.overrides.algorithm = optimize::Algorithm::kNsga2;
  if (a.algorithm == "cmaes") request.overrides.algorithm = optimize::Algorithm::kCmaes;
  if (a.generations >= 0) request.overrides.generations = a.generations;
  if (a.population >= 0) request.overrides.population = a.population;
  if (a.seed >= 0) request.overrides.seed = static_cast<std::uint64_t>(a.seed);
  if (a.particles >= 0) request.overrides.particles = a.particles;
  request.threads = a.threads;
  // The header once per call, before a resumed run's first row too (the lambda owns the flag).
  request.on_generation = [header = true](const optimize::GenerationReport& r,
                                          const app::PreparedExperiment& p) mutable {
    print_generation(r, p, header);
    header = false;
  };
  return request;
}

/// "boodle: rank K: error: <message>" on stderr (every rank of an MPI job reports its own
/// errors); returns exit code 1.
int report_on_rank(int rank, const Error& error) {
  std::fprintf(stderr, "boodle: rank %d: error: %s\n", rank, error.message().c_str());
  return 1;
}

/// The GA on this process (rank 0 under mpirun) with `evaluator`, described as `evaluator_name`;
/// errors are reported with `rank`'s prefix (-1: none).
int run_master(app::OptimiseRequest request, optimize::Evaluator& evaluator,
               const std::string& evaluator_name, const std::string& project, int rank) {
  std::printf("evaluator: %s\n", evaluator_name.c_str());
  std::fflush(stdout);
  request.evaluator = &evaluator;
  auto progress = make_console_progress(stderr);
  auto r = app::optimise(request, progress.get());
  if (!r) return rank < 0 ? report(r.error()) : report_on_rank(rank, r.error());
  std::printf("run %s: %lld generations (%lld evaluated now) in %.1f s; best F %.4f\n",
              r->run.c_str(), static_cast<long long>(r->generations),
              static_cast<long long>(r->evaluated), r->wall_s, r->best_fitness);
  std::printf("show it: boodle runs show %s --project %s\n", r->run.c_str(), project.c_str());
  return 0;
}

int run_on_threads(const app::OptimiseRequest& request, const std::string& project) {
  optimize::ThreadEvaluator threads(request.threads);
  const int n = threads.threads();
  return run_master(request, threads, std::to_string(n) + (n == 1 ? " thread" : " threads"),
                    project, -1);
}

#if BOODLE_HAVE_MPI
/// A worker rank: the same preparation as the master's (app::prepare_run writes nothing), then
/// genomes until the master says stop.
int run_worker(const optimize::MpiSession& mpi, const app::OptimiseRequest& request) {
  auto prepared = app::prepare_run(request);
  if (!prepared) {
    report_on_rank(mpi.rank(), prepared.error());
    optimize::refuse_mpi_work(mpi, prepared.error().message());
    return 1;
  }
  if (auto ok = optimize::run_mpi_worker(mpi, prepared->setup); !ok)
    return report_on_rank(mpi.rank(), ok.error());
  return 0;
}

/// Under mpirun: rank 0 runs the GA with the MPI evaluator, the others evaluate. One rank alone
/// uses threads. An exception (a bug, memory) on any rank is reported there and ends the job,
/// since the other ranks may be waiting on this one.
int run_under_mpirun(const app::OptimiseRequest& request, const std::string& project) {
  optimize::MpiSession mpi;
  try {
    if (mpi.size() == 1) return run_on_threads(request, project);
    if (mpi.rank() != 0) return run_worker(mpi, request);
    optimize::MpiEvaluator evaluator(mpi);
    const int workers = evaluator.workers();
    const int rc = run_master(
        request, evaluator,
        "MPI, " + std::to_string(workers) + (workers == 1 ? " worker" : " workers"), project, 0);
    evaluator.stop_workers();
    return rc;
  } catch (const std::exception& e) {
    report_on_rank(mpi.rank(), make_error(ErrorCode::kInternal, "",
                                          std::string("internal error: ") + e.what()));
    mpi.abort(1);
  }
}
#else
int run_under_mpirun(const app::OptimiseRequest& request, const std::string& project) {
  const optimize::MpirunEnvironment env = optimize::mpirun_environment();
  if (env.size <= 1) return run_on_threads(request, project);
  // Each rank would run the whole GA on its own and write the same run.
  return report_on_rank(
      env.rank, make_error(ErrorCode::kUnsupported, "mpirun -np " + std::to_string(env.size),
                           "this boodle was built without MPI (BOODLE_WITH_MPI=OFF, or no MPI "
                           "found)",
                           "a boodle built with Open MPI (libopenmpi-dev), or no mpirun"));
}
#endif

int run_optimise(const OptimiseArgs& a) {
  auto request = make_request(a);
  if (!request) return report(request.error());
  // MPI only under mpirun: a plain `boodle optimise` never initialises it.
  if (optimize::mpirun_environment().started) return run_under_mpirun(*request, a.project);
  return run_on_threads(*request, a.project);
}

struct RunsArgs {
  std::string project, name;
  bool json = false;
};

int run_runs_list(const RunsArgs& a) {
  auto runs = app::list_runs(a.project);
  if (!runs) return report(runs.error());
  if (a.json) {
    nlohmann::json list = nlohmann::json::array();
    for (const auto& r : *runs) list.push_back(store::to_json(r));
    print_json(list);
    return 0;
  }
  if (runs->empty()) std::printf("no runs in %s\n", a.project.c_str());
  for (const auto& r : *runs)
    std::printf("%-24s %-9s %4lld generations  updated %s\n", r.name.c_str(), r.status.c_str(),
                static_cast<long long>(r.generations_done), r.updated_utc.c_str());
  return 0;
}

int run_runs_show(const RunsArgs& a) {
  auto run = app::show_run(a.project, a.name);
  if (!run) return report(run.error());
  if (a.json) {
    print_json(*run);
    return 0;
  }
  std::printf("run %s (%s), %lld generations\n", a.name.c_str(),
              (*run)["status"].get<std::string>().c_str(),
              static_cast<long long>((*run)["generations_done"].get<std::int64_t>()));
  std::printf("%4s %8s %8s  best genome\n", "gen", "best", "mean");
  for (const auto& g : (*run)["generations"]) {
    const auto& best = g["genomes"][g["best"].get<std::size_t>()];
    std::printf("%4lld %8.4f %8.4f  %s\n", static_cast<long long>(g["generation"].get<std::int64_t>()),
                g["best_fitness"].get<double>(), g["mean_fitness"].get<double>(),
                best["bits"].get<std::string>().c_str());
  }
  // NSGA-II: the last generation's non-dominated front (shape, count error, cells per target).
  const nlohmann::json& generations = (*run)["generations"];
  if (!generations.empty() && generations.back().contains("front")) {
    std::printf("non-dominated front after generation %lld:\n%8s %11s  cells per target\n",
                static_cast<long long>(generations.back()["generation"].get<std::int64_t>()),
                "F", "count error");
    for (const nlohmann::json& m : generations.back()["front"])
      std::printf("%8.4f %11.4f  %s\n", m["shape"].get<double>(), m["count_error"].get<double>(),
                  m["cells"].dump().c_str());
  }
  return 0;
}

constexpr const char* kOptimiseExamples =
    "Examples:\n"
    "  boodle demo-project --out demo-out\n"
    "  boodle optimise scenes/mock-experiment.json --project demo-out/project --run quick \\\n"
    "      --generations 3 --population 8 --particles 1\n"
    "  boodle optimise --resume quick --project demo-out/project\n"
    "  boodle optimise scenes/mock-experiment.json --project demo-out/project --run front \\\n"
    "      --algorithm nsga2 --generations 3 --population 8 --particles 1   # a front (pagmo2)\n"
    "  boodle runs show quick --project demo-out/project --json\n"
    "  mpirun -np 3 boodle optimise scenes/mock-experiment.json --project demo-out/project \\\n"
    "      --run cluster --particles 1     # rank 0 breeds, ranks 1-2 evaluate\n"
    "Each generation is stored (with the GA's checkpoint) as soon as it is evaluated: a run that\n"
    "was stopped or killed continues with --resume, to the same result.\n"
    "Algorithms (the experiment's \"ga\" keys; docs/optimise.md):\n"
    "  binary  the paper's bit-string GA (default): selection, tournament_size, crossover,\n"
    "          crossover_rate [0, 1] (0.9), mutation_rate per bit (< 0: 1 / bits), elitism (1)\n"
    "  nsga2   pagmo2 NSGA-II over (shape F, cell-count error); population a multiple of 4, >= 8;\n"
    "          crossover_rate [0, 1) (0.9, SBX), mutation_rate per gene (< 0: 1 / free genes),\n"
    "          eta_c (10) and eta_m (50): SBX and polynomial-mutation distribution indices,\n"
    "          unitless, [1, 100] (larger: children nearer their parents)\n"
    "  cmaes   pagmo2 CMA-ES on the scalar fitness; population >= 5; sigma0 (0.5): the first\n"
    "          step as a fraction of each gene's range, (0, 1]\n"
    "nsga2 and cmaes need a build with pagmo2 (libpagmo-dev, BOODLE_WITH_PAGMO=ON).";

constexpr const char* kRunsExamples =
    "Examples:\n"
    "  boodle runs list --project demo-out/project\n"
    "  boodle runs show quick --project demo-out/project --json";

}  // namespace

void register_optimise(CLI::App& root, Registry& registry) {
  auto args = std::make_shared<OptimiseArgs>();
  auto* sub = add_command(
      root, registry, args, run_optimise, kOptimiseExamples, "optimise",
      "Fit cell parameters to target states with the paper's time-dependent genetic algorithm "
      "(experiment JSON, see docs/optimise.md): each genome runs from the initial state through "
      "the target times and is scored by convex-hull distance.");
  sub->add_option("experiment", args->experiment, "Experiment file, e.g. scenes/mock-experiment.json");
  sub->add_option("--project", args->project, "Project folder")->required();
  sub->add_option("--run", args->run, "Name of the run (default: the experiment's name)");
  sub->add_option("--resume", args->resume, "Continue this run from its last stored generation");
  sub->add_flag("--replace", args->replace, "Replace a stored run of the same name");
  sub->add_option("--algorithm", args->algorithm,
                  "binary (the paper's GA), nsga2 (pagmo2: shape and cell-count error) or cmaes "
                  "(pagmo2: the scalar fitness); default: the experiment's ga.algorithm")
      ->check(CLI::IsMember({"binary", "nsga2", "cmaes"}));
  sub->add_option("--generations", args->generations, "Generations (default: the experiment's)")
      ->check(CLI::Range(1, 1000000));
  sub->add_option("--population", args->population, "Genomes per generation")
      ->check(CLI::Range(2, 1000000));
  sub->add_option("--threads", args->threads,
                  "Genomes evaluated at once (0 = all cores); under mpirun with N > 1 ranks, N - 1 "
                  "worker ranks evaluate one genome each instead")
      ->capture_default_str()
      ->check(CLI::Range(0, 1024));
  sub->add_option("--seed", args->seed, "Seed of the GA and the worlds")
      ->check(CLI::Range(0LL, 1LL << 62));
  sub->add_option("--particles", args->particles,
                  "Particles per cell of every type (1: fast centre-based screening)")
      ->check(CLI::Range(1LL, 1024LL));
}

void register_runs(CLI::App& root, Registry& registry) {
  auto* runs = root.add_subcommand("runs", "List and show the project's optimisation runs");
  runs->require_subcommand(1);
  auto list_args = std::make_shared<RunsArgs>();
  auto* list = add_command(*runs, registry, list_args, run_runs_list, kRunsExamples, "list",
                           "List the runs: name, status, generations");
  list->add_option("--project", list_args->project, "Project folder")->required();
  list->add_flag("--json", list_args->json, "Print JSON");
  auto show_args = std::make_shared<RunsArgs>();
  auto* show = add_command(*runs, registry, show_args, run_runs_show, kRunsExamples, "show",
                           "Show a run: its generations (best and mean fitness, every genome)");
  show->add_option("name", show_args->name, "The run")->required();
  show->add_option("--project", show_args->project, "Project folder")->required();
  show->add_flag("--json", show_args->json,
                 "Print JSON: the run, its experiment and \"generations\" (every genome's bits and "
                 "fitness terms per target)");
}

}  // namespace boodle::cli
