// The Simulate menu: one live simulation per session (shared by every tab), its controls, and
// its stream: binary frames (frame.hpp) and {"type": "simulation"} status events.
#include <memory>
#include <mutex>

#include "boodle/app/json.hpp"
#include "boodle/app/live_simulation.hpp"
#include "decode_sim.hpp"
#include "frame.hpp"
#include "routes.hpp"

namespace boodle::server {

namespace {

namespace d = sim_decode;
using nlohmann::json;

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

Expected<app::LiveSpeed> decode_speed(const json& body, std::string_view pointer,
                                      app::LiveSpeed speed) {
  if (auto ok = d::only_keys(body, pointer, {"steps_per_s", "frame_every"}); !ok) return ok.error();
  auto steps_per_s = d::opt_number(body, pointer, "steps_per_s");
  if (!steps_per_s) return steps_per_s.error();
  auto frame_every = d::opt_int(body, pointer, "frame_every", 1);
  if (!frame_every) return frame_every.error();
  if (body.contains("steps_per_s")) speed.steps_per_s = *steps_per_s;  // null: unlimited
  if (*frame_every) speed.frame_every = **frame_every;
  if (speed.steps_per_s && !(*speed.steps_per_s > 0))
    return d::field_error(std::string(pointer) + "/steps_per_s", std::to_string(*speed.steps_per_s),
                          "steps per second > 0, or null (as fast as it goes)");
  return speed;
}

/// POST /api/v1/simulation's body as a request.
Expected<app::LiveSimulationRequest> decode_create(const json& body, const ApiContext& context,
                                                   bool& quantise) {
  if (auto ok = d::only_keys(
          body, "", {"state", "scene", "tissue_collider", "seed", "threads", "quantise", "speed"});
      !ok)
    return ok.error();
  app::LiveSimulationRequest r;
  auto state = d::req_state(body, "", "state", context.options.project);
  if (!state) return state.error();
  r.model.state = *state;
  auto scene = d::opt_string(body, "", "scene");
  auto collider = d::opt_bool(body, "", "tissue_collider");
  auto seed = d::opt_int(body, "", "seed");
  auto threads = d::opt_int(body, "", "threads", 0, 1024);
  auto q = d::opt_bool(body, "", "quantise");
  if (!scene) return scene.error();
  if (!collider) return collider.error();
  if (!seed) return seed.error();
  if (!threads) return threads.error();
  if (!q) return q.error();
  if (*scene) r.model.scene = **scene;
  r.model.tissue_collider = collider->value_or(false);
  if (*seed) r.options.seed = static_cast<std::uint64_t>(**seed);
  r.options.threads = static_cast<int>(threads->value_or(context.options.threads));
  quantise = q->value_or(false);
  if (const json* speed = d::find(body, "speed")) {
    if (!speed->is_object()) return d::field_error("/speed", speed->dump(), "an object");
    auto s = decode_speed(*speed, "/speed", r.options.speed);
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
    auto body = d::body_or_empty(request);
    if (!body) return error_response(body.error());
    if (auto ok = control(*sim, *body); !ok) return error_response(ok.error());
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
               auto r = decode_create(*body, context, quantise);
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
             control_route(slot, [](Sim& sim, const json&) { return sim.start(); }));
  router.add("POST", "/api/v1/simulation/pause",
             control_route(slot, [](Sim& sim, const json&) { return sim.pause(); }));
  router.add("POST", "/api/v1/simulation/stop", control_route(slot, [](Sim& sim, const json&) {
               sim.stop();
               return ok();
             }));
  router.add("POST", "/api/v1/simulation/step",
             control_route(slot, [](Sim& sim, const json& body) -> Expected<void> {
               if (auto ok = d::only_keys(body, "", {"steps"}); !ok) return ok.error();
               auto steps = d::opt_int(body, "", "steps", 1, 1'000'000'000);
               if (!steps) return steps.error();
               return sim.step(steps->value_or(1));
             }));
  router.add("PUT", "/api/v1/simulation/speed",
             control_route(slot, [](Sim& sim, const json& body) -> Expected<void> {
               auto speed = decode_speed(body, "", sim.status(false).speed);
               if (!speed) return speed.error();
               return sim.set_speed(*speed);
             }));
}

}  // namespace boodle::server
