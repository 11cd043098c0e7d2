#pragma once
/// The import pipeline: a fixed list of named, parameterised stages that turns a raw scan into a
/// ProcessedScan. `boodle import --explain` prints the stages, their parameters and defaults.
///
///   1. filter      noise filter on the grey values (median or curvature flow, ITK)
///   2. segment     tissue classes by Otsu's multi-threshold method or given thresholds (ITK)
///   3. components  removes connected tissue components that are small (speckles, detached
///                  debris), on the full-resolution grid (ITK)
///   4. downsample  resamples the grid by the paper's rate r in [1.2, 2.2] per axis (ITK)
///   5. outliers    statistical or radius outlier removal on the voxel cloud (VTK FiltersPoints)
///   6. mesh        surface of the tissue (flying edges on the lightly smoothed mask, quadric
///                  decimation for display) (VTK)

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "boodle/core/error.hpp"
#include "boodle/core/progress.hpp"
#include "boodle/preprocess/processed_scan.hpp"
#include "boodle/volume/volume.hpp"

namespace boodle::preprocess {

/// Bumped whenever a stage changes its output for the same parameters: part of the cache key.
constexpr int kPipelineVersion = 2;

enum class NoiseFilter { kNone, kMedian, kCurvatureFlow };
enum class SegmentMethod { kOtsu, kThresholds };
enum class CloudOutlierMethod { kNone, kRadius, kStatistical };

struct PipelineParams {
  struct Filter {
    NoiseFilter kind = NoiseFilter::kMedian;
    int radius_voxels = 1;        ///< median neighbourhood radius
    int iterations = 3;           ///< curvature-flow iterations
    double time_step = 0.0625;    ///< curvature-flow time step for unit spacing
  } filter;
  struct Segment {
    SegmentMethod method = SegmentMethod::kOtsu;
    int tissue_classes = 1;            ///< classes above background (Otsu finds this many thresholds)
    std::vector<double> thresholds;    ///< ascending grey thresholds, for kThresholds
    int histogram_bins = 256;
  } segment;
  struct Components {
    bool enabled = true;
    std::int64_t min_voxels = 64;           ///< smaller components are removed
    double min_fraction_of_largest = 0.05;  ///< components below this share of the largest go
  } components;
  /// The paper's down-sampling rate: the grid spacing grows by this factor on each axis.
  double downsample = 1.5;
  struct CloudOutliers {
    CloudOutlierMethod method = CloudOutlierMethod::kRadius;
    double radius_voxels = 1.8;  ///< radius: neighbourhood radius in (downsampled) voxels
    int min_neighbors = 4;       ///< radius: fewer tissue neighbours than this → outlier
    int k = 8;                   ///< statistical: neighbours for the mean distance
    double std_factor = 3.0;     ///< statistical: mean + factor·σ is the cut-off
  } cloud_outliers;
  struct Mesh {
    bool enabled = true;
    double smoothing_sigma_voxels = 1.0;  ///< Gaussian on the mask before the iso-surface
    std::int64_t max_triangles = 200000;  ///< decimate above this
  } mesh;
  int threads = 0;  ///< 0: all cores. Not part of the cache key (results do not depend on it).
};

/// Checks ranges; errors name the parameter ("downsample", "segment.tissue_classes").
[[nodiscard]] Expected<void> validate(const PipelineParams& params);
/// Canonical JSON of everything that changes the result (for the cache key and the store).
[[nodiscard]] nlohmann::json to_json(const PipelineParams& params);
/// Parses the JSON written by to_json (unknown keys are errors, named by JSON pointer).
[[nodiscard]] Expected<PipelineParams> params_from_json(const nlohmann::json& j);
/// Human-readable list of stages with their parameters and defaults.
[[nodiscard]] std::string explain();

/// Runs every stage. Progress shows each stage; the returned stats carry the timings.
[[nodiscard]] Expected<ProcessedScan> run_pipeline(const volume::Volume& input,
                                                   const PipelineParams& params,
                                                   Progress* progress = nullptr);

}  // namespace boodle::preprocess
