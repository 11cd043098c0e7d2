#pragma once
/// Workflow operations that show a project to a viewer (the server's 3D view, the time-series
/// strip and the import dialogue): the project overview, a state's summary, its voxel cloud
/// (subsampled), its mesh and a thumbnail, exact ray picking against its voxels, and a folder
/// listing limited to allowed roots. Positions are LPS µm, as everywhere in Boodle. The
/// functions that read a state's scan take an optional ScanCache (not owned; null: load afresh)
/// and give the same results with or without it.

#include <Eigen/Core>
#include <cstdint>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "boodle/app/scan_cache.hpp"
#include "boodle/app/state.hpp"
#include "boodle/preprocess/processed_scan.hpp"
#include "boodle/volume/io.hpp"

namespace boodle::app {

/// The session's project: its catalogue, or an empty one while the folder holds no project yet
/// (nothing imported: `exists` false; nothing is created).
struct ProjectOverview {
  std::filesystem::path project;
  bool exists = false;
  store::Catalogue catalogue;
};
[[nodiscard]] Expected<ProjectOverview> project_overview(const std::filesystem::path& project);

/// A state with its scan's figures, for a viewer to frame it.
struct StateSummary {
  std::string state_name;  ///< "series #index"
  store::StateRecord state;
  std::string source_path;  ///< the scan's input as imported
  std::string cache_key;
  nlohmann::json stats;    ///< the scan's stored statistics (scans::stats_to_json + grid)
  volume::Geometry grid;   ///< the processed grid
  std::size_t voxels = 0;  ///< tissue voxels of the state's voxel cloud
  std::size_t mesh_vertices = 0, mesh_triangles = 0;
  Eigen::Vector3d bounds_min_um = Eigen::Vector3d::Zero();  ///< of the voxel centres (0 if none)
  Eigen::Vector3d bounds_max_um = Eigen::Vector3d::Zero();
  float grey_min = 0, grey_max = 0;  ///< over the voxel cloud (0 if empty)
};
[[nodiscard]] Expected<StateSummary> state_summary(const StateRef& state,
                                                   ScanCache* cache = nullptr);

/// Every `stride`-th voxel of a state's cloud, stride = ceil(total / max_points), so at most
/// max_points; structure of arrays in cloud order.
struct VoxelCloudView {
  std::string state_name;
  std::uint32_t total = 0;  ///< voxels of the state
  std::uint32_t stride = 1;
  float grey_min = 0, grey_max = 0;  ///< over every voxel of the state (0 if empty)
  std::vector<float> positions_um;   ///< x, y, z per voxel
  std::vector<float> grey;
  std::vector<std::uint32_t> voxels;  ///< indices into the state's voxel cloud
  [[nodiscard]] std::size_t count() const { return voxels.size(); }
};
/// `max_points` must be >= 1 (kInvalidArgument at "max_points").
[[nodiscard]] Expected<VoxelCloudView> voxel_cloud(const StateRef& state, std::size_t max_points,
                                                   ScanCache* cache = nullptr);

/// The state's display surface (LPS µm); empty when the import made no mesh.
struct StateMesh {
  std::string state_name;
  preprocess::TriangleMesh mesh;
};
[[nodiscard]] Expected<StateMesh> state_mesh(const StateRef& state, ScanCache* cache = nullptr);

/// The world axis a thumbnail looks along.
enum class ViewAxis { kX, kY, kZ };
/// "x", "y" or "z"; errors name `where`.
[[nodiscard]] Expected<ViewAxis> parse_view_axis(std::string_view name, std::string_view where);

/// A maximum-intensity projection of the state's voxel cloud along a world axis, for the
/// time-series strip. The image spans the tissue voxels' boxes with their aspect kept: the
/// longer side has `size` pixels. Image axes (u, v): x → (y, z), y → (x, z), z → (x, y); column
/// 0 is the smallest u, row 0 the largest v (v up). A voxel covers the pixels whose centres fall
/// in its box's projection (at least one). A pixel is 0 where no voxel projects, else 1 + the
/// brightest voxel's grey mapped linearly from the cloud's [grey_min, grey_max] to [0, 254].
struct Thumbnail {
  std::string state_name;
  std::uint32_t width = 0, height = 0;
  std::vector<std::uint8_t> pixels;  ///< width * height, row by row
};
struct ThumbnailRequest {
  StateRef state;
  std::uint32_t size = 96;  ///< 8..1024
  ViewAxis axis = ViewAxis::kZ;
};
[[nodiscard]] Expected<Thumbnail> thumbnail(const ThumbnailRequest& request,
                                            ScanCache* cache = nullptr);

/// A ray in LPS µm; `direction` need not be unit length but must not be zero.
struct PickRequest {
  StateRef state;
  Eigen::Vector3d origin_um = Eigen::Vector3d::Zero();
  Eigen::Vector3d direction = Eigen::Vector3d::UnitZ();
};
/// The first tissue voxel the ray enters (t >= 0), exact against the voxel cells of the state's
/// processed grid (each voxel a box of its spacing about its centre).
struct PickResult {
  std::string state_name;
  bool hit = false;
  std::uint32_t voxel = 0;                                ///< index into the state's voxel cloud
  Eigen::Vector3d position_um = Eigen::Vector3d::Zero();  ///< the voxel's centre
  Eigen::Vector3d entry_um = Eigen::Vector3d::Zero();     ///< where the ray enters its cell
  float grey = 0;
  double distance_um = 0;  ///< from the origin to entry_um
};
/// Errors: a zero or non-finite direction or origin (kInvalidArgument at "direction" /
/// "origin_um"), the state's.
[[nodiscard]] Expected<PickResult> pick_voxel(const PickRequest& request,
                                              ScanCache* cache = nullptr);
/// The same against a loaded scan (tests, and callers that hold the scan already).
[[nodiscard]] Expected<PickResult> pick_voxel(const preprocess::ProcessedScan& scan,
                                              const Eigen::Vector3d& origin_um,
                                              const Eigen::Vector3d& direction);

/// One folder of the import dialogue's browser. `path` empty: the first root.
struct BrowseRequest {
  std::filesystem::path path;
  std::vector<std::filesystem::path> roots;  ///< at least one
};
struct BrowseEntry {
  std::string name;
  bool folder = false;
  volume::Format format = volume::Format::kAuto;  ///< volume::guess_format; kAuto: none
};
struct BrowseListing {
  std::filesystem::path path;                   ///< canonical
  std::optional<std::filesystem::path> parent;  ///< none at a root
  std::vector<std::filesystem::path> roots;     ///< canonical
  std::vector<BrowseEntry> entries;             ///< folders first, then files, each by name
};
/// Lists a folder inside the roots (names starting with '.' are left out). Errors: a path outside
/// every root (kInvalidArgument naming the path and the roots), a missing path (kNotFound), a
/// file (kInvalidArgument), an unreadable folder (kIo).
[[nodiscard]] Expected<BrowseListing> browse_folder(const BrowseRequest& request);

/// `path` made canonical when it lies inside one of `roots` (after resolving "..", symbolic links
/// and a relative path against the current folder); else kInvalidArgument at `where` naming the
/// path and the roots. The import dialogue checks its path with it too.
[[nodiscard]] Expected<std::filesystem::path> resolve_within_roots(
    const std::filesystem::path& path, const std::vector<std::filesystem::path>& roots,
    const std::string& where);

/// The browser's name of a volume format: "dicom", "nrrd", "nifti", "metaimage", "tiff"; "" for
/// kAuto.
[[nodiscard]] std::string_view browse_format_name(volume::Format format);

}  // namespace boodle::app
