// The JSON encoders of the live simulation, GA runs and the UI session (declared in json.hpp).
#include "boodle/app/json.hpp"
#include "boodle/optimize/ga.hpp"

namespace boodle::app {

using nlohmann::json;

json to_json(const LiveHistoryRow& r) {
  return {{"step", r.step},
          {"time_s", r.time_s},
          {"cells", r.cells},
          {"mean_stress", r.mean_stress},
          {"max_stress", r.max_stress}};
}

json to_json(const LiveSimulationStatus& s) {
  json j = {{"status", std::string(live_status_name(s.status))},
            {"step", s.step},
            {"time_s", s.time_s},
            {"cells", s.cells},
            {"particles", s.particles},
            {"steps_per_s", s.steps_per_s},
            {"speed",
             {{"steps_per_s", s.speed.steps_per_s ? json(*s.speed.steps_per_s) : json(nullptr)},
              {"frame_every", s.speed.frame_every}}},
            {"history_stride", s.history_stride},
            {"last", to_json(s.last)}};
  if (!s.history.empty()) {
    json rows = json::array();
    for (const LiveHistoryRow& r : s.history) rows.push_back(to_json(r));
    j["history"] = std::move(rows);
  }
  return j;
}

json to_json(const OptimiseResult& r) {
  return {{"run", r.run},
          {"generations", r.generations},
          {"evaluated", r.evaluated},
          {"best_fitness", r.best_fitness},
          {"best_bits", r.best_bits},
          {"best_values", r.best_values},
          {"wall_s", r.wall_s}};
}

json to_json(const optimize::GenerationReport& report, const PreparedExperiment& prepared) {
  json genomes = json::array();
  for (std::size_t i = 0; i < report.genomes.size(); ++i) {
    const optimize::Evaluation& e = report.evaluations[i];
    json cells = json::array();
    for (const optimize::TargetScore& t : e.targets) cells.push_back(t.cells);
    json g = {{"fitness", report.fitness[i]}, {"diverged", e.diverged}, {"cells", cells}};
    if (auto it = report.ratings.find(i); it != report.ratings.end()) g["rating"] = it->second;
    genomes.push_back(std::move(g));
  }
  json expected = json::array(), times = json::array();
  for (const optimize::PreparedTarget& t : prepared.setup.targets) {
    expected.push_back(t.expected_cells);
    times.push_back(t.time_s);
  }
  return {{"run", prepared.run},
          {"generation", report.generation},
          {"generations", prepared.experiment.ga.generations},
          {"best", report.best_fitness},
          {"mean", report.mean_fitness},
          {"best_genome", report.best},
          {"wall_s", report.wall_s},
          {"rated", report.ratings.size()},
          {"genomes", std::move(genomes)},
          {"expected_cells", std::move(expected)},
          {"target_times_s", std::move(times)}};
}

json to_json(const RateResult& r) {
  return {{"run", r.run}, {"generation", r.generation}, {"rated", r.rated}, {"stored", r.stored}};
}

namespace {
json hull_json(const std::vector<optimize::Point3>& vertices,
               const std::vector<std::array<std::uint32_t, 3>>& triangles) {
  return {{"vertices", vertices}, {"triangles", triangles}};
}
}  // namespace

json to_json(const BestPhenotype& b) {
  json targets = json::array();
  const auto& prepared = b.prepared.setup.targets;
  for (std::size_t k = 0; k < b.evaluation.targets.size(); ++k) {
    const optimize::TargetScore& t = b.evaluation.targets[k];
    json segments = json::array();
    for (const optimize::Segment& s : t.segments) segments.push_back({s.from, s.to});
    json entry = {{"time_s", t.time_s},
                  {"F", t.f},
                  {"d", t.d_um},
                  {"size_um", t.size_um},
                  {"cells", t.cells},
                  {"reached", t.reached},
                  {"hull", hull_json(t.hull_vertices, t.hull_triangles)},
                  {"segments", std::move(segments)}};
    if (k < prepared.size()) {
      entry["name"] = prepared[k].name;
      entry["expected_cells"] = prepared[k].expected_cells;
      entry["target_hull"] = hull_json(prepared[k].hull.vertices, prepared[k].hull.triangles);
    }
    targets.push_back(std::move(entry));
  }
  return {{"run", b.prepared.run},        {"generation", b.best.generation},
          {"genome", b.best.index},       {"bits", b.best.bits},
          {"fitness", b.best.fitness},    {"reproduced", b.reproduced},
          {"targets", std::move(targets)}};
}

json to_json(const SaveResult& r) {
  return {{"saved", true},
          {"project", r.project.string()},
          {"session_file", r.session_file.empty() ? json(nullptr) : json(r.session_file.string())},
          {"series", r.series},
          {"states", r.states},
          {"runs", r.runs}};
}

}  // namespace boodle::app
