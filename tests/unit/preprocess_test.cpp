#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "boodle/core/rng.hpp"
#include "boodle/preprocess/pipeline.hpp"
#include "test_util.hpp"

namespace boodle::preprocess {
namespace {

using boodle::testing::make_ball;

constexpr double kPi = std::numbers::pi;

PipelineParams quiet_params(double rate) {
  PipelineParams p;
  p.downsample = rate;
  p.threads = 2;
  return p;
}

TEST(Pipeline, SphereVolumeWithinTwoPercent) {
  const double r = 22.0 * 5.0;  // 22 voxels of 5 µm
  const auto ball = make_ball(64, 5.0, r, 2000.0f, 300.0f);
  auto scan = run_pipeline(ball, quiet_params(1.2));
  ASSERT_TRUE(scan) << scan.error().message();
  const double expected = 4.0 / 3.0 * kPi * r * r * r;
  EXPECT_NEAR(scan->stats.tissue_volume_um3 / expected, 1.0, 0.02);
  EXPECT_EQ(scan->stats.kept_voxels, static_cast<std::int64_t>(scan->cloud.size()));
}

TEST(Pipeline, MeshAreaWithinFivePercent) {
  const double r = 22.0 * 5.0;
  const auto ball = make_ball(64, 5.0, r, 2000.0f, 300.0f);
  auto scan = run_pipeline(ball, quiet_params(1.2));
  ASSERT_TRUE(scan) << scan.error().message();
  ASSERT_GT(scan->mesh.triangles.size(), 100u);
  EXPECT_NEAR(scan->mesh.area_um2() / (4.0 * kPi * r * r), 1.0, 0.05);
  EXPECT_GT(scan->mesh.enclosed_volume_um3(), 0.0);  // outward winding
  // The mesh sits where the ball is, in world µm.
  double cx = 0.0;
  for (const auto& v : scan->mesh.vertices_um) cx += v[0];
  cx /= static_cast<double>(scan->mesh.vertices_um.size());
  EXPECT_NEAR(cx, 100.0 + 31.5 * 5.0, 2.0);
}

TEST(Pipeline, DecimationCapsTriangles) {
  const auto ball = make_ball(64, 5.0, 110.0, 2000.0f, 300.0f);
  auto p = quiet_params(1.2);
  p.mesh.max_triangles = 2000;
  auto scan = run_pipeline(ball, p);
  ASSERT_TRUE(scan) << scan.error().message();
  EXPECT_LE(scan->mesh.triangles.size(), 2200u);
  EXPECT_NEAR(scan->mesh.area_um2() / (4.0 * kPi * 110.0 * 110.0), 1.0, 0.06);
}

TEST(Pipeline, DownsamplingAtTwoKeepsAnEighth) {
  const auto ball = make_ball(64, 5.0, 120.0, 2000.0f, 300.0f);
  auto at2 = run_pipeline(ball, quiet_params(2.0));
  ASSERT_TRUE(at2) << at2.error().message();
  EXPECT_EQ(at2->stats.processed_grid_voxels, 32 * 32 * 32);
  EXPECT_NEAR(at2->grey.geometry.spacing_um[0], 10.0, 1e-9);
  const double ratio = static_cast<double>(at2->stats.kept_voxels) /
                       static_cast<double>(at2->stats.segmented_voxels);
  EXPECT_NEAR(ratio, 1.0 / 8.0, 0.01);
}

TEST(Pipeline, OutlierRemovalDropsSpecklesAndBlobButNoTissue) {
  auto v = make_ball(64, 5.0, 100.0, 2000.0f, 300.0f);
  const auto clean = run_pipeline(v, quiet_params(1.2));
  ASSERT_TRUE(clean) << clean.error().message();
  // Bright speckles in the medium: 3x3x3 clusters, big enough to survive the median filter.
  CounterRng rng(5);
  int speckles = 0;
  while (speckles < 12) {
    const int i = 2 + static_cast<int>(rng.below(57)), j = 2 + static_cast<int>(rng.below(57)),
              k = 2 + static_cast<int>(rng.below(57));
    const double d = std::sqrt(std::pow(i - 31.5, 2) + std::pow(j - 31.5, 2) + std::pow(k - 31.5, 2));
    if (d < 26.0) continue;
    for (int a = 0; a < 3; ++a)
      for (int b = 0; b < 3; ++b)
        for (int c = 0; c < 3; ++c) v.at(i + a, j + b, k + c) = 4000.0f;
    ++speckles;
  }
  // A detached blob of radius 3 voxels in a corner.
  for (int k = 2; k < 10; ++k)
    for (int j = 2; j < 10; ++j)
      for (int i = 2; i < 10; ++i)
        if (std::pow(i - 5.5, 2) + std::pow(j - 5.5, 2) + std::pow(k - 5.5, 2) <= 9.0)
          v.at(i, j, k) = 2000.0f;
  auto dirty = run_pipeline(v, quiet_params(1.2));
  ASSERT_TRUE(dirty) << dirty.error().message();
  EXPECT_GE(dirty->stats.components_removed, 1);
  // Everything that was added is gone, and the ball is intact: the same voxels as the clean run.
  EXPECT_EQ(dirty->stats.kept_voxels, clean->stats.kept_voxels);
  // And without the component stage the debris would have survived.
  auto p = quiet_params(1.2);
  p.components.enabled = false;
  p.cloud_outliers.method = CloudOutlierMethod::kNone;
  auto kept = run_pipeline(v, p);
  ASSERT_TRUE(kept);
  EXPECT_GT(kept->stats.kept_voxels, clean->stats.kept_voxels);
}

TEST(Pipeline, RadiusOutliersRemoveIsolatedVoxelsOnly) {
  // Without components, a lone voxel on the downsampled grid is caught by the cloud stage.
  auto v = make_ball(48, 5.0, 70.0, 2000.0f, 300.0f);
  for (int a = 0; a < 3; ++a)
    for (int b = 0; b < 3; ++b)
      for (int c = 0; c < 3; ++c) v.at(3 + a, 3 + b, 40 + c) = 4000.0f;
  auto p = quiet_params(2.0);
  p.components.enabled = false;
  auto scan = run_pipeline(v, p);
  ASSERT_TRUE(scan) << scan.error().message();
  EXPECT_GE(scan->stats.cloud_outliers_removed, 1);
  auto ball_only = run_pipeline(make_ball(48, 5.0, 70.0, 2000.0f, 300.0f), p);
  ASSERT_TRUE(ball_only);
  EXPECT_EQ(scan->stats.kept_voxels, ball_only->stats.kept_voxels);
  EXPECT_EQ(ball_only->stats.cloud_outliers_removed, 0);
}

TEST(Pipeline, TwoTissueClassesAreLabelledByDensity) {
  // An outer shell of density 1400 around a core of 2400 in a medium of 400.
  auto v = make_ball(64, 5.0, 120.0, 1400.0f, 400.0f);
  const auto core = make_ball(64, 5.0, 70.0, 2400.0f, 0.0f);
  for (std::size_t i = 0; i < v.values.size(); ++i) {
    if (core.values[i] > 0.0f) {
      const float f = core.values[i] / 2400.0f;
      v.values[i] = v.values[i] * (1.0f - f) + 2400.0f * f;
    }
  }
  auto p = quiet_params(1.2);
  p.segment.tissue_classes = 2;
  auto scan = run_pipeline(v, p);
  ASSERT_TRUE(scan) << scan.error().message();
  ASSERT_EQ(scan->stats.thresholds.size(), 2u);
  EXPECT_GT(scan->stats.thresholds[0], 400.0);
  EXPECT_LT(scan->stats.thresholds[0], 1400.0);
  EXPECT_GT(scan->stats.thresholds[1], 1400.0);
  EXPECT_LT(scan->stats.thresholds[1], 2400.0);
  double v1 = 0, v2 = 0;
  for (auto l : scan->cloud.label) (l == 1 ? v1 : v2) += scan->labels.geometry.voxel_volume_um3();
  const double core_volume = 4.0 / 3.0 * kPi * std::pow(70.0, 3);
  const double shell_volume = 4.0 / 3.0 * kPi * std::pow(120.0, 3) - core_volume;
  EXPECT_NEAR(v2 / core_volume, 1.0, 0.05);
  EXPECT_NEAR(v1 / shell_volume, 1.0, 0.05);
}

TEST(Pipeline, RejectsRatesOutsideThePapersRange) {
  const auto ball = make_ball(16, 5.0, 20.0, 2000.0f, 300.0f);
  for (double rate : {1.0, 1.19, 2.21, 3.0}) {
    auto r = run_pipeline(ball, quiet_params(rate));
    ASSERT_FALSE(r) << rate;
    EXPECT_NE(r.error().message().find("1.2 and 2.2"), std::string::npos) << r.error().message();
  }
}

TEST(Pipeline, NoTissueIsAClearError) {
  volume::Volume flat;
  flat.geometry.size = {16, 16, 16};
  flat.values.assign(16 * 16 * 16, 100.0f);
  auto p = quiet_params(1.5);
  p.segment.method = SegmentMethod::kThresholds;
  p.segment.thresholds = {500.0};
  auto r = run_pipeline(flat, p);
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message().find("no tissue"), std::string::npos);
}

TEST(Params, JsonRoundTripAndStrictKeys) {
  PipelineParams p;
  p.downsample = 1.8;
  p.filter.kind = NoiseFilter::kCurvatureFlow;
  p.segment.tissue_classes = 2;
  auto back = params_from_json(to_json(p));
  ASSERT_TRUE(back) << back.error().message();
  EXPECT_EQ(to_json(*back), to_json(p));
  auto j = to_json(p);
  j["segment"]["tissue_clases"] = 3;
  auto bad = params_from_json(j);
  ASSERT_FALSE(bad);
  EXPECT_EQ(bad.error().where, "/segment/tissue_clases");
  EXPECT_NE(explain().find("downsample"), std::string::npos);
}

}  // namespace
}  // namespace boodle::preprocess
