// Cell engine behaviours: cohesion bonds, division, morphogen diffusion.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <string>
#include <vector>

#include "boodle/sim/fields.hpp"
#include "boodle/sim/scene.hpp"
#include "sim_test_util.hpp"
#include "boodle/sim/step.hpp"

namespace boodle::sim {
namespace {

using test_util::scene;

double bond_length(const World& w, std::size_t k) {
  const std::uint32_t p = w.cells.begin[w.bonds.cell_a[k]] + w.bonds.local_a[k];
  const std::uint32_t q = w.cells.begin[w.bonds.cell_b[k]] + w.bonds.local_b[k];
  const Particles& x = w.particles;
  return std::hypot(x.x[p] - x.x[q], x.y[p] - x.y[q], x.z[p] - x.z[q]);
}

// Two cells 1 um apart (centres 11 um, cohesion distance 60 su * 0.2 = 12 um) bond, are pulled
// into contact and settle at the bond distance (the bonded particles just touch). Pinning one
// and moving the other away, the bond holds below the threshold (43 su = 8.6 um of extension)
// and breaks past it.
TEST(SimCohesion, CellsSettleAtBondDistanceAndBondBreaksPastThreshold) {
  const Model model = scene(R"({
    "boodle_scene": 1, "damping_per_s": 5,
    "cell_types": [{"name": "a", "stiffness": 0.5, "max_clusters": 1, "cohesion_distance": 60,
                    "cohesion_threshold": 43}],
    "cells": [{"type": "a", "position_um": [0, 0, 0]}, {"type": "a", "position_um": [11, 0, 0]}]
  })");
  World world = make_world(model, 1);
  ParallelFor pool(1);
  StepContext ctx{&pool};
  step(model, world, ctx);
  ASSERT_EQ(world.bonds.size(), 1u);
  for (int s = 0; s < 300; ++s) step(model, world, ctx);
  ASSERT_EQ(world.bonds.size(), 1u);
  const double rest = world.particles.radius_um[world.cells.begin[0] + world.bonds.local_a[0]] +
                      world.particles.radius_um[world.cells.begin[1] + world.bonds.local_b[0]];
  EXPECT_NEAR(bond_length(world, 0), rest, 0.05 * rest);
  EXPECT_LT(world.cells.cx[1] - world.cells.cx[0], 10.5);  // pulled together from 11 um

  // Pin cell 0 and move cell 1 kinematically (inverse mass 0, constant velocity) along +x.
  Particles& p = world.particles;
  for (std::uint32_t k = 0; k < 2 * world.cells.count[0]; ++k) p.inv_mass[k] = 0;
  const double threshold = model.types[0].cohesion_threshold_um;
  double max_extension_bonded = 0;
  int broke_at = -1;
  for (int s = 0; s < 600 && broke_at < 0; ++s) {
    for (std::uint32_t k = 0; k < world.cells.count[1]; ++k) p.vx[world.cells.begin[1] + k] = 30;
    for (std::uint32_t k = 0; k < world.cells.count[1]; ++k) p.vy[world.cells.begin[1] + k] = 0;
    for (std::uint32_t k = 0; k < world.cells.count[1]; ++k) p.vz[world.cells.begin[1] + k] = 0;
    step(model, world, ctx);
    if (world.bonds.size() == 0) {
      broke_at = s;
    } else {
      max_extension_bonded = std::max(max_extension_bonded, bond_length(world, 0) - rest);
    }
  }
  ASSERT_GE(broke_at, 0) << "the bond never broke";
  EXPECT_LE(max_extension_bonded, threshold);
  EXPECT_GT(max_extension_bonded, 0.8 * threshold);  // it held until close to the threshold
  EXPECT_EQ(world.bonds_broken, 1u);
}

// A cell divides (chemically: the field is above its signal strength). The daughters' measured
// volumes sum to the mother's within 2 % (right after division and after they round up), the
// linear momentum is unchanged to round-off, and the daughters inherit the type.
TEST(SimDivision, ConservesVolumeAndMomentum) {
  const Model model = scene(R"({
    "boodle_scene": 1, "damping_per_s": 0,
    "fields": [{"name": "m", "origin_um": [-20, -20, -20], "spacing_um": 5, "dims": [9, 9, 9],
                "diffusion_um2_per_s": 0}],
    "cell_types": [{"name": "a", "stiffness": 0.5, "max_clusters": 0, "chemical_division": true,
                    "division_signal_strength": 5, "min_division_interval_s": 1000}],
    "cells": [{"type": "a", "position_um": [0.5, 0.2, -0.3], "velocity_um_per_s": [3, -2, 1]}]
  })");
  World world = make_world(model, 1);
  for (double& v : world.fields[0].value) v = 10;
  ParallelFor pool(1);
  StepContext ctx{&pool};
  const CellHandle mother = handle_of(world, 0);
  update_cell_geometry(model, world);
  const double v0 = world.cells.volume_um3[0];
  const auto p0 = linear_momentum(world);
  step(model, world, ctx);
  ASSERT_EQ(ctx.divisions, 1u);
  ASSERT_EQ(world.cells.size(), 2u);
  EXPECT_EQ(world.particles.size(), 128u);
  EXPECT_EQ(world.cells.type[1], world.cells.type[0]);
  EXPECT_EQ(dense_index(world, mother), 0u);  // daughter A keeps the handle
  // Division is exact: daughter particle k of A and of B carry the mother's particle k velocity
  // at half its mass. The step's physics adds only float round-off (bound as in
  // SimCell.LinearMomentumConservedWithoutExternalForces).
  const Particles& p = world.particles;
  for (std::uint32_t k = 0; k < 64; ++k) {
    EXPECT_EQ(p.vx[k], p.vx[64 + k]);
    EXPECT_EQ(p.vy[k], p.vy[64 + k]);
    EXPECT_EQ(p.vz[k], p.vz[64 + k]);
    EXPECT_EQ(p.inv_mass[k], p.inv_mass[64 + k]);
  }
  const double h = model.dt_s / model.substeps, m = 1.0 / p.inv_mass[0] * 2;
  const double bound = 3.0 * std::sqrt(model.substeps * 64.0 * m * m) * (8.0 * 0x1.0p-23) / h;
  const auto p1 = linear_momentum(world);
  for (int a = 0; a < 3; ++a) EXPECT_NEAR(p1[a], p0[a], bound) << a;
  update_cell_geometry(model, world);
  EXPECT_NEAR(world.cells.volume_um3[0] + world.cells.volume_um3[1], v0, 0.02 * v0);
  for (int s = 0; s < 300; ++s) step(model, world, ctx);
  EXPECT_EQ(world.cells.size(), 2u);
  update_cell_geometry(model, world);
  EXPECT_NEAR(world.cells.volume_um3[0] + world.cells.volume_um3[1], v0, 0.02 * v0);
  const double d =
      std::hypot(world.cells.cx[0] - world.cells.cx[1], world.cells.cy[0] - world.cells.cy[1],
                 world.cells.cz[0] - world.cells.cz[1]);
  const double r_daughter = model.types[0].radius_um / std::cbrt(2.0);
  EXPECT_GT(d, 1.8 * r_daughter);  // rounded up and pushed apart, not interpenetrating
  const auto p2 = linear_momentum(world);
  for (int a = 0; a < 3; ++a) EXPECT_NEAR(p2[a], p0[a], std::sqrt(301.0) * bound) << a;
}

// Apoptosis removes cells (random, keyed by seed, step and slot): the arrays stay contiguous,
// stale handles are refused, live handles still find their cell, bonds are remapped.
TEST(SimApoptosis, RemovesCellsAndKeepsHandlesSafe) {
  const Model model = scene(R"({
    "boodle_scene": 1, "substeps": 2,
    "cell_types": [{"name": "c", "particles": 1, "max_clusters": 4, "apoptosis_rate_per_s": 3}],
    "populate": [{"type": "c", "shape": "grid", "origin_um": [0, 0, 0], "spacing_um": 10.5,
                  "counts": [6, 6, 1]}]
  })");
  World world = make_world(model, 5);
  std::vector<CellHandle> handles;
  for (std::uint32_t i = 0; i < world.cells.size(); ++i) handles.push_back(handle_of(world, i));
  ParallelFor pool(1);
  StepContext ctx{&pool};
  for (int s = 0; s < 12; ++s) step(model, world, ctx);
  EXPECT_GT(world.deaths, 0u);
  EXPECT_LT(world.cells.size(), 36u);
  EXPECT_EQ(world.cells.size() + world.deaths, 36u);
  std::size_t live = 0;
  for (const CellHandle& h : handles) {
    const std::uint32_t d = dense_index(world, h);
    if (d == kNoIndex) continue;
    ++live;
    EXPECT_EQ(handle_of(world, d), h);
  }
  EXPECT_EQ(live, world.cells.size());
  std::uint32_t next = 0;
  for (std::size_t i = 0; i < world.cells.size(); ++i) {
    EXPECT_EQ(world.cells.begin[i], next);
    EXPECT_EQ(world.particles.cell[next], i);
    next += world.cells.count[i];
  }
  EXPECT_EQ(next, world.particles.size());
  for (std::size_t k = 0; k < world.bonds.size(); ++k) {
    EXPECT_LT(world.bonds.cell_a[k], world.bonds.cell_b[k]);
    EXPECT_LT(world.bonds.cell_b[k], world.cells.size());
  }
}

// Bi-directional division: when a cell divides by stress, its partner across the most tense
// bond divides with it. Without the flag, only the stressed cell divides.
TEST(SimDivision, BidirectionalDivisionSplitsThePair) {
  for (const bool bidirectional : {false, true}) {
    const std::string text = std::string(R"({
      "boodle_scene": 1, "damping_per_s": 5,
      "cell_types": [{"name": "a", "stiffness": 0.03, "max_clusters": 1, "cohesion_distance": 60,
                      "stress_division": true, "stress_level": 1.2, "bidirectional_division": )") +
                             (bidirectional ? "true" : "false") + R"(},
                     {"name": "b", "stiffness": 1.0, "max_clusters": 1, "cohesion_distance": 60}],
      "cells": [{"type": "a", "position_um": [0, 0, 0]}, {"type": "b", "position_um": [10.5, 0, 0]}]
    })";
    const Model model = scene(text);
    World world = make_world(model, 1);
    ParallelFor pool(1);
    StepContext ctx{&pool};
    for (int s = 0; s < 30; ++s) step(model, world, ctx);
    ASSERT_EQ(world.bonds.size(), 1u);
    // Pin the soft cell's back (x < -3 um) and pull the stiff cell away kinematically: the
    // soft shell stretches between its pinned back and its bond until it divides.
    Particles& p = world.particles;
    for (std::uint32_t k = 0; k < 64; ++k) {
      if (p.x[k] < world.cells.cx[0] - 3.0f) p.inv_mass[k] = 0, p.vx[k] = p.vy[k] = p.vz[k] = 0;
    }
    for (std::uint32_t k = 64; k < 128; ++k) p.inv_mass[k] = 0, p.vx[k] = 20, p.vy[k] = p.vz[k] = 0;
    for (int s = 0; s < 300 && world.divisions == 0; ++s) step(model, world, ctx);
    ASSERT_GT(world.divisions, 0u) << "the stressed cell never divided";
    EXPECT_EQ(world.divisions, bidirectional ? 2u : 1u);
    std::size_t type_b = 0;
    for (std::uint32_t t : world.cells.type) type_b += t == 1;
    EXPECT_EQ(type_b, bidirectional ? 2u : 1u);
  }
}

// A point source spreads as the Gaussian of the heat kernel, M (4 pi D t)^(-3/2) exp(-r^2/4Dt)
// per unit volume, within 5 % of the peak; mass is conserved without decay and decays as
// exp(-k t) with it.
TEST(SimFields, PointSourceMatchesAnalyticGaussian) {
  FieldSpec spec;
  spec.dims = {48, 48, 48};
  spec.spacing_um = 1;
  spec.origin_um = {0, 0, 0};
  spec.diffusion_um2_per_s = 1;
  FieldState f;
  init_field(spec, f);
  const double mass = 1000;
  deposit(spec, f, {24, 24, 24}, mass);
  ParallelFor pool(2);
  const double dt = 0.5, t = 8.0;  // sigma^2 = 2 D t = 16 voxels^2
  for (int s = 0; s < static_cast<int>(t / dt); ++s) advance_field(spec, f, dt, pool);
  EXPECT_GT(field_substeps(spec, dt), 1);
  EXPECT_NEAR(field_total(f), mass, 1e-9 * mass);
  const double peak = mass / std::pow(4 * std::numbers::pi * spec.diffusion_um2_per_s * t, 1.5);
  double worst = 0;
  for (int r = 0; r <= 10; ++r) {
    for (int axis = 0; axis < 3; ++axis) {
      int ijk[3] = {24, 24, 24};
      ijk[axis] += r;
      const double analytic = peak * std::exp(-double(r * r) / (4 * spec.diffusion_um2_per_s * t));
      const double got = f.value[(static_cast<std::size_t>(ijk[2]) * 48 + ijk[1]) * 48 + ijk[0]];
      worst = std::max(worst, std::abs(got - analytic) / peak);
    }
  }
  EXPECT_LT(worst, 0.05);
  // With decay.
  spec.decay_per_s = 0.1f;
  init_field(spec, f);
  deposit(spec, f, {24, 24, 24}, mass);
  for (int s = 0; s < 16; ++s) advance_field(spec, f, dt, pool);
  EXPECT_NEAR(field_total(f), mass * std::exp(-0.1 * 8.0), 1e-6 * mass);
}

// Cells emit into the field every tick; reactive cells move up (attraction) the gradient.
TEST(SimFields, EmissionAndChemotaxis) {
  const Model model = scene(R"({
    "boodle_scene": 1, "damping_per_s": 2,
    "fields": [{"name": "m", "origin_um": [-40, -40, -40], "spacing_um": 4, "dims": [21, 21, 21],
                "diffusion_um2_per_s": 40}],
    "cell_types": [{"name": "source", "particles": 1, "emission_rate": 100, "max_clusters": 0},
                   {"name": "follower", "particles": 1, "morphogen_reactivity": true,
                    "morphogen_reaction": "attraction", "max_clusters": 0}],
    "cells": [{"type": "source", "position_um": [0, 0, 0]},
              {"type": "follower", "position_um": [25, 0, 0]}]
  })");
  World world = make_world(model, 1);
  ParallelFor pool(1);
  StepContext ctx{&pool};
  for (int s = 0; s < 120; ++s) step(model, world, ctx);
  EXPECT_NEAR(field_total(world.fields[0]), 100.0 * 120, 1e-6 * 12000);
  EXPECT_LT(world.cells.cx[1], 20.0f);  // moved toward the source
}

}  // namespace
}  // namespace boodle::sim
