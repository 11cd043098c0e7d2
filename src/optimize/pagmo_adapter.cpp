/// pagmo2 behind PagmoAlgorithm (pagmo_adapter.hpp): the only file that includes pagmo.
///
/// pagmo 2.18's NSGA-II hands a generation's offspring to its batch evaluator (set_bfe) in one
/// call; its CMA-ES evaluates each sample through problem::fitness, one after another (it takes
/// no bfe). Both draw a whole generation from their random engine before any of it is evaluated,
/// and the engine is a member of the algorithm object, so a copy of the algorithm draws the same
/// generation as the original: ask() runs the copy with an Exchange that records, tell() the
/// original with an Exchange that answers.

#include "boodle/optimize/pagmo_adapter.hpp"

#include <algorithm>
#include <optional>
#include <stdexcept>
#include <string>
#include <utility>

#ifdef BOODLE_HAVE_PAGMO
#include <pagmo/algorithms/cmaes.hpp>
#include <pagmo/algorithms/nsga2.hpp>
#include <pagmo/bfe.hpp>
#include <pagmo/population.hpp>
#include <pagmo/problem.hpp>
#include <pagmo/types.hpp>
#include <pagmo/utils/multi_objective.hpp>
#endif

namespace boodle::optimize {

#ifdef BOODLE_HAVE_PAGMO

namespace {

/// What the problem and the batch evaluator do with the vectors pagmo hands them: record them
/// (ask) or answer them with the objectives told (tell). Shared by every copy of both, since
/// pagmo copies its problem into each population.
struct Exchange {
  std::size_t objectives = 1;
  bool answering = false;
  std::vector<DecisionVector> asked;
  std::vector<Objectives> answers;
  std::size_t next = 0;   ///< answering: the next answer
  bool mismatch = false;  ///< answering: pagmo handed a vector it did not hand when asked

  Objectives reply(const DecisionVector& x) {
    if (!answering) {
      asked.push_back(x);
      return Objectives(objectives, 0.0);  // thrown away with the copy that asked
    }
    if (next >= answers.size() || asked[next] != x) {
      mismatch = true;
      return Objectives(objectives, 0.0);
    }
    return answers[next++];
  }
};

/// The genome problem as pagmo sees it: box bounds and the objectives the Exchange gives.
struct ExchangeProblem {
  std::shared_ptr<Exchange> exchange;
  pagmo::vector_double lower, upper;

  pagmo::vector_double fitness(const pagmo::vector_double& x) const { return exchange->reply(x); }
  std::pair<pagmo::vector_double, pagmo::vector_double> get_bounds() const {
    return {lower, upper};
  }
  pagmo::vector_double::size_type get_nobj() const { return exchange ? exchange->objectives : 1; }
  std::string get_name() const { return "boodle genome"; }
};

/// NSGA-II's batch evaluator: the batch is one flat vector of nx reals per decision vector.
struct ExchangeBfe {
  std::shared_ptr<Exchange> exchange;

  pagmo::vector_double operator()(const pagmo::problem& p, const pagmo::vector_double& dvs) const {
    const std::size_t nx = p.get_nx();
    pagmo::vector_double out;
    for (std::size_t i = 0; i + nx <= dvs.size(); i += nx) {
      const Objectives f =
          exchange->reply(DecisionVector(dvs.begin() + static_cast<std::ptrdiff_t>(i),
                                         dvs.begin() + static_cast<std::ptrdiff_t>(i + nx)));
      out.insert(out.end(), f.begin(), f.end());
    }
    return out;
  }
  std::string get_name() const { return "boodle evaluator"; }
};

Error pagmo_error(const std::exception& e) {
  return make_error(ErrorCode::kInvalidArgument, "pagmo", e.what(),
                    "settings pagmo2 accepts (docs/optimise.md, \"Multi-objective mode\")");
}

}  // namespace

struct PagmoAlgorithm::State {
  PagmoSettings settings;
  std::shared_ptr<Exchange> exchange = std::make_shared<Exchange>();
  std::optional<pagmo::nsga2> nsga2;
  std::optional<pagmo::cmaes> cmaes;
  pagmo::population population;
  bool started = false;
  std::optional<std::vector<DecisionVector>> asked;

  /// One generation of `algorithm` (a copy for ask, the original for tell).
  template <typename Algorithm>
  static pagmo::population evolve(const Algorithm& algorithm, pagmo::population p) {
    return algorithm.evolve(std::move(p));
  }
  pagmo::population evolve_copy() const {
    if (nsga2) return evolve(pagmo::nsga2(*nsga2), population);
    return evolve(pagmo::cmaes(*cmaes), population);
  }
  pagmo::population evolve_original() const {
    if (nsga2) return evolve(*nsga2, population);
    return evolve(*cmaes, population);
  }
};

PagmoAlgorithm::PagmoAlgorithm(std::unique_ptr<State> state) : state_(std::move(state)) {}
PagmoAlgorithm::~PagmoAlgorithm() = default;
PagmoAlgorithm::PagmoAlgorithm(PagmoAlgorithm&&) noexcept = default;
PagmoAlgorithm& PagmoAlgorithm::operator=(PagmoAlgorithm&&) noexcept = default;

bool have_pagmo() { return true; }

Expected<PagmoAlgorithm> make_pagmo_algorithm(const PagmoSettings& s) {
  if (s.lower.empty() || s.lower.size() != s.upper.size())
    return make_error(ErrorCode::kInvalidArgument, "genome", "no free genes",
                      "at least one gene that is not frozen");
  auto state = std::make_unique<PagmoAlgorithm::State>();
  state->settings = s;
  state->exchange->objectives = s.kind == PagmoSettings::Kind::kNsga2 ? 2 : 1;
  try {
    if (s.kind == PagmoSettings::Kind::kNsga2) {
      state->nsga2.emplace(1u, s.crossover_rate, s.eta_c, s.mutation_rate, s.eta_m, s.seed);
      state->nsga2->set_bfe(pagmo::bfe(ExchangeBfe{state->exchange}));
    } else {
      // memory: the covariance, step and paths carry over from one generation (one evolve) to the
      // next; the tolerances are off (-1), so a run lasts its generations; force_bounds keeps
      // every sample inside the genes' ranges, where the genome can express it.
      state->cmaes.emplace(1u, -1., -1., -1., -1., s.sigma0, -1., -1., true, true, s.seed);
    }
    state->population =
        pagmo::population(pagmo::problem(ExchangeProblem{state->exchange, s.lower, s.upper}), 0u,
                          s.seed);
  } catch (const std::exception& e) {
    return pagmo_error(e);
  }
  return PagmoAlgorithm(std::move(state));
}

std::size_t PagmoAlgorithm::objective_count() const { return state_->exchange->objectives; }

Expected<void> PagmoAlgorithm::start(const std::vector<DecisionVector>& x,
                                     const std::vector<Objectives>& f) {
  if (state_->started || x.size() != f.size())
    return make_error(ErrorCode::kInternal, "pagmo start", "started twice or sizes differ",
                      "one start with one objective vector per decision vector");
  try {
    for (std::size_t i = 0; i < x.size(); ++i) state_->population.push_back(x[i], f[i]);
  } catch (const std::exception& e) {
    return pagmo_error(e);
  }
  state_->started = true;
  return ok();
}

Expected<std::vector<DecisionVector>> PagmoAlgorithm::ask() {
  if (state_->asked) return *state_->asked;
  Exchange& ex = *state_->exchange;
  ex.answering = false;
  ex.asked.clear();
  try {
    (void)state_->evolve_copy();
  } catch (const std::exception& e) {
    return pagmo_error(e);
  }
  state_->asked = ex.asked;
  return ex.asked;
}

Expected<void> PagmoAlgorithm::tell(const std::vector<Objectives>& f) {
  Exchange& ex = *state_->exchange;
  if (!state_->asked || f.size() != state_->asked->size())
    return make_error(ErrorCode::kInternal, "pagmo tell", "objectives without a matching ask",
                      "one objective vector per asked decision vector");
  ex.asked = *state_->asked;
  ex.answers = f;
  ex.next = 0;
  ex.mismatch = false;
  ex.answering = true;
  try {
    state_->population = state_->evolve_original();
  } catch (const std::exception& e) {
    ex.answering = false;
    return pagmo_error(e);
  }
  ex.answering = false;
  const bool all_answered = ex.next == ex.answers.size() && !ex.mismatch;
  state_->asked.reset();
  if (!all_answered)
    return make_error(ErrorCode::kInternal, "pagmo tell",
                      "pagmo drew other decision vectors when told than when asked",
                      "the same generation twice from the same state");
  return ok();
}

std::vector<DecisionVector> PagmoAlgorithm::population_x() const {
  return state_->population.get_x();
}
std::vector<Objectives> PagmoAlgorithm::population_f() const {
  return state_->population.get_f();
}

std::vector<std::size_t> PagmoAlgorithm::first_front() const {
  if (state_->population.size() == 0) return {};
  const auto sorted = pagmo::fast_non_dominated_sorting(state_->population.get_f());
  std::vector<std::size_t> front(std::get<0>(sorted).front().begin(),
                                 std::get<0>(sorted).front().end());
  std::sort(front.begin(), front.end());
  return front;
}

#else  // no pagmo2: every entry point says so

struct PagmoAlgorithm::State {};
PagmoAlgorithm::PagmoAlgorithm(std::unique_ptr<State> state) : state_(std::move(state)) {}
PagmoAlgorithm::~PagmoAlgorithm() = default;
PagmoAlgorithm::PagmoAlgorithm(PagmoAlgorithm&&) noexcept = default;
PagmoAlgorithm& PagmoAlgorithm::operator=(PagmoAlgorithm&&) noexcept = default;

bool have_pagmo() { return false; }

namespace {
Error no_pagmo() {
  return make_error(ErrorCode::kUnsupported, "ga/algorithm",
                    "this build of Boodle has no pagmo2 (BOODLE_WITH_PAGMO=OFF or not found)",
                    "\"binary\", or a build with libpagmo-dev");
}
}  // namespace

Expected<PagmoAlgorithm> make_pagmo_algorithm(const PagmoSettings&) { return no_pagmo(); }
std::size_t PagmoAlgorithm::objective_count() const { return 0; }
Expected<void> PagmoAlgorithm::start(const std::vector<DecisionVector>&,
                                     const std::vector<Objectives>&) {
  return no_pagmo();
}
Expected<std::vector<DecisionVector>> PagmoAlgorithm::ask() { return no_pagmo(); }
Expected<void> PagmoAlgorithm::tell(const std::vector<Objectives>&) { return no_pagmo(); }
std::vector<DecisionVector> PagmoAlgorithm::population_x() const { return {}; }
std::vector<Objectives> PagmoAlgorithm::population_f() const { return {}; }
std::vector<std::size_t> PagmoAlgorithm::first_front() const { return {}; }

#endif

}  // namespace boodle::optimize
