// Scenes: validation errors, the paper's Fig. 1 and Fig. 3 scenes, determinism.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>

#include "boodle/sim/scene.hpp"
#include "boodle/sim/step.hpp"
#include "boodle/sim/vtk_writer.hpp"

namespace boodle::sim {
namespace {

const std::string kScenes = std::string(BOODLE_SOURCE_DIR) + "/scenes/";

nlohmann::json read_json(const std::string& path) {
  std::ifstream in(path);
  return nlohmann::json::parse(in);
}

TEST(SimScene, ErrorsNameThePointerAndTheExpectedValue) {
  auto bad_key = parse_scene(
      R"({"boodle_scene": 1, "cell_types": [{"name": "a", "stifness": 0.5}]})", "s.json");
  ASSERT_FALSE(bad_key.has_value());
  EXPECT_NE(bad_key.error().where.find("s.json#/cell_types/0/stifness"), std::string::npos)
      << bad_key.error().message();
  EXPECT_NE(bad_key.error().what.find("unknown key"), std::string::npos);

  auto range = parse_scene(R"({"boodle_scene": 1, "cell_types": [{"name": "a", "stiffness": 2}]})",
                           "s.json");
  ASSERT_FALSE(range.has_value());
  EXPECT_EQ(range.error().where, "s.json#/cell_types/0/stiffness");
  EXPECT_EQ(range.error().expected, "a number in [0.01, 1]");

  auto type = parse_scene(R"({"boodle_scene": 1, "cell_types": [{"name": "a"}],
                              "cells": [{"type": "b", "position_um": [0, 0, 0]}]})",
                          "s.json");
  ASSERT_FALSE(type.has_value());
  EXPECT_EQ(type.error().where, "s.json#/cells/0/type");

  auto missing = parse_scene(R"({"boodle_scene": 1})", "s.json");
  ASSERT_FALSE(missing.has_value());
  EXPECT_EQ(missing.error().where, "s.json#/cell_types");

  auto top = parse_scene(
      R"({"boodle_scene": 1, "cell_types": [{"name": "a"}], "gravity": [0, 0, 1]})", "s.json");
  ASSERT_FALSE(top.has_value());
  EXPECT_EQ(top.error().where, "s.json#/gravity");

  auto json = parse_scene("{\"boodle_scene\": 1,", "s.json");
  ASSERT_FALSE(json.has_value());
  EXPECT_EQ(json.error().code, ErrorCode::kFormat);

  auto good =
      parse_scene(R"({"boodle_scene": 1, "cell_types": [{"name": "a", "cohesion_distance": 54}],
                              "cells": [{"type": "a", "position_um": [1, 2, 3]}]})",
                  "s.json");
  ASSERT_TRUE(good.has_value()) << good.error().message();
  EXPECT_FLOAT_EQ(good->types[0].cohesion_distance_um, 54 * 0.2f);  // Table 1 scene units -> um
  EXPECT_EQ(good->cells.size(), 1u);
}

// Paper Fig. 1: nine 64-particle cells on a dish stay nine round cells and stick together.
TEST(SimScene, NineCellsFigure1) {
  auto model = load_scene(kScenes + "nine-cells.json");
  ASSERT_TRUE(model.has_value()) << model.error().message();
  World world = make_world(*model, model->seed);
  ASSERT_EQ(world.cells.size(), 9u);
  ASSERT_EQ(world.particles.size(), 9u * 64u);
  ParallelFor pool(2);
  StepContext ctx{&pool};
  for (int s = 0; s < 200; ++s) step(*model, world, ctx);
  EXPECT_EQ(world.cells.size(), 9u);
  EXPECT_GE(world.bonds.size(), 8u);
  for (std::size_t i = 0; i < world.particles.size(); ++i) {
    ASSERT_TRUE(std::isfinite(world.particles.x[i]));
    EXPECT_GT(world.particles.z[i], 0.0f);  // on the dish, not through it
  }
  for (std::size_t c = 0; c < 9; ++c) {
    EXPECT_NEAR(world.cells.volume_um3[c], world.cells.rest_volume_um3[c],
                0.02 * world.cells.rest_volume_um3[c]);
  }
}

// Paper Fig. 3: cells on a growing sphere. The sheet's tension rises with the sphere until the
// first cells divide (within 400 steps); the count keeps rising; the mean tensile stress stays
// bounded by 1.5 (the top of Table 1's stress levels) because divisions relieve it.
TEST(SimScene, GrowingSphereFigure3) {
  auto model = load_scene(kScenes + "fig3-growing-sphere.json");
  ASSERT_TRUE(model.has_value()) << model.error().message();
  World world = make_world(*model, model->seed);
  const std::size_t initial = world.cells.size();
  ParallelFor pool(2);
  StepContext ctx{&pool};
  int first_division = -1;
  double max_mean_stress = 0;
  for (int s = 0; s < 400; ++s) {
    step(*model, world, ctx);
    if (ctx.divisions && first_division < 0) first_division = s;
    const StepStats st = compute_stats(*model, world);
    max_mean_stress = std::max(max_mean_stress, st.mean_stress);
    ASSERT_TRUE(std::isfinite(st.mean_stress));
  }
  ASSERT_GE(first_division, 0) << "no division within 400 steps";
  EXPECT_LT(first_division, 400);
  EXPECT_GT(world.cells.size(), initial);
  EXPECT_LT(max_mean_stress, 1.5);
  EXPECT_GT(max_mean_stress, 1.05);  // the sheet really is under tension
}

// The ParaView series: per frame a particle and a cell .vtp and one .vti per field, all in
// the .pvd; the cell file carries the bonds as lines and the stress arrays.
TEST(SimScene, WritesParaViewSeries) {
  auto model = load_scene(kScenes + "nine-cells.json");
  ASSERT_TRUE(model.has_value());
  model->fields.push_back(FieldSpec{"m", {-20, -20, 0}, 5, {9, 9, 4}, 10, 0});
  World world = make_world(*model, 1);
  const auto dir =
      std::filesystem::temp_directory_path() / ("boodle_sim_vtk_" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  VtkSeriesWriter writer(dir);
  ParallelFor pool(1);
  StepContext ctx{&pool};
  ASSERT_TRUE(writer.write_frame(*model, world).has_value());
  for (int s = 0; s < 5; ++s) step(*model, world, ctx);
  ASSERT_TRUE(writer.write_frame(*model, world).has_value());
  for (const char* f :
       {"sim.pvd", "sim_particles_000001.vtp", "sim_cells_000001.vtp", "sim_field_0_000001.vti"}) {
    EXPECT_TRUE(std::filesystem::exists(dir / f)) << f;
  }
  std::ifstream pvd(dir / "sim.pvd");
  std::stringstream text;
  text << pvd.rdbuf();
  std::size_t datasets = 0;
  for (std::size_t at = text.str().find("<DataSet"); at != std::string::npos;
       at = text.str().find("<DataSet", at + 1))
    ++datasets;
  EXPECT_EQ(datasets, 6u);
  std::ifstream cells(dir / "sim_cells_000001.vtp");
  std::stringstream ctext;
  ctext << cells.rdbuf();
  EXPECT_NE(ctext.str().find("NumberOfLines=\"" + std::to_string(world.bonds.size()) + "\""),
            std::string::npos);
  EXPECT_NE(ctext.str().find("Name=\"tensile_stress\""), std::string::npos);
  EXPECT_NE(ctext.str().find("Name=\"volume_um3\""), std::string::npos);
  std::filesystem::remove_all(dir);
}

// Same seed: identical state hash with 1 and 2 threads and across runs. The scene exercises
// contacts, bonds, colliders, stress division, apoptosis (random) and a field with emission
// and chemotaxis; it has more cells and particles than one parallel chunk.
TEST(SimScene, DeterministicAcrossThreadCountsAndRuns) {
  nlohmann::json j = read_json(kScenes + "fig3-growing-sphere.json");
  j["colliders"][0]["volume_rate_um3_per_s"] = 30000;
  j["cell_types"][0]["apoptosis_rate_per_s"] = 0.02;
  j["cell_types"][0]["emission_rate"] = 20;
  j["cell_types"][0]["morphogen_reactivity"] = true;
  j["fields"] = nlohmann::json::parse(R"([{"name": "m", "origin_um": [-40, -40, -40],
      "spacing_um": 5, "dims": [17, 17, 17], "diffusion_um2_per_s": 20, "decay_per_s": 0.1}])");
  auto model = compile_scene(j, "determinism");
  ASSERT_TRUE(model.has_value()) << model.error().message();
  auto run = [&](int threads, std::uint64_t& divisions, std::uint64_t& deaths) {
    World world = make_world(*model, 42);
    ParallelFor pool(threads);
    StepContext ctx{&pool};
    for (int s = 0; s < 120; ++s) step(*model, world, ctx);
    divisions = world.divisions;
    deaths = world.deaths;
    return state_hash(world);
  };
  std::uint64_t d1 = 0, k1 = 0, d2 = 0, k2 = 0, d3 = 0, k3 = 0;
  const Hash128 one = run(1, d1, k1);
  const Hash128 two = run(2, d2, k2);
  const Hash128 again = run(2, d3, k3);
  EXPECT_EQ(one.hex(), two.hex());
  EXPECT_EQ(two.hex(), again.hex());
  EXPECT_GT(d1, 0u) << "the run should divide cells";
  EXPECT_GT(k1, 0u) << "the run should kill cells";
  EXPECT_EQ(d1, d2);
  // A different seed changes the random draws (apoptosis), hence the state.
  World other = make_world(*model, 43);
  ParallelFor pool(1);
  StepContext ctx{&pool};
  for (int s = 0; s < 120; ++s) step(*model, other, ctx);
  EXPECT_NE(state_hash(other).hex(), one.hex());
}

}  // namespace
}  // namespace boodle::sim
