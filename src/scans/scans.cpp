#include "boodle/scans/scans.hpp"

#include "boodle/core/hash.hpp"
#include "boodle/core/version.hpp"
#include "boodle/io/mesh_io.hpp"

namespace boodle::scans {
namespace fs = std::filesystem;

nlohmann::json stats_to_json(const preprocess::ScanStats& s) {
  nlohmann::json timings = nlohmann::json::array();
  for (const auto& t : s.timings) timings.push_back({{"stage", t.stage}, {"seconds", t.seconds}});
  return {{"input_voxels", s.input_voxels},
          {"segmented_voxels", s.segmented_voxels},
          {"components_found", s.components_found},
          {"components_removed", s.components_removed},
          {"component_voxels_removed", s.component_voxels_removed},
          {"processed_grid_voxels", s.processed_grid_voxels},
          {"cloud_outliers_removed", s.cloud_outliers_removed},
          {"kept_voxels", s.kept_voxels},
          {"mesh_triangles", s.mesh_triangles},
          {"thresholds", s.thresholds},
          {"tissue_volume_um3", s.tissue_volume_um3},
          {"timings", timings}};
}

preprocess::ScanStats stats_from_json(const nlohmann::json& j) {
  preprocess::ScanStats s;
  auto get = [&](const char* key, auto* out) {
    if (j.contains(key)) *out = j.at(key).get<std::decay_t<decltype(*out)>>();
  };
  get("input_voxels", &s.input_voxels);
  get("segmented_voxels", &s.segmented_voxels);
  get("components_found", &s.components_found);
  get("components_removed", &s.components_removed);
  get("component_voxels_removed", &s.component_voxels_removed);
  get("processed_grid_voxels", &s.processed_grid_voxels);
  get("cloud_outliers_removed", &s.cloud_outliers_removed);
  get("kept_voxels", &s.kept_voxels);
  get("mesh_triangles", &s.mesh_triangles);
  get("thresholds", &s.thresholds);
  get("tissue_volume_um3", &s.tissue_volume_um3);
  if (j.contains("timings")) {
    for (const auto& t : j["timings"]) {
      s.timings.push_back({t.value("stage", ""), t.value("seconds", 0.0)});
    }
  }
  return s;
}

std::string cache_key(const std::string& content_hash, const preprocess::PipelineParams& params) {
  const std::string text = content_hash + "\n" + preprocess::to_json(params).dump() + "\n" +
                           std::to_string(preprocess::kPipelineVersion);
  return hash_bytes(text.data(), text.size()).hex();
}

namespace {

Expected<std::string> content_hash_of(const volume::SourceInfo& source,
                                      const volume::ReadOptions& read) {
  Hasher h;
  h.update(std::string(volume::to_string(source.format)) + "\n" + source.series_uid + "\n");
  if (read.spacing_um) {
    for (int a = 0; a < 3; ++a) h.update_pod((*read.spacing_um)[a]);
  }
  for (const auto& f : source.files) {
    if (auto r = hash_file_into(h, f); !r) return r.error();
  }
  return h.digest().hex();
}

struct WrittenBlob {
  std::string role;
  fs::path temp;
  std::string ext;
  std::string media;
};

constexpr std::string_view kImport = "import";

Expected<void> validate_request(const ImportRequest& req) {
  if (auto r = preprocess::validate(req.params); !r) {
    Error e = r.error();
    e.where = "--" + e.where;
    return e;
  }
  if (req.index < 0) {
    return make_error(ErrorCode::kInvalidArgument, "--index",
                      "index " + std::to_string(req.index) + " is negative", "0, 1, 2, ...");
  }
  if (req.series.empty()) {
    return make_error(ErrorCode::kInvalidArgument, "--series", "the series name is empty",
                      "a name such as 'chick'");
  }
  return ok();
}

// The state part of the catalogue record; the caller sets its scan (new or existing).
store::ImportRecord state_record(const ImportRequest& req) {
  return {req.series, req.index, req.time_h, req.label, req.replace, {}};
}

// Cache hits and index conflicts need no processing. Returns whether `out` is complete (served
// from the cache); an occupied index that would change without --replace is a conflict.
Expected<bool> serve_from_cache(store::Project& project, const ImportRequest& req,
                                ImportOutcome& out) {
  auto state = project.find_state(req.series, req.index);
  if (!state) return state.error();
  auto cached = project.find_scan_by_cache_key(out.cache_key);
  if (!cached) return cached.error();
  if (*state && !req.replace && (!*cached || (*state)->scan_id != (*cached)->id)) {
    auto other = project.scan((*state)->scan_id);
    const std::string key = other ? other->cache_key.substr(0, 8) : std::string("?");
    return make_error(ErrorCode::kConflict, req.project.string(),
                      "series '" + req.series + "' already has a state at index " +
                          std::to_string(req.index) + " (scan " + key + ")",
                      "another --index, or --replace to re-point it");
  }
  if (!*cached) return false;
  store::ImportRecord record = state_record(req);
  record.scan = store::ExistingScan{(*cached)->id};
  auto committed = project.commit_import(record);
  if (!committed) return committed.error();
  out.cached = true;
  out.already_present = committed->already_present;
  out.scan_id = committed->scan_id;
  out.state_id = committed->state_id;
  out.stats = stats_from_json(
      nlohmann::json::parse((*cached)->stats_json.empty() ? "{}" : (*cached)->stats_json));
  return true;
}

// Stages read and preprocess, with a cancellation check before each. The read timing counts
// from the start of the import (`watch`), as the source inspection and hashing read it too.
Expected<preprocess::ProcessedScan> read_and_process(const ImportRequest& req,
                                                     const volume::SourceInfo& source,
                                                     const Stopwatch& watch, Progress* pr) {
  if (auto r = check_stop(pr, kImport, "read"); !r) return r.error();
  pr->begin("read");
  auto input = volume::read_volume(req.source, req.read, pr);
  if (!input) return input.error();
  const double read_s = watch.seconds();
  const auto& g = input->geometry;
  pr->end(std::to_string(g.size[0]) + "x" + std::to_string(g.size[1]) + "x" +
          std::to_string(g.size[2]) + " " + volume::to_string(input->source_pixel_type) + " " +
          volume::to_string(source.format));
  if (auto r = check_stop(pr, kImport, "preprocess"); !r) return r.error();
  auto processed = preprocess::run_pipeline(*input, req.params, pr);
  if (!processed) return processed.error();
  processed->stats.timings.insert(processed->stats.timings.begin(), {"read", read_s});
  return processed;
}

// The catalogue's stats of a scan: the pipeline's, plus the grid and the source's format.
std::string scan_stats_json(const preprocess::ProcessedScan& processed,
                            const volume::SourceInfo& source) {
  nlohmann::json stats = stats_to_json(processed.stats);
  const auto& g = processed.grey.geometry;
  stats["grid"] = {{"size", g.size},
                   {"spacing_um", {g.spacing_um[0], g.spacing_um[1], g.spacing_um[2]}},
                   {"origin_um", {g.origin_um[0], g.origin_um[1], g.origin_um[2]}}};
  stats["source_format"] = volume::to_string(source.format);
  stats["source_pixel_type"] = volume::to_string(processed.grey.source_pixel_type);
  return stats.dump();
}

// Writes the processed grids, mesh and cloud as blobs (temp file, then put_blob). On failure the
// temp files are removed; blobs already put are unreferenced until a commit names them.
Expected<std::vector<store::ScanBlob>> store_blobs(store::Project& project,
                                                   const preprocess::ProcessedScan& processed) {
  std::vector<WrittenBlob> written;
  auto cleanup = [&] {
    for (const auto& w : written) {
      std::error_code ec;
      fs::remove(w.temp, ec);
    }
  };
  auto temp = [&](const char* role, const char* ext, const char* media) {
    written.push_back({role, project.temp_blob_path(ext), ext, media});
    return written.back().temp;
  };
  // The grey grid raw: float noise gzips poorly (55 -> 40 MB at 1 M voxels) and inflating it was
  // most of a state's first load; the labels gzip to almost nothing and inflate fast.
  Expected<void> w = volume::write_volume(processed.grey, temp("grey", ".nrrd", "application/x-nrrd"),
                                          {volume::Format::kNrrd, volume::PixelType::kFloat32, false});
  if (w) w = volume::write_labels(processed.labels, temp("labels", ".nrrd", "application/x-nrrd"));
  if (w) w = io::write_mesh_ply(processed.mesh, temp("mesh", ".ply", "model/ply"));
  if (w) w = io::write_cloud_ply(processed.cloud, temp("cloud", ".ply", "model/ply"));
  if (!w) {
    cleanup();
    return w.error();
  }
  std::vector<store::ScanBlob> blobs;
  for (const auto& blob : written) {
    auto ref = project.put_blob(blob.temp, blob.ext, blob.media);
    if (!ref) {
      cleanup();
      return ref.error();
    }
    blobs.push_back({blob.role, *ref});
  }
  return blobs;
}

// Stage store: the blobs and one catalogue transaction for the scan and its state.
Expected<void> store_scan(store::Project& project, const ImportRequest& req,
                          const volume::SourceInfo& source,
                          const preprocess::ProcessedScan& processed, ImportOutcome& out,
                          Progress* pr) {
  pr->begin("store");
  auto blobs = store_blobs(project, processed);
  if (!blobs) return blobs.error();
  store::ScanRecord scan;
  scan.blobs = std::move(*blobs);
  scan.source_path = fs::absolute(req.source).lexically_normal().string();
  scan.content_hash = out.content_hash;
  scan.pipeline_params_json = preprocess::to_json(req.params).dump();
  scan.pipeline_version = preprocess::kPipelineVersion;
  scan.code_version = std::string(code_version());
  scan.cache_key = out.cache_key;
  scan.stats_json = scan_stats_json(processed, source);
  store::ImportRecord record = state_record(req);
  record.scan = std::move(scan);
  auto committed = project.commit_import(record);
  if (!committed) return committed.error();
  pr->end("scan " + out.cache_key.substr(0, 8));
  out.scan_id = committed->scan_id;
  out.state_id = committed->state_id;
  out.stats = processed.stats;
  return ok();
}

}  // namespace

Expected<ImportOutcome> import_scan(const ImportRequest& req, Progress* progress) {
  NullProgress null_progress;
  Progress* pr = progress != nullptr ? progress : &null_progress;
  Stopwatch watch;
  if (auto r = validate_request(req); !r) return r.error();
  if (auto r = check_stop(pr, kImport, "inspecting the source"); !r) return r.error();
  auto source = volume::inspect_source(req.source, req.read);
  if (!source) return source.error();
  auto hash = content_hash_of(*source, req.read);
  if (!hash) return hash.error();
  ImportOutcome out;
  out.content_hash = *hash;
  out.cache_key = cache_key(*hash, req.params);

  // Look in the existing project first: cache hits and index conflicts need no processing.
  std::optional<store::Project> project;
  if (std::error_code ec; fs::exists(req.project / store::kCatalogueFileName, ec)) {
    auto p = store::Project::open(req.project, store::OpenMode::kOpenExisting);
    if (!p) return p.error();
    project.emplace(std::move(*p));
    auto served = serve_from_cache(*project, req, out);
    if (!served) return served.error();
    if (*served) {
      out.seconds = watch.seconds();
      pr->note("cache hit: scan " + out.cache_key.substr(0, 8) + " was processed before with " +
               "these parameters; no processing done");
      return out;
    }
  }
  auto processed = read_and_process(req, *source, watch, pr);
  if (!processed) return processed.error();
  // The last chance to stop: after this the project changes (and may be created).
  if (auto r = check_stop(pr, kImport, "store"); !r) return r.error();
  if (!project) {
    auto p = store::Project::open(req.project, store::OpenMode::kCreateIfMissing);
    if (!p) return p.error();
    project.emplace(std::move(*p));
  }
  if (auto r = store_scan(*project, req, *source, *processed, out, pr); !r) return r.error();
  out.seconds = watch.seconds();
  return out;
}

namespace {

Expected<store::ScanRecord> scan_of(const store::Project& project, const std::string& series,
                                    int index) {
  auto state = project.find_state(series, index);
  if (!state) return state.error();
  if (!*state) {
    return make_error(ErrorCode::kNotFound, project.dir().string(),
                      "no state at index " + std::to_string(index) + " in series '" + series +
                          "'",
                      "an index listed by 'boodle info'");
  }
  return project.scan((*state)->scan_id);
}

const store::BlobRef* blob(const store::ScanRecord& scan, const std::string& role) {
  for (const auto& b : scan.blobs) {
    if (b.role == role) return &b.blob;
  }
  return nullptr;
}

}  // namespace

Expected<preprocess::ProcessedScan> load_scan(const store::Project& project,
                                              const std::string& series, int index) {
  auto scan = scan_of(project, series, index);
  if (!scan) return scan.error();
  const auto* grey = blob(*scan, "grey");
  const auto* labels = blob(*scan, "labels");
  const auto* mesh = blob(*scan, "mesh");
  if (grey == nullptr || labels == nullptr) {
    return make_error(ErrorCode::kFormat, project.dir().string(),
                      "scan " + scan->cache_key.substr(0, 8) + " has no processed grids",
                      "blobs 'grey' and 'labels'");
  }
  preprocess::ProcessedScan out;
  auto g = volume::read_stored_volume(project.blob_path(*grey));
  if (!g) return g.error();
  out.grey = std::move(*g);
  auto l = volume::read_labels(project.blob_path(*labels));
  if (!l) return l.error();
  out.labels = std::move(*l);
  if (mesh != nullptr) {
    auto m = io::read_mesh_ply(project.blob_path(*mesh));
    if (!m) return m.error();
    out.mesh = std::move(*m);
  }
  out.cloud = preprocess::cloud_from_grids(out.grey, out.labels);
  out.stats = stats_from_json(nlohmann::json::parse(scan->stats_json.empty() ? "{}"
                                                                             : scan->stats_json));
  return out;
}

Expected<ScanCloud> load_scan_cloud(const store::Project& project, const std::string& series,
                                    int index) {
  auto scan = scan_of(project, series, index);
  if (!scan) return scan.error();
  const auto* labels = blob(*scan, "labels");
  const auto* cloud = blob(*scan, "cloud");
  const auto* mesh = blob(*scan, "mesh");
  std::optional<io::MeshCounts> mesh_counts(io::MeshCounts{});
  if (mesh != nullptr) {
    auto counts = io::read_mesh_ply_counts(project.blob_path(*mesh));
    mesh_counts = counts ? std::optional(*counts) : std::nullopt;
  }
  std::optional<ScanCloud> out;
  if (labels != nullptr && cloud != nullptr && mesh_counts) {
    auto l = volume::read_labels(project.blob_path(*labels));
    if (!l) return l.error();
    auto stored = io::read_cloud_ply(project.blob_path(*cloud));
    auto rebuilt = stored ? preprocess::cloud_from_labels(*l, *stored) : std::nullopt;
    if (rebuilt)
      out = ScanCloud{l->geometry, std::move(*rebuilt), mesh_counts->vertices,
                      mesh_counts->triangles};
  }
  if (out) return std::move(*out);
  // A scan whose blobs are not the ones Boodle writes now: the whole scan, as load_scan reads it.
  auto full = load_scan(project, series, index);
  if (!full) return full.error();
  return ScanCloud{full->labels.geometry, std::move(full->cloud), full->mesh.vertices_um.size(),
                   full->mesh.triangles.size()};
}

Expected<std::vector<fs::path>> export_scan(const store::Project& project,
                                            const std::string& series, int index,
                                            const fs::path& out_dir, ExportFormat format) {
  auto scan = load_scan(project, series, index);
  if (!scan) return scan.error();
  std::error_code ec;
  fs::create_directories(out_dir, ec);
  if (ec) return make_error(ErrorCode::kIo, out_dir.string(), "cannot create: " + ec.message());
  std::vector<fs::path> files;
  auto add = [&](Expected<void> r, const fs::path& p) -> Expected<void> {
    if (!r) return r;
    files.push_back(p);
    return ok();
  };
  const bool ply = format != ExportFormat::kVtp;
  const bool vtp = format != ExportFormat::kPly;
  if (ply) {
    if (auto r = add(io::write_cloud_ply(scan->cloud, out_dir / "cloud.ply"), out_dir / "cloud.ply"); !r)
      return r.error();
    if (auto r = add(io::write_mesh_ply(scan->mesh, out_dir / "mesh.ply"), out_dir / "mesh.ply"); !r)
      return r.error();
  }
  if (vtp) {
    if (auto r = add(io::write_cloud_vtp(scan->cloud, out_dir / "cloud.vtp"), out_dir / "cloud.vtp"); !r)
      return r.error();
    if (auto r = add(io::write_mesh_vtp(scan->mesh, out_dir / "mesh.vtp"), out_dir / "mesh.vtp"); !r)
      return r.error();
  }
  if (auto r = add(volume::write_volume(scan->grey, out_dir / "grey.nrrd"), out_dir / "grey.nrrd"); !r)
    return r.error();
  if (auto r = add(volume::write_labels(scan->labels, out_dir / "labels.nrrd"), out_dir / "labels.nrrd"); !r)
    return r.error();
  return files;
}

}  // namespace boodle::scans
