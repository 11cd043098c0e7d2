#include <gtest/gtest.h>
#include <itkImage.h>
#include <itkMedianImageFilter.h>

#include <vector>

#include "boodle/core/parallel.hpp"
#include "boodle/core/rng.hpp"
#include "preprocess/kernels/median.hpp"

namespace boodle::preprocess {
namespace {

// The fast kernel must give exactly ITK's MedianImageFilter (radius 1), edges included.
TEST(MedianKernel, MatchesItkExactly) {
  using Image = itk::Image<float, 3>;
  for (const auto& size : {std::array<std::int64_t, 3>{37, 23, 19},
                           std::array<std::int64_t, 3>{16, 3, 2},
                           std::array<std::int64_t, 3>{1, 5, 4}}) {
    auto image = Image::New();
    Image::RegionType region;
    Image::SizeType s;
    for (int a = 0; a < 3; ++a) s[a] = static_cast<itk::SizeValueType>(size[a]);
    region.SetSize(s);
    image->SetRegions(region);
    image->Allocate();
    CounterRng rng(3);
    const auto n = static_cast<std::size_t>(size[0] * size[1] * size[2]);
    for (std::size_t i = 0; i < n; ++i) {
      // Few distinct values, so ties are common.
      image->GetBufferPointer()[i] = static_cast<float>(rng.below(9)) * 100.0f;
    }
    auto f = itk::MedianImageFilter<Image, Image>::New();
    f->SetInput(image);
    Image::SizeType r;
    r.Fill(1);
    f->SetRadius(r);
    f->Update();
    for (int threads : {1, 2}) {
      std::vector<float> out(n);
      kernels::median_3x3x3(image->GetBufferPointer(), out.data(), size, ParallelFor(threads));
      for (std::size_t i = 0; i < n; ++i) {
        ASSERT_EQ(out[i], f->GetOutput()->GetBufferPointer()[i])
            << "voxel " << i << " of " << size[0] << "x" << size[1] << "x" << size[2];
      }
    }
  }
}

}  // namespace
}  // namespace boodle::preprocess
