#include "boodle/app/scan_cache.hpp"

#include <algorithm>
#include <future>
#include <system_error>
#include <type_traits>
#include <utility>

#include "boodle/scans/scans.hpp"

namespace boodle::app {

namespace fs = std::filesystem;
using ScanPtr = std::shared_ptr<const preprocess::ProcessedScan>;
using CloudPtr = std::shared_ptr<const StateCloud>;

namespace {

/// What the cached scan was loaded from: the scan's id and cache key, and each blob's role, hash,
/// size and file time. Equal fingerprints: the same bytes would load.
Expected<std::string> fingerprint(const OpenState& s) {
  auto scan = s.project.scan(s.state.scan_id);
  if (!scan) return scan.error();
  std::string out = std::to_string(scan->id) + "|" + scan->cache_key;
  for (const auto& b : scan->blobs) {
    std::error_code ec;
    const auto written = fs::last_write_time(s.project.blob_path(b.blob), ec);
    out += "|" + b.role + ":" + b.blob.hash + ":" + std::to_string(b.blob.size_bytes) + ":" +
           std::to_string(ec ? 0 : written.time_since_epoch().count());
  }
  return out;
}

std::string project_key(const fs::path& project) {
  std::error_code ec;
  return fs::weakly_canonical(fs::absolute(project, ec), ec).string();
}

Expected<ScanPtr> load_fresh(const OpenState& s, const StateRef& ref) {
  auto scan = scans::load_scan(s.project, ref.series, ref.index);
  if (!scan) return scan.error();
  return std::make_shared<const preprocess::ProcessedScan>(std::move(*scan));
}

Expected<CloudPtr> load_cloud_fresh(const OpenState& s, const StateRef& ref) {
  auto loaded = scans::load_scan_cloud(s.project, ref.series, ref.index);
  if (!loaded) return loaded.error();
  return std::make_shared<const StateCloud>(
      StateCloud{loaded->grid, std::make_shared<const preprocess::VoxelCloud>(std::move(loaded->cloud)),
                 loaded->mesh_vertices, loaded->mesh_triangles});
}

// The StateCloud of a loaded full scan: its cloud shared, not copied.
CloudPtr cloud_of(const ScanPtr& scan) {
  return std::make_shared<const StateCloud>(
      StateCloud{scan->labels.geometry, std::shared_ptr<const preprocess::VoxelCloud>(scan, &scan->cloud),
                 scan->mesh.vertices_um.size(), scan->mesh.triangles.size()});
}

template <class T>
std::uint64_t bytes_of(const std::vector<T>& v) {
  return static_cast<std::uint64_t>(v.size()) * sizeof(T);
}

std::uint64_t cloud_bytes(const preprocess::VoxelCloud& c) {
  return bytes_of(c.x_um) + bytes_of(c.y_um) + bytes_of(c.z_um) + bytes_of(c.grey) +
         bytes_of(c.label);
}

}  // namespace

struct ScanCache::Entry {
  std::string project, series;
  int index = 0;
  bool full = true;  ///< a full scan (else a StateCloud alone)
  std::string fingerprint;
  std::shared_future<Expected<ScanPtr>> scan;    ///< when full
  std::shared_future<Expected<CloudPtr>> cloud;  ///< when not
  bool ready = false;  ///< loaded (a loading entry is never evicted)
  std::uint64_t bytes = 0, used = 0;
  [[nodiscard]] bool is(const std::string& p, const StateRef& ref) const {
    return index == ref.index && series == ref.series && project == p;
  }
  template <class T>
  [[nodiscard]] static constexpr bool is_full() {
    return std::is_same_v<T, preprocess::ProcessedScan>;
  }
  template <class T>
  auto& future() {
    if constexpr (is_full<T>())
      return scan;
    else
      return cloud;
  }
};

std::uint64_t scan_bytes(const preprocess::ProcessedScan& scan) {
  return bytes_of(scan.grey.values) + bytes_of(scan.labels.labels) + cloud_bytes(scan.cloud) +
         bytes_of(scan.mesh.vertices_um) + bytes_of(scan.mesh.triangles);
}

ScanCache::ScanCache(ScanCacheLimits limits) : limits_(limits) {
  limits_.max_scans = std::max<std::size_t>(1, limits_.max_scans);
}

ScanCache::~ScanCache() = default;

// The entry of kind T for `ref`, loaded by `load` on a miss: one load per unchanged state, other
// states served meanwhile (the load runs outside the lock; the same state waits on its future).
template <class T, class Load>
Expected<std::shared_ptr<const T>> ScanCache::fetch(const std::string& project,
                                                    const std::string& print, const StateRef& ref,
                                                    Load load) {
  using Ptr = std::shared_ptr<const T>;
  constexpr bool kFull = Entry::is_full<T>();
  std::promise<Expected<Ptr>> promise;
  std::shared_ptr<Entry> mine;
  std::shared_future<Expected<Ptr>> hit;
  {
    std::lock_guard lock(mutex_);
    auto it = std::find_if(entries_.begin(), entries_.end(),
                           [&](const auto& e) { return e->full == kFull && e->is(project, ref); });
    if (it != entries_.end() && (*it)->fingerprint == print) {
      (*it)->used = ++tick_;
      hit = (*it)->template future<T>();
    } else {
      if (it != entries_.end()) entries_.erase(it);  // stale: the state or its blobs changed
      mine = std::make_shared<Entry>();
      *mine = Entry{project, ref.series, ref.index, kFull, print, {}, {}, false, 0, ++tick_};
      mine->template future<T>() = promise.get_future().share();
      entries_.push_back(mine);
      ++loads_;
    }
  }
  if (hit.valid()) return hit.get();  // waits for a load in progress without holding the cache
  Expected<Ptr> loaded = load();
  promise.set_value(loaded);
  std::lock_guard lock(mutex_);
  auto it = std::find(entries_.begin(), entries_.end(), mine);
  if (it != entries_.end()) {
    if (!loaded) {
      entries_.erase(it);  // errors are not cached: the next request tries again
    } else {
      mine->ready = true;
      if constexpr (kFull) {
        mine->bytes = scan_bytes(**loaded);
        // get_cloud answers from the full scan now: a cloud loaded alone is only a copy.
        std::erase_if(entries_, [&](const auto& e) {
          return !e->full && e->ready && e->is(project, ref) && e->fingerprint == print;
        });
      } else {
        mine->bytes = cloud_bytes(*(*loaded)->cloud);
      }
      evict_locked();
    }
  }
  return loaded;
}

Expected<ScanPtr> ScanCache::get(const OpenState& s, const StateRef& ref) {
  auto print = fingerprint(s);
  if (!print) return print.error();
  return fetch<preprocess::ProcessedScan>(project_key(s.project.dir()), *print, ref,
                                          [&] { return load_fresh(s, ref); });
}

Expected<CloudPtr> ScanCache::get_cloud(const OpenState& s, const StateRef& ref) {
  auto print = fingerprint(s);
  if (!print) return print.error();
  const std::string project = project_key(s.project.dir());
  {
    std::lock_guard lock(mutex_);
    for (const auto& e : entries_) {
      if (!e->full || !e->ready || !e->is(project, ref) || e->fingerprint != *print) continue;
      e->used = ++tick_;
      const auto& scan = e->scan.get();  // ready: does not wait
      if (scan) return cloud_of(*scan);
    }
  }
  return fetch<StateCloud>(project, *print, ref, [&] { return load_cloud_fresh(s, ref); });
}

void ScanCache::evict_locked() {
  for (;;) {
    std::uint64_t total = 0;
    std::shared_ptr<Entry> newest;
    for (const auto& e : entries_) {
      total += e->bytes;
      if (!newest || e->used > newest->used) newest = e;
    }
    if (entries_.size() <= limits_.max_scans && total <= limits_.max_bytes) return;
    std::shared_ptr<Entry> oldest;
    for (const auto& e : entries_)
      if (e->ready && e != newest && (!oldest || e->used < oldest->used)) oldest = e;
    if (!oldest) return;  // only the newest or loading entries left: keep them
    entries_.erase(std::find(entries_.begin(), entries_.end(), oldest));
  }
}

void ScanCache::invalidate(const StateRef& ref) {
  const std::string project = project_key(ref.project);
  std::lock_guard lock(mutex_);
  std::erase_if(entries_, [&](const auto& e) { return e->is(project, ref); });
}

void ScanCache::invalidate_project(const fs::path& project) {
  const std::string key = project_key(project);
  std::lock_guard lock(mutex_);
  std::erase_if(entries_, [&](const auto& e) { return e->project == key; });
}

std::uint64_t ScanCache::loads() const {
  std::lock_guard lock(mutex_);
  return loads_;
}

std::size_t ScanCache::size() const {
  std::lock_guard lock(mutex_);
  return entries_.size();
}

std::uint64_t ScanCache::bytes() const {
  std::lock_guard lock(mutex_);
  std::uint64_t total = 0;
  for (const auto& e : entries_) total += e->bytes;
  return total;
}

Expected<ScanPtr> state_scan(const OpenState& s, const StateRef& ref, ScanCache* cache) {
  return cache != nullptr ? cache->get(s, ref) : load_fresh(s, ref);
}

Expected<CloudPtr> state_cloud(const OpenState& s, const StateRef& ref, ScanCache* cache) {
  return cache != nullptr ? cache->get_cloud(s, ref) : load_cloud_fresh(s, ref);
}

}  // namespace boodle::app
