// The viewer's workflow operations: exact ray picking (against a brute-force ray-box test on an
// oblique grid), the voxel cloud's subsampling, the state summary, the mesh, the thumbnail, the
// project overview and the folder browser limited to its roots.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <fstream>
#include <limits>
#include <map>
#include <optional>
#include <random>
#include <string>
#include <vector>

#include "boodle/app/view.hpp"
#include "boodle/scans/scans.hpp"
#include "tiny_phantom.hpp"

namespace boodle {
namespace {

namespace fs = std::filesystem;
using boodle::testing::imported_phantom;
using boodle::testing::TempDir;

// A 5x4x3 grid, rotated and anisotropic, with a few tissue voxels.
preprocess::ProcessedScan oblique_scan() {
  preprocess::ProcessedScan scan;
  volume::Geometry g;
  g.size = {5, 4, 3};
  g.spacing_um = Eigen::Vector3d(2.0, 3.0, 4.0);
  g.origin_um = Eigen::Vector3d(10.0, -5.0, 7.0);
  g.direction = Eigen::AngleAxisd(0.4, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  scan.labels.geometry = scan.grey.geometry = g;
  scan.labels.labels.assign(static_cast<std::size_t>(g.voxel_count()), 0);
  scan.grey.values.assign(static_cast<std::size_t>(g.voxel_count()), 0.0F);
  for (auto [i, j, k] : {std::array<int, 3>{1, 1, 1}, {3, 2, 1}, {4, 3, 2}, {0, 0, 0}, {2, 1, 2}}) {
    scan.labels.labels[static_cast<std::size_t>(g.linear(i, j, k))] = 1;
    scan.grey.values[static_cast<std::size_t>(g.linear(i, j, k))] = static_cast<float>(10 * i + j);
  }
  scan.cloud = preprocess::cloud_from_grids(scan.grey, scan.labels);
  return scan;
}

// The first tissue cell along the ray by testing every cell's box: (cloud index, t) or none.
std::optional<std::pair<std::uint32_t, double>> brute_force_pick(
    const preprocess::ProcessedScan& scan, const Eigen::Vector3d& origin,
    const Eigen::Vector3d& dir) {
  const auto& g = scan.labels.geometry;
  const Eigen::Vector3d d = dir.normalized();
  std::optional<std::pair<std::uint32_t, double>> best;
  std::uint32_t rank = 0;
  for (std::int64_t k = 0; k < g.size[2]; ++k)
    for (std::int64_t j = 0; j < g.size[1]; ++j)
      for (std::int64_t i = 0; i < g.size[0]; ++i) {
        if (scan.labels.labels[static_cast<std::size_t>(g.linear(i, j, k))] == 0) continue;
        // The cell in index space is [c - ½, c + ½]; intersect the ray with its slabs.
        const Eigen::Vector3d o = g.world_to_index(origin);
        const Eigen::Vector3d v = g.world_to_index(origin + d) - o;
        const Eigen::Vector3d c(static_cast<double>(i), static_cast<double>(j),
                                static_cast<double>(k));
        double t0 = 0, t1 = std::numeric_limits<double>::infinity();
        for (int a = 0; a < 3; ++a) {
          double lo = (c[a] - 0.5 - o[a]) / v[a], hi = (c[a] + 0.5 - o[a]) / v[a];
          if (lo > hi) std::swap(lo, hi);
          t0 = std::max(t0, lo);
          t1 = std::min(t1, hi);
        }
        if (t0 <= t1 && (!best || t0 < best->second)) best = std::make_pair(rank, t0);
        ++rank;
      }
  return best;
}

TEST(AppPick, MatchesABruteForceRayBoxTestOnAnObliqueGrid) {
  const auto scan = oblique_scan();
  const auto& g = scan.labels.geometry;
  const Eigen::Vector3d centre = g.index_to_world(Eigen::Vector3d(2.0, 1.5, 1.0));
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  int hits = 0, misses = 0;
  for (int n = 0; n < 2000; ++n) {
    const Eigen::Vector3d origin = centre + 25.0 * Eigen::Vector3d(u(rng), u(rng), u(rng));
    // Mostly aim at the grid (a random point in it), sometimes anywhere.
    const Eigen::Vector3d target = n % 4 == 0
                                       ? origin + Eigen::Vector3d(u(rng), u(rng), u(rng))
                                       : g.index_to_world(Eigen::Vector3d(
                                             2 + 2.5 * u(rng), 1.5 + 2 * u(rng), 1 + 1.5 * u(rng)));
    const Eigen::Vector3d dir = target - origin;
    auto got = app::pick_voxel(scan, origin, dir);
    ASSERT_TRUE(got) << got.error().message();
    const auto want = brute_force_pick(scan, origin, dir);
    ASSERT_EQ(got->hit, want.has_value()) << "ray " << n;
    if (!want) {
      ++misses;
      continue;
    }
    ++hits;
    EXPECT_NEAR(got->distance_um, want->second, 1e-9) << "ray " << n;
    // A ray through a shared edge or corner may name either cell, at the same distance: the
    // entry point then lies on the named cell's box.
    if (got->voxel != want->first) {
      const Eigen::Vector3d off =
          g.world_to_index(got->entry_um) - g.world_to_index(got->position_um);
      EXPECT_LE(off.cwiseAbs().maxCoeff(), 0.5 + 1e-9) << "ray " << n;
    }
    const auto& c = scan.cloud;
    EXPECT_EQ(got->grey, c.grey[got->voxel]);
    EXPECT_EQ(got->position_um.cast<float>(),
              Eigen::Vector3f(c.x_um[got->voxel], c.y_um[got->voxel], c.z_um[got->voxel]));
    EXPECT_LT((got->entry_um - (origin + got->distance_um * dir.normalized())).norm(), 1e-9);
  }
  EXPECT_GT(hits, 300);
  EXPECT_GT(misses, 300);
}

TEST(AppPick, FromInsideATissueVoxelHitsItAtZeroAndARayAwayMisses) {
  const auto scan = oblique_scan();
  const auto& g = scan.labels.geometry;
  // Voxel (4, 3, 2) is the grid's last tissue voxel: cloud index 4, at the far corner.
  const Eigen::Vector3d corner = g.index_to_world(Eigen::Vector3d(4, 3, 2));
  auto inside = app::pick_voxel(scan, corner, g.direction.col(0));
  ASSERT_TRUE(inside);
  ASSERT_TRUE(inside->hit);
  EXPECT_EQ(inside->voxel, 4u);
  EXPECT_EQ(inside->distance_um, 0.0);
  EXPECT_EQ(inside->grey, 43.0F);
  // From just beyond the corner, pointing further out along +i: nothing.
  auto away = app::pick_voxel(scan, corner + 3.0 * g.direction.col(0), g.direction.col(0));
  ASSERT_TRUE(away);
  EXPECT_FALSE(away->hit);
  // Back towards it: enters its cell half a voxel (1 µm along i) before its centre.
  auto back = app::pick_voxel(scan, corner + 3.0 * g.direction.col(0), -g.direction.col(0));
  ASSERT_TRUE(back && back->hit);
  EXPECT_EQ(back->voxel, 4u);
  EXPECT_NEAR(back->distance_um, 2.0, 1e-9);
}

TEST(AppPick, RefusesAZeroOrNonFiniteRay) {
  const auto scan = oblique_scan();
  auto zero = app::pick_voxel(scan, Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero());
  ASSERT_FALSE(zero);
  EXPECT_EQ(zero.error().where, "direction");
  auto nan = app::pick_voxel(scan, Eigen::Vector3d(std::nan(""), 0, 0), Eigen::Vector3d::UnitX());
  ASSERT_FALSE(nan);
  EXPECT_EQ(nan.error().where, "origin_um");
}

TEST(AppView, VoxelCloudTakesEveryStrideThVoxel) {
  const auto& t = imported_phantom();
  auto project = store::Project::open(t.project, store::OpenMode::kOpenExisting);
  ASSERT_TRUE(project);
  auto scan = scans::load_scan(*project, "ph", 0);
  ASSERT_TRUE(scan);
  const auto& c = scan->cloud;
  ASSERT_GT(c.size(), 1000u);
  const auto [lo, hi] = std::minmax_element(c.grey.begin(), c.grey.end());

  auto all = app::voxel_cloud(t.state(), c.size());
  ASSERT_TRUE(all) << all.error().message();
  EXPECT_EQ(all->state_name, "ph #0");
  EXPECT_EQ(all->total, c.size());
  EXPECT_EQ(all->stride, 1u);
  EXPECT_EQ(all->count(), c.size());
  EXPECT_EQ(all->grey, c.grey);
  EXPECT_EQ(all->grey_min, *lo);
  EXPECT_EQ(all->grey_max, *hi);

  const std::size_t max_points = c.size() / 3;  // stride 4 when size is not a multiple of 3
  auto some = app::voxel_cloud(t.state(), max_points);
  ASSERT_TRUE(some);
  const std::size_t stride = (c.size() + max_points - 1) / max_points;
  EXPECT_EQ(some->stride, stride);
  EXPECT_LE(some->count(), max_points);
  EXPECT_EQ(some->count(), (c.size() + stride - 1) / stride);
  EXPECT_EQ(some->grey_min, *lo);  // over every voxel, not the sample
  for (std::size_t i = 0; i < some->count(); i += 97) {
    const std::size_t v = some->voxels[i];
    EXPECT_EQ(v, i * stride);
    EXPECT_EQ(some->positions_um[3 * i + 2], c.z_um[v]);
    EXPECT_EQ(some->grey[i], c.grey[v]);
  }
  auto none = app::voxel_cloud(t.state(), 0);
  ASSERT_FALSE(none);
  EXPECT_EQ(none.error().where, "max_points");
}

TEST(AppView, StateSummaryFramesTheCloudAndNamesAMissingState) {
  const auto& t = imported_phantom();
  auto s = app::state_summary(t.state());
  ASSERT_TRUE(s) << s.error().message();
  auto cloud = app::voxel_cloud(t.state(), 1u << 30);
  ASSERT_TRUE(cloud);
  EXPECT_EQ(s->voxels, cloud->total);
  EXPECT_EQ(s->stats["kept_voxels"].get<std::size_t>(), s->voxels);
  EXPECT_EQ(s->grey_min, cloud->grey_min);
  EXPECT_EQ(s->grey_max, cloud->grey_max);
  EXPECT_EQ(s->source_path, t.source().string());
  for (std::size_t i = 0; i < cloud->count(); ++i)
    for (int a = 0; a < 3; ++a) {
      EXPECT_GE(cloud->positions_um[3 * i + a], s->bounds_min_um[a]);
      EXPECT_LE(cloud->positions_um[3 * i + a], s->bounds_max_um[a]);
    }
  auto mesh = app::state_mesh(t.state());
  ASSERT_TRUE(mesh);
  EXPECT_GT(mesh->mesh.triangles.size(), 100u);
  EXPECT_EQ(s->mesh_triangles, mesh->mesh.triangles.size());
  EXPECT_EQ(s->mesh_vertices, mesh->mesh.vertices_um.size());

  auto missing = app::state_summary({t.project, "ph", 7});
  ASSERT_FALSE(missing);
  EXPECT_EQ(missing.error().code, ErrorCode::kNotFound);
  EXPECT_NE(missing.error().message().find("ph #7"), std::string::npos);
}

TEST(AppView, ThumbnailIsAMaximumIntensityProjectionOfTheCloud) {
  const auto& t = imported_phantom();
  for (auto axis : {app::ViewAxis::kX, app::ViewAxis::kY, app::ViewAxis::kZ}) {
    auto image = app::thumbnail({t.state(), 40, axis});
    ASSERT_TRUE(image) << image.error().message();
    EXPECT_EQ(std::max(image->width, image->height), 40u);
    ASSERT_EQ(image->pixels.size(), std::size_t{image->width} * image->height);
    const auto [lo, hi] = std::minmax_element(image->pixels.begin(), image->pixels.end());
    EXPECT_EQ(*hi, 255);  // the brightest voxel shows in every projection
    EXPECT_EQ(*lo, 0);    // and the body does not fill its bounding box
    const auto tissue = std::count_if(image->pixels.begin(), image->pixels.end(),
                                      [](std::uint8_t p) { return p > 0; });
    // A voxel fills every pixel its box covers: the body shows without gaps between voxels.
    EXPECT_GT(tissue, static_cast<std::ptrdiff_t>(image->pixels.size() / 3));
  }
  auto small = app::thumbnail({t.state(), 4, app::ViewAxis::kZ});
  ASSERT_FALSE(small);
  EXPECT_EQ(small.error().where, "size");
  EXPECT_FALSE(app::parse_view_axis("w", "query ?axis"));
}

TEST(AppView, ProjectOverviewOfAFolderWithoutAProjectIsEmptyAndCreatesNothing) {
  TempDir dir("view");
  auto o = app::project_overview(dir / "fresh");
  ASSERT_TRUE(o) << o.error().message();
  EXPECT_FALSE(o->exists);
  EXPECT_TRUE(o->catalogue.series.empty());
  EXPECT_EQ(o->catalogue.project_name, "fresh");
  EXPECT_FALSE(fs::exists(dir / "fresh"));
  auto existing = app::project_overview(imported_phantom().project);
  ASSERT_TRUE(existing);
  EXPECT_TRUE(existing->exists);
  ASSERT_EQ(existing->catalogue.series.size(), 1u);
  EXPECT_EQ(existing->catalogue.series[0].name, "ph");
}

void write_file(const fs::path& p, const std::string& bytes) {
  std::ofstream(p, std::ios::binary) << bytes;
}

TEST(AppBrowse, ListsFoldersFirstWithTheirVolumeFormatsInsideTheRoots) {
  TempDir dir("browse");
  const fs::path root = dir / "root";
  fs::create_directories(root / "b_series");
  fs::create_directories(root / "a_stack");
  fs::create_directories(root / "plain");
  fs::create_directories(dir / "outside");
  write_file(root / "b_series" / "IM0001", std::string(128, '\0') + "DICM");
  write_file(root / "a_stack" / "slice_001.tif", "x");
  for (const char* f : {"e.nii.gz", "d.nrrd", "c.mha", "notes.txt", "f.TIF", ".hidden"})
    write_file(root / f, "x");
  fs::create_directory_symlink(dir / "outside", root / "escape");

  auto listing = app::browse_folder({{}, {root}});
  ASSERT_TRUE(listing) << listing.error().message();
  EXPECT_EQ(listing->path, fs::canonical(root));
  EXPECT_FALSE(listing->parent);  // at a root
  std::vector<std::string> names, formats;
  for (const auto& e : listing->entries) {
    names.push_back(e.name + (e.folder ? "/" : ""));
    formats.emplace_back(app::browse_format_name(e.format));
  }
  EXPECT_EQ(names, (std::vector<std::string>{"a_stack/", "b_series/", "escape/", "plain/", "c.mha",
                                             "d.nrrd", "e.nii.gz", "f.TIF", "notes.txt"}));
  EXPECT_EQ(formats, (std::vector<std::string>{"tiff", "dicom", "", "", "metaimage", "nrrd",
                                               "nifti", "tiff", ""}));

  auto sub = app::browse_folder({root / "plain", {root}});
  ASSERT_TRUE(sub);
  ASSERT_TRUE(sub->parent);
  EXPECT_EQ(*sub->parent, fs::canonical(root));
  EXPECT_TRUE(sub->entries.empty());

  // Outside: the parent, a ".." path, a link out of the root; each names the path and the root.
  for (const fs::path& p : {dir.path(), root / ".." / "outside", root / "escape"}) {
    auto refused = app::browse_folder({p, {root}});
    ASSERT_FALSE(refused) << p;
    EXPECT_EQ(refused.error().code, ErrorCode::kInvalidArgument);
    EXPECT_NE(refused.error().what.find(p.string()), std::string::npos);
    EXPECT_NE(refused.error().expected.find(fs::canonical(root).string()), std::string::npos);
  }
  auto missing = app::browse_folder({root / "nope", {root}});
  ASSERT_FALSE(missing);
  EXPECT_EQ(missing.error().code, ErrorCode::kNotFound);
  EXPECT_FALSE(app::browse_folder({root / "d.nrrd", {root}}));
  EXPECT_FALSE(app::browse_folder({root, {}}));
}

TEST(AppBrowse, RealScannerFilesShowTheirFormats) {
  const fs::path real = boodle::testing::real_data("");
  if (!fs::exists(real / "dicom-ct-philips")) GTEST_SKIP() << "no real data at " << real;
  auto top = app::browse_folder({real, {real}});
  ASSERT_TRUE(top) << top.error().message();
  std::map<std::string, std::string> format;
  for (const auto& e : top->entries) format[e.name] = app::browse_format_name(e.format);
  EXPECT_EQ(format["dicom-ct-philips"], "dicom");  // Part-10 files without an extension
  EXPECT_EQ(format["metaimage"], "");              // a folder of single-file volumes
  auto meta = app::browse_folder({real / "metaimage", {real}});
  ASSERT_TRUE(meta);
  format.clear();
  for (const auto& e : meta->entries) format[e.name] = app::browse_format_name(e.format);
  EXPECT_EQ(format["CT_3D_lung_fixed_mask.mha"], "metaimage");
  EXPECT_EQ(format["frogtissue.mhd"], "metaimage");
  EXPECT_EQ(format["frogtissue.zraw"], "");
}

}  // namespace
}  // namespace boodle
