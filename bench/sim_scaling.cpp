// Cost per cell against population size: the same block scene at several sizes, every world
// at the same state age, timed in interleaved rounds so that machine noise hits every size
// alike. Prints one table (min and median ns per cell-step, and their ratio to the smallest
// size) with the machine, commit and command.
//
//   build/release/bench/bench_sim_scaling [--cells 10000,31623,100000] [--threads 1,2]
//       [--rounds 9] [--steps 10] [--warm-up 50] [--spacing 10] [--confine] [--particles 1]
//
// --spacing: grid spacing of N = 1 cells in um (radius 5: 10 touches; 9 starts compressed, and
// a free block then expands at a rate that depends on its size). --confine: a box holds the
// block at its spacing (uniform compression). --particles 64: shell cells.
#include <sys/utsname.h>

#include <algorithm>
#include <cstdio>
#include <cstring>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include "boodle/core/parallel.hpp"
#include "boodle/core/progress.hpp"
#include "boodle/core/version.hpp"
#include "boodle/sim/step.hpp"
#include "sim_scenes.hpp"

namespace {

using namespace boodle;

std::vector<long long> parse_list(const char* text) {
  std::vector<long long> out;
  std::string s = text;
  std::size_t pos = 0;
  while (pos < s.size()) {
    const auto comma = s.find(',', pos);
    out.push_back(std::stoll(s.substr(pos, comma - pos)));
    pos = comma == std::string::npos ? s.size() : comma + 1;
  }
  return out;
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

struct Run {
  sim::Model model;
  sim::World world;
  sim::StepContext ctx;
  std::vector<double> ns_per_cell_step;
};

}  // namespace

int main(int argc, char** argv) {
  std::vector<long long> sizes = {10000, 31623, 100000}, threads = {1, 2};
  int rounds = 9, steps = 10, warm_up = 50, particles = 1;
  double spacing = 10.0;
  bool confine = false, shuffle = false;
  long long sort_every = -1;
  for (int a = 1; a < argc; ++a) {
    const bool has_value = a + 1 < argc;
    auto is = [&](const char* flag) { return std::strcmp(argv[a], flag) == 0 && has_value; };
    if (is("--cells")) {
      sizes = parse_list(argv[++a]);
    } else if (is("--threads")) {
      threads = parse_list(argv[++a]);
    } else if (is("--rounds")) {
      rounds = std::max(1, std::stoi(argv[++a]));
    } else if (is("--steps")) {
      steps = std::max(1, std::stoi(argv[++a]));
    } else if (is("--warm-up")) {
      warm_up = std::max(0, std::stoi(argv[++a]));
    } else if (is("--spacing")) {
      spacing = std::stod(argv[++a]);
    } else if (std::strcmp(argv[a], "--shuffle") == 0) {
      shuffle = true;
    } else if (is("--sort-every")) {
      sort_every = std::stoll(argv[++a]);
    } else if (std::strcmp(argv[a], "--confine") == 0) {
      confine = true;
    } else if (is("--particles")) {
      particles = std::stoi(argv[++a]);
    } else {
      std::fprintf(stderr,
                   "usage: %s [--cells N,N,...] [--threads T,T] [--rounds R] [--steps S] "
                   "[--warm-up W] [--spacing UM] [--confine] [--shuffle] [--sort-every K] "
                   "[--particles 1|64]\n(unknown or incomplete "
                   "argument: %s)\n",
                   argv[0], argv[a]);
      return 2;
    }
  }
  utsname u{};
  uname(&u);
  std::printf("# Boodle cost per cell vs size | %s %s, %u hardware threads | code %s\n", u.sysname,
              u.machine, std::thread::hardware_concurrency(), std::string(code_version()).c_str());
  std::printf(
      "# %d-particle cells, spacing %.3g um%s, %d warm-up steps, %d interleaved rounds x "
      "%d steps\n",
      particles, particles == 1 ? spacing : 9.6, confine ? " in a box" : "", warm_up, rounds,
      steps);
  std::printf("%-8s %-9s %-11s %-11s %-9s %-9s %-9s %-9s\n", "threads", "cells", "ns/cell-st",
              "ns/cell-st", "ratio", "ratio", "contacts", "candid.");
  std::printf("%-8s %-9s %-11s %-11s %-9s %-9s %-9s %-9s\n", "", "", "(min)", "(median)", "(min)",
              "(median)", "/cell", "/cell");
  for (const long long t : threads) {
    ParallelFor pool(static_cast<int>(t));
    std::vector<Run> runs;
    runs.reserve(sizes.size());
    for (const long long n : sizes) {
      sim::Model model =
          bench::block_scene(particles, n, particles == 1 ? 2 : 8, 0, 0, 0, spacing, confine);
      if (shuffle) {  // cells in random memory order, as after many divisions
        std::mt19937 rng(1);
        std::shuffle(model.cells.begin(), model.cells.end(), rng);
      }
      if (sort_every >= 0) model.sort_every_steps = static_cast<std::uint32_t>(sort_every);
      sim::World world = sim::make_world(model, 1);
      runs.push_back(Run{std::move(model), std::move(world), sim::StepContext{&pool}, {}});
    }
    for (Run& r : runs) {
      r.ctx.pool = &pool;
      for (int s = 0; s < warm_up; ++s) sim::step(r.model, r.world, r.ctx);
    }
    for (int round = 0; round < rounds; ++round) {
      for (std::size_t k = 0; k < runs.size(); ++k) {  // rotate the order every round
        Run& r = runs[(k + static_cast<std::size_t>(round)) % runs.size()];
        Stopwatch w;
        for (int s = 0; s < steps; ++s) sim::step(r.model, r.world, r.ctx);
        r.ns_per_cell_step.push_back(w.seconds() * 1e9 /
                                     (static_cast<double>(steps) * r.world.cells.size()));
      }
    }
    const double base_min =
        *std::min_element(runs[0].ns_per_cell_step.begin(), runs[0].ns_per_cell_step.end());
    const double base_median = median(runs[0].ns_per_cell_step);
    for (const Run& r : runs) {
      const double mn = *std::min_element(r.ns_per_cell_step.begin(), r.ns_per_cell_step.end());
      const double md = median(r.ns_per_cell_step);
      double active = 0;
      for (const auto a : r.world.scratch.active_prev) active += a;
      const double cells = static_cast<double>(r.world.cells.size());
      std::printf("%-8lld %-9zu %-11.1f %-11.1f %-9.2f %-9.2f %-9.2f %-9.2f\n", t,
                  r.world.cells.size(), mn, md, mn / base_min, md / base_median, active / cells,
                  static_cast<double>(r.ctx.contact_candidates) / cells);
    }
  }
  return 0;
}
