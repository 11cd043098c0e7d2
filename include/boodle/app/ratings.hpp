#pragma once
/// Ratings a person gives while a GA run goes on (the UI's gallery, POST /api/v1/runs/{name}/
/// ratings), collected on one thread and handed to app::optimise on the run's thread through
/// OptimiseRequest::ratings. A rating is of a phenotype: given for a genome of a stored
/// generation, it weighs into every later breeding of a generation holding that genome (the
/// elite carry it on); given for the generation being evaluated, it weighs into that
/// generation's own breeding.

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <mutex>
#include <string>
#include <string_view>
#include <vector>

#include "boodle/core/error.hpp"
#include "boodle/optimize/run.hpp"

namespace boodle::app {

/// One rating: genome `genome` (index in its generation) rated `rating` in [0, 1]; `bits` the
/// genome's '0'/'1' text when known (stored generations).
struct GenomeRating {
  std::size_t genome = 0;
  double rating = 0;
  std::string bits;
};

/// The ratings of one run. Thread-safe.
class RatingBook {
 public:
  /// Records ratings of generation `generation` (a later rating of the same genome wins).
  void add(std::int64_t generation, const std::vector<GenomeRating>& ratings);
  /// The ratings that weigh into `report`'s breeding: those given for its generation by index
  /// (indices past its genomes are ignored), and those given for an earlier generation's genome
  /// with the same bits. A rating for its own generation wins over one carried by bits.
  [[nodiscard]] optimize::Ratings for_report(const optimize::GenerationReport& report) const;
  /// Ratings recorded so far.
  [[nodiscard]] std::size_t size() const;

  /// A rating as recorded: of genome `rating.genome` of generation `generation`.
  struct Entry {
    std::int64_t generation;
    GenomeRating rating;
  };
  /// Every rating recorded, in the order given (GET /api/v1/runs/{name}/ratings).
  [[nodiscard]] std::vector<Entry> entries() const;

 private:
  mutable std::mutex mutex_;
  std::vector<Entry> entries_;  ///< in the order given
};

/// What rate_genomes accepted.
struct RateResult {
  std::string run;
  std::int64_t generation = 0;
  std::size_t rated = 0;
  bool stored = false;  ///< the generation is stored (its ratings carry on by genome)
};

/// Checks ratings of run `run`'s generation `generation` against the store and records them in
/// `book`: `generation` must be stored (the genome index within its genomes; the bits recorded)
/// or the next one, being evaluated; ratings in [0, 1]. Errors: kInvalidArgument at `where` +
/// "/ratings/<i>/genome", "/ratings/<i>/rating" or "/generation" (`where` names the request:
/// "request body#"), no such run (kNotFound).
[[nodiscard]] Expected<RateResult> rate_genomes(const std::filesystem::path& project,
                                                std::string_view run, std::int64_t generation,
                                                std::vector<GenomeRating> ratings, RatingBook& book,
                                                std::string_view where = "");

}  // namespace boodle::app
