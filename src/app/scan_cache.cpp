#include "boodle/app/scan_cache.hpp"

#include <algorithm>
#include <future>
#include <system_error>
#include <utility>

#include "boodle/scans/scans.hpp"

namespace boodle::app {

namespace fs = std::filesystem;
using ScanPtr = std::shared_ptr<const preprocess::ProcessedScan>;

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

template <class T>
std::uint64_t bytes_of(const std::vector<T>& v) {
  return static_cast<std::uint64_t>(v.size()) * sizeof(T);
}

}  // namespace

struct ScanCache::Entry {
  std::string project, series;
  int index = 0;
  std::string fingerprint;
  std::shared_future<Expected<ScanPtr>> scan;
  bool ready = false;  ///< loaded (a loading entry is never evicted)
  std::uint64_t bytes = 0, used = 0;
  [[nodiscard]] bool is(const std::string& p, const StateRef& ref) const {
    return index == ref.index && series == ref.series && project == p;
  }
};

std::uint64_t scan_bytes(const preprocess::ProcessedScan& scan) {
  const auto& c = scan.cloud;
  return bytes_of(scan.grey.values) + bytes_of(scan.labels.labels) + bytes_of(c.x_um) +
         bytes_of(c.y_um) + bytes_of(c.z_um) + bytes_of(c.grey) + bytes_of(c.label) +
         bytes_of(scan.mesh.vertices_um) + bytes_of(scan.mesh.triangles);
}

ScanCache::ScanCache(ScanCacheLimits limits) : limits_(limits) {
  limits_.max_scans = std::max<std::size_t>(1, limits_.max_scans);
}

ScanCache::~ScanCache() = default;

Expected<ScanPtr> ScanCache::get(const OpenState& s, const StateRef& ref) {
  auto print = fingerprint(s);
  if (!print) return print.error();
  const std::string project = project_key(s.project.dir());
  std::promise<Expected<ScanPtr>> promise;
  std::shared_ptr<Entry> mine;
  std::shared_future<Expected<ScanPtr>> hit;
  {
    std::lock_guard lock(mutex_);
    auto it = std::find_if(entries_.begin(), entries_.end(),
                           [&](const auto& e) { return e->is(project, ref); });
    if (it != entries_.end() && (*it)->fingerprint == *print) {
      (*it)->used = ++tick_;
      hit = (*it)->scan;
    } else {
      if (it != entries_.end()) entries_.erase(it);  // stale: the state or its blobs changed
      mine = std::make_shared<Entry>(
          Entry{project, ref.series, ref.index, *print, promise.get_future().share(), false, 0, 0});
      mine->used = ++tick_;
      entries_.push_back(mine);
      ++loads_;
    }
  }
  if (hit.valid()) return hit.get();  // waits for a load in progress without holding the cache
  // Load outside the lock: other states stay served meanwhile, the same state waits on the future.
  Expected<ScanPtr> loaded = load_fresh(s, ref);
  promise.set_value(loaded);
  std::lock_guard lock(mutex_);
  auto it = std::find(entries_.begin(), entries_.end(), mine);
  if (it != entries_.end()) {
    if (!loaded) {
      entries_.erase(it);  // errors are not cached: the next request tries again
    } else {
      mine->ready = true;
      mine->bytes = scan_bytes(**loaded);
      evict_locked();
    }
  }
  return loaded;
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

}  // namespace boodle::app
