// The Simulate menu: one live simulation per session (shared by every tab), its controls, and
// its stream: binary frames (frame.hpp) and {"type": "simulation"} status events.
#include <limits>
#include <memory>
#include <mutex>
#include <optional>

#include "boodle/app/json.hpp"
#include "boodle/app/live_simulation.hpp"
#include "decode.hpp"
#include "frame.hpp"
#include "routes.hpp"

namespace boodle::server {

namespace {

using nlohmann::json;

// Far beyond any rate, finite for the arithmetic.
constexpr double kMaxNumber = std::numeric_limits<double>::max();

/// The session's simulation: replaced whole by POST /api/v1/simulation. Thread-safe.
class SimulationSlot {
 public:
  void replace(std::shared_ptr<app::LiveSimulation> next) {
    std::shared_ptr<app::LiveSimulation> old;
    {
      std::lock_guard lock(mutex_);
      old = std::exchange(sim_, std::move(next));
    }
    // The old one stops and joins here, outside the lock (a request in flight may hold it too;
    // then it goes when that request ends).
  }
  [[nodiscard]] std::shared_ptr<app::LiveSimulation> get() const {
    std::lock_guard lock(mutex_);
    return sim_;
  }

 private:
  mutable std::mutex mutex_;
  std::shared_ptr<app::LiveSimulation> sim_;
};

/// {"type": "simulation", ...the status without history}.
std::string status_event(const app::LiveSimulationStatus& status) {
  json event = app::to_json(status);
  event["type"] = "simulation";
  return event.dump(-1, ' ', false, json::error_handler_t::replace);
}

/// The callbacks that stream a simulation to the hub: frames, and status events.
void stream_to(Hub& hub, bool quantise, app::LiveSimulationOptions& options) {
  auto encoder = std::make_shared<FrameEncoder>();  // the stepping thread's alone
  options.on_frame = [&hub, encoder, quantise](const sim::Model& model, const sim::World& world) {
    hub.publish_frame(encoder->encode_shared(model, world, quantise));
  };
  options.on_status = [&hub](const app::LiveSimulationStatus& status) {
    hub.publish_event(status_event(status));
  };
}

Expected<app::LiveSpeed> decode_speed(const BodyFields& body, app::LiveSpeed speed) {
  std::optional<double> steps_per_s;
  std::optional<std::int64_t> frame_every;
  constexpr std::int64_t kMax = std::numeric_limits<std::int64_t>::max();
  if (auto r = first_error({body.only({"steps_per_s", "frame_every"}),
                            body.read_number("steps_per_s", 0.0, kMaxNumber, steps_per_s),
                            body.read_integer("frame_every", 1, kMax, frame_every)});
      !r)
    return r.error();
  if (body.has("steps_per_s")) speed.steps_per_s = steps_per_s;  // null: unlimited
  if (frame_every) speed.frame_every = *frame_every;
  if (speed.steps_per_s && !(*speed.steps_per_s > 0))
    return body.error("steps_per_s", std::to_string(*speed.steps_per_s),
                      "steps per second > 0, or null (as fast as it goes)");
  return speed;
}

/// POST /api/v1/simulation's body as a request.
Expected<app::LiveSimulationRequest> decode_create(const BodyFields& body,
                                                   const ApiContext& context, bool& quantise) {
  if (auto r =
          body.only({"state", "scene", "tissue_collider", "seed", "threads", "quantise", "speed"});
      !r)
    return r.error();
  app::LiveSimulationRequest r;
  auto state = body.required_state("state", context.options.project);
  if (!state) return state.error();
  r.model.state = *state;
  std::string scene;
  std::optional<std::int64_t> seed, threads;
  std::optional<BodyFields> speed;
  constexpr std::int64_t kMax = std::numeric_limits<std::int64_t>::max();
  if (auto e = first_error(
          {body.read_string("scene", scene, Text::kNonEmpty),
           body.read_bool("tissue_collider", r.model.tissue_collider),
           body.read_integer("seed", 0, kMax, seed), body.read_integer("threads", 0, 1024, threads),
           body.read_bool("quantise", quantise),
           body.read_object("speed", "{\"steps_per_s\", \"frame_every\"}", speed)});
      !e)
    return e.error();
  if (!scene.empty()) {
    auto inside = file_within_roots(body, "scene", scene, context.options);
    if (!inside) return inside.error();
    r.model.scene = *inside;
  }
  if (seed) r.options.seed = static_cast<std::uint64_t>(*seed);
  r.options.threads = static_cast<int>(threads.value_or(context.options.threads));
  if (speed) {
    auto s = decode_speed(*speed, r.options.speed);
    if (!s) return s.error();
    r.options.speed = *s;
  }
  return r;
}

Response no_simulation() {
  return error_response(make_error(ErrorCode::kNotFound, "simulation", "no simulation yet",
                                   "POST /api/v1/simulation with a state"));
}

Response status_response(const app::LiveSimulation& sim) {
  return json_response(app::to_json(sim.status(true)));
}

/// A control route: `control(sim, body)` on the session's simulation, then its status.
template <class Control>
Route control_route(std::shared_ptr<SimulationSlot> slot, Control control) {
  return [slot, control](const Request& request, const RouteArgs&) {
    auto sim = slot->get();
    if (!sim) return no_simulation();
    auto body = body_or_empty(request);
    if (!body) return error_response(body.error());
    if (auto ok = control(*sim, BodyFields(*body)); !ok) return error_response(ok.error());
    return status_response(*sim);
  };
}

}  // namespace

void add_simulation_routes(Router& router, ApiContext& context) {
  auto slot = std::make_shared<SimulationSlot>();
  router.add("GET", "/api/v1/simulation", [slot](const Request&, const RouteArgs&) {
    auto sim = slot->get();
    return sim ? status_response(*sim) : json_response({{"status", "none"}});
  });
  router.add("POST", "/api/v1/simulation",
             [slot, &context](const Request& request, const RouteArgs&) {
               auto body = parse_body(request);
               if (!body) return error_response(body.error());
               bool quantise = false;
               auto r = decode_create(BodyFields(*body), context, quantise);
               if (!r) return error_response(r.error());
               stream_to(context.hub, quantise, r->options);
               auto made = app::make_live_simulation(std::move(*r));
               if (!made) return error_response(made.error());
               std::shared_ptr<app::LiveSimulation> sim = std::move(*made);
               slot->replace(sim);  // the old one's last frame and events come before the new one's
               context.hub.publish_event(status_event(sim->status(false)));
               sim->request_frame();  // every tab sees step 0 before start
               return status_response(*sim);
             });
  using Sim = app::LiveSimulation;
  router.add("POST", "/api/v1/simulation/start",
             control_route(slot, [](Sim& sim, const BodyFields&) { return sim.start(); }));
  router.add("POST", "/api/v1/simulation/pause",
             control_route(slot, [](Sim& sim, const BodyFields&) { return sim.pause(); }));
  router.add("POST", "/api/v1/simulation/stop",
             control_route(slot, [](Sim& sim, const BodyFields&) {
               sim.stop();
               return ok();
             }));
  router.add("POST", "/api/v1/simulation/step",
             control_route(slot, [](Sim& sim, const BodyFields& body) -> Expected<void> {
               std::optional<std::int64_t> steps;
               if (auto r = first_error(
                       {body.only({"steps"}), body.read_integer("steps", 1, 1'000'000'000, steps)});
                   !r)
                 return r.error();
               return sim.step(steps.value_or(1));
             }));
  router.add("PUT", "/api/v1/simulation/speed",
             control_route(slot, [](Sim& sim, const BodyFields& body) -> Expected<void> {
               auto speed = decode_speed(body, sim.status(false).speed);
               if (!speed) return speed.error();
               return sim.set_speed(*speed);
             }));
}

}  // namespace boodle::server
