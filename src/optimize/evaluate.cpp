/// One genome through the target times (evaluate.hpp).

#include "boodle/optimize/evaluate.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>

#include "boodle/core/parallel.hpp"
#include "boodle/core/rng.hpp"
#include "boodle/sim/step.hpp"

namespace boodle::optimize {

Expected<sim::SceneSpec> phenotype_scene(const EvalSetup& setup,
                                         std::span<const std::uint8_t> bits) {
  sim::SceneSpec spec = setup.scene;
  if (auto ok = setup.genotype.apply(bits, spec); !ok) return ok.error();
  if (setup.particles)
    for (sim::CellTypeSpec& t : spec.cell_types) t.particles = *setup.particles;
  return spec;
}

std::vector<Point3> cell_surface_points(const sim::World& world) {
  const sim::Particles& p = world.particles;
  const sim::Cells& c = world.cells;
  std::vector<Point3> out;
  out.reserve(p.size() + 6 * c.size());
  for (std::size_t i = 0; i < c.size(); ++i) {
    const std::uint32_t b = c.begin[i];
    if (c.count[i] == 1) {
      const double x = p.x[b], y = p.y[b], z = p.z[b], r = p.radius_um[b];
      out.push_back({x + r, y, z}), out.push_back({x - r, y, z});
      out.push_back({x, y + r, z}), out.push_back({x, y - r, z});
      out.push_back({x, y, z + r}), out.push_back({x, y, z - r});
      continue;
    }
    for (std::uint32_t k = b; k < b + c.count[i]; ++k) out.push_back({p.x[k], p.y[k], p.z[k]});
  }
  return out;
}

namespace {

bool any_nan(const sim::World& world) {
  const sim::Cells& c = world.cells;
  for (std::size_t i = 0; i < c.size(); ++i)
    if (!std::isfinite(c.cx[i]) || !std::isfinite(c.cy[i]) || !std::isfinite(c.cz[i]))
      return true;
  return false;
}

/// Scores the world against target `k`.
TargetScore score(const EvalSetup& setup, std::size_t k, const sim::World& world) {
  const PreparedTarget& t = setup.targets[k];
  TargetScore s;
  s.time_s = t.time_s;
  s.reached = true;
  s.cells = static_cast<std::int64_t>(world.cells.size());
  s.size_um = t.size_um;
  if (t.expected_cells > 0)
    s.count_error = std::abs(static_cast<double>(s.cells - t.expected_cells)) /
                    static_cast<double>(t.expected_cells);
  const std::vector<Point3> points = cell_surface_points(world);
  auto hull = convex_hull(points, "the simulated cells at " + t.name);
  if (!hull) return s;  // too few cells to span a volume: F = 0
  const std::vector<Point3> sample = sample_surface(
      *hull, static_cast<std::size_t>(setup.fitness.samples), hash_key(setup.seed, 0x68756c6c, k));
  HullDistance d = compare_samples(sample, t.sample, t.size_um,
                                   static_cast<std::size_t>(setup.fitness.segments));
  s.d_um = d.d_um;
  s.f = d.f;
  s.segments = std::move(d.segments);
  s.hull_vertices = std::move(hull->vertices);
  s.hull_triangles = std::move(hull->triangles);
  return s;
}

/// The cell count past which the world counts as diverged while heading for target `k`.
double divergence_limit(const EvalSetup& setup, const sim::Model& model, std::size_t k) {
  const std::int64_t expected = setup.targets[k].expected_cells;
  if (expected <= 0) return static_cast<double>(model.max_cells);
  return setup.fitness.divergence_factor * static_cast<double>(expected);
}

void aggregate(const EvalSetup& setup, Evaluation& e) {
  double fw = 0, w = 0, cw = 0, cwsum = 0, fmin = 1;
  for (std::size_t k = 0; k < e.targets.size(); ++k) {
    const TargetScore& s = e.targets[k];
    const double weight = setup.targets[k].weight;
    fw += weight * s.f;
    w += weight;
    fmin = std::min(fmin, s.f);
    if (setup.targets[k].expected_cells > 0) {
      cw += weight * s.count_error;
      cwsum += weight;
    }
  }
  switch (setup.fitness.aggregation) {
    case Aggregation::kWeightedMean:
      e.shape = w > 0 ? fw / w : 0;
      break;
    case Aggregation::kMin:
      e.shape = fmin;
      break;
    case Aggregation::kLast:
      e.shape = e.targets.empty() ? 0 : e.targets.back().f;
      break;
  }
  e.count_error = cwsum > 0 ? cw / cwsum : 0;
  const bool counts = std::find(setup.fitness.objectives.begin(), setup.fitness.objectives.end(),
                                Objective::kCellCount) != setup.fitness.objectives.end();
  e.fitness = counts ? e.shape / (1 + e.count_error) : e.shape;
}

/// The penalty of the targets a diverged genome did not reach.
void fill_unreached(const EvalSetup& setup, std::int64_t cells, Evaluation& e) {
  for (std::size_t k = e.targets.size(); k < setup.targets.size(); ++k) {
    TargetScore s;
    s.time_s = setup.targets[k].time_s;
    s.cells = cells;
    s.size_um = setup.targets[k].size_um;
    s.count_error = setup.targets[k].expected_cells > 0 ? setup.fitness.divergence_factor : 0;
    e.targets.push_back(std::move(s));
  }
}

}  // namespace

Evaluation evaluate(const EvalSetup& setup, std::span<const std::uint8_t> bits) {
  const auto start = std::chrono::steady_clock::now();
  Evaluation e;
  auto finish = [&](std::int64_t cells) {
    fill_unreached(setup, cells, e);
    aggregate(setup, e);
    e.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    return e;
  };
  auto spec = phenotype_scene(setup, bits);
  auto model = spec ? sim::compile(*spec) : Expected<sim::Model>(spec.error());
  if (!model) {
    e.diverged = "invalid: " + model.error().message();
    return finish(setup.initial_cells);
  }
  sim::World world = sim::make_world(*model, setup.seed);
  const ParallelFor serial(1);  // genomes run in parallel, each world on one thread
  sim::StepContext ctx{&serial};
  const double dt = model->dt_s;
  e.cells_per_s.push_back(static_cast<std::int64_t>(world.cells.size()));
  for (std::size_t k = 0; k < setup.targets.size(); ++k) {
    const double limit = divergence_limit(setup, *model, k);
    // The step whose end is nearest the target time (times are sums of dt).
    while (world.time_s + 0.5 * dt < setup.targets[k].time_s) {
      sim::step(*model, world, ctx);
      ++e.steps;
      const auto cells = static_cast<double>(world.cells.size());
      if (world.time_s + 0.5 * dt >= static_cast<double>(e.cells_per_s.size()))
        e.cells_per_s.push_back(static_cast<std::int64_t>(cells));
      const char* why = cells == 0 ? "extinct" : cells >= limit ? "cells" : nullptr;
      if (!why && e.steps % 30 == 0 && any_nan(world)) why = "nan";
      if (why) {
        e.diverged = why;
        e.diverged_at_s = world.time_s;
        return finish(static_cast<std::int64_t>(cells));
      }
    }
    e.targets.push_back(score(setup, k, world));
  }
  return finish(static_cast<std::int64_t>(world.cells.size()));
}

}  // namespace boodle::optimize
