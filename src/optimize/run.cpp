/// A generation of a GA run (run.hpp): evaluation, ratings, breeding, history and checkpoints.

#include "boodle/optimize/run.hpp"

#include <algorithm>
#include <chrono>
#include <mutex>
#include <nlohmann/json.hpp>

namespace boodle::optimize {

using json = nlohmann::json;

std::vector<Evaluation> ThreadEvaluator::evaluate(const EvalSetup& setup,
                                                  std::span<const Bits> genomes,
                                                  const std::function<void(std::size_t)>& done) {
  std::vector<Evaluation> out(genomes.size());
  std::mutex progress;
  // Grain 1: each genome is a task, so a slow genome never holds up a chunk of fast ones.
  pool_.run(genomes.size(), 1, [&](std::size_t begin, std::size_t end) {
    for (std::size_t i = begin; i < end; ++i) {
      out[i] = optimize::evaluate(setup, genomes[i]);
      if (done) {
        const std::lock_guard<std::mutex> lock(progress);
        done(i);
      }
    }
  });
  return out;
}

json to_json(const GaCheckpoint& checkpoint) {
  json population = json::array();
  for (const Bits& b : checkpoint.population) population.push_back(to_text(b));
  return {{"generation", checkpoint.generation}, {"population", std::move(population)}};
}

Expected<GaCheckpoint> checkpoint_from_json(const json& j, int bit_count, std::string_view where) {
  auto bad = [&](std::string what) {
    return make_error(ErrorCode::kFormat, std::string(where), std::move(what),
                      "a GA checkpoint {\"generation\", \"population\"}");
  };
  if (!j.is_object() || !j.contains("generation") || !j["generation"].is_number_integer() ||
      !j.contains("population") || !j["population"].is_array())
    return bad("a malformed checkpoint");
  GaCheckpoint c;
  c.generation = j["generation"].get<std::int64_t>();
  for (const json& g : j["population"]) {
    if (!g.is_string()) return bad("a genome that is not a string");
    auto bits = from_text(g.get<std::string>(), bit_count);
    if (!bits) return bits.error();
    c.population.push_back(std::move(*bits));
  }
  if (c.generation < 0 || c.population.empty()) return bad("an empty checkpoint");
  return c;
}

namespace {

void rank(GenerationReport& r) {
  r.best = 0;
  double sum = 0;
  for (std::size_t i = 0; i < r.fitness.size(); ++i) {
    sum += r.fitness[i];
    if (r.fitness[i] > r.fitness[r.best]) r.best = i;
  }
  r.best_fitness = r.fitness.empty() ? 0 : r.fitness[r.best];
  r.mean_fitness = r.fitness.empty() ? 0 : sum / static_cast<double>(r.fitness.size());
}

}  // namespace

GenerationReport evaluate_generation(const EvalSetup& setup, const GaCheckpoint& checkpoint,
                                     Evaluator& evaluator,
                                     const std::function<void(std::size_t)>& done) {
  const auto start = std::chrono::steady_clock::now();
  GenerationReport r;
  r.generation = checkpoint.generation;
  r.genomes = checkpoint.population;
  r.evaluations = evaluator.evaluate(setup, r.genomes, done);
  for (const Evaluation& e : r.evaluations) r.fitness.push_back(e.fitness);
  rank(r);
  r.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return r;
}

Expected<void> apply_ratings(double rating_weight, GenerationReport& report,
                             const Ratings& ratings) {
  for (const auto& [i, rating] : ratings) {
    if (i >= report.genomes.size())
      return make_error(ErrorCode::kInvalidArgument, "ratings/" + std::to_string(i),
                        "generation " + std::to_string(report.generation) + " has " +
                            std::to_string(report.genomes.size()) + " genomes",
                        "a genome index below " + std::to_string(report.genomes.size()));
    if (!(rating >= 0 && rating <= 1))
      return make_error(ErrorCode::kInvalidArgument, "ratings/" + std::to_string(i),
                        "rating " + std::to_string(rating), "a rating in [0, 1]");
  }
  report.ratings = ratings;
  for (std::size_t i = 0; i < report.fitness.size(); ++i) {
    const auto it = ratings.find(i);
    const double f = report.evaluations[i].fitness;
    report.fitness[i] = it == ratings.end() ? f : (1 - rating_weight) * f + rating_weight * it->second;
  }
  rank(report);
  return ok();
}

Expected<GaCheckpoint> breed(const GaSettings& ga, double rating_weight, GenerationReport& report,
                             const Ratings& ratings) {
  if (auto ok = apply_ratings(rating_weight, report, ratings); !ok) return ok.error();
  GaCheckpoint next;
  next.generation = report.generation + 1;
  next.population = next_generation(ga, report.generation, report.genomes, report.fitness);
  return next;
}

json history_json(const GenerationReport& report, const Genotype& genotype) {
  json genomes = json::array();
  for (std::size_t i = 0; i < report.genomes.size(); ++i) {
    const Evaluation& e = report.evaluations[i];
    json targets = json::array();
    for (const TargetScore& t : e.targets)
      targets.push_back({{"time_s", t.time_s},
                         {"reached", t.reached},
                         {"cells", t.cells},
                         {"d_um", t.d_um},
                         {"size_um", t.size_um},
                         {"f", t.f},
                         {"count_error", t.count_error}});
    json g = {{"bits", to_text(report.genomes[i])},
              {"fitness", report.fitness[i]},
              {"shape", e.shape},
              {"count_error", e.count_error},
              {"diverged", e.diverged},
              {"diverged_at_s", e.diverged_at_s},
              {"steps", e.steps},
              {"wall_s", e.wall_s},
              {"values", genotype.decode(report.genomes[i])},
              {"cells_per_s", e.cells_per_s},
              {"targets", std::move(targets)}};
    if (const auto it = report.ratings.find(i); it != report.ratings.end())
      g["rating"] = it->second;
    genomes.push_back(std::move(g));
  }
  return {{"generation", report.generation},
          {"best_fitness", report.best_fitness},
          {"mean_fitness", report.mean_fitness},
          {"best", report.best},
          {"wall_s", report.wall_s},
          {"genomes", std::move(genomes)}};
}

}  // namespace boodle::optimize
