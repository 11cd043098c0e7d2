// The per-session scan cache: a second view of a state does not reload its scan, views give the
// same results with and without the cache, a re-import (the state now points at another scan) or
// invalidate() reloads, threads asking at once load once, and the bounds evict the oldest.
#include <gtest/gtest.h>

#include <fstream>
#include <thread>
#include <vector>

#include "boodle/app/json.hpp"
#include "boodle/app/scan_cache.hpp"
#include "boodle/app/view.hpp"
#include "boodle/scans/scans.hpp"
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
  // Two loads served every view: the cloud alone (without the grey grid), then the full scan
  // for the mesh, which replaced the cloud's entry.
  EXPECT_EQ(cache.loads(), 2u);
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
  EXPECT_EQ(cache.loads(), 2u);
}

// The views that frame and draw a state (summary, cloud, thumbnail) load its cloud alone once,
// and the same values come from the full scan once it is cached (without another load), and from
// scans::load_scan's cloud: byte for byte what the cloud route answered before it had its own load.
TEST(ScanCache, TheCloudAloneGivesTheFullScansViews) {
  const auto& t = imported_phantom();
  auto project = store::Project::open(t.project, store::OpenMode::kOpenExisting);
  ASSERT_TRUE(project);
  auto full = scans::load_scan(*project, "ph", 0);
  ASSERT_TRUE(full);
  auto alone = scans::load_scan_cloud(*project, "ph", 0);
  ASSERT_TRUE(alone) << alone.error().message();
  EXPECT_EQ(alone->cloud.x_um, full->cloud.x_um);
  EXPECT_EQ(alone->cloud.y_um, full->cloud.y_um);
  EXPECT_EQ(alone->cloud.z_um, full->cloud.z_um);
  EXPECT_EQ(alone->cloud.grey, full->cloud.grey);
  EXPECT_EQ(alone->cloud.label, full->cloud.label);
  EXPECT_EQ(alone->grid.size, full->labels.geometry.size);
  EXPECT_TRUE(alone->grid.same_grid(full->labels.geometry, 0.0));
  EXPECT_EQ(alone->mesh_vertices, full->mesh.vertices_um.size());
  EXPECT_EQ(alone->mesh_triangles, full->mesh.triangles.size());
  EXPECT_GT(alone->mesh_triangles, 0u);

  // The cloud route's answer as it was: every stride-th voxel of load_scan's cloud.
  app::ScanCache cache;
  auto view = app::voxel_cloud(t.state(), 1000, &cache);
  ASSERT_TRUE(view);
  EXPECT_EQ(cache.loads(), 1u);
  std::vector<float> positions, grey;
  for (std::size_t i = 0; i < full->cloud.size(); i += view->stride) {
    positions.insert(positions.end(), {full->cloud.x_um[i], full->cloud.y_um[i], full->cloud.z_um[i]});
    grey.push_back(full->cloud.grey[i]);
  }
  EXPECT_EQ(view->total, full->cloud.size());
  EXPECT_EQ(view->positions_um, positions);
  EXPECT_EQ(view->grey, grey);

  auto summary = app::state_summary(t.state(), &cache);
  ASSERT_TRUE(summary);
  EXPECT_EQ(cache.loads(), 1u);
  ASSERT_TRUE(app::state_mesh(t.state(), &cache));  // the full scan
  EXPECT_EQ(cache.loads(), 2u);
  auto from_full = app::state_summary(t.state(), &cache);
  auto view_from_full = app::voxel_cloud(t.state(), 1000, &cache);
  ASSERT_TRUE(from_full && view_from_full);
  EXPECT_EQ(cache.loads(), 2u);
  expect_same_cloud(*view, *view_from_full);
  EXPECT_EQ(app::to_json(*summary), app::to_json(*from_full));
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

// The path of the blob of `role` of state "ph #0".
std::filesystem::path blob_of(const store::Project& project, const std::string& role) {
  auto state = project.find_state("ph", 0);
  EXPECT_TRUE(state && *state);
  auto scan = project.scan((*state)->scan_id);
  EXPECT_TRUE(scan);
  for (const auto& b : scan->blobs)
    if (b.role == role) return project.blob_path(b.blob);
  ADD_FAILURE() << "no blob " << role;
  return {};
}

// New imports store the grey grid raw; a project made before stored it gzip, and it still loads
// to the same voxels. A cloud blob that is not the labels' cloud (here: cut short) is not
// trusted: the cloud then comes from the full scan, with the same values.
TEST(ScanCache, OldGzipGreyBlobsAndForeignCloudBlobsLoadTheSameScan) {
  testing::TempDir dir("scan_cache_blobs");
  auto manifest = testing::write_tiny_phantom(dir / "phantom");
  ASSERT_TRUE(manifest);
  ASSERT_TRUE(app::import_scan(tiny_import_request(*manifest, dir / "project")));
  auto project = store::Project::open(dir / "project", store::OpenMode::kOpenExisting);
  ASSERT_TRUE(project);
  auto before = scans::load_scan(*project, "ph", 0);
  ASSERT_TRUE(before);
  const auto grey = blob_of(*project, "grey");
  std::string header;
  for (std::ifstream in(grey); std::getline(in, header) && header.rfind("encoding:", 0) != 0;) {
  }
  EXPECT_EQ(header, "encoding: raw");

  // The grey blob as the store wrote it before (gzip), in its place.
  ASSERT_TRUE(volume::write_volume(before->grey, dir / "old.nrrd",
                                   {volume::Format::kNrrd, volume::PixelType::kFloat32, true}));
  EXPECT_LT(std::filesystem::file_size(dir / "old.nrrd"), std::filesystem::file_size(grey));
  std::filesystem::rename(dir / "old.nrrd", grey);
  auto old = scans::load_scan(*project, "ph", 0);
  ASSERT_TRUE(old) << old.error().message();
  EXPECT_EQ(old->grey.values, before->grey.values);
  EXPECT_TRUE(old->grey.geometry.same_grid(before->grey.geometry, 0.0));
  EXPECT_EQ(old->cloud.grey, before->cloud.grey);

  const auto cloud = blob_of(*project, "cloud");
  std::filesystem::resize_file(cloud, std::filesystem::file_size(cloud) - 17);
  auto alone = scans::load_scan_cloud(*project, "ph", 0);
  ASSERT_TRUE(alone) << alone.error().message();
  EXPECT_EQ(alone->cloud.x_um, before->cloud.x_um);
  EXPECT_EQ(alone->cloud.grey, before->cloud.grey);
  EXPECT_EQ(alone->mesh_triangles, before->mesh.triangles.size());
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
