// The per-session scan cache: a second view of a state does not reload its scan, views give the
// same results with and without the cache, a re-import (the state now points at another scan) or
// invalidate() reloads, threads asking at once load once, and the bounds evict the oldest.
#include <gtest/gtest.h>

#include <thread>
#include <vector>

#include "boodle/app/scan_cache.hpp"
#include "boodle/app/view.hpp"
#include "tiny_phantom.hpp"

namespace boodle {
namespace {

using boodle::testing::imported_phantom;
using boodle::testing::tiny_import_request;

void expect_same_cloud(const app::VoxelCloudView& a, const app::VoxelCloudView& b) {
  EXPECT_EQ(a.total, b.total);
  EXPECT_EQ(a.stride, b.stride);
  EXPECT_EQ(a.positions_um, b.positions_um);
  EXPECT_EQ(a.grey, b.grey);
  EXPECT_EQ(a.voxels, b.voxels);
}

TEST(ScanCache, ASecondViewDoesNotReloadAndMatchesTheUncachedOne) {
  const auto& t = imported_phantom();
  app::ScanCache cache;
  auto first = app::voxel_cloud(t.state(), 1000, &cache);
  ASSERT_TRUE(first) << first.error().message();
  EXPECT_EQ(cache.loads(), 1u);
  auto cached = app::voxel_cloud(t.state(), 1000, &cache);
  auto mesh = app::state_mesh(t.state(), &cache);
  auto summary = app::state_summary(t.state(), &cache);
  auto image = app::thumbnail({t.state(), 32, app::ViewAxis::kY}, &cache);
  ASSERT_TRUE(cached && mesh && summary && image);
  EXPECT_EQ(cache.loads(), 1u);  // one load served every view
  EXPECT_EQ(cache.size(), 1u);
  EXPECT_GT(cache.bytes(), 0u);

  auto fresh = app::voxel_cloud(t.state(), 1000);
  ASSERT_TRUE(fresh);
  expect_same_cloud(*cached, *fresh);
  auto fresh_mesh = app::state_mesh(t.state());
  ASSERT_TRUE(fresh_mesh);
  EXPECT_EQ(mesh->mesh.vertices_um, fresh_mesh->mesh.vertices_um);
  EXPECT_EQ(mesh->mesh.triangles, fresh_mesh->mesh.triangles);
  auto fresh_image = app::thumbnail({t.state(), 32, app::ViewAxis::kY});
  ASSERT_TRUE(fresh_image);
  EXPECT_EQ(image->pixels, fresh_image->pixels);
  auto fresh_summary = app::state_summary(t.state());
  ASSERT_TRUE(fresh_summary);
  EXPECT_EQ(summary->voxels, fresh_summary->voxels);
  EXPECT_EQ(summary->bounds_max_um, fresh_summary->bounds_max_um);

  const Eigen::Vector3d centre = 0.5 * (summary->bounds_min_um + summary->bounds_max_um);
  const app::PickRequest ray{t.state(), centre - Eigen::Vector3d(0, 0, 1e4),
                               Eigen::Vector3d::UnitZ()};
  auto hit = app::pick_voxel(ray, &cache), fresh_hit = app::pick_voxel(ray);
  ASSERT_TRUE(hit && fresh_hit);
  EXPECT_EQ(hit->hit, fresh_hit->hit);
  EXPECT_EQ(hit->voxel, fresh_hit->voxel);
  EXPECT_EQ(cache.loads(), 1u);
}

TEST(ScanCache, AReimportOrInvalidateReloads) {
  testing::TempDir dir("scan_cache");
  auto manifest = testing::write_tiny_phantom(dir / "phantom");
  ASSERT_TRUE(manifest) << manifest.error().message();
  auto request = tiny_import_request(*manifest, dir / "project");
  ASSERT_TRUE(app::import_scan(request));
  const app::StateRef state{dir / "project", "ph", 0};
  app::ScanCache cache;
  auto before = app::voxel_cloud(state, 1u << 30, &cache);
  ASSERT_TRUE(before);
  EXPECT_EQ(cache.loads(), 1u);

  // Another downsampling is another scan: the state now points at it.
  request.params.downsample = 2.0;
  request.replace = true;
  ASSERT_TRUE(app::import_scan(request));
  auto after = app::voxel_cloud(state, 1u << 30, &cache);
  ASSERT_TRUE(after);
  EXPECT_EQ(cache.loads(), 2u);
  EXPECT_NE(after->total, before->total);
  auto fresh = app::voxel_cloud(state, 1u << 30);
  ASSERT_TRUE(fresh);
  expect_same_cloud(*after, *fresh);
  EXPECT_EQ(cache.size(), 1u);  // the stale entry went

  ASSERT_TRUE(app::voxel_cloud(state, 10, &cache));
  EXPECT_EQ(cache.loads(), 2u);
  cache.invalidate(state);
  EXPECT_EQ(cache.size(), 0u);
  ASSERT_TRUE(app::voxel_cloud(state, 10, &cache));
  EXPECT_EQ(cache.loads(), 3u);
  cache.invalidate_project(dir / "project" / ".");
  EXPECT_EQ(cache.size(), 0u);
}

TEST(ScanCache, ThreadsAskingAtOnceLoadOnceAndAgree) {
  const auto& t = imported_phantom();
  app::ScanCache cache;
  constexpr int kThreads = 6;
  std::vector<Expected<app::VoxelCloudView>> clouds(
      kThreads, make_error(ErrorCode::kInternal, "test", "not run"));
  std::vector<std::thread> threads;
  for (int i = 0; i < kThreads; ++i)
    threads.emplace_back([&, i] { clouds[i] = app::voxel_cloud(t.state(), 500, &cache); });
  for (auto& th : threads) th.join();
  EXPECT_EQ(cache.loads(), 1u);
  auto fresh = app::voxel_cloud(t.state(), 500);
  ASSERT_TRUE(fresh);
  for (const auto& c : clouds) {
    ASSERT_TRUE(c) << c.error().message();
    expect_same_cloud(*c, *fresh);
  }
}

TEST(ScanCache, BoundsEvictTheLeastRecentlyUsedAndErrorsAreNotCached) {
  testing::TempDir dir("scan_cache_lru");
  auto manifest = testing::write_tiny_phantom(dir / "phantom");
  ASSERT_TRUE(manifest);
  const auto project = dir / "project";
  for (int index = 0; index < 3; ++index)
    ASSERT_TRUE(app::import_scan(tiny_import_request(*manifest, project, index)));
  app::ScanCache cache({2, std::uint64_t{1} << 40});
  for (int index : {0, 1, 0, 2}) ASSERT_TRUE(app::voxel_cloud({project, "ph", index}, 10, &cache));
  EXPECT_EQ(cache.loads(), 3u);
  EXPECT_EQ(cache.size(), 2u);
  ASSERT_TRUE(app::voxel_cloud({project, "ph", 0}, 10, &cache));  // kept: used after #1
  EXPECT_EQ(cache.loads(), 3u);
  ASSERT_TRUE(app::voxel_cloud({project, "ph", 1}, 10, &cache));  // evicted: reloads
  EXPECT_EQ(cache.loads(), 4u);

  app::ScanCache tiny({4, 1});  // every scan is over the byte bound: only the newest stays
  for (int index : {0, 1}) ASSERT_TRUE(app::voxel_cloud({project, "ph", index}, 10, &tiny));
  EXPECT_EQ(tiny.size(), 1u);

  EXPECT_FALSE(app::voxel_cloud({project, "ph", 7}, 10, &cache));
  EXPECT_EQ(cache.size(), 2u);
}

}  // namespace
}  // namespace boodle
