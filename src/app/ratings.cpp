#include "boodle/app/ratings.hpp"

#include <cmath>
#include <nlohmann/json.hpp>

#include "boodle/app/optimise.hpp"
#include "boodle/optimize/ga.hpp"

namespace boodle::app {

void RatingBook::add(std::int64_t generation, const std::vector<GenomeRating>& ratings) {
  std::lock_guard lock(mutex_);
  for (const GenomeRating& r : ratings) entries_.push_back({generation, r});
}

optimize::Ratings RatingBook::for_report(const optimize::GenerationReport& report) const {
  std::vector<std::string> bits;
  bits.reserve(report.genomes.size());
  for (const auto& g : report.genomes) bits.push_back(optimize::to_text(g));
  optimize::Ratings carried, own;
  std::lock_guard lock(mutex_);
  for (const Entry& e : entries_) {
    if (e.generation == report.generation) {
      if (e.rating.genome < report.genomes.size()) own[e.rating.genome] = e.rating.rating;
    } else if (e.generation < report.generation && !e.rating.bits.empty()) {
      for (std::size_t i = 0; i < bits.size(); ++i)
        if (bits[i] == e.rating.bits) carried[i] = e.rating.rating;
    }
  }
  for (const auto& [i, r] : own) carried[i] = r;
  return carried;
}

std::vector<RatingBook::Entry> RatingBook::entries() const {
  std::lock_guard lock(mutex_);
  return entries_;
}

std::size_t RatingBook::size() const {
  std::lock_guard lock(mutex_);
  return entries_.size();
}

Expected<RateResult> rate_genomes(const std::filesystem::path& project, std::string_view run,
                                  std::int64_t generation, std::vector<GenomeRating> ratings,
                                  RatingBook& book, std::string_view where) {
  auto shown = show_run(project, run);
  if (!shown) return shown.error();
  const nlohmann::json& generations = (*shown)["generations"];
  const auto stored = static_cast<std::int64_t>(generations.size());
  if (generation < 0 || generation > stored)
    return make_error(ErrorCode::kInvalidArgument, std::string(where) + "/generation",
                      std::to_string(generation),
                      "a stored generation 0.." + std::to_string(stored - 1) +
                          " or the one being evaluated, " + std::to_string(stored));
  const nlohmann::json* genomes =
      generation < stored ? &generations[static_cast<std::size_t>(generation)]["genomes"] : nullptr;
  for (std::size_t i = 0; i < ratings.size(); ++i) {
    GenomeRating& r = ratings[i];
    const std::string at = std::string(where) + "/ratings/" + std::to_string(i);
    if (!(std::isfinite(r.rating) && r.rating >= 0 && r.rating <= 1))
      return make_error(ErrorCode::kInvalidArgument, at + "/rating", std::to_string(r.rating),
                        "a rating in [0, 1]");
    if (genomes == nullptr) continue;  // being evaluated: its genomes are not stored yet
    if (r.genome >= genomes->size())
      return make_error(ErrorCode::kInvalidArgument, at + "/genome", std::to_string(r.genome),
                        "a genome index below " + std::to_string(genomes->size()));
    r.bits = (*genomes)[r.genome].value("bits", "");
  }
  book.add(generation, ratings);
  return RateResult{std::string(run), generation, ratings.size(), genomes != nullptr};
}

}  // namespace boodle::app
