/// The run's algorithms (search.hpp): the binary GA over its checkpoint, and pagmo2's NSGA-II and
/// CMA-ES through PagmoAlgorithm's ask/tell, with genomes quantised from decision vectors.

#include "boodle/optimize/search.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <nlohmann/json.hpp>
#include <string>

#include "boodle/core/rng.hpp"
#include "boodle/optimize/pagmo_adapter.hpp"

namespace boodle::optimize {

namespace {

using json = nlohmann::json;

class BinarySearch final : public Search {
 public:
  BinarySearch(const GaSettings& ga, double rating_weight, int bit_count)
      : ga_(ga), rating_weight_(rating_weight), bit_count_(bit_count) {
    next_.population = initial_population(ga, bit_count);
  }
  const GaCheckpoint& next() const override { return next_; }
  Expected<void> tell(GenerationReport& report, const Ratings& ratings) override {
    auto next = breed(ga_, rating_weight_, report, ratings);
    if (!next) return next.error();
    next_ = std::move(*next);
    return ok();
  }
  void annotate(json&) const override {}
  Expected<void> resume(const json& checkpoint, const std::vector<json>&,
                        std::string_view where) override {
    if (checkpoint.is_null()) return ok();  // stopped before its first generation was stored
    auto c = checkpoint_from_json(checkpoint, bit_count_, where);
    if (!c) return c.error();
    next_ = std::move(*c);
    return ok();
  }

 private:
  GaSettings ga_;
  double rating_weight_;
  int bit_count_;
  GaCheckpoint next_;
};

/// A pagmo objective: minimised, and finite (a NaN would stall pagmo's sorting).
double finite_or_worst(double v) { return std::isfinite(v) ? v : 1e300; }

class PagmoSearch final : public Search {
 public:
  PagmoSearch(const Genotype& genotype, const GaSettings& ga, double rating_weight,
              PagmoAlgorithm algorithm)
      : genotype_(genotype), ga_(ga), rating_weight_(rating_weight),
        algorithm_(std::move(algorithm)) {
    next_.population = initial_population(ga, genotype.bit_count());
    for (const Bits& b : next_.population) next_x_.push_back(free_values(genotype_.decode(b)));
  }

  const GaCheckpoint& next() const override { return next_; }

  Expected<void> tell(GenerationReport& report, const Ratings& ratings) override {
    if (auto ok = apply_ratings(rating_weight_, report, ratings); !ok) return ok;
    std::vector<Objectives> f;
    std::vector<json> summaries;
    for (std::size_t i = 0; i < report.genomes.size(); ++i) {
      const Evaluation& e = report.evaluations[i];
      json cells = json::array();
      for (const TargetScore& t : e.targets) cells.push_back(t.cells);
      summaries.push_back({{"bits", to_text(report.genomes[i])},
                           {"shape", e.shape},
                           {"count_error", e.count_error},
                           {"fitness", report.fitness[i]},
                           {"cells", std::move(cells)}});
      f.push_back(objectives(e, report.fitness[i], report.ratings, i));
    }
    return advance(f, summaries);
  }

  void annotate(json& history) const override {
    history["algorithm"] = algorithm_name(ga_.algorithm);
    json& genomes = history["genomes"];
    for (std::size_t i = 0; i < genomes.size() && i < told_x_.size(); ++i) {
      genomes[i]["x"] = told_x_[i];
      genomes[i]["objectives"] = told_f_[i];
    }
    if (ga_.algorithm == Algorithm::kNsga2) history["front"] = front_;
  }

  Expected<void> resume(const json& checkpoint, const std::vector<json>& history,
                        std::string_view where) override;

 private:
  /// The free genes' values of a full value list (the decision vector of a decoded genome).
  DecisionVector free_values(const std::vector<double>& values) const {
    DecisionVector x;
    for (std::size_t i = 0; i < values.size(); ++i)
      if (!genotype_.genes()[i].frozen) x.push_back(values[i]);
    return x;
  }
  /// The genome nearest to a decision vector: each real quantised to its gene's bits.
  Bits quantise(const DecisionVector& x) const {
    std::vector<double> values(genotype_.genes().size(), 0.0);
    for (std::size_t i = 0, k = 0; i < values.size(); ++i)
      if (!genotype_.genes()[i].frozen) values[i] = x[k++];
    return genotype_.encode(values);
  }
  Objectives objectives(const Evaluation& e, double fitness, const Ratings& ratings,
                        std::size_t i) const {
    if (ga_.algorithm == Algorithm::kCmaes) return {finite_or_worst(-fitness)};
    double shape = e.shape;
    if (const auto it = ratings.find(i); it != ratings.end())
      shape = (1 - rating_weight_) * shape + rating_weight_ * it->second;
    return {finite_or_worst(-shape), finite_or_worst(e.count_error)};
  }

  Expected<void> advance(const std::vector<Objectives>& f, const std::vector<json>& summaries);
  void update_front(const std::vector<json>& summaries);

  Genotype genotype_;
  GaSettings ga_;
  double rating_weight_;
  PagmoAlgorithm algorithm_;
  GaCheckpoint next_;
  std::vector<DecisionVector> next_x_;
  std::vector<DecisionVector> told_x_;
  std::vector<Objectives> told_f_;
  /// NSGA-II: the summary of each population member by decision vector (exact doubles), for
  /// the front; evaluation is a pure function of the genome, so one summary serves every copy.
  std::map<DecisionVector, json> members_;
  json front_ = json::array();
};

Expected<void> PagmoSearch::advance(const std::vector<Objectives>& f,
                                    const std::vector<json>& summaries) {
  auto told = next_.generation == 0 ? algorithm_.start(next_x_, f) : algorithm_.tell(f);
  if (!told) return told;
  told_x_ = next_x_;
  told_f_ = f;
  if (ga_.algorithm == Algorithm::kNsga2) update_front(summaries);
  auto x = algorithm_.ask();
  if (!x) return x.error();
  next_.generation += 1;
  next_x_ = std::move(*x);
  next_.population.clear();
  for (const DecisionVector& v : next_x_) next_.population.push_back(quantise(v));
  return ok();
}

void PagmoSearch::update_front(const std::vector<json>& summaries) {
  for (std::size_t i = 0; i < told_x_.size() && i < summaries.size(); ++i)
    members_[told_x_[i]] = summaries[i];
  const std::vector<DecisionVector> population = algorithm_.population_x();
  std::map<DecisionVector, json> kept;
  for (const DecisionVector& x : population)
    if (const auto it = members_.find(x); it != members_.end()) kept.insert(*it);
  members_ = std::move(kept);
  std::vector<json> front;
  for (std::size_t i : algorithm_.first_front()) {
    const auto it = members_.find(population[i]);
    if (it == members_.end()) continue;  // cannot happen: every member was told
    if (std::none_of(front.begin(), front.end(),
                     [&](const json& j) { return j["bits"] == it->second["bits"]; }))
      front.push_back(it->second);
  }
  // Best shape first; ties by count error, then bits, so the order is the population's content.
  std::sort(front.begin(), front.end(), [](const json& a, const json& b) {
    const double sa = a["shape"].get<double>(), sb = b["shape"].get<double>();
    if (sa != sb) return sa > sb;
    const double ca = a["count_error"].get<double>(), cb = b["count_error"].get<double>();
    if (ca != cb) return ca < cb;
    return a["bits"].get<std::string>() < b["bits"].get<std::string>();
  });
  front_ = json(front);
}

Error replay_error(std::string_view where, std::int64_t generation, std::string what) {
  return make_error(ErrorCode::kConflict,
                    std::string(where) + ": generation " + std::to_string(generation),
                    std::move(what),
                    "a history that replays to the same genomes (the same Boodle and pagmo2 "
                    "as when the run began)");
}

Expected<void> PagmoSearch::resume(const json& checkpoint, const std::vector<json>& history,
                                   std::string_view where) {
  for (const json& h : history) {
    const std::int64_t g = next_.generation;
    if (!h.is_object() || h.value("generation", std::int64_t{-1}) != g ||
        !h.contains("genomes") || !h["genomes"].is_array() ||
        h["genomes"].size() != next_.population.size())
      return replay_error(where, g, "a history entry of another generation or size");
    std::vector<Objectives> f;
    std::vector<json> summaries;
    for (std::size_t i = 0; i < next_.population.size(); ++i) {
      const json& e = h["genomes"][i];
      if (e.value("bits", std::string()) != to_text(next_.population[i]) ||
          !e.contains("x") || e["x"] != json(next_x_[i]) || !e.contains("objectives"))
        return replay_error(where, g, "genome " + std::to_string(i) + " differs in the replay");
      f.push_back(e["objectives"].get<Objectives>());
      json cells = json::array();
      for (const json& t : e.value("targets", json::array())) cells.push_back(t.value("cells", 0));
      summaries.push_back({{"bits", e["bits"]},
                           {"shape", e.value("shape", 0.0)},
                           {"count_error", e.value("count_error", 0.0)},
                           {"fitness", e.value("fitness", 0.0)},
                           {"cells", std::move(cells)}});
    }
    if (auto ok = advance(f, summaries); !ok) return ok;
  }
  if (checkpoint.is_null()) return ok();
  auto c = checkpoint_from_json(checkpoint, genotype_.bit_count(), where);
  if (!c) return c.error();
  if (c->generation != next_.generation || c->population != next_.population)
    return replay_error(where, next_.generation, "the checkpoint differs from the replay");
  return ok();
}

}  // namespace

json checkpoint_json(const Search& search) { return to_json(search.next()); }

Expected<std::unique_ptr<Search>> make_search(const EvalSetup& setup, const GaSettings& ga,
                                              double rating_weight) {
  const Genotype& g = setup.genotype;
  if (ga.algorithm == Algorithm::kBinary)
    return std::unique_ptr<Search>(std::make_unique<BinarySearch>(ga, rating_weight, g.bit_count()));
  PagmoSettings s;
  s.kind = ga.algorithm == Algorithm::kNsga2 ? PagmoSettings::Kind::kNsga2
                                             : PagmoSettings::Kind::kCmaes;
  s.population = ga.population;
  s.crossover_rate = ga.crossover_rate;
  s.eta_c = ga.eta_c;
  s.eta_m = ga.eta_m;
  s.sigma0 = ga.sigma0;
  // pagmo's engines take 32-bit seeds: a hash of ours, so nearby seeds do not share a prefix.
  s.seed = static_cast<std::uint32_t>(hash_key(ga.seed, 0x7061676d6f) >> 32);
  for (const Gene& gene : g.genes()) {
    if (gene.frozen) continue;
    s.lower.push_back(gene.min);
    s.upper.push_back(gene.max);
  }
  s.mutation_rate = ga.mutation_rate >= 0 ? ga.mutation_rate
                    : s.lower.empty()     ? 0.0
                                          : 1.0 / static_cast<double>(s.lower.size());
  auto algorithm = make_pagmo_algorithm(s);
  if (!algorithm) return algorithm.error();
  return std::unique_ptr<Search>(
      std::make_unique<PagmoSearch>(g, ga, rating_weight, std::move(*algorithm)));
}

}  // namespace boodle::optimize
