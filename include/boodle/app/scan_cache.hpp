#pragma once
/// A small least-recently-used cache of loaded processed scans, keyed by state. Loading a state's
/// scan (scans::load_scan: two NRRD grids, a PLY mesh, the cloud rebuilt) costs far more than the
/// view it feeds, and a viewer asks for a state's summary, cloud, mesh and thumbnail at once; the
/// server keeps one cache per session (ApiContext), the CLI may pass one too. No globals: two
/// caches share nothing.
///
/// An entry stays valid while the state points at the same scan with the same blobs: each lookup
/// re-reads the state's record (one catalogue query) and compares the scan's id, cache key and
/// blob hashes, sizes and file times, so a re-import or a changed blob reloads by itself.
/// invalidate() drops entries at once (after an import, to free their memory).

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "boodle/app/state.hpp"
#include "boodle/preprocess/processed_scan.hpp"

namespace boodle::app {

struct ScanCacheLimits {
  std::size_t max_scans = 4;                         ///< >= 1
  std::uint64_t max_bytes = std::uint64_t{2} << 30;  ///< of the scans kept; the newest stays
};

/// What the views that frame and draw a state need of its scan (summary, cloud, thumbnail): the
/// processed grid's geometry, the voxel cloud (shared: part of a cached full scan, or loaded on
/// its own by scans::load_scan_cloud, without the grey grid) and the mesh's sizes.
struct StateCloud {
  volume::Geometry grid;
  std::shared_ptr<const preprocess::VoxelCloud> cloud;  ///< never null
  std::size_t mesh_vertices = 0, mesh_triangles = 0;
};

/// Thread-safe. Several threads asking for the same state at once load it once; they share the
/// scan (immutable, owned jointly by the cache and its users).
class ScanCache {
 public:
  explicit ScanCache(ScanCacheLimits limits = {});
  ~ScanCache();
  ScanCache(const ScanCache&) = delete;
  ScanCache& operator=(const ScanCache&) = delete;

  /// The processed scan of the open state `s` (opened from `ref`), loaded at most once while it
  /// is unchanged. Errors: scans::load_scan's (nothing is cached then).
  [[nodiscard]] Expected<std::shared_ptr<const preprocess::ProcessedScan>> get(const OpenState& s,
                                                                               const StateRef& ref);
  /// The state's StateCloud: from its full scan when that is cached, else loaded once on its own
  /// (scans::load_scan_cloud, far cheaper than the full scan) and cached beside it. The same
  /// values either way.
  [[nodiscard]] Expected<std::shared_ptr<const StateCloud>> get_cloud(const OpenState& s,
                                                                      const StateRef& ref);
  /// Drops the entries of `ref`'s state, if any.
  void invalidate(const StateRef& ref);
  /// Drops every entry of `project`.
  void invalidate_project(const std::filesystem::path& project);

  /// Scans (full or cloud only) loaded from the store so far (misses), for tests and benchmarks.
  [[nodiscard]] std::uint64_t loads() const;
  /// Entries and their bytes now.
  [[nodiscard]] std::size_t size() const;
  [[nodiscard]] std::uint64_t bytes() const;

 private:
  struct Entry;
  ScanCacheLimits limits_;
  mutable std::mutex mutex_;
  std::vector<std::shared_ptr<Entry>> entries_;  ///< few: a linear search beats a map
  std::uint64_t tick_ = 0, loads_ = 0;
  void evict_locked();
  template <class T, class Load>
  Expected<std::shared_ptr<const T>> fetch(const std::string& project, const std::string& print,
                                           const StateRef& ref, Load load);
};

/// The bytes a processed scan holds in memory (grids, cloud, mesh).
[[nodiscard]] std::uint64_t scan_bytes(const preprocess::ProcessedScan& scan);

/// The state's StateCloud: from `cache` when given, else loaded afresh.
[[nodiscard]] Expected<std::shared_ptr<const StateCloud>> state_cloud(const OpenState& s,
                                                                      const StateRef& ref,
                                                                      ScanCache* cache);

/// The state's processed scan: from `cache` when given, else loaded afresh (then owned by the
/// result alone). What every app function that reads a state's scan calls.
[[nodiscard]] Expected<std::shared_ptr<const preprocess::ProcessedScan>> state_scan(
    const OpenState& s, const StateRef& ref, ScanCache* cache);

}  // namespace boodle::app
