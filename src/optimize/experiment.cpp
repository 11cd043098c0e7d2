/// Experiment file -> Experiment (read_experiment), and the experiment's genotype over its scene
/// (make_experiment_genotype). Schema: docs/optimise.md, "Experiment files".

#include "boodle/optimize/experiment.hpp"

#include <algorithm>
#include <cmath>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>

#include "boodle/core/fs.hpp"
#include "boodle/core/json_reader.hpp"

namespace boodle::optimize {

namespace {

using json = nlohmann::json;

constexpr const char* kTopKeys =
    "boodle_experiment, name, description, scene, initial, tissue_collider, targets, genome, "
    "ga, fitness";

std::string fmt(double v) {
  std::ostringstream o;
  o << v;
  return o.str();
}

void read_state_name(JsonReader& r, StateName& out) {
  r.string("series", out.series, true);
  std::int64_t index = -1;
  if (!r.has("index")) r.fail(r.at("index"), "missing", "an integer >= 0");
  r.integer("index", index);
  if (!r.failed() && index < 0) r.fail(r.at("index"), std::to_string(index), "an integer >= 0");
  out.index = index;
}

void read_targets(JsonReader& r, std::vector<TargetSpec>& targets) {
  r.each("targets", true, [&](JsonReader& t) {
    TargetSpec spec;
    read_state_name(t, spec.state);
    t.string("selection", spec.selection);
    t.number("time_s", spec.time_s, true);
    t.number("weight", spec.weight);
    std::int64_t cells = -1;
    t.integer("cells", cells);
    if (t.has("cells")) spec.cells = cells;
    t.finish("series, index, selection, time_s, weight, cells");
    if (t.failed()) return;
    const double previous = targets.empty() ? 0 : targets.back().time_s;
    if (!std::isfinite(spec.time_s) || spec.time_s <= previous)
      t.fail(t.at("time_s"), fmt(spec.time_s),
             "a time after " + fmt(previous) + " s (targets in increasing time order)");
    else if (!std::isfinite(spec.weight) || spec.weight < 0)
      t.fail(t.at("weight"), fmt(spec.weight), "a number >= 0");
    else if (spec.cells && *spec.cells < 1)
      t.fail(t.at("cells"), std::to_string(*spec.cells), "an expected cell count >= 1");
    targets.push_back(std::move(spec));
  });
  if (!r.failed() && targets.empty()) r.fail(r.at("targets"), "is empty", "at least one target");
}

void read_genome(JsonReader& r, GenomeSettings& g) {
  if (const json* types = r.array("table1_types")) {
    for (std::size_t i = 0; i < types->size(); ++i) {
      if (!(*types)[i].is_string())
        return r.fail(r.at("table1_types") + "/" + std::to_string(i), "not a string",
                      "a cell type name");
      g.table1_types.push_back((*types)[i].get<std::string>());
    }
  }
  if (const json* frozen = r.typed("frozen", false, "an object of gene: value",
                                   [](const json& x) { return x.is_object(); })) {
    for (auto it = frozen->begin(); it != frozen->end(); ++it) {
      if (!it->is_number() && !it->is_boolean())
        return r.fail(r.at("frozen") + "/" + json_detail::escape_pointer(it.key()),
                      "is " + std::string(it->type_name()), "a number (switches: true or false)");
      g.frozen.push_back({it.key(), it->is_boolean() ? (it->get<bool>() ? 1.0 : 0.0)
                                                     : it->get<double>()});
    }
  }
  r.each("genes", false, [&](JsonReader& e) {
    ExtraGene gene;
    e.string("path", gene.path, true);
    std::int64_t bits = gene.bits;
    e.integer("bits", bits);
    gene.bits = static_cast<int>(std::clamp<std::int64_t>(bits, -1, 64));
    e.number("min", gene.min);
    e.number("max", gene.max);
    e.finish("path, bits, min, max");
    g.extra.push_back(std::move(gene));
  });
  r.finish("table1_types, frozen, genes");
}

/// Keys of the ga object that only one algorithm reads: given for another, they are errors.
void check_algorithm_keys(JsonReader& r, Algorithm algorithm) {
  struct Only {
    const char* key;
    Algorithm algorithm;
  };
  static constexpr Only kOnly[] = {
      {"selection", Algorithm::kBinary}, {"tournament_size", Algorithm::kBinary},
      {"crossover", Algorithm::kBinary}, {"elitism", Algorithm::kBinary},
      {"eta_c", Algorithm::kNsga2},      {"eta_m", Algorithm::kNsga2},
      {"sigma0", Algorithm::kCmaes}};
  for (const Only& o : kOnly) {
    if (r.failed() || o.algorithm == algorithm || !r.has(o.key)) continue;
    r.fail(r.at(o.key), "is set for algorithm \"" + std::string(algorithm_name(algorithm)) + "\"",
           "a key of algorithm \"" + std::string(algorithm_name(o.algorithm)) + "\" only");
  }
}

void read_ga(JsonReader& r, GaSettings& ga) {
  std::int64_t population = ga.population, generations = ga.generations,
               tournament = ga.tournament_size, elitism = ga.elitism, seed = 1;
  if (auto a = r.choice("algorithm", {"binary", "nsga2", "cmaes"}, "binary, nsga2 or cmaes"))
    ga.algorithm = static_cast<Algorithm>(*a);
  r.integer("population", population);
  r.integer("generations", generations);
  if (auto s = r.choice("selection", {"tournament", "rank"}, "tournament or rank"))
    ga.selection = static_cast<Selection>(*s);
  r.integer("tournament_size", tournament);
  if (auto c = r.choice("crossover", {"one_point", "two_point", "uniform"},
                        "one_point, two_point or uniform"))
    ga.crossover = static_cast<Crossover>(*c);
  r.number("crossover_rate", ga.crossover_rate);
  r.number("mutation_rate", ga.mutation_rate);
  r.integer("elitism", elitism);
  r.number("eta_c", ga.eta_c);
  r.number("eta_m", ga.eta_m);
  r.number("sigma0", ga.sigma0);
  r.integer("seed", seed);
  r.finish(
      "algorithm, population, generations, selection, tournament_size, crossover, "
      "crossover_rate, mutation_rate, elitism, eta_c, eta_m, sigma0, seed");
  check_algorithm_keys(r, ga.algorithm);
  // Narrowed for GaSettings; out-of-range values stay out of range, so check() names them.
  auto narrow = [](std::int64_t v) {
    return static_cast<int>(std::clamp<std::int64_t>(v, -1, 1'000'000'000));
  };
  ga.population = narrow(population);
  ga.generations = narrow(generations);
  ga.tournament_size = narrow(tournament);
  ga.elitism = narrow(elitism);
  if (!r.failed() && seed < 0) r.fail(r.at("seed"), std::to_string(seed), "an integer >= 0");
  ga.seed = static_cast<std::uint64_t>(seed);
}

void read_fitness(JsonReader& r, FitnessSettings& f) {
  std::int64_t samples = f.samples, segments = f.segments;
  r.integer("samples", samples);
  if (auto a = r.choice("aggregation", {"weighted_mean", "min", "last"},
                        "weighted_mean, min or last"))
    f.aggregation = static_cast<Aggregation>(*a);
  if (const json* objectives = r.array("objectives")) {
    f.objectives.clear();
    for (std::size_t i = 0; i < objectives->size(); ++i) {
      const json& o = (*objectives)[i];
      const std::string ptr = r.at("objectives") + "/" + std::to_string(i);
      if (o == "shape")
        f.objectives.push_back(Objective::kShape);
      else if (o == "cell_count")
        f.objectives.push_back(Objective::kCellCount);
      else
        return r.fail(ptr, o.dump(), "\"shape\" or \"cell_count\"");
    }
  }
  r.number("divergence_factor", f.divergence_factor);
  r.integer("segments", segments);
  r.number("rating_weight", f.rating_weight);
  r.finish("samples, aggregation, objectives, divergence_factor, segments, rating_weight");
  if (r.failed()) return;
  if (samples < 16 || samples > 1'000'000)
    return r.fail(r.at("samples"), std::to_string(samples), "an integer in [16, 1000000]");
  if (segments < 0 || segments > 100'000)
    return r.fail(r.at("segments"), std::to_string(segments), "an integer in [0, 100000]");
  if (!(f.divergence_factor > 1) || !std::isfinite(f.divergence_factor))
    return r.fail(r.at("divergence_factor"), fmt(f.divergence_factor), "a number > 1");
  if (!(f.rating_weight >= 0 && f.rating_weight <= 1))
    return r.fail(r.at("rating_weight"), fmt(f.rating_weight), "a number in [0, 1]");
  if (f.objectives.empty() || f.objectives.front() != Objective::kShape ||
      (f.objectives.size() == 2 && f.objectives[1] != Objective::kCellCount) ||
      f.objectives.size() > 2)
    return r.fail(r.at("objectives"), json(f.objectives.size()).dump() + " entries",
                  "[\"shape\"] or [\"shape\", \"cell_count\"]");
  f.samples = static_cast<int>(samples);
  f.segments = static_cast<int>(segments);
}

}  // namespace

Expected<Experiment> parse_experiment(const json& j, std::string origin,
                                      const std::filesystem::path& base_dir) {
  Experiment e;
  e.origin = std::move(origin);
  std::optional<Error> error;
  JsonReader r(j, "", e.origin, error);
  std::int64_t version = 0;
  if (!r.has("boodle_experiment"))
    r.fail("/boodle_experiment", "missing", "\"boodle_experiment\": 1");
  r.integer("boodle_experiment", version);
  if (!r.failed() && version != 1)
    r.fail("/boodle_experiment", std::to_string(version), "version 1");
  r.string("name", e.name);
  r.string("description", e.description);
  std::string scene;
  r.string("scene", scene, true);
  if (!scene.empty()) e.scene = base_dir / scene;
  if (const json* initial = r.get("initial")) {
    JsonReader ri = r.child(*initial, "/initial");
    read_state_name(ri, e.initial);
    ri.finish("series, index");
  } else {
    r.fail("/initial", "missing", "{\"series\": ..., \"index\": ...}");
  }
  r.boolean("tissue_collider", e.tissue_collider);
  read_targets(r, e.targets);
  auto section = [&](const char* key, auto read) {
    if (const json* v = r.get(key)) {
      JsonReader rs = r.child(*v, std::string("/") + key);
      read(rs);
    }
  };
  section("genome", [&](JsonReader& rs) { read_genome(rs, e.genome); });
  section("ga", [&](JsonReader& rs) { read_ga(rs, e.ga); });
  section("fitness", [&](JsonReader& rs) { read_fitness(rs, e.fitness); });
  r.finish(kTopKeys);
  if (error) return *error;
  if (auto ok = check_algorithm(e, e.origin); !ok) return ok.error();
  return e;
}

Expected<void> check_algorithm(const Experiment& e, std::string_view where) {
  const std::string at(where);
  if (auto ok = check(e.ga, at + "#/ga"); !ok) return ok.error();
  if (e.ga.algorithm != Algorithm::kNsga2) return ok();
  const std::vector<Objective>& o = e.fitness.objectives;
  if (std::find(o.begin(), o.end(), Objective::kCellCount) == o.end())
    return make_error(ErrorCode::kInvalidArgument, at + "#/fitness/objectives",
                      "has no \"cell_count\" for algorithm \"nsga2\"",
                      "[\"shape\", \"cell_count\"]: NSGA-II's two objectives");
  if (std::none_of(e.targets.begin(), e.targets.end(),
                   [](const TargetSpec& t) { return t.cells.has_value(); }))
    return make_error(ErrorCode::kInvalidArgument, at + "#/targets",
                      "no target has an expected cell count (\"cells\")",
                      "at least one target with \"cells\", the cell-count objective of nsga2");
  return ok();
}

Expected<Experiment> read_experiment(const std::filesystem::path& file) {
  auto text = read_file(file);
  if (!text) return text.error();
  auto j = parse_json(*text, file.string(), "a JSON experiment document");
  if (!j) return j.error();
  return parse_experiment(*j, file.string(), file.parent_path());
}

namespace {

/// The frozen entry of gene `path` of a type (a full path wins over a Table 1 key), or null.
const FrozenGene* frozen_entry(const GenomeSettings& g, const std::string& type_prefix,
                               const std::string& path) {
  const FrozenGene* by_key = nullptr;
  for (const FrozenGene& f : g.frozen) {
    if (f.key == path) return &f;
    if (type_prefix + f.key == path) by_key = &f;
  }
  return by_key;
}

}  // namespace

Expected<Genotype> make_experiment_genotype(const Experiment& experiment,
                                            const sim::SceneSpec& scene) {
  const std::string where = experiment.origin + "#/genome";
  const GenomeSettings& g = experiment.genome;
  std::vector<std::string> types = g.table1_types;
  if (types.empty())
    for (const sim::CellTypeSpec& t : scene.cell_types) types.push_back(t.name);
  std::vector<Gene> genes;
  for (std::size_t i = 0; i < types.size(); ++i) {
    if (!scene.cell_type(types[i]))
      return make_error(ErrorCode::kInvalidArgument,
                        where + "/table1_types/" + std::to_string(i),
                        "cell type '" + types[i] + "' is not in the scene " + scene.origin,
                        "a cell type of the scene or the initial state");
    const std::string prefix = "cell_types/" + json_detail::escape_pointer(types[i]) + "/";
    for (Gene gene : table1_genes(types[i])) {
      if (const FrozenGene* f = frozen_entry(g, prefix, gene.path)) {
        if (!(f->value >= gene.min && f->value <= gene.max))
          return make_error(ErrorCode::kInvalidArgument,
                            where + "/frozen/" + json_detail::escape_pointer(f->key),
                            gene.path + " frozen at " + fmt(f->value),
                            "a value in [" + fmt(gene.min) + ", " + fmt(gene.max) + "]");
        gene.frozen = f->value;
        gene.bits = 0;
      }
      genes.push_back(std::move(gene));
    }
  }
  // Every frozen key must name a gene.
  for (const FrozenGene& f : g.frozen) {
    const bool used = std::any_of(genes.begin(), genes.end(), [&](const Gene& gene) {
      return gene.path == f.key || gene.path.ends_with("/" + f.key);
    });
    if (!used)
      return make_error(ErrorCode::kInvalidArgument,
                        where + "/frozen/" + json_detail::escape_pointer(f.key),
                        "'" + f.key + "' is not a gene of the genome",
                        "a Table 1 key (cohesion_distance, ..., morphogen_reaction) or a gene path");
  }
  const std::vector<sim::SpecParameter> params = sim::optimisable_parameters(scene);
  for (std::size_t i = 0; i < g.extra.size(); ++i) {
    const ExtraGene& x = g.extra[i];
    const std::string ptr = where + "/genes/" + std::to_string(i);
    auto p = std::find_if(params.begin(), params.end(),
                          [&](const sim::SpecParameter& s) { return s.path == x.path; });
    if (p == params.end()) {
      std::string known;
      for (const sim::SpecParameter& s : params) known += (known.empty() ? "" : ", ") + s.path;
      return make_error(ErrorCode::kInvalidArgument, ptr + "/path",
                        "'" + x.path + "' is not an optimisable parameter of the scene",
                        "one of: " + known);
    }
    Gene gene{x.path, p->kind, x.min.value_or(p->min), x.max.value_or(p->max), x.bits};
    if (gene.min < p->min || gene.max > p->max)
      return make_error(ErrorCode::kInvalidArgument, ptr,
                        "range [" + fmt(gene.min) + ", " + fmt(gene.max) + "] leaves the "
                        "parameter's range",
                        "a range within [" + fmt(p->min) + ", " + fmt(p->max) + "]");
    genes.push_back(std::move(gene));
  }
  return make_genotype(std::move(genes), where);
}

}  // namespace boodle::optimize
