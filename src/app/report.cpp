/// A run looked back at (app/report.hpp): its best genome, re-evaluated, written as a report or
/// as a ParaView series. The page itself is report_html.cpp.

#include "boodle/app/report.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <optional>
#include <system_error>

#include "boodle/core/fs.hpp"
#include "boodle/optimize/ga.hpp"
#include "boodle/sim/model.hpp"

namespace boodle::app {

namespace {

using json = nlohmann::json;
namespace opt = boodle::optimize;

/// A stored number equals a computed one (JSON keeps doubles exactly; NaN is stored as null).
bool same(const json& stored, double value) {
  if (stored.is_number()) return stored.get<double>() == value;
  return stored.is_null() && std::isnan(value);
}

/// Whether `e` reproduces the stored genome entry `g` (BestPhenotype::reproduced).
bool reproduces(const json& g, const opt::Evaluation& e) {
  if (!same(g.value("shape", json()), e.shape) ||
      !same(g.value("count_error", json()), e.count_error))
    return false;
  if (!g.contains("rating") && !same(g.value("fitness", json()), e.fitness)) return false;
  const json targets = g.value("targets", json::array());
  if (!targets.is_array() || targets.size() != e.targets.size()) return false;
  for (std::size_t k = 0; k < e.targets.size(); ++k) {
    if (targets[k].value("cells", std::int64_t{-1}) != e.targets[k].cells ||
        !same(targets[k].value("f", json()), e.targets[k].f))
      return false;
  }
  return true;
}

/// A run's record and history, its best genome and its experiment as it began.
struct LoadedRun {
  json run;
  BestGenome best;
  std::size_t best_entry = 0;  ///< index into run["generations"]
  PreparedExperiment prepared;
  opt::Bits bits;
};

/// Points `out.best` and `out.best_entry` at the stored genome `chosen` instead of the best.
Expected<void> choose_genome(LoadedRun& out, GenomeRef chosen, const std::string& where) {
  const json& generations = out.run["generations"];
  for (std::size_t i = 0; i < generations.size(); ++i) {
    if (generations[i].value("generation", std::int64_t{-1}) != chosen.generation) continue;
    const json genomes = generations[i].value("genomes", json::array());
    if (!genomes.is_array() || chosen.index >= genomes.size())
      return make_error(ErrorCode::kNotFound, where,
                        fmt::format("generation {} has no genome #{}", chosen.generation,
                                    chosen.index),
                        fmt::format("a genome index below {}", genomes.size()));
    const json f = genomes[chosen.index].value("fitness", json());
    out.best = BestGenome{chosen.generation, chosen.index,
                          genomes[chosen.index].value("bits", std::string()),
                          f.is_number() ? f.get<double>() : std::nan("")};
    out.best_entry = i;
    return {};
  }
  return make_error(ErrorCode::kNotFound, where,
                    fmt::format("has no stored generation {}", chosen.generation),
                    fmt::format("a generation of 0 … {}",
                                static_cast<std::int64_t>(generations.size()) - 1));
}

/// The run, its experiment and the genome to re-evaluate: `chosen`, or the best one.
Expected<LoadedRun> load_run(const std::filesystem::path& project, std::string_view name,
                             Progress* progress, std::optional<GenomeRef> chosen = std::nullopt) {
  LoadedRun out;
  auto shown = show_run(project, name);
  if (!shown) return shown.error();
  out.run = std::move(*shown);
  const std::string where = fmt::format("run '{}' in project '{}'", name, project.string());
  auto best = best_genome(out.run["generations"], where);
  if (!best) {
    if (best.error().code != ErrorCode::kNotFound) return best.error();
    return make_error(ErrorCode::kNotFound, where, "has no generations yet",
                      fmt::format("a run with an evaluated generation (boodle optimise --resume {} "
                                  "--project {})",
                                  name, project.string()));
  }
  out.best = *best;
  const json& generations = out.run["generations"];
  for (std::size_t i = 0; i < generations.size(); ++i)
    if (generations[i].value("generation", std::int64_t{-1}) == out.best.generation)
      out.best_entry = i;
  if (chosen)
    if (auto c = choose_genome(out, *chosen, where); !c) return c.error();
  OptimiseRequest request;
  request.project = project;
  request.run = std::string(name);
  request.resume = true;
  auto prepared = prepare_run(request, progress);
  if (!prepared) return prepared.error();
  out.prepared = std::move(*prepared);
  auto bits = opt::from_text(out.best.bits, out.prepared.setup.genotype.bit_count());
  if (!bits)
    return make_error(
        bits.error().code,
        fmt::format("{}, generation {} genome {}", where, out.best.generation, out.best.index),
        bits.error().message());
  out.bits = std::move(*bits);
  return out;
}

/// A folder that a file can be written into.
Expected<void> check_out_folder(const std::filesystem::path& file) {
  const std::filesystem::path folder =
      file.has_parent_path() ? file.parent_path() : std::filesystem::path(".");
  std::error_code ec;
  if (!std::filesystem::is_directory(folder, ec))
    return make_error(ErrorCode::kIo, file.string(),
                      "its folder " + folder.string() + " does not exist",
                      "an output path in an existing folder");
  return {};
}

}  // namespace

Expected<BestGenome> best_genome(const json& generations, std::string_view where) {
  if (!generations.is_array() || generations.empty())
    return make_error(ErrorCode::kNotFound, std::string(where), "has no generations yet",
                      "a run with an evaluated generation");
  std::optional<BestGenome> best;
  for (const json& g : generations) {
    const json genomes = g.value("genomes", json());
    if (!genomes.is_array() || genomes.empty())
      return make_error(ErrorCode::kFormat, std::string(where), "a generation without genomes",
                        "a history entry with \"genomes\"");
    for (std::size_t i = 0; i < genomes.size(); ++i) {
      const json f = genomes[i].value("fitness", json());
      const double fitness = f.is_number() ? f.get<double>() : -HUGE_VAL;  // NaN ranks last
      // Strictly greater: ties keep the earlier generation, then the lower index.
      if (best && !(fitness > best->fitness)) continue;
      best = BestGenome{g.value("generation", std::int64_t{0}), i,
                        genomes[i].value("bits", std::string()), fitness};
    }
  }
  return *best;
}

namespace {

/// Re-evaluates the loaded run's chosen genome (`what` names it in the progress).
BestPhenotype reevaluate(LoadedRun&& loaded, std::string_view what, Progress* progress) {
  NullProgress quiet;
  Progress& p = progress ? *progress : quiet;
  p.begin(fmt::format("re-evaluate {} (generation {}, #{})", what, loaded.best.generation,
                      loaded.best.index));
  BestPhenotype out;
  out.evaluation = opt::evaluate(loaded.prepared.setup, loaded.bits);
  const json& stored =
      loaded.run["generations"][loaded.best_entry]["genomes"][loaded.best.index];
  out.reproduced = reproduces(stored, out.evaluation);
  p.end(fmt::format("F {:.4f}{}", out.evaluation.fitness,
                    out.reproduced ? " (as stored)" : ": differs from the stored history"));
  out.prepared = std::move(loaded.prepared);
  out.run = std::move(loaded.run);
  out.best = std::move(loaded.best);
  out.bits = std::move(loaded.bits);
  return out;
}

}  // namespace

Expected<BestPhenotype> best_phenotype(const std::filesystem::path& project, std::string_view run,
                                       Progress* progress) {
  auto loaded = load_run(project, run, progress);
  if (!loaded) return loaded.error();
  return reevaluate(std::move(*loaded), "the best genome", progress);
}

Expected<BestPhenotype> genome_phenotype(const std::filesystem::path& project,
                                         std::string_view run, GenomeRef genome,
                                         Progress* progress) {
  auto loaded = load_run(project, run, progress, genome);
  if (!loaded) return loaded.error();
  return reevaluate(std::move(*loaded), "the genome", progress);
}

Expected<ReportResult> write_report(const std::filesystem::path& project, std::string_view run,
                                    const std::filesystem::path& out_html, Progress* progress) {
  if (auto ok = check_out_folder(out_html); !ok) return ok.error();
  auto best = best_phenotype(project, run, progress);
  if (!best) return best.error();
  if (auto ok = write_file_atomic(out_html, report_html(*best)); !ok) return ok.error();
  return ReportResult{out_html, best->best, best->evaluation.fitness, best->reproduced};
}

Expected<ExportBestResult> export_best(const ExportBestRequest& r, Progress* progress) {
  if (r.every < 1)
    return make_error(ErrorCode::kInvalidArgument, "--every", std::to_string(r.every),
                      "a frame interval of at least 1 step");
  auto loaded = load_run(r.project, r.run, progress);
  if (!loaded) return loaded.error();
  const opt::EvalSetup& setup = loaded->prepared.setup;
  auto spec = opt::phenotype_scene(setup, loaded->bits);
  if (!spec) return spec.error();
  auto model = sim::compile(*spec);
  if (!model) return model.error();
  double until_s = 0;
  for (const opt::PreparedTarget& t : setup.targets) until_s = std::max(until_s, t.time_s);
  SimulateRequest request;
  request.out = r.out;
  // The evaluation's steps: it stops at the step whose end is nearest each target time.
  request.steps = std::llround(until_s / model->dt_s);
  request.seed = setup.seed;
  request.threads = r.threads;
  request.every = r.every;
  auto simulated = simulate(*model, request, progress);
  if (!simulated) return simulated.error();
  return ExportBestResult{loaded->best, std::move(*simulated)};
}

}  // namespace boodle::app
