/// The optimiser's workflow (app/optimise.hpp): experiment preparation on a project, GA runs
/// with a checkpoint per generation, run listings.

#include "boodle/app/optimise.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

#include "boodle/app/report.hpp"
#include "boodle/app/simulate.hpp"
#include "boodle/app/state.hpp"
#include "boodle/core/fs.hpp"
#include "boodle/core/hash.hpp"
#include "boodle/core/json_reader.hpp"
#include "boodle/core/rng.hpp"
#include "boodle/optimize/search.hpp"
#include "boodle/scans/scans.hpp"

namespace boodle::app {

namespace {

using json = nlohmann::json;
namespace opt = boodle::optimize;

/// An error of a state an experiment names, at the experiment's field `pointer`.
Error at_field(const opt::Experiment& e, const std::string& pointer, const Error& inner) {
  return make_error(inner.code, e.origin + "#" + pointer, inner.message());
}

/// The target's points: the state's segmented voxels, or those of its selection.
Expected<std::vector<opt::Point3>> target_points(const opt::Experiment& e, std::size_t k,
                                                 const std::filesystem::path& project) {
  const opt::TargetSpec& t = e.targets[k];
  const std::string ptr = "/targets/" + std::to_string(k);
  auto s = open_state(StateRef{project, t.state.series, static_cast<int>(t.state.index)});
  if (!s) return at_field(e, ptr, s.error());
  auto scan = scans::load_scan(s->project, t.state.series, static_cast<int>(t.state.index));
  if (!scan) return at_field(e, ptr, scan.error());
  const preprocess::VoxelCloud& cloud = scan->cloud;
  std::vector<opt::Point3> points;
  auto add = [&](std::size_t i) { points.push_back({cloud.x_um[i], cloud.y_um[i], cloud.z_um[i]}); };
  if (t.selection) {
    auto sel = s->project.load_selection(s->state.id, *t.selection);
    if (!sel) return at_field(e, ptr + "/selection", sel.error());
    for (std::uint32_t v : sel->result.voxels)
      if (v < cloud.size()) add(v);
  } else {
    for (std::size_t i = 0; i < cloud.size(); ++i) add(i);
  }
  if (points.size() < 4)
    return make_error(ErrorCode::kInvalidArgument, e.origin + "#" + ptr,
                      "state " + s->name + (t.selection ? " selection '" + *t.selection + "'" : "") +
                          " has " + std::to_string(points.size()) + " segmented voxels",
                      "a target with segmented voxels (import it with a segmentation)");
  return points;
}

Expected<opt::PreparedTarget> prepare_target(const opt::Experiment& e, std::size_t k,
                                             const std::filesystem::path& project) {
  const opt::TargetSpec& t = e.targets[k];
  auto points = target_points(e, k, project);
  if (!points) return points.error();
  opt::PreparedTarget p;
  p.name = t.state.series + " #" + std::to_string(t.state.index) +
           (t.selection ? " / " + *t.selection : "");
  p.time_s = t.time_s;
  p.weight = t.weight;
  p.expected_cells = t.cells.value_or(0);
  p.voxels = points->size();
  auto hull = opt::convex_hull(*points, e.origin + "#/targets/" + std::to_string(k));
  if (!hull) return hull.error();
  p.hull = std::move(*hull);
  p.sample = opt::sample_surface(p.hull, static_cast<std::size_t>(e.fitness.samples),
                                 hash_key(e.ga.seed, 0x746172676574, k));
  p.size_um = opt::hull_size_um(p.hull);
  return p;
}

Expected<std::string> experiment_hash(const opt::Experiment& e,
                                      const std::filesystem::path& file) {
  Hasher h;
  if (auto ok = hash_file_into(h, file); !ok) return ok.error();
  if (auto ok = hash_file_into(h, e.scene); !ok) return ok.error();
  return h.digest().hex();
}

/// Every gene must be able to take each of its values without making the scene invalid (a
/// morphogen switch in a scene without a field, say): the scene is compiled with all genes at
/// their lowest code, then with each free gene alone at its highest. A failure names the gene,
/// so a user freezes it or fixes the scene before the run, rather than watching every genome
/// that draws it score 0.
Expected<void> check_genes_compile(const opt::Experiment& e, const opt::EvalSetup& setup) {
  const opt::Genotype& g = setup.genotype;
  opt::Bits bits(static_cast<std::size_t>(g.bit_count()), 0);
  auto try_compile = [&](const std::string& what) -> Expected<void> {
    auto spec = opt::phenotype_scene(setup, bits);
    auto model = spec ? sim::compile(*spec) : Expected<sim::Model>(spec.error());
    if (model) return ok();
    return make_error(ErrorCode::kInvalidArgument, e.origin + "#/genome",
                      what + " makes the scene invalid: " + model.error().message(),
                      "genes whose every value the scene accepts (freeze this one, or change the "
                      "scene)");
  };
  if (auto ok = try_compile("the genome with every gene at its lowest value"); !ok) return ok;
  for (const opt::Gene& gene : g.genes()) {
    if (gene.frozen) continue;
    std::fill(bits.begin(), bits.end(), 0);
    std::fill(bits.begin() + gene.offset, bits.begin() + gene.offset + gene.bits, 1);
    if (auto ok = try_compile("gene " + gene.path + " at " + fmt::format("{}", gene.max)); !ok)
      return ok;
  }
  return ok();
}

void apply(const ExperimentOverrides& o, opt::Experiment& e) {
  if (o.algorithm) e.ga.algorithm = *o.algorithm;
  if (o.generations) e.ga.generations = *o.generations;
  if (o.population) e.ga.population = *o.population;
  if (o.seed) e.ga.seed = *o.seed;
}

}  // namespace

Expected<PreparedExperiment> prepare_experiment(const std::filesystem::path& experiment_file,
                                                const std::filesystem::path& project,
                                                const ExperimentOverrides& overrides,
                                                Progress* progress) {
  NullProgress quiet;
  Progress& p = progress ? *progress : quiet;
  auto e = opt::read_experiment(experiment_file);
  if (!e) return e.error();
  apply(overrides, *e);
  if (auto ok = opt::check_algorithm(
          *e, "--algorithm/--generations/--population/--seed over " + e->origin);
      !ok)
    return ok.error();
  if (overrides.particles && (*overrides.particles < 1 || *overrides.particles > 1024))
    return make_error(ErrorCode::kInvalidArgument, "--particles",
                      std::to_string(*overrides.particles), "1 (centre-based) or 4..1024");
  PreparedExperiment out;
  auto hash = experiment_hash(*e, experiment_file);
  if (!hash) return hash.error();
  out.experiment_hash = *hash;
  ModelRequest request;
  request.scene = e->scene;
  request.state = StateRef{project, e->initial.series, static_cast<int>(e->initial.index)};
  request.tissue_collider = e->tissue_collider;
  auto built = build_spec(request);
  if (!built) return at_field(*e, "/initial", built.error());
  out.initial_name = built->state_name;
  p.begin(fmt::format("prepare {} target hulls", e->targets.size()));
  for (std::size_t k = 0; k < e->targets.size(); ++k) {
    auto t = prepare_target(*e, k, project);
    if (!t) return t.error();
    out.setup.targets.push_back(std::move(*t));
    p.update(static_cast<double>(k + 1) / static_cast<double>(e->targets.size()));
  }
  p.end(fmt::format("{} targets", e->targets.size()));
  auto genotype = opt::make_experiment_genotype(*e, built->spec);
  if (!genotype) return genotype.error();
  out.setup.scene = std::move(built->spec);
  out.setup.genotype = std::move(*genotype);
  out.setup.fitness = e->fitness;
  out.setup.particles = overrides.particles;
  out.setup.seed = e->ga.seed;
  out.setup.initial_cells = static_cast<std::int64_t>(built->state_cells);
  if (auto ok = check_genes_compile(*e, out.setup); !ok) return ok.error();
  out.experiment = std::move(*e);
  return out;
}

namespace {

json genes_json(const opt::Genotype& g) {
  json out = json::array();
  for (const opt::Gene& gene : g.genes()) {
    json j = {{"path", gene.path}, {"min", gene.min}, {"max", gene.max}, {"bits", gene.bits}};
    j["frozen"] = gene.frozen ? json(*gene.frozen) : json(nullptr);
    out.push_back(std::move(j));
  }
  return out;
}

json settings_json(const std::filesystem::path& file, const ExperimentOverrides& o,
                   const PreparedExperiment& p) {
  json s = {{"experiment_file", std::filesystem::absolute(file).lexically_normal().string()},
            {"generations", p.experiment.ga.generations},
            {"population", p.experiment.ga.population},
            {"seed", p.experiment.ga.seed},
            {"genes", genes_json(p.setup.genotype)},
            {"bit_count", p.setup.genotype.bit_count()}};
  s["particles"] = o.particles ? json(*o.particles) : json(nullptr);
  // Only when overridden, so the settings of a binary run read as they always did.
  if (o.algorithm) s["algorithm"] = opt::algorithm_name(*o.algorithm);
  return s;
}

/// The overrides a stored run was started with.
ExperimentOverrides overrides_of(const json& s) {
  ExperimentOverrides o;
  o.generations = s.value("generations", 0);
  o.population = s.value("population", 0);
  o.seed = s.value("seed", std::uint64_t{1});
  if (s.contains("particles") && s["particles"].is_number_integer())
    o.particles = s["particles"].get<std::int64_t>();
  for (opt::Algorithm a : {opt::Algorithm::kBinary, opt::Algorithm::kNsga2, opt::Algorithm::kCmaes})
    if (s.value("algorithm", std::string()) == opt::algorithm_name(a)) o.algorithm = a;
  return o;
}

struct RunStart {
  PreparedExperiment prepared;
  std::unique_ptr<opt::Search> search;
};

Expected<std::unique_ptr<opt::Search>> search_for(const PreparedExperiment& p) {
  return opt::make_search(p.setup, p.experiment.ga, p.experiment.fitness.rating_weight);
}

/// A new run's record in the store, and its first checkpoint.
Expected<RunStart> start_new(const OptimiseRequest& r, PreparedExperiment prepared,
                             store::Project& project) {
  auto search = search_for(prepared);  // before the store changes: pagmo may refuse
  if (!search) return search.error();
  auto existing = project.find_run(prepared.run);
  if (!existing) return existing.error();
  if (*existing && r.replace) {
    if (auto ok = project.delete_run(prepared.run); !ok) return ok.error();
  } else if (*existing)
    return make_error(ErrorCode::kConflict, "--run " + prepared.run,
                      "project " + r.project.string() + " already has a run '" + prepared.run +
                          "'",
                      "a new name (--run NAME), --replace, or --resume " + prepared.run +
                          " to continue it");
  auto text = read_file(r.experiment);
  if (!text) return text.error();
  auto experiment = parse_json(*text, r.experiment.string(), "a JSON experiment document");
  if (!experiment) return experiment.error();
  store::RunRecord record;
  record.name = prepared.run;
  record.experiment_json = experiment->dump();
  record.experiment_hash = prepared.experiment_hash;
  record.settings_json = settings_json(r.experiment, r.overrides, prepared).dump();
  if (auto ok = project.create_run(record); !ok) return ok.error();
  RunStart s;
  s.search = std::move(*search);
  s.prepared = std::move(prepared);
  return s;
}

/// A stored run's search, continued from its checkpoint and history (generation 0 when it has
/// none yet).
Expected<RunStart> start_resume(PreparedExperiment prepared, const store::Project& project) {
  auto search = search_for(prepared);
  if (!search) return search.error();
  auto text = project.run_checkpoint(prepared.run);
  if (!text) return text.error();
  auto generations = project.run_generations(prepared.run);
  if (!generations) return generations.error();
  std::vector<json> history;
  for (const store::GenerationRecord& g : *generations)
    history.push_back(json::parse(g.history_json, nullptr, false));
  const json checkpoint = text->empty() ? json(nullptr) : json::parse(*text, nullptr, false);
  if (auto ok = (*search)->resume(checkpoint, history, "run '" + prepared.run + "' checkpoint");
      !ok)
    return ok.error();
  RunStart s;
  s.search = std::move(*search);
  s.prepared = std::move(prepared);
  return s;
}

std::string eta(double seconds) {
  if (!std::isfinite(seconds) || seconds < 0) return "?";
  const auto s = static_cast<long long>(seconds + 0.5);
  if (s >= 3600) return fmt::format("{}h{:02}m", s / 3600, (s % 3600) / 60);
  if (s >= 60) return fmt::format("{}m{:02}s", s / 60, s % 60);
  return fmt::format("{}s", s);
}

}  // namespace

Expected<PreparedExperiment> prepare_run(const OptimiseRequest& r, Progress* progress) {
  if (!r.resume) {
    auto prepared = prepare_experiment(r.experiment, r.project, r.overrides, progress);
    if (!prepared) return prepared.error();
    prepared->run = r.run.empty() ? prepared->experiment.name : r.run;
    if (prepared->run.empty()) prepared->run = r.experiment.stem().string();
    return prepared;
  }
  if (r.run.empty())
    return make_error(ErrorCode::kInvalidArgument, "--resume", "needs a run name", "--resume NAME");
  auto project = store::Project::open(r.project, store::OpenMode::kOpenExisting);
  if (!project) return project.error();
  auto run = project->load_run(r.run);
  if (!run) return run.error();
  const json settings = json::parse(run->settings_json, nullptr, false);
  const std::filesystem::path file = settings.value("experiment_file", std::string());
  auto prepared = prepare_experiment(file, r.project, overrides_of(settings), progress);
  if (!prepared) return prepared.error();
  if (prepared->experiment_hash != run->experiment_hash)
    return make_error(ErrorCode::kConflict, file.string(),
                      "the experiment or its scene " + prepared->experiment.scene.string() +
                          " changed since run '" + r.run + "' began",
                      "the files as they were, or a new run (--run NEW)");
  prepared->run = r.run;
  return prepared;
}

Expected<OptimiseResult> optimise(const OptimiseRequest& r, Progress* progress) {
  NullProgress quiet;
  Progress& p = progress ? *progress : quiet;
  Stopwatch clock;
  auto prepared = prepare_run(r, progress);
  if (!prepared) return prepared.error();
  auto project = store::Project::open(r.project, store::OpenMode::kOpenExisting);
  if (!project) return project.error();
  auto start = r.resume ? start_resume(std::move(*prepared), *project)
                        : start_new(r, std::move(*prepared), *project);
  if (!start) return start.error();
  const PreparedExperiment& prep = start->prepared;
  const opt::GaSettings& ga = prep.experiment.ga;
  opt::ThreadEvaluator threads(r.threads);
  opt::Evaluator& evaluator = r.evaluator ? *r.evaluator : threads;
  OptimiseResult result;
  result.run = prep.run;
  opt::Search& search = *start->search;
  if (r.resume)
    if (auto ok = project->set_run_status(result.run, "running"); !ok) return ok.error();
  double evaluated_s = 0;
  for (; search.next().generation < ga.generations; ++result.evaluated) {
    const opt::GaCheckpoint& checkpoint = search.next();
    const std::int64_t g = checkpoint.generation;
    if (auto ok = check_stop(progress, "optimise " + result.run, "generation " + std::to_string(g));
        !ok) {
      (void)project->set_run_status(result.run, "cancelled");  // resumable; the stop is the news
      return ok.error();
    }
    const std::size_t n = checkpoint.population.size();
    p.begin(fmt::format("generation {}/{} ({} genomes)", g + 1, ga.generations, n));
    std::size_t finished = 0;
    opt::GenerationReport report = opt::evaluate_generation(
        prep.setup, checkpoint, evaluator,
        [&](std::size_t) { p.update(static_cast<double>(++finished) / static_cast<double>(n)); });
    const opt::Ratings ratings = r.ratings ? r.ratings(report) : opt::Ratings{};
    if (auto ok = search.tell(report, ratings); !ok) return ok.error();
    json history = opt::history_json(report, prep.setup.genotype);
    search.annotate(history);
    if (auto ok = project->append_generation(result.run, {g, history.dump()},
                                             opt::checkpoint_json(search).dump());
        !ok)
      return ok.error();
    evaluated_s += report.wall_s;
    const double per_generation = evaluated_s / static_cast<double>(result.evaluated + 1);
    const std::string front =
        history.contains("front") ? fmt::format(", front of {}", history["front"].size()) : "";
    p.end(fmt::format("best F {:.4f}, mean {:.4f}{}, {:.2f} genomes/s, ETA {}", report.best_fitness,
                      report.mean_fitness, front,
                      static_cast<double>(n) / std::max(report.wall_s, 1e-9),
                      eta(per_generation * static_cast<double>(ga.generations - g - 1))));
    if (r.on_generation) r.on_generation(report, prep);
  }
  if (auto ok = project->set_run_status(result.run, "finished"); !ok) return ok.error();
  // The run's best over every stored generation (a resumed run's earlier ones too), as reports
  // pick it.
  auto stored = show_run(r.project, result.run);
  if (!stored) return stored.error();
  auto best = best_genome((*stored)["generations"], "run '" + result.run + "'");
  if (!best) return best.error();
  result.best_fitness = best->fitness;
  result.best_bits = best->bits;
  auto bits = opt::from_text(best->bits, prep.setup.genotype.bit_count());
  if (bits) result.best_values = prep.setup.genotype.decode(*bits);
  result.generations = search.next().generation;
  result.wall_s = clock.seconds();
  return result;
}

Expected<std::vector<store::RunRecord>> list_runs(const std::filesystem::path& project) {
  auto p = store::Project::open(project, store::OpenMode::kOpenExisting);
  if (!p) return p.error();
  return p->list_runs();
}

Expected<json> show_run(const std::filesystem::path& project, std::string_view run) {
  auto p = store::Project::open(project, store::OpenMode::kOpenExisting);
  if (!p) return p.error();
  auto record = p->load_run(run);
  if (!record) return record.error();
  auto generations = p->run_generations(run);
  if (!generations) return generations.error();
  json out = store::to_json(*record);
  out["experiment"] = json::parse(record->experiment_json, nullptr, false);
  json list = json::array();
  for (const store::GenerationRecord& g : *generations)
    list.push_back(json::parse(g.history_json, nullptr, false));
  out["generations"] = std::move(list);
  return out;
}

}  // namespace boodle::app
