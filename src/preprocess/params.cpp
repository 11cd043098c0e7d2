#include <array>
#include <sstream>

#include "boodle/preprocess/pipeline.hpp"

namespace boodle::preprocess {
namespace {

/// The JSON and CLI names of an option's values, one table per option.
template <class E>
struct Choice {
  E value;
  const char* name;
};
constexpr std::array<Choice<NoiseFilter>, 3> kFilterNames{
    {{NoiseFilter::kNone, "none"},
     {NoiseFilter::kMedian, "median"},
     {NoiseFilter::kCurvatureFlow, "curvature-flow"}}};
constexpr std::array<Choice<SegmentMethod>, 2> kSegmentNames{
    {{SegmentMethod::kOtsu, "otsu"}, {SegmentMethod::kThresholds, "thresholds"}}};
constexpr std::array<Choice<CloudOutlierMethod>, 3> kOutlierNames{
    {{CloudOutlierMethod::kNone, "none"},
     {CloudOutlierMethod::kRadius, "radius"},
     {CloudOutlierMethod::kStatistical, "statistical"}}};

template <class E, std::size_t N>
const char* name_in(const std::array<Choice<E>, N>& table, E value) {
  for (const auto& c : table)
    if (c.value == value) return c.name;
  return "?";
}
const char* name(NoiseFilter f) { return name_in(kFilterNames, f); }
const char* name(SegmentMethod m) { return name_in(kSegmentNames, m); }
const char* name(CloudOutlierMethod m) { return name_in(kOutlierNames, m); }

Error bad(const std::string& field, const std::string& what, const std::string& expected) {
  return make_error(ErrorCode::kInvalidArgument, field, what, expected);
}

// Reads an object's keys strictly: unknown keys are errors named by JSON pointer.
class Reader {
 public:
  Reader(const nlohmann::json& j, std::string pointer) : j_(j), pointer_(std::move(pointer)) {}
  Expected<void> check_keys(std::initializer_list<const char*> keys) const {
    if (!j_.is_object()) return bad(pointer_.empty() ? "/" : pointer_, "not an object", "{...}");
    for (const auto& [key, value] : j_.items()) {
      bool known = false;
      for (const char* k : keys) known = known || key == k;
      if (!known) {
        std::string list;
        for (const char* k : keys) list += (list.empty() ? "" : ", ") + std::string(k);
        return bad(pointer_ + "/" + key, "unknown key", "one of " + list);
      }
    }
    return ok();
  }
  template <class T>
  Expected<void> get(const char* key, T* out) const {
    if (!j_.contains(key)) return ok();
    try {
      *out = j_.at(key).get<T>();
    } catch (const std::exception&) {
      return bad(pointer_ + "/" + key, "has the wrong type", "a value like " + nlohmann::json(*out).dump());
    }
    return ok();
  }
  /// The named value of `key`, looked up in `table`; an unknown name is "unknown `noun` 'x'",
  /// with `expected` listing the names.
  template <class E, std::size_t N>
  Expected<void> choice(const char* key, const std::array<Choice<E>, N>& table, E* out,
                        const char* noun, const char* expected) const {
    std::string text = name_in(table, *out);
    if (auto r = get(key, &text); !r) return r;
    for (const auto& c : table) {
      if (text == c.name) {
        *out = c.value;
        return ok();
      }
    }
    return bad(at(key), std::string("unknown ") + noun + " '" + text + "'", expected);
  }
  const nlohmann::json& json() const { return j_; }
  std::string at(const char* key) const { return pointer_ + "/" + key; }

 private:
  const nlohmann::json& j_;
  std::string pointer_;
};

#define BOODLE_TRY(expr)          \
  do {                            \
    if (auto r_ = (expr); !r_) {  \
      return r_.error();          \
    }                             \
  } while (false)

}  // namespace

Expected<void> validate(const PipelineParams& p) {
  if (!(p.downsample >= 1.2 && p.downsample <= 2.2)) {
    std::ostringstream s;
    s << "down-sampling rate " << p.downsample << " is out of range";
    return bad("downsample", s.str(), "a rate between 1.2 and 2.2, as in the paper");
  }
  if (p.filter.radius_voxels < 1 || p.filter.radius_voxels > 5)
    return bad("filter.radius", "median radius out of range", "1..5 voxels");
  if (p.filter.iterations < 1 || p.filter.iterations > 50)
    return bad("filter.iterations", "out of range", "1..50");
  if (!(p.filter.time_step > 0.0 && p.filter.time_step <= 0.125))
    return bad("filter.time_step", "out of range", "(0, 0.125] for stability");
  if (p.segment.method == SegmentMethod::kOtsu &&
      (p.segment.tissue_classes < 1 || p.segment.tissue_classes > 4))
    return bad("segment.tissue_classes", "out of range", "1..4 tissue classes");
  if (p.segment.method == SegmentMethod::kThresholds) {
    if (p.segment.thresholds.empty() || p.segment.thresholds.size() > 4)
      return bad("segment.thresholds", "needs 1..4 grey thresholds", "e.g. 900,1900");
    for (std::size_t i = 1; i < p.segment.thresholds.size(); ++i) {
      if (!(p.segment.thresholds[i] > p.segment.thresholds[i - 1]))
        return bad("segment.thresholds", "thresholds are not ascending", "ascending values");
    }
  }
  if (p.segment.histogram_bins < 16 || p.segment.histogram_bins > 4096)
    return bad("segment.histogram_bins", "out of range", "16..4096");
  if (p.components.min_voxels < 0) return bad("components.min_voxels", "negative", ">= 0");
  if (!(p.components.min_fraction_of_largest >= 0.0 && p.components.min_fraction_of_largest < 1.0))
    return bad("components.min_fraction", "out of range", "[0, 1)");
  if (!(p.cloud_outliers.radius_voxels >= 1.0 && p.cloud_outliers.radius_voxels <= 5.0))
    return bad("outliers.radius", "out of range", "1..5 voxels");
  if (p.cloud_outliers.min_neighbors < 0 || p.cloud_outliers.min_neighbors > 100)
    return bad("outliers.min_neighbors", "out of range", "0..100");
  if (p.cloud_outliers.k < 1 || p.cloud_outliers.k > 64)
    return bad("outliers.k", "out of range", "1..64");
  if (!(p.cloud_outliers.std_factor > 0.0)) return bad("outliers.std_factor", "not positive", "> 0");
  if (!(p.mesh.smoothing_sigma_voxels >= 0.0 && p.mesh.smoothing_sigma_voxels <= 4.0))
    return bad("mesh.smoothing_sigma", "out of range", "0..4 voxels");
  if (p.mesh.max_triangles < 100) return bad("mesh.max_triangles", "too small", ">= 100");
  return ok();
}

nlohmann::json to_json(const PipelineParams& p) {
  nlohmann::json j;
  j["filter"] = {{"kind", name(p.filter.kind)},
                 {"radius_voxels", p.filter.radius_voxels},
                 {"iterations", p.filter.iterations},
                 {"time_step", p.filter.time_step}};
  j["segment"] = {{"method", name(p.segment.method)},
                  {"tissue_classes", p.segment.tissue_classes},
                  {"thresholds", p.segment.thresholds},
                  {"histogram_bins", p.segment.histogram_bins}};
  j["components"] = {{"enabled", p.components.enabled},
                     {"min_voxels", p.components.min_voxels},
                     {"min_fraction_of_largest", p.components.min_fraction_of_largest}};
  j["downsample"] = p.downsample;
  j["outliers"] = {{"method", name(p.cloud_outliers.method)},
                   {"radius_voxels", p.cloud_outliers.radius_voxels},
                   {"min_neighbors", p.cloud_outliers.min_neighbors},
                   {"k", p.cloud_outliers.k},
                   {"std_factor", p.cloud_outliers.std_factor}};
  j["mesh"] = {{"enabled", p.mesh.enabled},
               {"smoothing_sigma_voxels", p.mesh.smoothing_sigma_voxels},
               {"max_triangles", p.mesh.max_triangles}};
  return j;
}

Expected<PipelineParams> params_from_json(const nlohmann::json& j) {
  PipelineParams p;
  Reader top(j, "");
  BOODLE_TRY(top.check_keys({"filter", "segment", "components", "downsample", "outliers", "mesh"}));
  BOODLE_TRY(top.get("downsample", &p.downsample));
  if (j.contains("filter")) {
    Reader r(j["filter"], "/filter");
    BOODLE_TRY(r.check_keys({"kind", "radius_voxels", "iterations", "time_step"}));
    BOODLE_TRY(
        r.choice("kind", kFilterNames, &p.filter.kind, "filter", "median, curvature-flow or none"));
    BOODLE_TRY(r.get("radius_voxels", &p.filter.radius_voxels));
    BOODLE_TRY(r.get("iterations", &p.filter.iterations));
    BOODLE_TRY(r.get("time_step", &p.filter.time_step));
  }
  if (j.contains("segment")) {
    Reader r(j["segment"], "/segment");
    BOODLE_TRY(r.check_keys({"method", "tissue_classes", "thresholds", "histogram_bins"}));
    BOODLE_TRY(
        r.choice("method", kSegmentNames, &p.segment.method, "method", "otsu or thresholds"));
    BOODLE_TRY(r.get("tissue_classes", &p.segment.tissue_classes));
    BOODLE_TRY(r.get("thresholds", &p.segment.thresholds));
    BOODLE_TRY(r.get("histogram_bins", &p.segment.histogram_bins));
  }
  if (j.contains("components")) {
    Reader r(j["components"], "/components");
    BOODLE_TRY(r.check_keys({"enabled", "min_voxels", "min_fraction_of_largest"}));
    BOODLE_TRY(r.get("enabled", &p.components.enabled));
    BOODLE_TRY(r.get("min_voxels", &p.components.min_voxels));
    BOODLE_TRY(r.get("min_fraction_of_largest", &p.components.min_fraction_of_largest));
  }
  if (j.contains("outliers")) {
    Reader r(j["outliers"], "/outliers");
    BOODLE_TRY(r.check_keys({"method", "radius_voxels", "min_neighbors", "k", "std_factor"}));
    BOODLE_TRY(r.choice("method", kOutlierNames, &p.cloud_outliers.method, "method",
                        "radius, statistical or none"));
    BOODLE_TRY(r.get("radius_voxels", &p.cloud_outliers.radius_voxels));
    BOODLE_TRY(r.get("min_neighbors", &p.cloud_outliers.min_neighbors));
    BOODLE_TRY(r.get("k", &p.cloud_outliers.k));
    BOODLE_TRY(r.get("std_factor", &p.cloud_outliers.std_factor));
  }
  if (j.contains("mesh")) {
    Reader r(j["mesh"], "/mesh");
    BOODLE_TRY(r.check_keys({"enabled", "smoothing_sigma_voxels", "max_triangles"}));
    BOODLE_TRY(r.get("enabled", &p.mesh.enabled));
    BOODLE_TRY(r.get("smoothing_sigma_voxels", &p.mesh.smoothing_sigma_voxels));
    BOODLE_TRY(r.get("max_triangles", &p.mesh.max_triangles));
  }
  BOODLE_TRY(validate(p));
  return p;
}

std::string explain() {
  const PipelineParams d;
  std::ostringstream s;
  s << "Import pipeline (version " << kPipelineVersion << "); each stage, its flags and defaults:\n"
    << "  1. filter      noise filter on the grey values (ITK)\n"
    << "                 --filter median|curvature-flow|none   [" << name(d.filter.kind) << "]\n"
    << "                 --filter-radius N  median radius, voxels   [" << d.filter.radius_voxels << "]\n"
    << "                 --filter-iterations N  curvature-flow iterations   [" << d.filter.iterations << "]\n"
    << "  2. segment     tissue classes above the background (ITK Otsu multiple thresholds)\n"
    << "                 --classes N  tissue classes, 1..4   [" << d.segment.tissue_classes << "]\n"
    << "                 --thresholds A,B,...  fixed ascending grey thresholds instead of Otsu\n"
    << "  3. components  drops small connected tissue pieces: speckles, detached debris (ITK)\n"
    << "                 --min-component N  voxels   [" << d.components.min_voxels << "]\n"
    << "                 --min-component-fraction F  of the largest piece   ["
    << d.components.min_fraction_of_largest << "]\n"
    << "  4. downsample  resamples the grid by the paper's rate; spacing x rate per axis (ITK)\n"
    << "                 --downsample R  1.2..2.2   [" << d.downsample << "]\n"
    << "  5. outliers    outlier removal on the tissue voxel cloud (VTK FiltersPoints)\n"
    << "                 --outliers radius|statistical|none   [" << name(d.cloud_outliers.method) << "]\n"
    << "                 radius: fewer than " << d.cloud_outliers.min_neighbors
    << " tissue neighbours within " << d.cloud_outliers.radius_voxels << " voxels → removed\n"
    << "                 statistical: mean distance to " << d.cloud_outliers.k
    << " neighbours above mean + " << d.cloud_outliers.std_factor << " sigma → removed\n"
    << "  6. mesh        display surface: flying edges on the mask smoothed by sigma "
    << d.mesh.smoothing_sigma_voxels << " voxel, decimated (VTK)\n"
    << "                 --max-triangles N   [" << d.mesh.max_triangles << "]   --no-mesh\n"
    << "The result is cached in the project: key = (input content hash, these parameters, "
       "pipeline version).\n";
  return s.str();
}

}  // namespace boodle::preprocess
