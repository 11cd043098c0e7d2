/// `boodle report` (a run's HTML report) and `boodle export --best` (the best phenotype's
/// ParaView series). The work is app/report.hpp's; this file parses and prints.

#include <cstdio>
#include <memory>
#include <string>

#include "boodle/app/report.hpp"
#include "boodle/core/progress.hpp"
#include "commands.hpp"

namespace boodle::cli {

namespace {

struct ReportArgs {
  std::string name, project, out;
};

/// A warning when the re-evaluation did not give the stored numbers.
void warn_unreproduced(bool reproduced) {
  if (!reproduced)
    std::fprintf(stderr,
                 "boodle: warning: the re-evaluated best genome differs from the stored history "
                 "(the engine changed since the run); the report shows the re-evaluation\n");
}

int run_report(const ReportArgs& a) {
  auto progress = make_console_progress(stderr);
  auto r = app::write_report(a.project, a.name, a.out, progress.get());
  if (!r) return report(r.error());
  warn_unreproduced(r->reproduced);
  std::printf("best genome: generation %lld, #%zu, F %.4f\n",
              static_cast<long long>(r->best.generation), r->best.index, r->best.fitness);
  std::printf("wrote %s\n", r->html.string().c_str());
  return 0;
}

struct ExportArgs {
  std::string name, project, out;
  bool best = false;
  long long every = 10;
  int threads = 0;
};

int run_export(const ExportArgs& a) {
  if (!a.best)
    return report(make_error(ErrorCode::kInvalidArgument, "export", "nothing chosen to export",
                             "--best (the only choice yet)"));
  app::ExportBestRequest request;
  request.project = a.project;
  request.run = a.name;
  request.out = a.out;
  request.every = a.every;
  request.threads = a.threads;
  auto progress = make_console_progress(stderr);
  auto r = app::export_best(request, progress.get());
  if (!r) return report(r.error());
  std::printf("best genome: generation %lld, #%zu, F %.4f\n",
              static_cast<long long>(r->best.generation), r->best.index, r->best.fitness);
  std::printf("%lld steps, final %zu cells; wrote %s and %s\n",
              static_cast<long long>(r->simulation.steps), r->simulation.cells,
              r->simulation.stats_csv.string().c_str(),
              r->simulation.pvd ? r->simulation.pvd->string().c_str() : "no frames");
  return 0;
}

constexpr const char* kReportExamples =
    "Examples:\n"
    "  boodle optimise scenes/mock-experiment.json --project demo-out/project --run quick \\\n"
    "      --generations 4 --population 8 --particles 1\n"
    "  boodle report quick --project demo-out/project --out quick.html\n"
    "The best genome is re-evaluated (the experiment and scene files must be as the run began).";

constexpr const char* kExportExamples =
    "Examples:\n"
    "  boodle export quick --project demo-out/project --best --out quick-best\n"
    "  boodle export quick --project demo-out/project --best --out quick-best --every 5 "
    "--threads 2\n"
    "Open quick-best/sim.pvd in ParaView.";

}  // namespace

void register_report(CLI::App& root, Registry& registry) {
  auto args = std::make_shared<ReportArgs>();
  auto* sub = add_command(
      root, registry, args, run_report, kReportExamples, "report",
      "Write an optimisation run's report: one self-contained HTML file (fitness over "
      "generations, the best genome's cell count, its hulls against the targets' with the "
      "shortest-distance segments, its Table 1 values)");
  sub->add_option("name", args->name, "The run")->required();
  sub->add_option("--project", args->project, "Project folder")->required();
  sub->add_option("--out", args->out, "The HTML file to write, e.g. report.html")->required();
}

void register_export(CLI::App& root, Registry& registry) {
  auto args = std::make_shared<ExportArgs>();
  auto* sub = add_command(root, registry, args, run_export, kExportExamples, "export",
                          "Export a phenotype of an optimisation run as a ParaView series "
                          "(sim.pvd, its frames and stats.csv)");
  sub->add_option("name", args->name, "The run")->required();
  sub->add_option("--project", args->project, "Project folder")->required();
  sub->add_flag("--best", args->best,
                "Export the run's best genome, run to the last target time (required: the only "
                "choice yet)");
  sub->add_option("--out", args->out, "Output folder (created if missing)")->required();
  sub->add_option("--every", args->every, "A frame every this many steps (and the last)")
      ->capture_default_str()
      ->check(CLI::Range(1LL, 1LL << 40));
  sub->add_option("--threads", args->threads, "Threads of the simulation (0 = all cores)")
      ->capture_default_str()
      ->check(CLI::Range(0, 1024));
}

}  // namespace boodle::cli
