/// Cell order: moving cells to a new dense order (deaths drop cells; the spatial sort puts
/// neighbours next to each other in memory). Handles, bonds and the contact averaging counts
/// follow the cells; nothing allocates once the scratch has its reserved size.

#include <algorithm>

#include "internal.hpp"

namespace boodle::sim::detail {

namespace {

/// v[k] = old v[order[k]] for k < m, through `tmp`.
template <class T>
void gather_rows(std::vector<T>& v, std::vector<T>& tmp, const std::uint32_t* order, std::size_t m,
                 std::size_t stride = 1) {
  tmp.assign(v.begin(), v.end());
  v.resize(m * stride);
  for (std::size_t k = 0; k < m; ++k)
    std::copy_n(tmp.begin() + static_cast<std::ptrdiff_t>(order[k] * stride), stride,
                v.begin() + static_cast<std::ptrdiff_t>(k * stride));
}

/// The particle ranges of cells order[0..m) placed one after another (new_begin[k] = start of
/// new cell k), through `tmp`.
template <class T>
void gather_particles(std::vector<T>& v, std::vector<T>& tmp,
                      const std::vector<std::uint32_t>& old_begin,
                      const std::vector<std::uint32_t>& new_begin,
                      const std::vector<std::uint32_t>& new_count, const std::uint32_t* order,
                      std::size_t m, std::size_t parts) {
  tmp.assign(v.begin(), v.end());
  v.resize(parts);
  for (std::size_t k = 0; k < m; ++k)
    std::copy_n(tmp.begin() + old_begin[order[k]], new_count[k], v.begin() + new_begin[k]);
}

/// The scratch array that holds a column's old values while it is reordered (one per element
/// type; a column of a new type needs one here and in reserve_world).
std::vector<float>& tmp_for(StepScratch& s, const std::vector<float>&) { return s.tmp_f; }
std::vector<std::uint32_t>& tmp_for(StepScratch& s, const std::vector<std::uint32_t>&) {
  return s.tmp_u;
}
std::vector<std::uint16_t>& tmp_for(StepScratch& s, const std::vector<std::uint16_t>&) {
  return s.tmp_h;
}

/// Drops the bonds with a dropped end and renumbers the rest (keeping cell_a < cell_b), in order.
void remap_bonds(Bonds& b, const std::vector<std::uint32_t>& remap) {
  compact_bonds(b, [&](std::size_t k) {
    return remap[b.cell_a[k]] != kNoIndex && remap[b.cell_b[k]] != kNoIndex;
  });
  for (std::size_t k = 0; k < b.size(); ++k) {
    b.cell_a[k] = remap[b.cell_a[k]], b.cell_b[k] = remap[b.cell_b[k]];
    if (b.cell_a[k] > b.cell_b[k])
      std::swap(b.cell_a[k], b.cell_b[k]), std::swap(b.local_a[k], b.local_b[k]);
  }
}

}  // namespace

void reorder_cells(World& world, std::size_t stride, const std::uint32_t* order, std::size_t m) {
  Cells& c = world.cells;
  Particles& p = world.particles;
  StepScratch& s = world.scratch;
  const std::size_t n = c.size(), old_parts = p.size();
  // old -> new dense index (kNoIndex: dropped)
  s.remap.assign(n, kNoIndex);
  for (std::size_t k = 0; k < m; ++k) s.remap[order[k]] = static_cast<std::uint32_t>(k);
  // Every cell column (world.hpp's list); begin is then rebuilt from the moved counts.
  s.old_begin.assign(c.begin.begin(), c.begin.end());
  for_each_cell_column(c, [&](auto& v, const CellColumn& col) {
    gather_rows(v, tmp_for(s, v), order, m, col.attribute_rows ? stride : 1);
  });
  s.new_begin.resize(m);
  std::uint32_t parts = 0;
  for (std::size_t k = 0; k < m; ++k) {
    s.new_begin[k] = parts;
    parts += c.count[k];
  }
  c.begin.assign(s.new_begin.begin(), s.new_begin.end());
  // Particles, cell by cell; each then names its cell's new dense index.
  for_each_particle_column(p, [&](auto& v, StateColumn) {
    gather_particles(v, tmp_for(s, v), s.old_begin, s.new_begin, c.count, order, m, parts);
  });
  for (std::size_t k = 0; k < m; ++k)
    std::fill_n(p.cell.begin() + s.new_begin[k], c.count[k], static_cast<std::uint32_t>(k));
  // Last substep's contact counts (constraint averaging) stay with their particles.
  if (s.active_prev.size() == old_parts)
    gather_particles(s.active_prev, s.tmp_h, s.old_begin, s.new_begin, c.count, order, m, parts);
  // Handles.
  for (std::size_t k = 0; k < m; ++k) world.slot_dense[c.slot[k]] = static_cast<std::uint32_t>(k);
  remap_bonds(world.bonds, s.remap);
}

bool sort_cells_spatially(const Model& model, World& world) {
  Cells& c = world.cells;
  const std::size_t n = c.size();
  if (n < 2) return false;
  // The centre's cell on a grid of one cell diameter (plus the contact margin), in row-major
  // order (z, then y, then x): the order in which the contact grid scans its buckets, so the
  // neighbour search and the contact gather then walk memory in step with space.
  float lo[3] = {c.cx[0], c.cy[0], c.cz[0]}, hi[3] = {lo[0], lo[1], lo[2]}, max_scale = 0;
  for (std::size_t i = 0; i < n; ++i) {
    lo[0] = std::min(lo[0], c.cx[i]);
    lo[1] = std::min(lo[1], c.cy[i]);
    lo[2] = std::min(lo[2], c.cz[i]);
    hi[0] = std::max(hi[0], c.cx[i]);
    hi[1] = std::max(hi[1], c.cy[i]);
    hi[2] = std::max(hi[2], c.cz[i]);
    max_scale = std::max(max_scale, c.scale_um[i]);
  }
  const float inv = 1.0f / std::max(2.0f * max_scale + model.contact_margin_um, 1e-3f);
  auto cell_of = [inv](float v, float l) {
    const float g = (v - l) * inv;  // >= 0; NaN and far-away centres go to the last cell
    return static_cast<std::uint64_t>(g >= 0 && g < 2097151.0f ? g : 2097151.0f);
  };
  const std::uint64_t nx = cell_of(hi[0], lo[0]) + 1, ny = cell_of(hi[1], lo[1]) + 1;
  StepScratch& s = world.scratch;
  s.sort_keys.resize(n);
  bool sorted = true;
  for (std::size_t i = 0; i < n; ++i) {
    const std::uint64_t key =
        (cell_of(c.cz[i], lo[2]) * ny + cell_of(c.cy[i], lo[1])) * nx + cell_of(c.cx[i], lo[0]);
    s.sort_keys[i] = {key, static_cast<std::uint32_t>(i)};
    sorted = sorted && (i == 0 || c.type[i - 1] < c.type[i] ||
                        (c.type[i - 1] == c.type[i] && s.sort_keys[i - 1].key <= key));
  }
  if (sorted) return false;
  // By type first: the shell solver batches runs of same-type cells into its 8 lanes. Ties keep
  // their current order: deterministic, and stable between sorts.
  const std::uint32_t* type = c.type.data();
  std::sort(s.sort_keys.begin(), s.sort_keys.end(), [type](const auto& a, const auto& b) {
    if (type[a.cell] != type[b.cell]) return type[a.cell] < type[b.cell];
    return a.key < b.key || (a.key == b.key && a.cell < b.cell);
  });
  s.order.resize(n);
  for (std::size_t k = 0; k < n; ++k) s.order[k] = s.sort_keys[k].cell;
  reorder_cells(world, model.attribute_stride, s.order.data(), n);
  return true;
}

}  // namespace boodle::sim::detail
