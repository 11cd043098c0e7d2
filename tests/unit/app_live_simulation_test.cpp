// The live simulation: the same seed and threads give the same world whatever the pausing,
// start/pause/step/stop move through the statuses, frames come every frame_every steps, the
// history stays bounded, and bad settings are refused naming the field.
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "boodle/app/live_simulation.hpp"
#include "boodle/app/simulate.hpp"
#include "boodle/core/parallel.hpp"
#include "boodle/sim/step.hpp"

namespace boodle {
namespace {

sim::Model nine_cells() {
  app::ModelRequest r;
  r.scene = std::string(BOODLE_SOURCE_DIR) + "/scenes/nine-cells.json";
  auto built = app::build_model(r);
  EXPECT_TRUE(built) << built.error().message();
  return std::move(built->model);
}

Hash128 stepped_by_hand(const sim::Model& model, int steps, int threads) {
  sim::World world = sim::make_world(model, model.seed);
  ParallelFor pool(threads);
  sim::StepContext ctx{&pool};
  for (int s = 0; s < steps; ++s) sim::step(model, world, ctx);
  return sim::state_hash(world);
}

std::unique_ptr<app::LiveSimulation> live(app::LiveSimulationOptions options = {}) {
  auto sim = app::LiveSimulation::create(nine_cells(), std::move(options));
  EXPECT_TRUE(sim) << sim.error().message();
  return std::move(*sim);
}

TEST(AppLiveSimulation, PausingDoesNotChangeTheWorld) {
  const sim::Model model = nine_cells();
  const Hash128 straight = stepped_by_hand(model, 100, 2);
  app::LiveSimulationOptions options;
  options.threads = 2;
  auto sim = live(options);
  ASSERT_TRUE(sim->step(30));
  ASSERT_TRUE(sim->wait_until_idle(60));
  EXPECT_EQ(sim->status().status, app::LiveStatus::kPaused);
  EXPECT_EQ(sim->status().step, 30u);
  ASSERT_TRUE(sim->step(70));
  ASSERT_TRUE(sim->wait_until_idle(60));
  EXPECT_EQ(sim->status().step, 100u);
  EXPECT_EQ(sim->state_hash(), straight);

  // Free running, paused wherever it happens to be: the same world as that many steps by hand.
  auto free = live(options);
  ASSERT_TRUE(free->start());
  for (int i = 0; i < 60000 && free->status().step < 5; ++i)  // bounded: 60 s at most
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  ASSERT_TRUE(free->pause());
  const auto at = free->status();
  EXPECT_EQ(at.status, app::LiveStatus::kPaused);
  EXPECT_EQ(free->state_hash(), stepped_by_hand(model, static_cast<int>(at.step), 2));
}

TEST(AppLiveSimulation, StatusesFramesAndStop) {
  std::mutex m;
  std::vector<std::uint64_t> frames;
  std::vector<app::LiveStatus> statuses;
  app::LiveSimulationOptions options;
  options.threads = 1;
  options.speed.frame_every = 4;
  options.on_frame = [&](const sim::Model&, const sim::World& w) {
    std::lock_guard lock(m);
    frames.push_back(w.step_index);
  };
  options.on_status = [&](const app::LiveSimulationStatus& s) {
    std::lock_guard lock(m);
    EXPECT_TRUE(s.history.empty());
    statuses.push_back(s.status);
  };
  auto sim = live(options);
  EXPECT_EQ(sim->status().status, app::LiveStatus::kReady);
  EXPECT_EQ(sim->status().history.size(), 1u);  // step 0
  EXPECT_FALSE(sim->step(0));
  ASSERT_TRUE(sim->step(10));
  ASSERT_TRUE(sim->wait_until_idle(60));
  sim->stop();
  EXPECT_EQ(sim->status().status, app::LiveStatus::kFinished);
  auto again = sim->start();
  ASSERT_FALSE(again);
  EXPECT_EQ(again.error().code, ErrorCode::kConflict);
  sim.reset();  // joins: every callback has run
  std::lock_guard lock(m);
  // Every 4th step, the end of the step(10), and the stop's frame.
  EXPECT_EQ(frames, (std::vector<std::uint64_t>{4, 8, 10, 10}));
  ASSERT_GE(statuses.size(), 3u);
  EXPECT_EQ(statuses.front(), app::LiveStatus::kRunning);
  EXPECT_EQ(statuses.back(), app::LiveStatus::kFinished);
}

TEST(AppLiveSimulation, HistoryStaysBoundedAndEvenlySpaced) {
  app::LiveSimulationOptions options;
  options.threads = 1;
  options.history_capacity = 8;
  auto sim = live(options);
  ASSERT_TRUE(sim->step(40));
  ASSERT_TRUE(sim->wait_until_idle(60));
  const auto s = sim->status();
  EXPECT_LT(s.history.size(), 8u);
  EXPECT_GE(s.history.size(), 4u);
  EXPECT_EQ(s.history.front().step, 0u);
  for (std::size_t i = 1; i < s.history.size(); ++i)
    EXPECT_EQ(s.history[i].step - s.history[i - 1].step, s.history_stride);
  EXPECT_EQ(s.last.step, 40u);
  EXPECT_EQ(s.last.cells, s.cells);
}

TEST(AppLiveSimulation, SpeedLimitsTheStepRate) {
  app::LiveSimulationOptions options;
  options.threads = 1;
  options.speed.steps_per_s = 50;
  auto sim = live(options);
  const auto t0 = std::chrono::steady_clock::now();
  ASSERT_TRUE(sim->step(10));
  ASSERT_TRUE(sim->wait_until_idle(60));
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  EXPECT_GE(s, 0.15);  // 10 steps at 50/s: 0.18 s after the first
  ASSERT_TRUE(sim->set_speed({std::nullopt, 2}));
  EXPECT_FALSE(sim->status().speed.steps_per_s);
  EXPECT_EQ(sim->status().speed.frame_every, 2);
}

TEST(AppLiveSimulation, BadSettingsNameTheField) {
  app::LiveSimulationOptions options;
  options.speed.steps_per_s = 0;
  auto bad = app::LiveSimulation::create(nine_cells(), options);
  ASSERT_FALSE(bad);
  EXPECT_EQ(bad.error().where, "speed/steps_per_s");
  options.speed = {};
  options.speed.frame_every = 0;
  bad = app::LiveSimulation::create(nine_cells(), options);
  ASSERT_FALSE(bad);
  EXPECT_EQ(bad.error().where, "speed/frame_every");
  auto sim = live();
  auto speed = sim->set_speed({-1.0, 1});
  ASSERT_FALSE(speed);
  EXPECT_EQ(speed.error().where, "speed/steps_per_s");
  app::LiveSimulationRequest no_state;
  no_state.model.tissue_collider = true;  // the built-in scene, but a collider needs a state
  auto refused = app::make_live_simulation(no_state);
  ASSERT_FALSE(refused);
  EXPECT_EQ(refused.error().code, ErrorCode::kInvalidArgument);
}

}  // namespace
}  // namespace boodle
