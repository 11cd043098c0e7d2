// The Optimise menu: GA runs as jobs (cancel = pause, resume), {"type": "generation"} events,
// the person's ratings handed to the running GA, and the best phenotype for Fig. 8's view.
#include <map>
#include <memory>
#include <mutex>

#include "boodle/app/json.hpp"
#include "boodle/app/optimise.hpp"
#include "boodle/app/ratings.hpp"
#include "boodle/app/report.hpp"
#include "decode_sim.hpp"
#include "routes.hpp"

namespace boodle::server {

namespace {

namespace d = sim_decode;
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
Expected<app::OptimiseRequest> decode_run(const json& body, const ApiContext& context) {
  if (auto ok = d::only_keys(body, "",
                             {"experiment", "name", "generations", "population", "replace",
                              "particles", "seed", "threads"});
      !ok)
    return ok.error();
  app::OptimiseRequest r;
  r.project = context.options.project;
  auto experiment = d::req_string(body, "", "experiment");
  if (!experiment) return experiment.error();
  auto name = d::req_string(body, "", "name");
  if (!name) return name.error();
  auto generations = d::opt_int(body, "", "generations", 1, 1'000'000);
  auto population = d::opt_int(body, "", "population", 2, 1'000'000);
  auto particles = d::opt_int(body, "", "particles", 1, 100'000);
  auto seed = d::opt_int(body, "", "seed");
  auto threads = d::opt_int(body, "", "threads", 0, 1024);
  auto replace = d::opt_bool(body, "", "replace");
  for (const auto* e : {&generations, &population, &particles, &seed, &threads})
    if (!*e) return e->error();
  if (!replace) return replace.error();
  r.experiment = *experiment;
  r.run = *name;
  if (*generations) r.overrides.generations = static_cast<int>(**generations);
  if (*population) r.overrides.population = static_cast<int>(**population);
  if (*particles) r.overrides.particles = **particles;
  if (*seed) r.overrides.seed = static_cast<std::uint64_t>(**seed);
  r.threads = static_cast<int>(threads->value_or(context.options.threads));
  r.replace = replace->value_or(false);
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
Expected<std::vector<app::GenomeRating>> decode_ratings(const json& body,
                                                        std::int64_t& generation) {
  if (auto ok = d::only_keys(body, "", {"generation", "ratings"}); !ok) return ok.error();
  auto g = d::opt_int(body, "", "generation");
  if (!g) return g.error();
  if (!*g) return d::field_error("/generation", "missing", "a generation number");
  generation = **g;
  const json* list = d::find(body, "ratings");
  if (list == nullptr || !list->is_array())
    return d::field_error("/ratings", list ? list->dump() : "missing",
                          "an array of {\"genome\", \"rating\"}");
  std::vector<app::GenomeRating> out;
  for (std::size_t i = 0; i < list->size(); ++i) {
    const json& e = (*list)[i];
    const std::string here = "/ratings/" + std::to_string(i);
    if (!e.is_object()) return d::field_error(here, e.dump(), "{\"genome\", \"rating\"}");
    if (auto ok = d::only_keys(e, here, {"genome", "rating"}); !ok) return ok.error();
    auto genome = d::opt_int(e, here, "genome");
    auto rating = d::opt_number(e, here, "rating");
    if (!genome) return genome.error();
    if (!rating) return rating.error();
    if (!*genome) return d::field_error(here + "/genome", "missing", "a genome index");
    if (!*rating || **rating < 0 || **rating > 1)
      return d::field_error(here + "/rating", *rating ? std::to_string(**rating) : "missing",
                            "a rating in [0, 1]");
    out.push_back({static_cast<std::size_t>(**genome), **rating, {}});
  }
  return out;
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
    auto r = decode_run(*body, context);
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
               auto ratings = decode_ratings(*body, generation);
               if (!ratings) return error_response(ratings.error());
               auto rated = app::rate_genomes(context.options.project, args.at("name"), generation,
                                              std::move(*ratings), *board->book(args.at("name")),
                                              "request body#");
               return rated ? json_response(app::to_json(*rated)) : error_response(rated.error());
             });
  router.add("GET", "/api/v1/runs/{name}/best", [&context](const Request&, const RouteArgs& args) {
    auto best = app::best_phenotype(context.options.project, args.at("name"));
    return best ? json_response(app::to_json(*best)) : error_response(best.error());
  });
}

}  // namespace boodle::server
