// Cell engine: shell templates, single-cell mechanics, momentum, packing.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <string>
#include <vector>

#include "boodle/core/rng.hpp"
#include "boodle/sim/scene.hpp"
#include "boodle/sim/step.hpp"
#include "kernels/geometry.hpp"
#include "sim_test_util.hpp"

namespace boodle::sim {
namespace {

using test_util::scene;

TEST(SimShell, FibonacciTemplatesTriangulateAsClosedSpheres) {
  for (int n : {4, 12, 32, 64, 100, 128, 256}) {
    auto t = make_shell_template(n);
    ASSERT_TRUE(t.has_value()) << n << ": " << t.error().message();
    EXPECT_EQ(t->tri_a.size(), static_cast<std::size_t>(2 * n - 4)) << n;
    EXPECT_EQ(t->edge_a.size(), static_cast<std::size_t>(3 * n - 6)) << n;  // Euler: E = 3V - 6
    if (n >= 12) {
      EXPECT_GT(t->volume_unit, 0.5 * 4.0 / 3.0 * std::numbers::pi) << n;
    }
    EXPECT_LT(t->volume_unit, 4.0 / 3.0 * std::numbers::pi) << n;
  }
  EXPECT_FALSE(make_shell_template(2).has_value());
  auto one = make_shell_template(1);
  ASSERT_TRUE(one.has_value());
  EXPECT_TRUE(one->edge_a.empty());
}

constexpr const char* kOneCell = R"({
  "boodle_scene": 1, "substeps": 8, "damping_per_s": 0,
  "cell_types": [{"name": "a", "particles": 64, "radius_um": 5, "stiffness": 0.05, "max_clusters": 0}],
  "cells": [{"type": "a", "position_um": [0, 0, 0]}]
})";

// Random particle velocities (normal, sigma um/s) with the net momentum removed, so the cell
// stays put. Returns sum |m v|, the scale a momentum drift is measured against.
double kick(World& world, std::uint64_t seed, double sigma) {
  Particles& p = world.particles;
  CounterRng rng(seed);
  for (std::size_t i = 0; i < p.size(); ++i) {
    p.vx[i] = static_cast<float>(rng.normal() * sigma);
    p.vy[i] = static_cast<float>(rng.normal() * sigma);
    p.vz[i] = static_cast<float>(rng.normal() * sigma);
  }
  const auto mean = linear_momentum(world);
  double total = 0, scale = 0;
  for (float w : p.inv_mass) total += 1.0 / w;
  for (std::size_t i = 0; i < p.size(); ++i) {
    p.vx[i] -= static_cast<float>(mean[0] / total), p.vy[i] -= static_cast<float>(mean[1] / total);
    p.vz[i] -= static_cast<float>(mean[2] / total);
    scale += std::hypot(p.vx[i], p.vy[i], p.vz[i]) / p.inv_mass[i];
  }
  return scale;
}

// Steps `steps` times; the worst relative error of cell 0's volume, sampled every 50 steps.
double worst_volume_error(const Model& model, World& world, StepContext& ctx, int steps) {
  const double rest = world.cells.rest_volume_um3[0];
  double worst = 0;
  for (int s = 0; s < steps; ++s) {
    step(model, world, ctx);
    if (s % 50 == 0) {
      update_cell_geometry(model, world);
      worst = std::max(worst, std::abs(world.cells.volume_um3[0] - rest) / rest);
    }
  }
  return worst;
}

// Squashes the (single) cell to 60 % height at constant volume.
void squash(World& world) {
  Particles& p = world.particles;
  const float s = 0.6f, widen = 1.0f / std::sqrt(s);
  for (std::size_t i = 0; i < p.size(); ++i) p.x[i] *= widen, p.y[i] *= widen, p.z[i] *= s;
}

// Largest over smallest particle distance from cell 0's centre (1 for a sphere).
double anisotropy(const Model& model, World& world) {
  update_cell_geometry(model, world);
  const Particles& p = world.particles;
  double rmin = 1e9, rmax = 0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    const double r =
        std::hypot(p.x[i] - world.cells.cx[0], p.y[i] - world.cells.cy[0], p.z[i] - world.cells.cz[0]);
    rmin = std::min(rmin, r), rmax = std::max(rmax, r);
  }
  return rmax / rmin;
}

// A free cell, kicked by random particle velocities (zero net momentum), keeps its rest volume.
// Without the volume constraint the soft shell (stiffness 0.05) loses > 1 %.
TEST(SimCell, FreeCellHoldsRestVolumeOver10000Steps) {
  const Model model = scene(kOneCell);
  World world = make_world(model, 7);
  kick(world, 3, 20);
  ParallelFor pool(1);
  StepContext ctx{&pool};
  const double worst = worst_volume_error(model, world, ctx, 10000);
  EXPECT_LT(worst, 0.01) << "worst relative volume error";
  EXPECT_GT(kinetic_energy(world), 0.0);  // undamped: it keeps wobbling, and still holds
}

// Squash a cell to 60 % height (volume-preserving), release: it returns to a sphere.
TEST(SimCell, RecoversShapeAfterDeformation) {
  std::string text = kOneCell;
  text.replace(text.find("\"damping_per_s\": 0"), 18, "\"damping_per_s\": 5");
  const Model model = scene(text);
  World world = make_world(model, 1);
  squash(world);
  EXPECT_GT(anisotropy(model, world), 1.5);
  ParallelFor pool(1);
  StepContext ctx{&pool};
  for (int s = 0; s < 600; ++s) step(model, world, ctx);
  EXPECT_LT(anisotropy(model, world), 1.02);
  EXPECT_NEAR(world.cells.volume_um3[0], world.cells.rest_volume_um3[0],
              0.01 * world.cells.rest_volume_um3[0]);
}

// Shape matching instead of the volume constraint: a kicked free cell (no damping) keeps its
// volume within 1 %, its momentum to round-off, and a squashed one returns to a sphere. Without
// shape matching (and without the volume constraint) the soft shell loses volume.
TEST(SimCell, ShapeMatchedCellHoldsVolumeMomentumAndShape) {
  auto sub = [](std::string t, const std::string& from, const std::string& to) {
    return t.replace(t.find(from), from.size(), to);
  };
  const std::string text =
      sub(kOneCell, "\"max_clusters\": 0", "\"max_clusters\": 0, \"shape_model\": \"shape_matching\"");
  const Model model = scene(text);
  ASSERT_EQ(model.types[0].shape_model, ShapeModel::kShapeMatching);
  World world = make_world(model, 7);
  const double scale = kick(world, 3, 20);
  const auto m0 = linear_momentum(world);
  const double rest = world.cells.rest_volume_um3[0];
  ParallelFor pool(1);
  StepContext ctx{&pool};
  EXPECT_LT(worst_volume_error(model, world, ctx, 3000), 0.01) << "worst relative volume error";
  const auto m1 = linear_momentum(world);
  // Float round-off of 24 000 substeps of 64 corrected positions (a random walk, as in the
  // momentum test below): about 1e-3 of sum |m v|; a real leak would be of order 1.
  for (int a = 0; a < 3; ++a) EXPECT_NEAR(m1[a], m0[a], 3e-3 * scale) << a;

  // Squash (volume-preserving) and release with damping.
  const Model dm = scene(sub(text, "\"damping_per_s\": 0", "\"damping_per_s\": 5"));
  World w2 = make_world(dm, 1);
  squash(w2);
  for (int s = 0; s < 600; ++s) step(dm, w2, ctx);
  EXPECT_LT(anisotropy(dm, w2), 1.02);
  EXPECT_NEAR(w2.cells.volume_um3[0], w2.cells.rest_volume_um3[0], 0.01 * rest);

  // The control: neither volume constraint nor shape matching (volume compliance huge).
  const Model lm = scene(sub(sub(text, "\"shape_matching\"", "\"volume\""), "\"substeps\": 8",
                             "\"substeps\": 8, \"volume_compliance\": 1e6"));
  World w3 = make_world(lm, 7);
  for (std::size_t i = 0; i < w3.particles.size(); ++i) {
    w3.particles.z[i] = w3.cells.cz[0] + (w3.particles.z[i] - w3.cells.cz[0]) * 0.6f;
  }
  for (int s = 0; s < 600; ++s) step(lm, w3, ctx);
  update_cell_geometry(lm, w3);
  EXPECT_GT(std::abs(w3.cells.volume_um3[0] - rest) / rest, 0.05);
}

// Three cells collide near the origin and bond, without gravity, damping or colliders. Every
// internal constraint (edges, volume, Jacobi contacts with symmetric averaging, bonds) is
// momentum-free, so the only change is float round-off of v = (x - p) / h: per particle and
// substep at most ulp(|x|) / h, adding up as a random walk. The bound below is 3 sigma of that.
TEST(SimCell, LinearMomentumConservedWithoutExternalForces) {
  const Model model = scene(R"({
    "boodle_scene": 1, "damping_per_s": 0,
    "cell_types": [{"name": "a", "stiffness": 0.3, "max_clusters": 4, "cohesion_distance": 60}],
    "cells": [{"type": "a", "position_um": [-7, 0.5, 0], "velocity_um_per_s": [40, 0, 0]},
              {"type": "a", "position_um": [7, -0.5, 0.3], "velocity_um_per_s": [-25, 5, 0]},
              {"type": "a", "position_um": [0, 12, 0], "velocity_um_per_s": [-15, -5, 0]}]
  })");
  World world = make_world(model, 1);
  const auto p0 = linear_momentum(world);
  double scale = 0, m2 = 0;
  for (std::size_t i = 0; i < world.particles.size(); ++i) {
    const double m = 1.0 / world.particles.inv_mass[i];
    scale += m * std::hypot(world.particles.vx[i], world.particles.vy[i], world.particles.vz[i]);
    m2 += m * m;
  }
  ParallelFor pool(2);
  StepContext ctx{&pool};
  std::uint64_t contacts = 0;
  const int steps = 600;
  double max_x = 0;
  for (int s = 0; s < steps; ++s) {
    step(model, world, ctx);
    contacts += ctx.contact_candidates;
    for (float x : world.particles.x) max_x = std::max(max_x, double(std::abs(x)));
  }
  EXPECT_GT(contacts, 0u);
  EXPECT_GT(world.bonds.size(), 0u);
  const double h = model.dt_s / model.substeps;
  const double ulp = max_x * 0x1.0p-23;
  const double bound = 3.0 * std::sqrt(double(steps * model.substeps) * m2) * ulp / h;
  const auto p1 = linear_momentum(world);
  for (int a = 0; a < 3; ++a) {
    EXPECT_NEAR(p1[a], p0[a], bound) << "axis " << a;
    EXPECT_LT(bound, 1e-3 * scale);  // the bound is far below the momentum exchanged
  }
}

// Centre-based cells (N = 1) dropped overlapping into a box relax to a packing without
// overlap beyond 2 % of the contact distance.
TEST(SimCell, CentreBasedCellsPackWithoutOverlap) {
  const Model model = scene(R"({
    "boodle_scene": 1, "substeps": 4, "damping_per_s": 10,
    "cell_types": [{"name": "c", "particles": 1, "radius_um": 5, "max_clusters": 0}],
    "populate": [{"type": "c", "shape": "grid", "origin_um": [-20, -20, -20], "spacing_um": 7,
                  "counts": [7, 7, 7], "jitter_um": 2}],
    "colliders": [{"type": "box", "min_um": [-28, -28, -28], "max_um": [50, 50, 50], "inside": true}]
  })");
  World world = make_world(model, 1);
  ParallelFor pool(2);
  StepContext ctx{&pool};
  auto worst_overlap = [&] {
    const Particles& p = world.particles;
    double worst = 0;
    for (std::size_t i = 0; i < p.size(); ++i) {
      for (std::size_t j = i + 1; j < p.size(); ++j) {
        const double d = std::hypot(p.x[i] - p.x[j], p.y[i] - p.y[j], p.z[i] - p.z[j]);
        const double rr = p.radius_um[i] + p.radius_um[j];
        worst = std::max(worst, (rr - d) / rr);
      }
    }
    return worst;
  };
  EXPECT_GT(worst_overlap(), 0.2);
  for (int s = 0; s < 300; ++s) step(model, world, ctx);
  EXPECT_LT(worst_overlap(), 0.02);
}

// The Fibonacci sphere has one home (kernels/geometry.hpp): bit for bit the points of the
// scene's sphere_surface population (c + radius cos(phi) r, ...) and of the shell templates.
TEST(SimGeometry, FibonacciSphereIsTheOneFormula) {
  const double golden = std::numbers::pi * (3.0 - std::sqrt(5.0));
  const double radius = 25, c = 3;
  const std::size_t n = 90;
  for (std::size_t k = 0; k < n; ++k) {
    const double y = 1.0 - 2.0 * (static_cast<double>(k) + 0.5) / static_cast<double>(n);
    const double rr = std::sqrt(std::max(0.0, 1.0 - y * y));
    const double phi = golden * static_cast<double>(k);
    const auto q = kernels::fibonacci_sphere_point(k, n, radius);
    EXPECT_EQ(static_cast<float>(c + q[0]), static_cast<float>(c + radius * std::cos(phi) * rr));
    EXPECT_EQ(static_cast<float>(c + q[1]), static_cast<float>(c + radius * y));
    EXPECT_EQ(static_cast<float>(c + q[2]), static_cast<float>(c + radius * std::sin(phi) * rr));
  }
  auto t = make_shell_template(64);
  ASSERT_TRUE(t.has_value());
  for (std::size_t k = 0; k < 64; ++k) {
    const auto q = kernels::fibonacci_sphere_point(k, 64);
    EXPECT_EQ(t->ux[k], static_cast<float>(q[0]));
    EXPECT_EQ(t->uy[k], static_cast<float>(q[1]));
    EXPECT_EQ(t->uz[k], static_cast<float>(q[2]));
  }
}

// Shell volume and cell centre: one helper each, the same from any origin and for each rounding.
TEST(SimGeometry, ShellVolumeAndCentre) {
  auto t = make_shell_template(64);
  ASSERT_TRUE(t.has_value());
  const float scale = 3, at[3] = {100, -20, 7};
  std::vector<float> x, y, z, r(64, 0.5f);
  for (std::size_t k = 0; k < 64; ++k) {
    x.push_back(at[0] + scale * t->ux[k]);
    y.push_back(at[1] + scale * t->uy[k]);
    z.push_back(at[2] + scale * t->uz[k]);
  }
  const double v = kernels::measured_volume_um3(*t, x.data(), y.data(), z.data(), r.data(), 0,
                                                at[0], at[1], at[2]);
  EXPECT_NEAR(v, t->volume_unit * scale * scale * scale, 1e-3 * v);
  EXPECT_NEAR(kernels::shell_six_volume(*t, x.data(), y.data(), z.data(), 0, 0, 0, 0) / 6.0, v,
              1e-3 * v);
  auto one = make_shell_template(1);
  ASSERT_TRUE(one.has_value());
  EXPECT_NEAR(
      kernels::measured_volume_um3(*one, x.data(), y.data(), z.data(), r.data(), 0, 0, 0, 0),
      4.0 / 3.0 * std::numbers::pi * 0.125, 1e-9);
  const auto cd =
      kernels::cell_centre<kernels::CentreSum::kDouble>(x.data(), y.data(), z.data(), 0, 64);
  const auto cf =
      kernels::cell_centre<kernels::CentreSum::kFloat>(x.data(), y.data(), z.data(), 0, 64);
  const auto c1 =
      kernels::cell_centre<kernels::CentreSum::kFromFirst>(x.data(), y.data(), z.data(), 0, 64);
  const std::vector<float>* axes[3] = {&x, &y, &z};
  for (std::size_t a = 0; a < 3; ++a) {
    double mean = 0;
    for (const float v : *axes[a]) mean += v;
    mean /= 64;
    EXPECT_EQ(cd[a], mean);
    EXPECT_NEAR(cf[a], mean, 1e-4);
    EXPECT_NEAR(c1[a], mean, 1e-4);
  }
}

}  // namespace
}  // namespace boodle::sim
