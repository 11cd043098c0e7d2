// The import pipeline stages. Each stage is one function; run_pipeline reads like the list in
// pipeline.hpp.
#include "boodle/preprocess/pipeline.hpp"

#include <itkBinaryThresholdImageFilter.h>
#include <itkCommand.h>
#include <itkConnectedComponentImageFilter.h>
#include <itkCurvatureFlowImageFilter.h>
#include <itkLinearInterpolateImageFunction.h>
#include <itkMedianImageFilter.h>
#include <itkHistogram.h>
#include <itkOtsuMultipleThresholdsCalculator.h>
#include <itkRelabelComponentImageFilter.h>
#include <itkResampleImageFilter.h>
#include <itkSmoothingRecursiveGaussianImageFilter.h>
#include <vtkCellArray.h>
#include <vtkFlyingEdges3D.h>
#include <vtkFloatArray.h>
#include <vtkIdList.h>
#include <vtkImageData.h>
#include <vtkNew.h>
#include <vtkPointCloudFilter.h>
#include <vtkPointData.h>
#include <vtkPoints.h>
#include <vtkPolyData.h>
#include <vtkQuadricDecimation.h>
#include <vtkRadiusOutlierRemoval.h>
#include <vtkStaticPointLocator.h>
#include <vtkStatisticalOutlierRemoval.h>

#include <algorithm>
#include <cmath>
#include <sstream>
#include <thread>

#include "volume/itk_bridge.hpp"
#include "kernels/median.hpp"
#include "volume/itk_progress.hpp"

namespace boodle::preprocess {
namespace {

using volume::itk_bridge::FloatImage;
using LabelImage = itk::Image<unsigned char, 3>;
using ComponentImage = itk::Image<std::uint32_t, 3>;


struct Context {
  Progress* progress;
  int threads;
  const ParallelFor* pool;
  template <class Filter>
  void prepare(Filter* f) const {
    f->SetNumberOfWorkUnits(static_cast<itk::ThreadIdType>(threads));
    volume::itk_bridge::observe(f, progress);
  }
};

std::string itk_what(const std::exception& e) {
  if (const auto* ie = dynamic_cast<const itk::ExceptionObject*>(&e)) return ie->GetDescription();
  return e.what();
}

// --- 1. filter ---------------------------------------------------------------------------------
Expected<FloatImage::Pointer> filter_noise(FloatImage::Pointer image,
                                           const PipelineParams::Filter& p, const Context& ctx) {
  try {
    switch (p.kind) {
      case NoiseFilter::kNone: return image;
      case NoiseFilter::kMedian: {
        if (p.radius_voxels == 1) {
          // The common case has its own kernel: same result as ITK's, several times faster.
          auto out = FloatImage::New();
          out->CopyInformation(image);
          out->SetRegions(image->GetLargestPossibleRegion());
          out->Allocate();
          const auto sz = image->GetLargestPossibleRegion().GetSize();
          kernels::median_3x3x3(image->GetBufferPointer(), out->GetBufferPointer(),
                                {static_cast<std::int64_t>(sz[0]), static_cast<std::int64_t>(sz[1]),
                                 static_cast<std::int64_t>(sz[2])},
                                *ctx.pool);
          ctx.progress->update(1.0);
          return out;
        }
        auto f = itk::MedianImageFilter<FloatImage, FloatImage>::New();
        f->SetInput(image);
        FloatImage::SizeType r;
        r.Fill(static_cast<itk::SizeValueType>(p.radius_voxels));
        f->SetRadius(r);
        ctx.prepare(f.GetPointer());
        f->Update();
        return FloatImage::Pointer(f->GetOutput());
      }
      case NoiseFilter::kCurvatureFlow: {
        // Curvature flow (Sethian 1999) evolves grey-level contours by their curvature. Its time
        // step is stable up to 1/2^(N+1) for unit spacing; scale by the smallest spacing squared.
        auto f = itk::CurvatureFlowImageFilter<FloatImage, FloatImage>::New();
        f->SetInput(image);
        const auto s = image->GetSpacing();
        const double min_s = std::min({s[0], s[1], s[2]});
        f->SetTimeStep(p.time_step * min_s * min_s);
        f->SetNumberOfIterations(static_cast<unsigned>(p.iterations));
        ctx.prepare(f.GetPointer());
        f->Update();
        return FloatImage::Pointer(f->GetOutput());
      }
    }
  } catch (const std::exception& e) {
    return make_error(ErrorCode::kInternal, "filter", itk_what(e));
  }
  return image;
}

// --- 2. segment --------------------------------------------------------------------------------
struct Segmentation {
  LabelImage::Pointer labels;
  std::vector<double> thresholds;
};

std::uint8_t classify(float grey, const std::vector<double>& thresholds) {
  std::uint8_t c = 0;
  for (double t : thresholds) c += grey > t ? 1 : 0;
  return c;
}

// Otsu's method generalised to several thresholds (Liao, Chen & Chung 2001), on a histogram we
// build in parallel; ITK's calculator picks the thresholds. (ITK's image filter builds the
// histogram on one thread, which made it the slowest stage.)
Expected<std::vector<double>> otsu_thresholds(const float* g, std::size_t n, int classes,
                                              int bins, const ParallelFor& pool) {
  constexpr std::size_t kChunk = 1 << 18;
  const std::size_t chunks = (n + kChunk - 1) / kChunk;
  std::vector<float> lo(chunks), hi(chunks);
  pool.run(n, kChunk, [&](std::size_t b, std::size_t e) {
    const auto [mn, mx] = std::minmax_element(g + b, g + e);
    lo[b / kChunk] = *mn;
    hi[b / kChunk] = *mx;
  });
  const double min_g = *std::min_element(lo.begin(), lo.end());
  const double max_g = *std::max_element(hi.begin(), hi.end());
  if (!(max_g > min_g)) {
    return make_error(ErrorCode::kInvalidArgument, "segment",
                      "the scan has a single grey value", "tissue and background of different grey");
  }
  const double scale = bins / (max_g - min_g);
  std::vector<std::uint64_t> counts(chunks * static_cast<std::size_t>(bins), 0);
  pool.run(n, kChunk, [&](std::size_t b, std::size_t e) {
    std::uint64_t* h = counts.data() + (b / kChunk) * static_cast<std::size_t>(bins);
    for (std::size_t i = b; i < e; ++i) {
      const auto bin = static_cast<int>((g[i] - min_g) * scale);
      ++h[std::min(bin, bins - 1)];
    }
  });
  using Histogram = itk::Statistics::Histogram<double>;
  auto histogram = Histogram::New();
  histogram->SetMeasurementVectorSize(1);
  Histogram::SizeType size(1);
  size.Fill(static_cast<Histogram::SizeValueType>(bins));
  Histogram::MeasurementVectorType lower(1), upper(1);
  lower.Fill(min_g);
  upper.Fill(max_g);
  histogram->Initialize(size, lower, upper);
  for (int b = 0; b < bins; ++b) {
    std::uint64_t total = 0;
    for (std::size_t c = 0; c < chunks; ++c) total += counts[c * static_cast<std::size_t>(bins) + b];
    histogram->SetFrequency(static_cast<Histogram::InstanceIdentifier>(b),
                            static_cast<Histogram::AbsoluteFrequencyType>(total));
  }
  auto calculator = itk::OtsuMultipleThresholdsCalculator<Histogram>::New();
  calculator->SetInputHistogram(histogram);
  calculator->SetNumberOfThresholds(static_cast<itk::SizeValueType>(classes));
  try {
    calculator->Compute();
  } catch (const std::exception& e) {
    return make_error(ErrorCode::kInternal, "segment", itk_what(e));
  }
  std::vector<double> thresholds(calculator->GetOutput().begin(), calculator->GetOutput().end());
  return thresholds;
}

Expected<Segmentation> segment(const FloatImage* image, const PipelineParams::Segment& p,
                               const Context& ctx) {
  Segmentation out;
  const std::size_t n = image->GetLargestPossibleRegion().GetNumberOfPixels();
  const float* g = image->GetBufferPointer();
  if (p.method == SegmentMethod::kOtsu) {
    auto t = otsu_thresholds(g, n, p.tissue_classes, p.histogram_bins, *ctx.pool);
    if (!t) return t.error();
    out.thresholds = std::move(*t);
  } else {
    out.thresholds = p.thresholds;
  }
  ctx.progress->update(0.5);
  out.labels = LabelImage::New();
  out.labels->CopyInformation(image);
  out.labels->SetRegions(image->GetLargestPossibleRegion());
  out.labels->Allocate();
  std::uint8_t* l = out.labels->GetBufferPointer();
  ctx.pool->run(n, 1 << 16, [&](std::size_t b, std::size_t e) {
    for (std::size_t i = b; i < e; ++i) l[i] = classify(g[i], out.thresholds);
  });
  return out;
}

// --- 3. components -----------------------------------------------------------------------------
Expected<void> remove_small_components(LabelImage* labels, const PipelineParams::Components& p,
                                       const Context& ctx, ScanStats* stats) {
  const std::size_t n = labels->GetLargestPossibleRegion().GetNumberOfPixels();
  std::uint8_t* l = labels->GetBufferPointer();
  if (!p.enabled) return ok();
  auto cc = itk::ConnectedComponentImageFilter<LabelImage, ComponentImage>::New();
  cc->SetInput(labels);  // non-zero voxels are foreground: all tissue classes together
  cc->SetFullyConnected(false);
  ctx.prepare(cc.GetPointer());
  auto relabel = itk::RelabelComponentImageFilter<ComponentImage, ComponentImage>::New();
  relabel->SetInput(cc->GetOutput());  // sorts components by size: 1 is the largest
  try {
    relabel->Update();
  } catch (const std::exception& e) {
    return make_error(ErrorCode::kInternal, "components", itk_what(e));
  }
  const auto& sizes = relabel->GetSizeOfObjectsInPixels();
  stats->components_found = static_cast<std::int64_t>(sizes.size());
  if (sizes.empty()) return ok();
  const double cut = std::max(static_cast<double>(p.min_voxels),
                              p.min_fraction_of_largest * static_cast<double>(sizes.front()));
  std::uint32_t keep = 0;
  while (keep < sizes.size() && static_cast<double>(sizes[keep]) >= cut) ++keep;
  stats->components_removed = static_cast<std::int64_t>(sizes.size() - keep);
  const std::uint32_t* c = relabel->GetOutput()->GetBufferPointer();
  std::int64_t removed = 0;
  for (std::size_t i = 0; i < n; ++i) {
    if (c[i] > keep) {
      l[i] = 0;
      ++removed;
    }
  }
  stats->component_voxels_removed = removed;
  return ok();
}

// --- 4. downsample -----------------------------------------------------------------------------
template <class TImage>
typename TImage::Pointer resample(const TImage* image, const volume::Geometry& target,
                                  const Context& ctx) {
  auto f = itk::ResampleImageFilter<TImage, TImage>::New();
  f->SetInput(image);
  f->SetInterpolator(itk::LinearInterpolateImageFunction<TImage, double>::New());
  auto out = TImage::New();
  volume::itk_bridge::apply_geometry(out.GetPointer(), target);
  f->SetOutputParametersFromImage(out);
  f->SetDefaultPixelValue(0);
  ctx.prepare(f.GetPointer());
  f->Update();
  return f->GetOutput();
}

volume::Geometry downsampled_geometry(const volume::Geometry& g, double rate) {
  volume::Geometry d = g;
  for (int a = 0; a < 3; ++a) {
    d.size[a] = std::max<std::int64_t>(1, static_cast<std::int64_t>(
                                              std::floor(static_cast<double>(g.size[a]) / rate)));
    d.spacing_um[a] = g.spacing_um[a] * rate;
  }
  // Keep the grid's outer edge: the first new voxel centre sits (rate - 1) / 2 old voxels in.
  d.origin_um = g.index_to_world(Eigen::Vector3d::Constant((rate - 1.0) / 2.0));
  return d;
}

// --- 5. outliers on the voxel cloud ------------------------------------------------------------
std::int64_t remove_cloud_outliers(volume::LabelVolume* labels,
                                   const PipelineParams::CloudOutliers& p) {
  if (p.method == CloudOutlierMethod::kNone) return 0;
  const auto& g = labels->geometry;
  std::vector<std::size_t> where;
  vtkNew<vtkPoints> points;
  points->SetDataTypeToFloat();
  for (std::size_t at = 0; at < labels->labels.size(); ++at) {
    if (labels->labels[at] == 0) continue;
    const auto i = static_cast<std::int64_t>(at) % g.size[0];
    const auto j = (static_cast<std::int64_t>(at) / g.size[0]) % g.size[1];
    const auto k = static_cast<std::int64_t>(at) / (g.size[0] * g.size[1]);
    const Eigen::Vector3d w = g.index_to_world(
        {static_cast<double>(i), static_cast<double>(j), static_cast<double>(k)});
    points->InsertNextPoint(w.data());
    where.push_back(at);
  }
  if (where.empty()) return 0;
  vtkNew<vtkPolyData> cloud;
  cloud->SetPoints(points);
  vtkNew<vtkStaticPointLocator> locator;
  vtkSmartPointer<vtkPointCloudFilter> filter;
  if (p.method == CloudOutlierMethod::kRadius) {
    // Radius outlier removal (as PCL's RadiusOutlierRemoval): isolated points have few
    // neighbours. Safe on dense voxel clouds, where a statistical cut would eat the surface.
    auto f = vtkSmartPointer<vtkRadiusOutlierRemoval>::New();
    f->SetLocator(locator);
    f->SetRadius(p.radius_voxels * g.spacing_um.maxCoeff());
    f->SetNumberOfNeighbors(p.min_neighbors);
    filter = f;
  } else {
    // Statistical outlier removal (Rusu et al. 2008; PCL's StatisticalOutlierRemoval).
    auto f = vtkSmartPointer<vtkStatisticalOutlierRemoval>::New();
    f->SetLocator(locator);
    f->SetSampleSize(p.k);
    f->SetStandardDeviationFactor(p.std_factor);
    filter = f;
  }
  filter->SetInputData(cloud);
  filter->Update();
  const vtkIdType* map = filter->GetPointMap();  // -1 marks a removed point
  std::int64_t removed = 0;
  for (std::size_t n = 0; n < where.size(); ++n) {
    if (map[n] < 0) {
      labels->labels[where[n]] = 0;
      ++removed;
    }
  }
  return removed;
}

// --- 6. mesh -----------------------------------------------------------------------------------
constexpr std::int64_t kMeshPad = 3;  // closes surfaces that touch the grid border

/// The tissue mask (1 inside) in index space (spacing 1), padded by kMeshPad voxels on every
/// side; nullptr when there is no tissue. Vertices are mapped to world µm at the end, which also
/// honours oblique and flipped directions.
FloatImage::Pointer padded_mask(const volume::LabelVolume& labels,
                                const std::array<std::int64_t, 3>& dims) {
  const auto& g = labels.geometry;
  auto mask = FloatImage::New();
  FloatImage::RegionType region;
  FloatImage::SizeType size;
  for (int a = 0; a < 3; ++a) size[a] = static_cast<itk::SizeValueType>(dims[a]);
  region.SetSize(size);
  mask->SetRegions(region);
  mask->Allocate();
  mask->FillBuffer(0.0f);
  float* m = mask->GetBufferPointer();
  bool any = false;
  for (std::int64_t k = 0; k < g.size[2]; ++k) {
    for (std::int64_t j = 0; j < g.size[1]; ++j) {
      for (std::int64_t i = 0; i < g.size[0]; ++i) {
        if (labels.labels[static_cast<std::size_t>(g.linear(i, j, k))] != 0) {
          m[(i + kMeshPad) + dims[0] * ((j + kMeshPad) + dims[1] * (k + kMeshPad))] = 1.0f;
          any = true;
        }
      }
    }
  }
  return any ? mask : nullptr;
}

/// The surface at one half of the field (as a VTK image of the same dimensions), decimated to
/// at most `max_triangles`.
vtkSmartPointer<vtkPolyData> iso_surface(const FloatImage* field,
                                         const std::array<std::int64_t, 3>& dims,
                                         vtkIdType max_triangles) {
  vtkNew<vtkImageData> image;
  image->SetDimensions(static_cast<int>(dims[0]), static_cast<int>(dims[1]),
                       static_cast<int>(dims[2]));
  vtkNew<vtkFloatArray> scalars;
  const vtkIdType count = dims[0] * dims[1] * dims[2];
  scalars->SetNumberOfTuples(count);
  std::copy(field->GetBufferPointer(), field->GetBufferPointer() + count, scalars->GetPointer(0));
  image->GetPointData()->SetScalars(scalars);

  // Flying edges (Schroeder, Maynard & Geveci 2015): a fast, threaded marching cubes.
  vtkNew<vtkFlyingEdges3D> surface;
  surface->SetInputData(image);
  surface->SetValue(0, 0.5);
  surface->ComputeNormalsOff();
  surface->ComputeGradientsOff();
  surface->ComputeScalarsOff();
  surface->Update();
  vtkSmartPointer<vtkPolyData> poly = surface->GetOutput();
  const vtkIdType triangles = poly->GetNumberOfPolys();
  if (triangles <= max_triangles) return poly;
  // Quadric error decimation (Garland & Heckbert 1997) keeps the shape for display.
  vtkNew<vtkQuadricDecimation> decimate;
  decimate->SetInputData(poly);
  decimate->SetTargetReduction(1.0 -
                               static_cast<double>(max_triangles) / static_cast<double>(triangles));
  decimate->VolumePreservationOn();
  decimate->Update();
  return decimate->GetOutput();
}

/// The surface's triangles with vertices in world µm, wound outward.
TriangleMesh triangle_mesh(vtkPolyData* surface, const volume::Geometry& g) {
  TriangleMesh mesh;
  vtkPoints* pts = surface->GetPoints();
  mesh.vertices_um.resize(static_cast<std::size_t>(pts->GetNumberOfPoints()));
  for (vtkIdType v = 0; v < pts->GetNumberOfPoints(); ++v) {
    double xyz[3];
    pts->GetPoint(v, xyz);
    const Eigen::Vector3d w =
        g.index_to_world({xyz[0] - kMeshPad, xyz[1] - kMeshPad, xyz[2] - kMeshPad});
    mesh.vertices_um[static_cast<std::size_t>(v)] = {static_cast<float>(w[0]),
                                                     static_cast<float>(w[1]),
                                                     static_cast<float>(w[2])};
  }
  vtkCellArray* polys = surface->GetPolys();
  mesh.triangles.reserve(static_cast<std::size_t>(polys->GetNumberOfCells()));
  vtkNew<vtkIdList> ids;
  for (polys->InitTraversal(); polys->GetNextCell(ids);) {
    if (ids->GetNumberOfIds() != 3) continue;
    mesh.triangles.push_back({static_cast<std::uint32_t>(ids->GetId(0)),
                              static_cast<std::uint32_t>(ids->GetId(1)),
                              static_cast<std::uint32_t>(ids->GetId(2))});
  }
  // Make the winding outward (flipped directions and the iso-surface convention both vary).
  if (mesh.enclosed_volume_um3() < 0.0) {
    for (auto& t : mesh.triangles) std::swap(t[1], t[2]);
  }
  return mesh;
}

Expected<TriangleMesh> make_mesh(const volume::LabelVolume& labels, const PipelineParams::Mesh& p,
                                 const Context& ctx) {
  const auto& g = labels.geometry;
  const std::array<std::int64_t, 3> dims{g.size[0] + 2 * kMeshPad, g.size[1] + 2 * kMeshPad,
                                         g.size[2] + 2 * kMeshPad};
  FloatImage::Pointer field = padded_mask(labels, dims);
  if (!field) return TriangleMesh{};
  if (p.smoothing_sigma_voxels > 0.0) {
    auto blur = itk::SmoothingRecursiveGaussianImageFilter<FloatImage, FloatImage>::New();
    blur->SetInput(field);
    blur->SetSigma(p.smoothing_sigma_voxels);
    ctx.prepare(blur.GetPointer());
    try {
      blur->Update();
    } catch (const std::exception& e) {
      return make_error(ErrorCode::kInternal, "mesh", itk_what(e));
    }
    field = blur->GetOutput();
  }
  const auto surface = iso_surface(field.GetPointer(), dims, p.max_triangles);
  return triangle_mesh(surface, g);
}

/// One run of the pipeline: the stages in order, each a method that updates the scan and
/// returns its one-line summary for the progress report.
class PipelineRun {
 public:
  PipelineRun(const volume::Volume& input, const PipelineParams& params, const Context& ctx)
      : input_(input), params_(params), ctx_(ctx) {
    out_.stats.input_voxels = input.geometry.voxel_count();
  }

  Expected<ProcessedScan> run() {
    grey_ = volume::itk_bridge::to_itk(input_);
    if (auto r = timed("filter", &PipelineRun::filter); !r) return r.error();
    if (auto r = timed("segment", &PipelineRun::segment_tissue); !r) return r.error();
    if (out_.stats.segmented_voxels == 0) {
      return make_error(ErrorCode::kInvalidArgument, "segment",
                        "no tissue found above the grey threshold",
                        "a scan with tissue brighter than its background, or --thresholds");
    }
    if (auto r = timed("components", &PipelineRun::components); !r) return r.error();
    if (auto r = timed("downsample", &PipelineRun::downsample); !r) return r.error();
    grey_ = nullptr;
    if (auto r = timed("outliers", &PipelineRun::outliers); !r) return r.error();
    ScanStats& stats = out_.stats;
    out_.cloud = cloud_from_grids(out_.grey, out_.labels);
    stats.kept_voxels = static_cast<std::int64_t>(out_.cloud.size());
    stats.tissue_volume_um3 =
        static_cast<double>(stats.kept_voxels) * out_.labels.geometry.voxel_volume_um3();
    if (params_.mesh.enabled) {
      if (auto r = timed("mesh", &PipelineRun::mesh); !r) return r.error();
    }
    return std::move(out_);
  }

 private:
  using Stage = Expected<std::string> (PipelineRun::*)();

  /// Runs one stage between the progress report's begin and end, and records its time.
  /// Stops before the stage when the caller asked to (check_stop: kCancelled naming it).
  Expected<void> timed(const char* name, Stage stage) {
    if (auto r = check_stop(ctx_.progress, "preprocess", std::string("the ") + name + " stage");
        !r)
      return r.error();
    ctx_.progress->begin(name);
    Stopwatch watch;
    auto summary = (this->*stage)();
    out_.stats.timings.push_back({name, watch.seconds()});
    if (!summary) return summary.error();
    ctx_.progress->end(*summary);
    return ok();
  }

  Expected<std::string> filter() {
    auto f = filter_noise(grey_, params_.filter, ctx_);
    if (!f) return f.error();
    grey_ = *f;
    std::ostringstream m;
    m << (params_.filter.kind == NoiseFilter::kMedian          ? "median"
          : params_.filter.kind == NoiseFilter::kCurvatureFlow ? "curvature flow"
                                                               : "none");
    return m.str();
  }

  Expected<std::string> segment_tissue() {
    auto sg = segment(grey_.GetPointer(), params_.segment, ctx_);
    if (!sg) return sg.error();
    seg_ = std::move(*sg);
    ScanStats& stats = out_.stats;
    stats.thresholds = seg_.thresholds;
    const std::uint8_t* l = seg_.labels->GetBufferPointer();
    std::int64_t n = 0;
    for (std::int64_t i = 0; i < stats.input_voxels; ++i) n += l[i] != 0 ? 1 : 0;
    stats.segmented_voxels = n;
    std::ostringstream m;
    m << n << " tissue voxels; thresholds";
    for (double t : seg_.thresholds) m << " " << t;
    return m.str();
  }

  Expected<std::string> components() {
    ScanStats& stats = out_.stats;
    if (auto c =
            remove_small_components(seg_.labels.GetPointer(), params_.components, ctx_, &stats);
        !c)
      return c.error();
    return std::to_string(stats.components_removed) + " of " +
           std::to_string(stats.components_found) + " pieces removed (" +
           std::to_string(stats.component_voxels_removed) + " voxels)";
  }

  /// Grey values: linear interpolation of the filtered volume. Tissue: the kept mask, linearly
  /// interpolated and cut at one half, keeps the volume.
  Expected<std::string> downsample() {
    const volume::Geometry target = downsampled_geometry(input_.geometry, params_.downsample);
    auto mask = FloatImage::New();
    mask->CopyInformation(grey_);
    mask->SetRegions(grey_->GetLargestPossibleRegion());
    mask->Allocate();
    {
      const std::uint8_t* l = seg_.labels->GetBufferPointer();
      float* m = mask->GetBufferPointer();
      for (std::int64_t i = 0; i < out_.stats.input_voxels; ++i) m[i] = l[i] != 0 ? 1.0f : 0.0f;
    }
    FloatImage::Pointer small_grey;
    FloatImage::Pointer small_mask;
    try {
      small_grey = resample(grey_.GetPointer(), target, ctx_);
      small_mask = resample(mask.GetPointer(), target, ctx_);
    } catch (const std::exception& e) {
      return make_error(ErrorCode::kInternal, "downsample", itk_what(e));
    }
    seg_.labels = nullptr;
    mask = nullptr;
    out_.grey = volume::itk_bridge::from_itk(small_grey.GetPointer(), input_.source_pixel_type);
    out_.labels.geometry = out_.grey.geometry;
    const auto n = static_cast<std::size_t>(target.voxel_count());
    out_.labels.labels.assign(n, 0);
    const float* m = small_mask->GetBufferPointer();
    for (std::size_t i = 0; i < n; ++i) {
      if (m[i] >= 0.5f) {
        // The class follows the grey value; partial-volume voxels at the surface that fall
        // below the first threshold still belong to the lowest tissue class.
        out_.labels.labels[i] =
            std::max<std::uint8_t>(1, classify(out_.grey.values[i], out_.stats.thresholds));
      }
    }
    out_.stats.processed_grid_voxels = static_cast<std::int64_t>(n);
    std::ostringstream msg;
    msg << "rate " << params_.downsample << ": " << target.size[0] << "x" << target.size[1] << "x"
        << target.size[2] << " voxels";
    return msg.str();
  }

  Expected<std::string> outliers() {
    out_.stats.cloud_outliers_removed = remove_cloud_outliers(&out_.labels, params_.cloud_outliers);
    return std::to_string(out_.stats.cloud_outliers_removed) + " voxels removed";
  }

  Expected<std::string> mesh() {
    auto m = make_mesh(out_.labels, params_.mesh, ctx_);
    if (!m) return m.error();
    out_.mesh = std::move(*m);
    out_.stats.mesh_triangles = static_cast<std::int64_t>(out_.mesh.triangles.size());
    return std::to_string(out_.stats.mesh_triangles) + " triangles";
  }

  const volume::Volume& input_;
  const PipelineParams& params_;
  const Context& ctx_;
  ProcessedScan out_;
  FloatImage::Pointer grey_;  ///< the full-resolution grey image, until downsampling
  Segmentation seg_;
};

}  // namespace

Expected<ProcessedScan> run_pipeline(const volume::Volume& input, const PipelineParams& params,
                                     Progress* progress) {
  if (auto r = validate(params); !r) return r.error();
  NullProgress null_progress;
  Progress* pr = progress != nullptr ? progress : &null_progress;
  const int threads = params.threads > 0
                          ? params.threads
                          : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  const ParallelFor pool(threads);
  const Context ctx{pr, threads, &pool};
  return PipelineRun(input, params, ctx).run();
}

}  // namespace boodle::preprocess
