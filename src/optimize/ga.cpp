/// The binary GA: elitism, then pairs of parents by tournament or linear rank selection,
/// crossover and bit-flip mutation (Goldberg & Holland 1988; Goldberg 1989, ch. 1 and 4).
///
/// Every draw comes from a CounterRng keyed by (seed, generation, purpose, slot), with the slot
/// the offspring pair (selection, crossover) or the child (mutation), so a child does not depend
/// on how many draws another child needed.

#include <algorithm>
#include <cassert>
#include <cmath>
#include <limits>
#include <numeric>
#include <sstream>
#include <utility>

#include "boodle/core/rng.hpp"
#include "boodle/optimize/ga.hpp"

namespace boodle::optimize {

namespace {

/// What a CounterRng stream is for; part of the key, so two purposes never share draws.
enum Purpose : std::uint64_t {
  kInitial = 1,
  kSelect = 2,
  kCrossover = 3,
  kMutate = 4,
};

CounterRng rng_for(const GaSettings& s, std::int64_t generation, Purpose purpose,
                   std::uint64_t slot) {
  return CounterRng(hash_key(s.seed, static_cast<std::uint64_t>(generation), purpose), slot);
}

std::string fmt(double v) {
  std::ostringstream o;
  o << v;
  return o.str();
}

Error setting_error(std::string_view where, std::string_view key, std::string what,
                    std::string expected) {
  return make_error(ErrorCode::kInvalidArgument, std::string(where) + "/" + std::string(key),
                    std::move(what), std::move(expected));
}

/// Fills `bits` with random bits, 64 per draw.
void fill_random(Bits& bits, CounterRng& rng) {
  for (std::size_t i = 0; i < bits.size(); i += 64) {
    const std::uint64_t word = rng.next_u64();
    const std::size_t end = std::min(bits.size(), i + 64);
    for (std::size_t b = i; b < end; ++b) bits[b] = static_cast<std::uint8_t>((word >> (b - i)) & 1U);
  }
}

/// The genomes' order, best first (higher fitness; NaN counts as the worst; ties by index).
std::vector<std::size_t> best_first(std::span<const double> fitness) {
  std::vector<std::size_t> order(fitness.size());
  std::iota(order.begin(), order.end(), std::size_t{0});
  auto key = [&](std::size_t i) {
    return std::isnan(fitness[i]) ? -std::numeric_limits<double>::infinity() : fitness[i];
  };
  std::stable_sort(order.begin(), order.end(),
                   [&](std::size_t a, std::size_t b) { return key(a) > key(b); });
  return order;
}

/// Picks parents from a ranked population.
class ParentPicker {
 public:
  ParentPicker(const GaSettings& s, std::vector<std::size_t> order)
      : settings_(s), order_(std::move(order)), rank_of_(order_.size()) {
    for (std::size_t r = 0; r < order_.size(); ++r) rank_of_[order_[r]] = r;
    // Linear ranking (Baker 1985): the genome at rank r (0 = best) of m has weight m - r, so the
    // best is picked m times as often as the worst. Cumulative weights, for a binary search.
    if (s.selection == Selection::kRank) {
      const std::size_t m = order_.size();
      cumulative_.resize(m);
      std::uint64_t total = 0;
      for (std::size_t r = 0; r < m; ++r) cumulative_[r] = total += m - r;
    }
  }

  /// The index of one parent.
  std::size_t pick(CounterRng& rng) const {
    const std::size_t m = order_.size();
    if (settings_.selection == Selection::kRank) {
      const std::uint64_t t = rng.below(cumulative_.back());
      const auto it = std::upper_bound(cumulative_.begin(), cumulative_.end(), t);
      return order_[static_cast<std::size_t>(it - cumulative_.begin())];
    }
    // Tournament: k contestants drawn with replacement; the best ranked wins.
    std::size_t best_rank = m;
    const int contestants = std::max(settings_.tournament_size, 1);  // check() asks for >= 2
    for (int k = 0; k < contestants; ++k)
      best_rank = std::min(best_rank, rank_of_[rng.below(m)]);
    return order_[best_rank];
  }

 private:
  const GaSettings& settings_;
  std::vector<std::size_t> order_;    ///< genome indices, best first
  std::vector<std::size_t> rank_of_;  ///< genome index -> its rank
  std::vector<std::uint64_t> cumulative_;
};

/// Recombines two children (copies of their parents) in place.
void cross(Crossover kind, Bits& a, Bits& b, CounterRng& rng) {
  const std::size_t n = a.size();
  if (n < 2) return;
  switch (kind) {
    case Crossover::kOnePoint: {
      const std::size_t cut = 1 + rng.below(n - 1);  // both sides keep at least one bit
      std::swap_ranges(a.begin() + static_cast<std::ptrdiff_t>(cut), a.end(),
                       b.begin() + static_cast<std::ptrdiff_t>(cut));
      return;
    }
    case Crossover::kTwoPoint: {
      std::size_t lo = rng.below(n), hi = rng.below(n);
      if (lo > hi) std::swap(lo, hi);
      std::swap_ranges(a.begin() + static_cast<std::ptrdiff_t>(lo),
                       a.begin() + static_cast<std::ptrdiff_t>(hi + 1),
                       b.begin() + static_cast<std::ptrdiff_t>(lo));
      return;
    }
    case Crossover::kUniform:
      for (std::size_t i = 0; i < n; i += 64) {
        const std::uint64_t mask = rng.next_u64();
        const std::size_t end = std::min(n, i + 64);
        for (std::size_t k = i; k < end; ++k) {
          if ((mask >> (k - i)) & 1U) std::swap(a[k], b[k]);
        }
      }
      return;
  }
}

/// Flips each bit with chance `rate`. The gaps between flips are geometric, so a draw is made
/// per flip, not per bit.
void mutate(Bits& bits, double rate, CounterRng& rng) {
  if (rate <= 0 || bits.empty()) return;
  if (rate >= 1) {
    for (auto& bit : bits) bit ^= 1U;
    return;
  }
  const double log_keep = std::log1p(-rate);
  for (double pos = 0;;) {
    // P(gap = g) = (1 - rate)^g * rate; 1 - uniform() is in (0, 1], so the log is finite.
    pos += std::floor(std::log(1.0 - rng.uniform()) / log_keep);
    if (pos >= static_cast<double>(bits.size())) return;
    bits[static_cast<std::size_t>(pos)] ^= 1U;
    pos += 1;
  }
}

}  // namespace

std::string_view algorithm_name(Algorithm algorithm) {
  switch (algorithm) {
    case Algorithm::kBinary: return "binary";
    case Algorithm::kNsga2: return "nsga2";
    case Algorithm::kCmaes: return "cmaes";
  }
  return "?";
}

namespace {

/// The checks of pagmo's algorithms (pagmo2 2.18 refuses the same at evolve time).
Expected<void> check_pagmo(const GaSettings& s, std::string_view where) {
#ifndef BOODLE_HAVE_PAGMO
  return setting_error(where, "algorithm", "is \"" + std::string(algorithm_name(s.algorithm)) +
                                               "\" in a build without pagmo2",
                       "\"binary\" (or a build with libpagmo-dev, BOODLE_WITH_PAGMO=ON)");
#endif
  if (s.algorithm == Algorithm::kNsga2 && (s.population < 8 || s.population % 4 != 0))
    return setting_error(where, "population", "is " + std::to_string(s.population),
                         "a multiple of 4, at least 8, for nsga2");
  if (s.algorithm == Algorithm::kCmaes && s.population < 5)
    return setting_error(where, "population", "is " + std::to_string(s.population),
                         "at least 5 genomes for cmaes");
  if (s.algorithm == Algorithm::kNsga2 && s.crossover_rate >= 1)
    return setting_error(where, "crossover_rate", "is " + fmt(s.crossover_rate),
                         "a chance in [0, 1) for nsga2");
  for (auto [key, v] : {std::pair{"eta_c", s.eta_c}, std::pair{"eta_m", s.eta_m}})
    if (!(v >= 1 && v <= 100))
      return setting_error(where, key, "is " + fmt(v), "a distribution index in [1, 100]");
  if (!(s.sigma0 > 0 && s.sigma0 <= 1))
    return setting_error(where, "sigma0", "is " + fmt(s.sigma0),
                         "a fraction of each gene's range in (0, 1]");
  return ok();
}

}  // namespace

Expected<void> check(const GaSettings& s, std::string_view where) {
  if (s.population < 2)
    return setting_error(where, "population", "is " + std::to_string(s.population),
                         "at least 2 genomes");
  if (s.generations < 1)
    return setting_error(where, "generations", "is " + std::to_string(s.generations),
                         "at least 1");
  if (s.selection == Selection::kTournament &&
      (s.tournament_size < 2 || s.tournament_size > s.population))
    return setting_error(where, "tournament_size", "is " + std::to_string(s.tournament_size),
                         "2..population (" + std::to_string(s.population) + ")");
  if (!(s.crossover_rate >= 0 && s.crossover_rate <= 1))
    return setting_error(where, "crossover_rate", "is " + fmt(s.crossover_rate),
                         "a chance in [0, 1]");
  if (std::isnan(s.mutation_rate) || s.mutation_rate > 1)
    return setting_error(where, "mutation_rate", "is " + fmt(s.mutation_rate),
                         "a chance in [0, 1], or < 0 for 1 / bit count");
  if (s.elitism < 0 || s.elitism >= s.population)
    return setting_error(where, "elitism", "is " + std::to_string(s.elitism),
                         "0..population - 1 (" + std::to_string(s.population - 1) + ")");
  if (s.algorithm != Algorithm::kBinary) return check_pagmo(s, where);
  return ok();
}

std::vector<Bits> initial_population(const GaSettings& settings, int bit_count) {
  assert(bit_count >= 0);
  std::vector<Bits> out(static_cast<std::size_t>(std::max(settings.population, 0)),
                        Bits(static_cast<std::size_t>(bit_count)));
  for (std::size_t slot = 0; slot < out.size(); ++slot) {
    CounterRng rng = rng_for(settings, 0, kInitial, slot);
    fill_random(out[slot], rng);
  }
  return out;
}

std::vector<Bits> next_generation(const GaSettings& settings, std::int64_t generation,
                                  std::span<const Bits> population,
                                  std::span<const double> fitness) {
  assert(!population.empty() && population.size() == fitness.size());
  const std::size_t n = static_cast<std::size_t>(settings.population);
  const std::size_t bit_count = population.front().size();
  const double rate = settings.mutation_rate >= 0 ? settings.mutation_rate
                      : bit_count > 0            ? 1.0 / static_cast<double>(bit_count)
                                                 : 0.0;
  std::vector<std::size_t> order = best_first(fitness);
  std::vector<Bits> next;
  next.reserve(n + 1);  // an odd offspring count makes one child too many, dropped below
  const std::size_t elite = std::min({static_cast<std::size_t>(std::max(settings.elitism, 0)),
                                      n, population.size()});
  for (std::size_t e = 0; e < elite; ++e) next.push_back(population[order[e]]);
  const ParentPicker picker(settings, std::move(order));
  for (std::uint64_t pair = 0; next.size() < n; ++pair) {
    CounterRng select = rng_for(settings, generation, kSelect, pair);
    const std::size_t first = next.size();
    next.push_back(population[picker.pick(select)]);
    next.push_back(population[picker.pick(select)]);
    CounterRng recombine = rng_for(settings, generation, kCrossover, pair);
    if (recombine.uniform() < settings.crossover_rate)
      cross(settings.crossover, next[first], next[first + 1], recombine);
    for (std::size_t c = first; c < first + 2; ++c) {
      CounterRng flip = rng_for(settings, generation, kMutate, c);
      mutate(next[c], rate, flip);
    }
  }
  next.resize(n);
  return next;
}

std::string to_text(std::span<const std::uint8_t> bits) {
  std::string text(bits.size(), '0');
  for (std::size_t i = 0; i < bits.size(); ++i) {
    if (bits[i]) text[i] = '1';
  }
  return text;
}

Expected<Bits> from_text(std::string_view text, int bit_count) {
  if (text.size() != static_cast<std::size_t>(bit_count))
    return make_error(ErrorCode::kFormat, "genome text",
                      "has " + std::to_string(text.size()) + " characters",
                      std::to_string(bit_count) + " bits of '0' or '1'");
  Bits bits(text.size());
  for (std::size_t i = 0; i < text.size(); ++i) {
    if (text[i] != '0' && text[i] != '1')
      return make_error(ErrorCode::kFormat, "genome text",
                        "character " + std::to_string(i) + " is '" + std::string(1, text[i]) + "'",
                        "'0' or '1'");
    bits[i] = text[i] == '1' ? 1 : 0;
  }
  return bits;
}

}  // namespace boodle::optimize
