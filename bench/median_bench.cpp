// The 3x3x3 median: Boodle's kernel against itk::MedianImageFilter, side by side in one run.
//   build/release/bench/bench_median --benchmark_counters_tabular=true
#include <benchmark/benchmark.h>
#include <itkImage.h>
#include <itkMedianImageFilter.h>

#include <vector>

#include "boodle/core/parallel.hpp"
#include "boodle/core/rng.hpp"
#include "preprocess/kernels/median.hpp"

namespace {

using Image = itk::Image<float, 3>;

Image::Pointer noisy_volume(int n) {
  auto image = Image::New();
  Image::RegionType region;
  Image::SizeType size;
  size.Fill(static_cast<itk::SizeValueType>(n));
  region.SetSize(size);
  image->SetRegions(region);
  image->Allocate();
  boodle::CounterRng rng(1);
  const auto count = region.GetNumberOfPixels();
  for (std::size_t i = 0; i < count; ++i) {
    image->GetBufferPointer()[i] = static_cast<float>(1000.0 + 80.0 * rng.normal());
  }
  return image;
}

void BM_ItkMedian(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  auto image = noisy_volume(n);
  for (auto _ : state) {
    auto f = itk::MedianImageFilter<Image, Image>::New();
    f->SetInput(image);
    Image::SizeType r;
    r.Fill(1);
    f->SetRadius(r);
    f->SetNumberOfWorkUnits(static_cast<itk::ThreadIdType>(state.range(1)));
    f->Update();
    benchmark::DoNotOptimize(f->GetOutput()->GetBufferPointer());
  }
  state.counters["voxels/s"] = benchmark::Counter(static_cast<double>(n) * n * n,
                                                  benchmark::Counter::kIsIterationInvariantRate);
}

void BM_BoodleMedian(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  auto image = noisy_volume(n);
  std::vector<float> out(static_cast<std::size_t>(n) * n * n);
  const boodle::ParallelFor pool(static_cast<int>(state.range(1)));
  for (auto _ : state) {
    boodle::preprocess::kernels::median_3x3x3(image->GetBufferPointer(), out.data(), {n, n, n},
                                              pool);
    benchmark::DoNotOptimize(out.data());
  }
  state.counters["voxels/s"] = benchmark::Counter(static_cast<double>(n) * n * n,
                                                  benchmark::Counter::kIsIterationInvariantRate);
}

// Interleaved: ITK and Boodle at each size and thread count.
BENCHMARK(BM_ItkMedian)->Args({128, 1})->Args({128, 2})->Args({256, 2})->UseRealTime()->Unit(benchmark::kMillisecond);
BENCHMARK(BM_BoodleMedian)->Args({128, 1})->Args({128, 2})->Args({256, 2})->UseRealTime()->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
