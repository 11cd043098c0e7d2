// The simulation, run and session routes through Api::handle (no network) on a small demo
// project: a live simulation's controls, its frames and status events on the hub, a two-
// generation GA run with generation events, ratings and Fig. 8's best phenotype, the UI session
// surviving a new Api (a reload), and bad bodies answered 400 naming the field.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <fstream>
#include <functional>
#include <string>
#include <thread>
#include <vector>

#include "boodle/app/simulate.hpp"
#include "boodle/server/api.hpp"
#include "boodle/sim/scene.hpp"
#include "frame.hpp"
#include "optimise_test_util.hpp"
#include "test_util.hpp"

namespace boodle::server {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using testing::TempDir;

Response call(Api& api, const std::string& method, const std::string& path,
              const std::string& body = "") {
  return api.handle(Request{method, path, {}, body, "application/json"});
}

json body_of(const Response& r) { return json::parse(r.body); }

/// The error's `where` of a 400 answer ("" when the answer is not a 400).
std::string bad_field(const Response& r) {
  EXPECT_EQ(r.status, 400) << r.body;
  return r.status == 400 ? body_of(r)["error"]["where"].get<std::string>() : "";
}

/// Waits up to `seconds` for `done`; returns it.
bool eventually(const std::function<bool()>& done, double seconds = 120) {
  const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
  while (!done()) {
    if (std::chrono::steady_clock::now() > end) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  return true;
}

/// Everything a hub subscriber received so far.
struct Received {
  std::vector<json> events;
  std::vector<DecodedFrame> frames;
  void drain(Subscriber& sub) {
    while (auto m = sub.next()) {
      if (m->binary) {
        auto f = decode_frame(*m->data);
        EXPECT_TRUE(f) << f.error().message();
        if (f) frames.push_back(std::move(*f));
      } else {
        events.push_back(json::parse(*m->data));
      }
    }
  }
  [[nodiscard]] std::size_t of_type(const std::string& type) const {
    std::size_t n = 0;
    for (const json& e : events) n += e["type"] == type ? 1 : 0;
    return n;
  }
};

TEST(ServerFrame, EncodesAndDecodesAWorld) {
  auto model = sim::load_scene(std::string(BOODLE_SOURCE_DIR) + "/scenes/nine-cells.json");
  ASSERT_TRUE(model) << model.error().message();
  sim::World world = sim::make_world(*model, 1);
  FrameEncoder encoder;
  const std::string exact = encoder.encode(*model, world, false);
  EXPECT_EQ(exact.size() % 4, 0u);
  auto f = decode_frame(exact);
  ASSERT_TRUE(f) << f.error().message();
  ASSERT_EQ(f->particles, world.particles.size());
  ASSERT_EQ(f->cells, world.cells.size());
  EXPECT_EQ(f->flags & kFrameQuantised, 0u);
  for (std::size_t i = 0; i < world.particles.size(); ++i) {
    EXPECT_EQ(f->positions[3 * i], world.particles.x[i]);
    EXPECT_EQ(f->positions[3 * i + 1], world.particles.y[i]);
    EXPECT_EQ(f->positions[3 * i + 2], world.particles.z[i]);
  }
  EXPECT_EQ(f->first_particle, world.cells.begin);
  EXPECT_EQ(f->type, world.cells.type);
  EXPECT_EQ(f->stress, world.cells.tensile_stress);

  const std::string small = *encoder.encode_shared(*model, world, true);
  EXPECT_EQ(small.size() % 4, 0u);
  EXPECT_LT(small.size(), exact.size());
  auto q = decode_frame(small);
  ASSERT_TRUE(q) << q.error().message();
  EXPECT_NE(q->flags & kFrameQuantised, 0u);
  const std::vector<float>* axes[3] = {&world.particles.x, &world.particles.y, &world.particles.z};
  // Within half a quantum, plus the float rounding of origin + q * scale (a few ulps).
  for (std::size_t i = 0; i < world.particles.size(); ++i)
    for (int a = 0; a < 3; ++a) {
      const float x = (*axes[a])[i];
      EXPECT_NEAR(q->positions[3 * i + a], x, q->scale[a] / 2 + 1e-6f * (1 + std::abs(x)));
    }
  EXPECT_EQ(q->first_particle, world.cells.begin);

  EXPECT_FALSE(decode_frame(exact.substr(0, exact.size() - 4)));
  EXPECT_FALSE(decode_frame("BFRX" + exact.substr(4)));
}

TEST(ServerSession, RoundTripSurvivesAReload) {
  const TempDir dir("server-session");
  ApiOptions options;
  options.project = dir / "project";
  {
    Api api(options);
    EXPECT_EQ(body_of(call(api, "GET", "/api/v1/session")), json::object());
    auto put = call(api, "PUT", "/api/v1/session", R"({"menu": "simulate", "state": [1, 2]})");
    EXPECT_EQ(put.status, 200) << put.body;
    EXPECT_EQ(bad_field(call(api, "PUT", "/api/v1/session", "[1]")), "request body");
  }
  Api reloaded(options);
  const json session = body_of(call(reloaded, "GET", "/api/v1/session"));
  EXPECT_EQ(session["menu"], "simulate");
  auto saved = call(reloaded, "POST", "/api/v1/save", R"({"session": {"menu": "save"}})");
  ASSERT_EQ(saved.status, 200) << saved.body;
  EXPECT_EQ(body_of(saved)["saved"], true);
  EXPECT_EQ(body_of(saved)["project"], options.project.string());
  EXPECT_EQ(body_of(call(reloaded, "GET", "/api/v1/session"))["menu"], "save");
  EXPECT_EQ(call(reloaded, "POST", "/api/v1/save").status, 200);
  EXPECT_EQ(bad_field(call(reloaded, "POST", "/api/v1/save", R"({"sesion": {}})")),
            "request body#/sesion");
}

/// One small demo project for the simulation and run tests (built once per process).
class ServerSim : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new TempDir("server-sim");
    auto r = testing::build_small_demo(dir_->path());
    ASSERT_TRUE(r) << r.error().message();
  }
  static void TearDownTestSuite() {
    delete dir_;
    dir_ = nullptr;
  }
  static ApiOptions options() {
    ApiOptions o;
    o.project = dir_->path() / "project";
    o.threads = 1;
    return o;
  }
  static fs::path write_experiment() {
    const json e = testing::small_experiment({{"ga", {{"generations", 2}}}});
    const fs::path path = dir_->path() / "small.json";
    std::ofstream(path) << e.dump(2);
    return path;
  }
  static TempDir* dir_;
};

TempDir* ServerSim::dir_ = nullptr;

constexpr const char* kState = R"("state": {"series": "phantom", "index": 0})";

TEST_F(ServerSim, BadSimulationBodiesNameTheField) {
  Api api(options());
  EXPECT_EQ(body_of(call(api, "GET", "/api/v1/simulation"))["status"], "none");
  EXPECT_EQ(call(api, "POST", "/api/v1/simulation/start").status, 404);
  EXPECT_EQ(bad_field(call(api, "POST", "/api/v1/simulation", "{}")), "request body#/state");
  EXPECT_EQ(bad_field(call(api, "POST", "/api/v1/simulation",
                           R"({"state": {"series": "phantom", "index": "0"}})")),
            "request body#/state/index");
  EXPECT_EQ(bad_field(call(api, "POST", "/api/v1/simulation",
                           std::string("{") + kState + R"(, "sed": 3})")),
            "request body#/sed");
  EXPECT_EQ(bad_field(call(api, "POST", "/api/v1/simulation",
                           std::string("{") + kState + R"(, "speed": {"steps_per_s": 0}})")),
            "request body#/speed/steps_per_s");
  auto missing =
      call(api, "POST", "/api/v1/simulation", R"({"state": {"series": "phantom", "index": 9}})");
  EXPECT_EQ(missing.status, 404) << missing.body;
}

TEST_F(ServerSim, ASimulationStartsPausesStepsStopsAndStreams) {
  Api api(options());
  auto sub = api.hub().subscribe(nullptr);
  Received got;
  auto created = call(api, "POST", "/api/v1/simulation",
                      std::string("{") + kState + R"(, "threads": 1, "quantise": true,
                                                       "speed": {"frame_every": 2}})");
  ASSERT_EQ(created.status, 200) << created.body;
  const json ready = body_of(created);
  EXPECT_EQ(ready["status"], "ready");
  EXPECT_EQ(ready["history"].size(), 1u);
  const std::size_t cells = ready["cells"], particles = ready["particles"];
  EXPECT_GT(cells, 0u);
  ASSERT_TRUE(eventually([&] { return got.drain(*sub), !got.frames.empty(); }));  // step 0
  EXPECT_EQ(got.frames.back().step, 0u);
  EXPECT_EQ(got.frames.back().cells, cells);
  EXPECT_EQ(got.frames.back().particles, particles);

  auto stepped = call(api, "POST", "/api/v1/simulation/step", R"({"steps": 4})");
  ASSERT_EQ(stepped.status, 200) << stepped.body;
  ASSERT_TRUE(eventually(
      [&] { return body_of(call(api, "GET", "/api/v1/simulation"))["status"] == "paused"; }));
  const json paused = body_of(call(api, "GET", "/api/v1/simulation"));
  EXPECT_EQ(paused["step"], 4);
  EXPECT_GT(paused["history"].size(), 1u);
  ASSERT_TRUE(eventually([&] { return got.drain(*sub), got.frames.back().step == 4; }));

  EXPECT_EQ(bad_field(call(api, "POST", "/api/v1/simulation/step", R"({"steps": 0})")),
            "request body#/steps");
  EXPECT_EQ(bad_field(call(api, "PUT", "/api/v1/simulation/speed", R"({"steps_per_s": -1})")),
            "request body#/steps_per_s");
  auto speed =
      call(api, "PUT", "/api/v1/simulation/speed", R"({"steps_per_s": null, "frame_every": 3})");
  ASSERT_EQ(speed.status, 200) << speed.body;
  EXPECT_EQ(body_of(speed)["speed"]["frame_every"], 3);
  EXPECT_TRUE(body_of(speed)["speed"]["steps_per_s"].is_null());

  ASSERT_EQ(body_of(call(api, "POST", "/api/v1/simulation/start"))["status"], "running");
  ASSERT_TRUE(
      eventually([&] { return body_of(call(api, "GET", "/api/v1/simulation"))["step"] >= 7; }));
  const json at = body_of(call(api, "POST", "/api/v1/simulation/pause"));
  EXPECT_EQ(at["status"], "paused");
  EXPECT_GE(at["step"], 7);
  EXPECT_EQ(body_of(call(api, "POST", "/api/v1/simulation/stop"))["status"], "finished");
  EXPECT_EQ(call(api, "POST", "/api/v1/simulation/start").status, 409);
  ASSERT_TRUE(eventually([&] {
    got.drain(*sub);
    return !got.events.empty() && got.events.back()["status"] == "finished";
  }));
  EXPECT_GE(got.of_type("simulation"), 4u);  // ready, running, paused, ..., finished
  for (const json& e : got.events)
    if (e["type"] == "simulation") {
      EXPECT_FALSE(e.contains("history"));
      EXPECT_TRUE(e.contains("last"));
    }
  EXPECT_EQ(got.frames.back().step, at["step"]);
}

// A scene (POST /api/v1/simulation) or an experiment (POST /api/v1/runs) is read only from inside
// the allowed roots (by default the project's parent folder), as a landmark file or a scan is:
// not an absolute path elsewhere, not a ".." escape. Nothing starts.
TEST_F(ServerSim, SceneAndExperimentPathsOutsideTheAllowedRootsAreRefused) {
  Api api(options());
  const fs::path experiment = write_experiment();
  const fs::path root = dir_->path();
  for (const fs::path& outside : {fs::path("/etc/boodle-scene.json"),
                                  root / ".." / experiment.filename()}) {
    const Response sim = call(api, "POST", "/api/v1/simulation",
                              json{{"state", {{"series", "phantom"}, {"index", 0}}},
                                   {"scene", outside.string()}}
                                  .dump());
    EXPECT_EQ(bad_field(sim), "request body#/scene") << sim.body;
    EXPECT_NE(sim.body.find("outside the allowed folders"), std::string::npos) << sim.body;
    const Response run = call(api, "POST", "/api/v1/runs",
                              json{{"experiment", outside.string()}, {"name", "outside"}}.dump());
    EXPECT_EQ(bad_field(run), "request body#/experiment") << run.body;
    EXPECT_NE(run.body.find("outside the allowed folders"), std::string::npos) << run.body;
  }
  EXPECT_EQ(body_of(call(api, "GET", "/api/v1/simulation"))["status"], "none");
  for (const auto& r : body_of(call(api, "GET", "/api/v1/runs"))) EXPECT_NE(r["name"], "outside");
}

TEST_F(ServerSim, ARunReportsGenerationsTakesRatingsAndShowsItsBest) {
  Api api(options());
  auto sub = api.hub().subscribe(nullptr);
  Received got;
  const std::string experiment = write_experiment().string();
  EXPECT_EQ(bad_field(call(api, "POST", "/api/v1/runs", json{{"experiment", experiment}}.dump())),
            "request body#/name");
  EXPECT_EQ(
      bad_field(call(api, "POST", "/api/v1/runs",
                     json{{"experiment", experiment}, {"name", "x"}, {"population", 1}}.dump())),
      "request body#/population");
  auto started = call(api, "POST", "/api/v1/runs",
                      json{{"experiment", experiment}, {"name", "live"}, {"particles", 1}}.dump());
  ASSERT_EQ(started.status, 202) << started.body;
  const std::string job = body_of(started)["job"];
  auto state = [&] { return body_of(call(api, "GET", "/api/v1/jobs/" + job))["state"]; };
  ASSERT_TRUE(eventually([&] { return state() != "running"; }, 600));
  ASSERT_EQ(state(), "done") << call(api, "GET", "/api/v1/jobs/" + job).body;
  got.drain(*sub);
  ASSERT_EQ(got.of_type("generation"), 2u);
  for (const json& e : got.events)
    if (e["type"] == "generation") {
      EXPECT_EQ(e["run"], "live");
      EXPECT_EQ(e["genomes"].size(), 4u);
      EXPECT_EQ(e["expected_cells"], json({554, 889, 1296}));
    }

  const json runs = body_of(call(api, "GET", "/api/v1/runs"));
  bool listed = false;
  for (const json& r : runs) listed = listed || r["name"] == "live";
  EXPECT_TRUE(listed);
  EXPECT_EQ(body_of(call(api, "GET", "/api/v1/runs/live"))["generations"].size(), 2u);
  EXPECT_EQ(call(api, "GET", "/api/v1/runs/nope").status, 404);

  auto rated = call(api, "POST", "/api/v1/runs/live/ratings",
                    R"({"generation": 1, "ratings": [{"genome": 0, "rating": 0.5}]})");
  ASSERT_EQ(rated.status, 200) << rated.body;
  EXPECT_EQ(body_of(rated)["rated"], 1);
  EXPECT_EQ(body_of(rated)["stored"], true);
  EXPECT_EQ(bad_field(call(api, "POST", "/api/v1/runs/live/ratings",
                           R"({"generation": 1, "ratings": [{"genome": 0, "rating": 1.5}]})")),
            "request body#/ratings/0/rating");
  EXPECT_EQ(bad_field(call(api, "POST", "/api/v1/runs/live/ratings",
                           R"({"generation": 1, "ratings": [{"genome": 9, "rating": 1}]})")),
            "request body#/ratings/0/genome");

  auto best = call(api, "GET", "/api/v1/runs/live/best");
  ASSERT_EQ(best.status, 200) << best.body;
  const json b = body_of(best);
  ASSERT_EQ(b["targets"].size(), 3u);
  const json& t = b["targets"][0];
  EXPECT_GT(t["hull"]["vertices"].size(), 3u);
  EXPECT_GT(t["target_hull"]["triangles"].size(), 3u);
  EXPECT_FALSE(t["segments"].empty());
  EXPECT_EQ(t["segments"][0].size(), 2u);
  EXPECT_TRUE(t.contains("F"));

  // A finished run resumes to done at once (nothing left to evaluate).
  auto resumed = call(api, "POST", "/api/v1/runs/live/resume");
  ASSERT_EQ(resumed.status, 202) << resumed.body;
  const std::string again = body_of(resumed)["job"];
  ASSERT_TRUE(eventually(
      [&] { return body_of(call(api, "GET", "/api/v1/jobs/" + again))["state"] != "running"; },
      600));
  EXPECT_EQ(body_of(call(api, "GET", "/api/v1/jobs/" + again))["state"], "done");
}

// The optimise gallery: ?generation=G&genome=I re-evaluates that stored genome for its thumbnail
// (the BEST shape, naming it; a generation or genome the run lacks is a 404, one of the two
// alone a 400), and GET .../ratings lists the ratings the session recorded.
TEST_F(ServerSim, AnyStoredGenomesPhenotypeIsShownByGenerationAndIndex) {
  Api api(options());
  // GET /api/v1/runs/gallery/best with a query.
  auto shown_genome = [](Api& a, std::vector<std::pair<std::string, std::string>> query) {
    return a.handle(Request{"GET", "/api/v1/runs/gallery/best", std::move(query), "", ""});
  };
  const std::string experiment = write_experiment().string();
  auto started = call(api, "POST", "/api/v1/runs",
                      json{{"experiment", experiment}, {"name", "gallery"}, {"generations", 1},
                           {"population", 2}, {"particles", 1}}
                          .dump());
  ASSERT_EQ(started.status, 202) << started.body;
  const std::string job = body_of(started)["job"];
  auto state = [&] { return body_of(call(api, "GET", "/api/v1/jobs/" + job))["state"]; };
  ASSERT_TRUE(eventually([&] { return state() != "running"; }, 600));
  ASSERT_EQ(state(), "done") << call(api, "GET", "/api/v1/jobs/" + job).body;

  const json run = body_of(call(api, "GET", "/api/v1/runs/gallery"));
  ASSERT_EQ(run["generations"].size(), 1u);
  const json& stored = run["generations"][0]["genomes"][1];
  auto shown = shown_genome(api, {{"generation", "0"}, {"genome", "1"}});
  ASSERT_EQ(shown.status, 200) << shown.body;
  const json g = body_of(shown);
  EXPECT_EQ(g["generation"], 0);
  EXPECT_EQ(g["genome"], 1);
  EXPECT_EQ(g["bits"], stored["bits"]);
  EXPECT_EQ(g["reproduced"], true);
  ASSERT_EQ(g["targets"].size(), stored["targets"].size());
  EXPECT_EQ(g["targets"][0]["cells"], stored["targets"][0]["cells"]);
  EXPECT_GT(g["targets"][0]["hull"]["vertices"].size(), 3u);

  // A rating of this stored genome is recorded with its bits, and listed.
  auto rated = call(api, "POST", "/api/v1/runs/gallery/ratings",
                    R"({"generation": 0, "ratings": [{"genome": 1, "rating": 0.25}]})");
  ASSERT_EQ(rated.status, 200) << rated.body;
  const json ratings = body_of(call(api, "GET", "/api/v1/runs/gallery/ratings"));
  EXPECT_EQ(ratings["run"], "gallery");
  EXPECT_EQ(ratings["ratings"], json::array({{{"generation", 0},
                                              {"genome", 1},
                                              {"rating", 0.25},
                                              {"bits", stored["bits"]}}}));
  EXPECT_EQ(call(api, "GET", "/api/v1/runs/nope/ratings").status, 404);

  EXPECT_EQ(shown_genome(api, {{"generation", "3"}, {"genome", "0"}}).status, 404);
  EXPECT_EQ(shown_genome(api, {{"generation", "0"}, {"genome", "2"}}).status, 404);
  EXPECT_EQ(bad_field(shown_genome(api, {{"generation", "0"}})),
            "query ?genome");
  EXPECT_EQ(bad_field(shown_genome(api, {{"generation", "x"}, {"genome", "0"}})),
            "query ?generation");
}

}  // namespace
}  // namespace boodle::server
