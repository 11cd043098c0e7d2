#include "boodle/population/populate.hpp"

#include <fmt/format.h>

#include <Eigen/Dense>  // volume.hpp (via processed_scan.hpp) uses inverse()
#include <algorithm>
#include <cmath>
#include <functional>
#include <nlohmann/json.hpp>
#include <numbers>
#include <tuple>
#include <utility>

#include "boodle/core/rng.hpp"
#include "boodle/landmarks/detail/json_fields.hpp"
#include "boodle/preprocess/processed_scan.hpp"
#include "boodle/sim/population_graph.hpp"
#include "uniform_grid.hpp"

namespace boodle::population {

using nlohmann::json;
namespace dj = landmarks::detail;

namespace {
/// CounterRng stream of the automatic population ("pop").
constexpr std::uint64_t kPopulationStream = 0x706f70;

/// The unassigned voxels (local indices) with O(1) removal and uniform draws.
class UnassignedPool {
 public:
  explicit UnassignedPool(std::size_t n) : items_(n), slot_(n) {
    for (std::size_t i = 0; i < n; ++i) {
      items_[i] = static_cast<std::uint32_t>(i);
      slot_[i] = static_cast<std::uint32_t>(i);
    }
  }
  [[nodiscard]] std::size_t size() const { return items_.size(); }
  [[nodiscard]] std::uint32_t at(std::size_t i) const { return items_[i]; }
  void remove(std::uint32_t item) {
    const std::uint32_t s = slot_[item];
    const std::uint32_t last = items_.back();
    items_[s] = last;
    slot_[last] = s;
    items_.pop_back();
  }

 private:
  std::vector<std::uint32_t> items_;
  std::vector<std::uint32_t> slot_;
};
}  // namespace

namespace {
/// The selection is non-empty, sorted, unique and on the cloud; the rules are valid.
Expected<void> check_inputs(const preprocess::VoxelCloud& cloud,
                            const landmarks::Selection& selection, const PopulationRules& rules,
                            const PopulateOptions& options) {
  if (selection.voxels.empty())
    return make_error(ErrorCode::kInvalidArgument, "populate",
                      "the selection is empty, so no cells were placed",
                      "a selection with at least one voxel");
  if (auto v = validate(rules, "population rules"); !v) return v.error();
  if (std::adjacent_find(selection.voxels.begin(), selection.voxels.end(),
                         std::greater_equal<>()) != selection.voxels.end())
    return make_error(ErrorCode::kInvalidArgument, "populate",
                      "selection voxels are not strictly ascending", "a sorted, unique selection");
  for (auto v : selection.voxels)
    if (v >= cloud.size())
      return make_error(
          ErrorCode::kInvalidArgument, "populate",
          fmt::format("selection voxel {} is outside the cloud of {}", v, cloud.size()),
          "a selection made on this cloud");
  if (options.target_count && *options.target_count == 0)
    return make_error(ErrorCode::kInvalidArgument, "populate", "target count 0",
                      "a count >= 1, or none to cover the selection");
  return ok();
}
}  // namespace

namespace {
/// The selection's voxels in double (the distance test is exact there), gathered through a
/// grid, and what one gathering holds.
class Gatherer {
 public:
  Gatherer(const preprocess::VoxelCloud& cloud, const landmarks::Selection& selection,
           double cell_um)
      : cloud_(cloud),
        selection_(selection),
        x_(points(0)),
        y_(points(1)),
        z_(points(2)),
        grid_(x_, y_, z_, cell_um) {}

  /// The voxels (local indices) within `radius` of voxel `seed` whose owner is kUnassigned.
  const std::vector<std::uint32_t>& gather(std::uint32_t seed, double radius,
                                           const std::vector<std::int32_t>& owner) {
    gathered_.clear();
    grid_.for_each_within({x_[seed], y_[seed], z_[seed]}, radius, [&](std::uint32_t local) {
      if (owner[local] == kUnassigned) gathered_.push_back(local);
    });
    // Ascending order makes sums (mean grey, centroid) independent of the grid's layout.
    std::sort(gathered_.begin(), gathered_.end());
    return gathered_;
  }
  /// The centroid (LPS µm) and mean grey of the last gathering.
  [[nodiscard]] std::pair<Eigen::Vector3d, double> centroid_and_grey() const {
    Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
    double sum_grey = 0.0;
    for (auto local : gathered_) {
      centroid += Eigen::Vector3d(x_[local], y_[local], z_[local]);
      sum_grey += cloud_.grey[selection_.voxels[local]];
    }
    const auto n = static_cast<double>(gathered_.size());
    return {centroid / n, sum_grey / n};
  }

 private:
  std::vector<double> points(int axis) const {
    const std::vector<float>& v = axis == 0 ? cloud_.x_um : axis == 1 ? cloud_.y_um : cloud_.z_um;
    std::vector<double> out(selection_.voxels.size());
    for (std::size_t i = 0; i < out.size(); ++i) out[i] = v[selection_.voxels[i]];
    return out;
  }

  const preprocess::VoxelCloud& cloud_;
  const landmarks::Selection& selection_;
  std::vector<double> x_, y_, z_;
  detail::UniformGrid grid_;
  std::vector<std::uint32_t> gathered_;
};
}  // namespace

Expected<PopulateResult> populate(const preprocess::VoxelCloud& cloud,
                                  const landmarks::Selection& selection,
                                  const PopulationRules& rules, const PopulateOptions& options) {
  if (auto v = check_inputs(cloud, selection, rules, options); !v) return v.error();
  // The rules' graph (or their ranges as one) picks the types: one program, evaluated per
  // candidate without allocation.
  auto program = compile_rules(rules);
  if (!program) return program.error();
  sim::PopulationGraphRunner pick_type(*program, options.seed);
  const std::size_t n = selection.voxels.size();
  const double gather_r = rules.gather_radius();
  Gatherer gatherer(cloud, selection, gather_r);
  PopulateResult result;
  result.owner.assign(n, kUnassigned);
  UnassignedPool pool(n);
  CounterRng rng(options.seed, kPopulationStream);

  while (pool.size() > 0 &&
         (!options.target_count || result.population.cells.size() < *options.target_count)) {
    // 1. a random unassigned voxel of the selection
    const std::uint32_t seed = pool.at(static_cast<std::size_t>(rng.below(pool.size())));
    // 2. the unassigned selection voxels within the cell radius (the seed is among them)
    const std::vector<std::uint32_t>* gathered = &gatherer.gather(seed, gather_r, result.owner);
    // 3. their mean grey value (and centroid, count) picks the type; draws keyed by the seed
    auto [centroid, grey] = gatherer.centroid_and_grey();
    const std::int32_t picked = pick_type.classify({grey,
                                                    {centroid.x(), centroid.y(), centroid.z()},
                                                    static_cast<double>(gathered->size()),
                                                    selection.voxels[seed]});
    if (picked == sim::kSkipCandidate) {
      for (auto local : *gathered) {
        result.owner[local] = kSkipped;
        pool.remove(local);
      }
      result.skipped_voxels += gathered->size();
      continue;
    }
    const CellType& type = rules.cell_types[static_cast<std::size_t>(picked)];
    // A type with its own radius takes the voxels within that radius.
    if (type.radius_um != gather_r) {
      gathered = &gatherer.gather(seed, type.radius_um, result.owner);
      std::tie(centroid, grey) = gatherer.centroid_and_grey();
    }
    // 4. the cell sits at the centroid of its voxels, which become assigned
    const auto cell = static_cast<std::int32_t>(result.population.cells.size());
    for (auto local : *gathered) {
      result.owner[local] = cell;
      pool.remove(local);
    }
    PlacedCell placed;
    placed.type = type.name;
    placed.position_um = centroid;
    placed.mean_grey = grey;
    placed.voxel_count = static_cast<std::uint32_t>(gathered->size());
    placed.seed_voxel = selection.voxels[seed];
    result.population.cells.push_back(std::move(placed));
    result.assigned_voxels += gathered->size();
  }
  result.covered = pool.size() == 0;
  return result;
}

Expected<PlacedCell> place_cell(const PopulationRules& rules, std::string_view type,
                                const Eigen::Vector3d& position_um) {
  if (!rules.find(type))
    return make_error(ErrorCode::kNotFound, "place cell", fmt::format("no cell type '{}'", type),
                      "the name of a cell type");
  if (!position_um.allFinite())
    return make_error(ErrorCode::kInvalidArgument, "place cell", "non-finite position",
                      "finite x, y, z");
  PlacedCell cell;
  cell.type = std::string(type);
  cell.position_um = position_um;
  cell.manual = true;
  return cell;
}

Expected<PlacedCell> place_cell_at_voxel(const preprocess::VoxelCloud& cloud, std::uint32_t voxel,
                                         const PopulationRules& rules, std::string_view type) {
  if (voxel >= cloud.size())
    return make_error(ErrorCode::kInvalidArgument, "place cell",
                      fmt::format("voxel {} is outside the cloud of {}", voxel, cloud.size()),
                      fmt::format("a voxel index below {}", cloud.size()));
  auto cell = place_cell(rules, type, {cloud.x_um[voxel], cloud.y_um[voxel], cloud.z_um[voxel]});
  if (!cell) return cell;
  cell->mean_grey = cloud.grey[voxel];
  cell->seed_voxel = voxel;
  return cell;
}

double cell_volume_um3(double gather_radius_um) {
  const double r = gather_radius_um;
  return std::numbers::pi / 6.0 * r * r * r / kRsaSaturationDensity;
}

double expected_cell_count(double region_volume_um3, double gather_radius_um) {
  return region_volume_um3 / cell_volume_um3(gather_radius_um);
}

json to_json(const Population& population) {
  json cells = json::array();
  for (const auto& c : population.cells) {
    json j = {{"type", c.type},
              {"position_um", dj::vec3_json(c.position_um)},
              {"mean_grey", c.mean_grey},
              {"voxel_count", c.voxel_count},
              {"manual", c.manual}};
    if (c.seed_voxel) j["seed_voxel"] = *c.seed_voxel;
    cells.push_back(std::move(j));
  }
  return {{"cells", cells}};
}

namespace {
Expected<PlacedCell> placed_cell_at(const json& c, std::string_view where, const std::string& ptr) {
  if (auto k = dj::only_keys(
          c, {"type", "position_um", "mean_grey", "voxel_count", "seed_voxel", "manual"}, where,
          ptr);
      !k)
    return k.error();
  PlacedCell cell;
  auto t = dj::read_required(c, "type", where, ptr, dj::string, "a cell type name");
  if (!t) return t.error();
  cell.type = *t;
  auto p = dj::read_required(c, "position_um", where, ptr, dj::vec3, "[x, y, z] in LPS µm");
  if (!p) return p.error();
  cell.position_um = *p;
  if (auto r = dj::read_optional(c, "mean_grey", where, ptr, dj::number, cell.mean_grey); !r)
    return r.error();
  if (auto r =
          dj::read_optional(c, "voxel_count", where, ptr, dj::unsigned_integer, cell.voxel_count);
      !r)
    return r.error();
  if (auto r =
          dj::read_optional(c, "seed_voxel", where, ptr, dj::unsigned_integer, cell.seed_voxel);
      !r)
    return r.error();
  if (auto r = dj::read_optional(c, "manual", where, ptr, dj::boolean, cell.manual); !r)
    return r.error();
  return cell;
}
}  // namespace

Expected<Population> population_from_json(const json& j, std::string_view where) {
  if (auto k = dj::only_keys(j, {"cells"}, where, ""); !k) return k.error();
  const json* cells = dj::member(j, "cells");
  if (!cells) return dj::missing(where, "", "cells", "an array of cells");
  auto placed = dj::read_array(*cells, where, "/cells", "[cells]", placed_cell_at);
  if (!placed) return placed.error();
  Population pop;
  pop.cells = std::move(*placed);
  return pop;
}

}  // namespace boodle::population
