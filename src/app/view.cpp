#include "boodle/app/view.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <utility>

#include "boodle/app/scan_cache.hpp"
#include "boodle/app/scans.hpp"
#include "boodle/scans/scans.hpp"

namespace boodle::app {

namespace fs = std::filesystem;

namespace {

/// An open state with what the cache (if any) gave for it: its processed scan (Loaded<ProcessedScan>)
/// or what its views draw (Loaded<StateCloud>), shared with the cache.
template <class T>
struct Loaded {
  OpenState open;
  std::shared_ptr<const T> got;
};

/// The open state `ref` with get(state, ref, cache): state_scan or state_cloud.
template <class T, class Get>
Expected<Loaded<T>> load(const StateRef& ref, ScanCache* cache, Get get) {
  auto s = open_state(ref);
  if (!s) return s.error();
  auto got = get(*s, ref, cache);
  if (!got) return got.error();
  return Loaded<T>{std::move(*s), std::move(*got)};
}

Expected<Loaded<preprocess::ProcessedScan>> load_state(const StateRef& ref, ScanCache* cache) {
  return load<preprocess::ProcessedScan>(ref, cache, state_scan);
}

Expected<Loaded<StateCloud>> load_cloud(const StateRef& ref, ScanCache* cache) {
  return load<StateCloud>(ref, cache, state_cloud);
}

std::pair<float, float> grey_range(const preprocess::VoxelCloud& cloud) {
  if (cloud.size() == 0) return {0.0F, 0.0F};
  const auto [lo, hi] = std::minmax_element(cloud.grey.begin(), cloud.grey.end());
  return {*lo, *hi};
}

}  // namespace

Expected<ProjectOverview> project_overview(const fs::path& project) {
  ProjectOverview out;
  out.project = project;
  std::error_code ec;
  if (!fs::exists(project / store::kCatalogueFileName, ec)) {
    // Nothing imported yet: the session shows an empty project rather than an error.
    const fs::path dir = fs::absolute(project, ec).lexically_normal();
    out.catalogue.dir = dir;
    out.catalogue.project_name =
        dir.has_filename() ? dir.filename().string() : dir.parent_path().filename().string();
    return out;
  }
  auto catalogue = project_info(project);
  if (!catalogue) return catalogue.error();
  out.exists = true;
  out.catalogue = std::move(*catalogue);
  return out;
}

Expected<StateSummary> state_summary(const StateRef& ref, ScanCache* cache) {
  auto loaded = load_cloud(ref, cache);
  if (!loaded) return loaded.error();
  auto record = loaded->open.project.scan(loaded->open.state.scan_id);
  if (!record) return record.error();
  StateSummary out;
  out.state_name = loaded->open.name;
  out.state = loaded->open.state;
  out.source_path = record->source_path;
  out.cache_key = record->cache_key;
  out.stats = nlohmann::json::parse(record->stats_json, nullptr, /*allow_exceptions=*/false);
  if (!out.stats.is_object()) out.stats = nlohmann::json::object();
  const StateCloud& view = *loaded->got;
  out.grid = view.grid;
  out.voxels = view.cloud->size();
  out.mesh_vertices = view.mesh_vertices;
  out.mesh_triangles = view.mesh_triangles;
  const auto& c = *view.cloud;
  std::tie(out.grey_min, out.grey_max) = grey_range(c);
  for (std::size_t i = 0; i < c.size(); ++i) {
    const Eigen::Vector3d p(c.x_um[i], c.y_um[i], c.z_um[i]);
    out.bounds_min_um = i == 0 ? p : Eigen::Vector3d(out.bounds_min_um.cwiseMin(p));
    out.bounds_max_um = i == 0 ? p : Eigen::Vector3d(out.bounds_max_um.cwiseMax(p));
  }
  return out;
}

Expected<VoxelCloudView> voxel_cloud(const StateRef& ref, std::size_t max_points,
                                     ScanCache* cache) {
  if (max_points == 0)
    return make_error(ErrorCode::kInvalidArgument, "max_points", "0", "at least 1");
  auto loaded = load_cloud(ref, cache);
  if (!loaded) return loaded.error();
  const auto& cloud = *loaded->got->cloud;
  const std::size_t n = cloud.size();
  // The binary format counts in u32; a cloud that large does not reach a browser anyway.
  if (n > std::numeric_limits<std::uint32_t>::max())
    return make_error(ErrorCode::kUnsupported, loaded->open.name, std::to_string(n) + " voxels",
                      "at most 2^32 - 1 voxels");
  VoxelCloudView out;
  out.state_name = loaded->open.name;
  out.total = static_cast<std::uint32_t>(n);
  out.stride = static_cast<std::uint32_t>(
      std::max<std::size_t>(1, n / max_points + (n % max_points != 0 ? 1 : 0)));
  std::tie(out.grey_min, out.grey_max) = grey_range(cloud);
  const std::size_t count = (n + out.stride - 1) / out.stride;
  out.positions_um.reserve(3 * count);
  out.grey.reserve(count);
  out.voxels.reserve(count);
  for (std::size_t i = 0; i < n; i += out.stride) {
    out.positions_um.insert(out.positions_um.end(), {cloud.x_um[i], cloud.y_um[i], cloud.z_um[i]});
    out.grey.push_back(cloud.grey[i]);
    out.voxels.push_back(static_cast<std::uint32_t>(i));
  }
  return out;
}

Expected<StateMesh> state_mesh(const StateRef& ref, ScanCache* cache) {
  auto loaded = load_state(ref, cache);
  if (!loaded) return loaded.error();
  return StateMesh{loaded->open.name, loaded->got->mesh};
}

Expected<ViewAxis> parse_view_axis(std::string_view name, std::string_view where) {
  return parse_choice<ViewAxis>(name, where, "axis",
                                {{"x", ViewAxis::kX}, {"y", ViewAxis::kY}, {"z", ViewAxis::kZ}});
}

namespace {

/// The pixels [first, last) of a row of `n` whose centres (p + ½) / scale lie within `half` µm
/// of `centre` (µm from the image's edge); at least the pixel holding the centre.
std::pair<std::int64_t, std::int64_t> covered(double centre, double half, double scale,
                                              std::int64_t n) {
  auto first = static_cast<std::int64_t>(std::ceil((centre - half) * scale - 0.5));
  auto last = static_cast<std::int64_t>(std::ceil((centre + half) * scale - 0.5));
  if (last <= first) {
    first = static_cast<std::int64_t>(std::floor(centre * scale));
    last = first + 1;
  }
  first = std::clamp<std::int64_t>(first, 0, n - 1);
  return {first, std::clamp<std::int64_t>(last, first + 1, n)};
}

/// Projects the cloud's voxels onto the (u, v) plane of `axis` and keeps the brightest per
/// pixel. A voxel fills the pixels its box's projected bounding box covers, so an image finer
/// than the grid has no gaps.
Thumbnail project_max_intensity(const preprocess::VoxelCloud& cloud, const volume::Geometry& grid,
                                ViewAxis axis, std::uint32_t size) {
  const int ua = axis == ViewAxis::kX ? 1 : 0, va = axis == ViewAxis::kZ ? 1 : 2;
  const std::vector<float>* coords[3] = {&cloud.x_um, &cloud.y_um, &cloud.z_um};
  const auto& u = *coords[ua];
  const auto& v = *coords[va];
  Thumbnail out;
  if (cloud.size() == 0) {
    out.width = out.height = size;
    out.pixels.assign(static_cast<std::size_t>(size) * size, 0);
    return out;
  }
  // Half a voxel box's extent along each world axis (an oblique grid's box is wider).
  const Eigen::Vector3d half = 0.5 * (grid.direction.cwiseAbs() * grid.spacing_um);
  const auto [u_lo, u_hi] = std::minmax_element(u.begin(), u.end());
  const auto [v_lo, v_hi] = std::minmax_element(v.begin(), v.end());
  const double u0 = *u_lo - half[ua], v0 = *v_lo - half[va];
  const double du = *u_hi - u0 + half[ua], dv = *v_hi - v0 + half[va];
  const double scale = size / std::max(du, dv);  // pixels per µm
  out.width =
      std::clamp<std::uint32_t>(static_cast<std::uint32_t>(std::lround(du * scale)), 1, size);
  out.height =
      std::clamp<std::uint32_t>(static_cast<std::uint32_t>(std::lround(dv * scale)), 1, size);
  out.pixels.assign(static_cast<std::size_t>(out.width) * out.height, 0);
  const auto [g_lo, g_hi] = grey_range(cloud);
  const double g_span = static_cast<double>(g_hi) - g_lo;
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    const double level = g_span > 0 ? (cloud.grey[i] - g_lo) / g_span : 1.0;
    const auto value = static_cast<std::uint8_t>(1 + std::lround(level * 254.0));
    const auto [c0, c1] = covered(u[i] - u0, half[ua], scale, out.width);
    const auto [r0, r1] = covered(v[i] - v0, half[va], scale, out.height);
    for (std::int64_t r = r0; r < r1; ++r) {
      std::uint8_t* row = &out.pixels[static_cast<std::size_t>(out.height - 1 - r) * out.width];
      for (std::int64_t c = c0; c < c1; ++c) row[c] = std::max(row[c], value);
    }
  }
  return out;
}

}  // namespace

Expected<Thumbnail> thumbnail(const ThumbnailRequest& r, ScanCache* cache) {
  if (r.size < 8 || r.size > 1024)
    return make_error(ErrorCode::kInvalidArgument, "size", std::to_string(r.size),
                      "8 to 1024 pixels");
  auto loaded = load_cloud(r.state, cache);
  if (!loaded) return loaded.error();
  Thumbnail out = project_max_intensity(*loaded->got->cloud, loaded->got->grid, r.axis, r.size);
  out.state_name = loaded->open.name;
  return out;
}

Expected<PickResult> pick_voxel(const PickRequest& r, ScanCache* cache) {
  auto loaded = load_state(r.state, cache);
  if (!loaded) return loaded.error();
  auto hit = pick_voxel(*loaded->got, r.origin_um, r.direction);
  if (!hit) return hit.error();
  hit->state_name = loaded->open.name;
  return hit;
}

namespace {

/// Whether `p` lies in `root` or below it, both normalised.
bool within(const fs::path& p, const fs::path& root) {
  auto [r, q] = std::mismatch(root.begin(), root.end(), p.begin(), p.end());
  return r == root.end();
}

/// Absolute, with "..", symbolic links and a trailing separator resolved.
fs::path normalised(const fs::path& p) {
  std::error_code ec;
  fs::path out = fs::weakly_canonical(fs::absolute(p, ec), ec);
  if (ec) out = fs::absolute(p, ec).lexically_normal();
  if (!out.has_filename() && out.has_parent_path() && out != out.root_path())
    out = out.parent_path();
  return out;
}

std::string root_names(const std::vector<fs::path>& roots) {
  std::string names;
  for (const auto& r : roots) names += (names.empty() ? "" : ", ") + normalised(r).string();
  return names;
}

}  // namespace

Expected<fs::path> resolve_within_roots(const fs::path& path, const std::vector<fs::path>& roots,
                                        const std::string& where) {
  const fs::path p = normalised(path);
  for (const auto& root : roots)
    if (within(p, normalised(root))) return p;
  return make_error(ErrorCode::kInvalidArgument, where,
                    "'" + path.string() + "' is outside the allowed folders",
                    roots.empty() ? "no folder is allowed in this session"
                                  : "a path inside " + root_names(roots));
}

std::string_view browse_format_name(volume::Format format) {
  switch (format) {
    case volume::Format::kDicom:
      return "dicom";
    case volume::Format::kNrrd:
      return "nrrd";
    case volume::Format::kNifti:
      return "nifti";
    case volume::Format::kMeta:
      return "metaimage";
    case volume::Format::kTiff:
      return "tiff";
    case volume::Format::kAuto:
      break;
  }
  return "";
}

namespace {

Expected<std::vector<BrowseEntry>> list_entries(const fs::path& folder) {
  std::vector<BrowseEntry> entries;
  std::error_code ec;
  fs::directory_iterator it(folder, ec);
  if (ec)
    return make_error(ErrorCode::kIo, folder.string(), "cannot list the folder: " + ec.message(),
                      "a readable folder");
  for (const auto& entry : it) {
    std::string name = entry.path().filename().string();
    if (name.empty() || name.front() == '.') continue;
    const bool folder_entry = entry.is_directory(ec);
    entries.push_back({std::move(name), folder_entry, volume::guess_format(entry.path())});
  }
  std::sort(entries.begin(), entries.end(), [](const BrowseEntry& a, const BrowseEntry& b) {
    return a.folder != b.folder ? a.folder : a.name < b.name;
  });
  return entries;
}

}  // namespace

Expected<BrowseListing> browse_folder(const BrowseRequest& r) {
  if (r.roots.empty())
    return make_error(ErrorCode::kInvalidArgument, "browse", "no allowed folders",
                      "at least one root folder");
  auto path = resolve_within_roots(r.path.empty() ? r.roots.front() : r.path, r.roots, "browse");
  if (!path) return path.error();
  std::error_code ec;
  if (!fs::exists(*path, ec))
    return make_error(ErrorCode::kNotFound, path->string(), "no such folder",
                      "a folder inside " + root_names(r.roots));
  if (!fs::is_directory(*path, ec))
    return make_error(ErrorCode::kInvalidArgument, path->string(), "a file, not a folder",
                      "a folder to list");
  BrowseListing out;
  out.path = *path;
  for (const auto& root : r.roots) out.roots.push_back(normalised(root));
  // Up one folder while that stays inside a root (a root's own parent is not offered).
  const fs::path up = out.path.parent_path();
  if (up != out.path && std::any_of(out.roots.begin(), out.roots.end(),
                                    [&](const fs::path& root) { return within(up, root); }))
    out.parent = up;
  auto entries = list_entries(out.path);
  if (!entries) return entries.error();
  out.entries = std::move(*entries);
  return out;
}

}  // namespace boodle::app
