// The Optimise menu: GA runs as jobs (cancel = pause, resume), {"type": "generation"} events,
// the person's ratings handed to the running GA, and the best phenotype for Fig. 8's view.
#include <limits>
#include <map>
#include <memory>
#include <mutex>

#include "boodle/app/json.hpp"
#include "boodle/app/optimise.hpp"
#include "boodle/app/ratings.hpp"
#include "boodle/app/report.hpp"
#include "decode.hpp"
#include "routes.hpp"

namespace boodle::server {

namespace {

using nlohmann::json;

/// Per run name: its ratings and its last job. Thread-safe.
class RunBoard {
 public:
  /// The run's ratings (created on first use; a replaced run starts a new book).
  std::shared_ptr<app::RatingBook> book(const std::string& run, bool fresh = false) {
    std::lock_guard lock(mutex_);
    auto& b = books_[run];
    if (!b || fresh) b = std::make_shared<app::RatingBook>();
    return b;
  }
  void set_job(const std::string& run, std::string job) {
    std::lock_guard lock(mutex_);
    jobs_[run] = std::move(job);
  }
  [[nodiscard]] std::optional<std::string> job(const std::string& run) const {
    std::lock_guard lock(mutex_);
    auto it = jobs_.find(run);
    return it == jobs_.end() ? std::nullopt : std::optional<std::string>(it->second);
  }

 private:
  mutable std::mutex mutex_;
  std::map<std::string, std::shared_ptr<app::RatingBook>> books_;
  std::map<std::string, std::string> jobs_;
};

bool job_running(const ApiContext& context, const std::optional<std::string>& job) {
  if (!job) return false;
  auto status = context.jobs.status(*job);
  return status && (*status)["state"] == "running";
}

Error run_busy(const std::string& run, const std::string& job) {
  return make_error(ErrorCode::kConflict, "run '" + run + "'", "it is running as " + job,
                    "a paused or finished run (POST /api/v1/jobs/" + job + "/cancel pauses it)");
}

/// POST /api/v1/runs's body as an optimise request (without the callbacks).
Expected<app::OptimiseRequest> decode_run(const BodyFields& body, const ApiContext& context) {
  if (auto r = body.only({"experiment", "name", "generations", "population", "replace", "particles",
                          "seed", "threads"});
      !r)
    return r.error();
  app::OptimiseRequest r;
  r.project = context.options.project;
  auto experiment = body.required_string("experiment", "the experiment file");
  if (!experiment) return experiment.error();
  auto name = body.required_string("name", "the run's name");
  if (!name) return name.error();
  auto inside = file_within_roots(body, "experiment", *experiment, context.options);
  if (!inside) return inside.error();
  r.experiment = *inside;
  r.run = *name;
  std::optional<std::int64_t> generations, population, particles, seed, threads;
  constexpr std::int64_t kMax = std::numeric_limits<std::int64_t>::max();
  if (auto e = first_error({body.read_integer("generations", 1, 1'000'000, generations),
                            body.read_integer("population", 2, 1'000'000, population),
                            body.read_integer("particles", 1, 100000, particles),
                            body.read_integer("seed", 0, kMax, seed),
                            body.read_integer("threads", 0, 1024, threads),
                            body.read_bool("replace", r.replace)});
      !e)
    return e.error();
  if (generations) r.overrides.generations = static_cast<int>(*generations);
  if (population) r.overrides.population = static_cast<int>(*population);
  if (particles) r.overrides.particles = *particles;
  if (seed) r.overrides.seed = static_cast<std::uint64_t>(*seed);
  r.threads = static_cast<int>(threads.value_or(context.options.threads));
  return r;
}

/// Starts (or resumes) `r` as a job that reports each generation and takes the run's ratings.
Response start_run(app::OptimiseRequest r, ApiContext& context, RunBoard& board) {
  if (auto job = board.job(r.run); job_running(context, job))
    return error_response(run_busy(r.run, *job));
  auto book = board.book(r.run, !r.resume);
  Hub& hub = context.hub;
  r.on_generation = [&hub](const optimize::GenerationReport& report,
                           const app::PreparedExperiment& prepared) {
    json event = app::to_json(report, prepared);
    event["type"] = "generation";
    hub.publish_event(event.dump(-1, ' ', false, json::error_handler_t::replace));
  };
  r.ratings = [book](const optimize::GenerationReport& report) { return book->for_report(report); };
  const std::string run = r.run;
  auto id = context.jobs.start("run", [r = std::move(r)](Progress& p) -> Expected<json> {
    auto result = app::optimise(r, &p);
    if (!result) return result.error();
    return app::to_json(*result);
  });
  board.set_job(run, id);
  return json_response({{"job", id}, {"run", run}}, 202);
}

/// POST /api/v1/runs/{name}/ratings's body: the generation and its ratings.
Expected<std::vector<app::GenomeRating>> decode_ratings(const BodyFields& body,
                                                        std::int64_t& generation) {
  constexpr std::int64_t kMax = std::numeric_limits<std::int64_t>::max();
  std::optional<std::int64_t> g;
  std::vector<BodyFields> list;
  if (auto r = first_error({body.only({"generation", "ratings"}),
                            body.require("generation", "a generation number"),
                            body.read_integer("generation", 0, kMax, g),
                            body.require("ratings", "an array of {\"genome\", \"rating\"}"),
                            body.read_objects("ratings", "{\"genome\", \"rating\"}", list)});
      !r)
    return r.error();
  generation = *g;
  std::vector<app::GenomeRating> out;
  for (const BodyFields& e : list) {
    std::optional<std::int64_t> genome;
    std::optional<double> rating;
    if (auto r = first_error({e.only({"genome", "rating"}), e.require("genome", "a genome index"),
                              e.read_integer("genome", 0, kMax, genome),
                              e.require("rating", "a rating in [0, 1]"),
                              e.read_number("rating", 0.0, 1.0, rating)});
        !r)
      return r.error();
    out.push_back({static_cast<std::size_t>(*genome), *rating, {}});
  }
  return out;
}

// The ratings this session recorded for a run, in the order given (they live with the session's
// GA, not in the store: a stored generation's genomes carry a rating once bred with it).
Response get_ratings(const ApiContext& context, RunBoard& board, const std::string& run) {
  if (auto shown = app::show_run(context.options.project, run); !shown)
    return error_response(shown.error());
  json list = json::array();
  for (const app::RatingBook::Entry& e : board.book(run)->entries()) {
    json item = {{"generation", e.generation},
                 {"genome", e.rating.genome},
                 {"rating", e.rating.rating}};
    if (!e.rating.bits.empty()) item["bits"] = e.rating.bits;
    list.push_back(std::move(item));
  }
  return json_response({{"run", run}, {"ratings", std::move(list)}});
}

// The best genome's phenotype, or with ?generation=G&genome=I that stored genome's (the
// gallery's thumbnails): one re-evaluation either way.
Response get_phenotype(const ApiContext& context, const Request& request, const std::string& run) {
  const bool chosen = request.param("generation") || request.param("genome");
  if (!chosen) {
    auto best = app::best_phenotype(context.options.project, run);
    return best ? json_response(app::to_json(*best)) : error_response(best.error());
  }
  constexpr std::int64_t kMax = std::numeric_limits<std::int64_t>::max();
  auto generation = query_integer(request, "generation", -1, 0, kMax);
  if (!generation) return error_response(generation.error());
  auto genome = query_integer(request, "genome", -1, 0, kMax);
  if (!genome) return error_response(genome.error());
  if (*generation < 0 || *genome < 0)
    return error_response(make_error(ErrorCode::kInvalidArgument,
                                     *generation < 0 ? "query ?generation" : "query ?genome",
                                     "missing", "both ?generation=G and ?genome=I, or neither"));
  auto phenotype = app::genome_phenotype(
      context.options.project, run, {*generation, static_cast<std::size_t>(*genome)});
  return phenotype ? json_response(app::to_json(*phenotype)) : error_response(phenotype.error());
}

}  // namespace

void add_run_routes(Router& router, ApiContext& context) {
  auto board = std::make_shared<RunBoard>();
  router.add("GET", "/api/v1/runs", [&context](const Request&, const RouteArgs&) {
    auto runs = app::list_runs(context.options.project);
    if (!runs) return error_response(runs.error());
    json out = json::array();
    for (const auto& run : *runs) out.push_back(store::to_json(run));
    return json_response(out);
  });
  router.add("GET", "/api/v1/runs/{name}", [&context](const Request&, const RouteArgs& args) {
    auto shown = app::show_run(context.options.project, args.at("name"));
    return shown ? json_response(*shown) : error_response(shown.error());
  });
  router.add("POST", "/api/v1/runs", [&context, board](const Request& request, const RouteArgs&) {
    auto body = parse_body(request);
    if (!body) return error_response(body.error());
    auto r = decode_run(BodyFields(*body), context);
    if (!r) return error_response(r.error());
    return start_run(std::move(*r), context, *board);
  });
  router.add("POST", "/api/v1/runs/{name}/resume",
             [&context, board](const Request&, const RouteArgs& args) {
               app::OptimiseRequest r;
               r.project = context.options.project;
               r.run = args.at("name");
               r.resume = true;
               r.threads = context.options.threads;
               return start_run(std::move(r), context, *board);
             });
  router.add(
      "POST", "/api/v1/runs/{name}/pause",
      [&context, board](const Request&, const RouteArgs& args) {
        auto job = board->job(args.at("name"));
        if (!job_running(context, job))
          return error_response(make_error(ErrorCode::kConflict, "run '" + args.at("name") + "'",
                                           "it is not running", "a running run"));
        context.jobs.cancel(*job);
        return json_response(*context.jobs.status(*job), 202);
      });
  router.add("POST", "/api/v1/runs/{name}/ratings",
             [&context, board](const Request& request, const RouteArgs& args) {
               auto body = parse_body(request);
               if (!body) return error_response(body.error());
               std::int64_t generation = 0;
               auto ratings = decode_ratings(BodyFields(*body), generation);
               if (!ratings) return error_response(ratings.error());
               auto rated = app::rate_genomes(context.options.project, args.at("name"), generation,
                                              std::move(*ratings), *board->book(args.at("name")),
                                              "request body#");
               return rated ? json_response(app::to_json(*rated)) : error_response(rated.error());
             });
  router.add("GET", "/api/v1/runs/{name}/ratings",
             [&context, board](const Request&, const RouteArgs& args) {
               return get_ratings(context, *board, args.at("name"));
             });
  router.add("GET", "/api/v1/runs/{name}/best", [&context](const Request& r, const RouteArgs& args) {
    return get_phenotype(context, r, args.at("name"));
  });
}

}  // namespace boodle::server
