// Rigid colliders: triangle meshes (side rule, tunnelling, scene and PLY loading), dynamic
// rigid bodies (momentum exchange), the per-cell collider force, determinism and errors.
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "boodle/io/mesh_io.hpp"
#include "boodle/sim/scene.hpp"
#include "sim_test_util.hpp"
#include "boodle/sim/step.hpp"
#include "boodle/sim/vtk_writer.hpp"
#include "kernels/xpbd.hpp"

namespace boodle::sim {
namespace {

using json = nlohmann::json;
using Tri = std::array<std::uint32_t, 3>;

struct Soup {
  std::vector<Vec3f> v;
  std::vector<Tri> t;
};

/// Axis-aligned box [-h, h]^3 as 12 outward (counter-clockwise seen from outside) triangles.
Soup box_soup(float h) {
  Soup s;
  for (int i = 0; i < 8; ++i) s.v.push_back({i & 1 ? h : -h, i & 2 ? h : -h, i & 4 ? h : -h});
  // Quads (a, b, c, d) counter-clockwise seen from outside.
  const int quads[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4},
                           {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
  for (const auto& q : quads) {
    s.t.push_back({std::uint32_t(q[0]), std::uint32_t(q[1]), std::uint32_t(q[2])});
    s.t.push_back({std::uint32_t(q[0]), std::uint32_t(q[2]), std::uint32_t(q[3])});
  }
  return s;
}

/// Octahedron subdivided `levels` times onto the sphere of radius r (shared vertices).
Soup sphere_soup(float r, int levels) {
  Soup s;
  s.v = {{1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1}};
  s.t = {{0, 2, 4}, {2, 1, 4}, {1, 3, 4}, {3, 0, 4}, {2, 0, 5}, {1, 2, 5}, {3, 1, 5}, {0, 3, 5}};
  for (int l = 0; l < levels; ++l) {
    std::map<std::pair<std::uint32_t, std::uint32_t>, std::uint32_t> mid;
    auto middle = [&](std::uint32_t a, std::uint32_t b) {
      const auto key = std::minmax(a, b);
      auto it = mid.find(key);
      if (it != mid.end()) return it->second;
      Vec3f m{0.5f * (s.v[a][0] + s.v[b][0]), 0.5f * (s.v[a][1] + s.v[b][1]),
              0.5f * (s.v[a][2] + s.v[b][2])};
      const float n = std::sqrt(m[0] * m[0] + m[1] * m[1] + m[2] * m[2]);
      s.v.push_back({m[0] / n, m[1] / n, m[2] / n});
      return mid[key] = static_cast<std::uint32_t>(s.v.size() - 1);
    };
    std::vector<Tri> next;
    for (const Tri& t : s.t) {
      const std::uint32_t ab = middle(t[0], t[1]), bc = middle(t[1], t[2]), ca = middle(t[2], t[0]);
      next.push_back({t[0], ab, ca});
      next.push_back({ab, t[1], bc});
      next.push_back({ca, bc, t[2]});
      next.push_back({ab, bc, ca});
    }
    s.t = next;
  }
  for (Vec3f& p : s.v) p = {p[0] * r, p[1] * r, p[2] * r};
  return s;
}

json soup_json(const Soup& s) {
  json v = json::array(), t = json::array();
  for (const Vec3f& p : s.v) v.push_back({p[0], p[1], p[2]});
  for (const Tri& k : s.t) t.push_back({k[0], k[1], k[2]});
  return {{"vertices_um", v}, {"triangles", t}};
}

using test_util::compile;

float min_particle_z(const World& w) {
  return *std::min_element(w.particles.z.begin(), w.particles.z.end());
}

// make_collision_mesh validates indices, drops degenerate triangles and counts them, and orients
// the pseudo-normals outward; the box encloses its volume.
TEST(SimMeshCollider, BuildsFromATriangleSoup) {
  Soup s = box_soup(10);
  s.t.push_back({0, 0, 1});  // repeated corner
  s.t.push_back({0, 1, 1});
  auto mesh = make_collision_mesh(s.v, s.t);
  ASSERT_TRUE(mesh.has_value()) << mesh.error().message();
  EXPECT_EQ(mesh->triangles(), 12u);
  EXPECT_EQ(mesh->triangles_in, 14u);
  EXPECT_EQ(mesh->degenerate_skipped, 2u);
  EXPECT_NEAR(mesh->enclosed_volume_um3, 8000.0, 1e-3);
  for (std::size_t v = 0; v < 8; ++v) {  // corner normals point away from the centre
    EXPECT_GT(mesh->vnx[v] * s.v[v][0] + mesh->vny[v] * s.v[v][1] + mesh->vnz[v] * s.v[v][2], 0);
  }
  s.t.push_back({0, 1, 8});
  auto bad = make_collision_mesh(s.v, s.t);
  ASSERT_FALSE(bad.has_value());
  EXPECT_EQ(bad.error().where, "triangles/14/2");
  EXPECT_FALSE(make_collision_mesh(s.v, {{0, 0, 1}}).has_value());  // nothing of non-zero area
}

// The side rule: inside a closed mesh, a particle within r of the surface goes to distance r; a
// particle that tunnelled out (within the band) comes back inside, across a face or an edge;
// one beyond the band is not seen. Outside colliders do the mirror image.
TEST(SimMeshCollider, SideRuleKeepsParticlesOnTheirSideAndUndoesTunnelling) {
  const Soup s = box_soup(15);
  auto mesh = make_collision_mesh(s.v, s.t);
  ASSERT_TRUE(mesh.has_value());
  kernels::ColliderNow c{};
  c.kind = ColliderKind::kMesh;
  c.inside = true;
  c.mesh = &*mesh;
  c.band = 1;
  const float r = 0.5f;
  auto run = [&](float x, float y, float z) {
    kernels::collide(&c, 1, x, y, z, r, 1.0f, nullptr);
    return std::array<float, 3>{x, y, z};
  };
  EXPECT_EQ(run(3, 4, 5), (std::array<float, 3>{3, 4, 5}));  // far inside: untouched
  auto near = run(14.8f, 1, 2);
  EXPECT_NEAR(near[0], 14.5f, 1e-5);
  EXPECT_NEAR(near[1], 1, 1e-5);
  auto tunnelled = run(15.3f, 1, 2);
  EXPECT_NEAR(tunnelled[0], 14.5f, 1e-5);
  auto edge = run(15.3f, 15.3f, 0);  // out across an edge: back inside
  EXPECT_LT(edge[0], 15 - 0.3f);
  EXPECT_LT(edge[1], 15 - 0.3f);
  auto corner = run(15.2f, 15.2f, 15.2f);
  for (float q : corner) EXPECT_LT(q, 15.0f);
  EXPECT_EQ(run(20, 0, 0), (std::array<float, 3>{20, 0, 0}));  // beyond the band
  c.inside = false;
  EXPECT_NEAR(run(15.2f, 1, 2)[0], 15.5f, 1e-5);
  EXPECT_NEAR(run(14.9f, 1, 2)[0], 15.5f, 1e-5);             // tunnelled in: back out
  EXPECT_EQ(run(3, 4, 5), (std::array<float, 3>{3, 4, 5}));  // deep inside: beyond the band
}

json plane_scene() {
  json j = json::parse(R"({
    "boodle_scene": 1, "gravity_um_per_s2": [0, 0, -200],
    "cell_types": [{"name": "a", "max_clusters": 0}],
    "cells": [{"type": "a", "position_um": [3, -2, 8]}],
    "colliders": [{"type": "mesh", "vertices_um": [[-50, -50, 0], [50, -50, 0], [50, 50, 0], [-50, 50, 0]],
                   "triangles": [[0, 1, 2], [0, 2, 3]]}]
  })");
  return j;
}

// A cell dropped under gravity onto a two-triangle mesh floor rests on it, its lowest particles
// one particle radius above it; the floor carries the cell's weight (Cells::collider_force).
TEST(SimMeshCollider, CellRestsOnAMeshPlane) {
  const Model model = compile(plane_scene());
  ASSERT_EQ(model.meshes.size(), 1u);
  World world = make_world(model, 1);
  ParallelFor pool(1);
  StepContext ctx{&pool};
  for (int s = 0; s < 300; ++s) step(model, world, ctx);
  const float r = world.particles.radius_um[0];
  EXPECT_NEAR(min_particle_z(world), r, 0.05f * r);
  EXPECT_GT(world.cells.cz[0], 3.5f);  // resting, not squashed through
  const double mass = model.types[0].density_pg_per_um3 * world.cells.rest_volume_um3[0];
  ASSERT_EQ(world.cells.collider_force.size(), 1u);
  EXPECT_NEAR(world.cells.collider_force[0], mass * 200, 0.05 * mass * 200);
  // ... and writes it to the cells' .vtp.
  const auto dir =
      std::filesystem::temp_directory_path() / ("boodle_sim_col_" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  VtkSeriesWriter writer(dir);
  ASSERT_TRUE(writer.write_frame(model, world).has_value());
  std::ifstream cells(dir / "sim_cells_000000.vtp");
  std::stringstream text;
  text << cells.rdbuf();
  EXPECT_NE(text.str().find("Name=\"collider_force\""), std::string::npos);
  std::filesystem::remove_all(dir);
}

// Cells inside a closed mesh (a subdivided octahedron of radius 20 um) are driven outward at
// 150 um/s every step; every particle stays inside, at least about its radius from every face.
TEST(SimMeshCollider, CellsStayInsideAClosedMesh) {
  const Soup sphere = sphere_soup(20, 2);
  json j = json::parse(
      R"({"boodle_scene": 1, "cell_types": [{"name": "a", "radius_um": 4, "max_clusters": 0}]})");
  json col = soup_json(sphere);
  col["type"] = "mesh";
  col["inside"] = true;
  j["colliders"] = json::array({col});
  j["cells"] = json::array();
  const float at[7][3] = {{0, 0, 0},  {9, 0, 0}, {-9, 0, 0}, {0, 9, 0},
                          {0, -9, 0}, {0, 0, 9}, {0, 0, -9}};
  for (const auto& p : at)
    j["cells"].push_back({{"type", "a"}, {"position_um", {p[0], p[1], p[2]}}});
  const Model model = compile(j);
  World world = make_world(model, 1);
  ParallelFor pool(2);
  StepContext ctx{&pool};
  Particles& p = world.particles;
  for (int s = 0; s < 150; ++s) {
    for (std::size_t i = 0; i < p.size(); ++i) {
      const std::uint32_t c = p.cell[i];
      const float cx = world.cells.cx[c], cy = world.cells.cy[c], cz = world.cells.cz[c];
      const float n = std::max(1e-3f, std::sqrt(cx * cx + cy * cy + cz * cz));
      const float ox = c == 0 ? 1.0f : cx / n, oy = c == 0 ? 0.0f : cy / n;
      const float oz = c == 0 ? 0.0f : cz / n;
      p.vx[i] = 150 * ox, p.vy[i] = 150 * oy, p.vz[i] = 150 * oz;
    }
    step(model, world, ctx);
  }
  // Convex: inside iff below every face plane; the depth is the smallest distance to them.
  const CollisionMesh& m = model.meshes[0];
  float worst = 1e30f, r = p.radius_um[0];
  for (std::size_t i = 0; i < p.size(); ++i) {
    float depth = 1e30f;
    for (std::size_t t = 0; t < m.triangles(); ++t) {
      const std::uint32_t a = m.tri[3 * t];
      depth = std::min(depth, -(m.fnx[t] * (p.x[i] - m.vx[a]) + m.fny[t] * (p.y[i] - m.vy[a]) +
                                m.fnz[t] * (p.z[i] - m.vz[a])));
    }
    worst = std::min(worst, depth);
  }
  EXPECT_GT(worst, 0.8f * r) << "a particle came within " << worst << " um of the surface";
  EXPECT_GT(std::hypot(world.cells.cx[1], world.cells.cy[1], world.cells.cz[1]), 12.0f);
}

// Cells far from a mesh skip its per-particle queries for the step (a cull that changes no
// result); a cell near the surface is tested and held inside.
TEST(SimMeshCollider, FarCellsSkipTheMeshQueries) {
  json j = json::parse(R"({"boodle_scene": 1, "damping_per_s": 5,
    "cell_types": [{"name": "a", "max_clusters": 0}],
    "cells": [{"type": "a", "position_um": [0, 0, 0]},
              {"type": "a", "position_um": [42, 0, 0], "velocity_um_per_s": [30, 0, 0]}],
    "colliders": [{"type": "mesh", "inside": true}]})");
  const Soup box = box_soup(50);  // the closed box [-50, 50]^3
  const json mesh = soup_json(box);
  for (const auto& [k, v] : mesh.items()) j["colliders"][0][k] = v;
  const Model m = compile(j);
  World w = make_world(m, 1);
  ParallelFor pool(1);
  StepContext ctx{&pool};
  for (int s = 0; s < 120; ++s) {
    step(m, w, ctx);
    ASSERT_EQ(w.scratch.mesh_skip.size(), w.particles.size());
    EXPECT_EQ(w.scratch.mesh_skip[w.cells.begin[0]], 1u) << s;  // 45 um from every face
    EXPECT_EQ(w.scratch.mesh_skip[w.cells.begin[1]], 0u) << s;  // at the +x face
  }
  float max_x = 0;
  for (std::uint32_t k = w.cells.begin[1]; k < w.cells.begin[1] + w.cells.count[1]; ++k)
    max_x = std::max(max_x, w.particles.x[k] + w.particles.radius_um[k]);
  EXPECT_LE(max_x, 50.0f + 1e-3f);
}

// A mesh written as PLY by boodle::io loads through the scene's "path", relative to the scene
// file's folder; a missing file is an error at the path's pointer.
TEST(SimMeshCollider, LoadsAPlyMeshRelativeToTheSceneFile) {
  const auto dir =
      std::filesystem::temp_directory_path() / ("boodle_sim_ply_" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir / "meshes");
  const Soup box = box_soup(10);
  preprocess::TriangleMesh tm;
  tm.vertices_um = box.v;
  tm.triangles = box.t;
  ASSERT_TRUE(io::write_mesh_ply(tm, dir / "meshes" / "box.ply").has_value());
  json j = json::parse(R"({"boodle_scene": 1, "cell_types": [{"name": "a"}],
    "colliders": [{"type": "mesh", "path": "meshes/box.ply", "inside": true, "scale": 2,
                   "translate_um": [1, 0, 0]}]})");
  { std::ofstream(dir / "scene.json") << j.dump(); }
  // The engine reads no file format itself: without a loader the scene says what is missing.
  auto no_loader = load_scene(dir / "scene.json");
  ASSERT_FALSE(no_loader.has_value());
  EXPECT_NE(no_loader.error().message().find("mesh_loader"), std::string::npos);
  SceneOptions options;
  options.mesh_loader = [](const std::filesystem::path& path) -> Expected<MeshFile> {
    auto mesh = io::read_mesh_ply(path);
    if (!mesh) return mesh.error();
    return MeshFile{std::move(mesh->vertices_um), std::move(mesh->triangles)};
  };
  auto model = load_scene(dir / "scene.json", options);
  ASSERT_TRUE(model.has_value()) << model.error().message();
  ASSERT_EQ(model->meshes.size(), 1u);
  EXPECT_EQ(model->meshes[0].triangles(), 12u);
  EXPECT_NEAR(model->meshes[0].enclosed_volume_um3, 64000.0, 1.0);
  EXPECT_FLOAT_EQ(model->meshes[0].max_um[0], 21.0f);
  EXPECT_EQ(model->colliders[0].kind, ColliderKind::kMesh);
  j["colliders"][0]["path"] = "meshes/none.ply";
  { std::ofstream(dir / "scene.json") << j.dump(); }
  auto missing = load_scene(dir / "scene.json", options);
  ASSERT_FALSE(missing.has_value());
  EXPECT_NE(missing.error().where.find("scene.json#/colliders/0/path"), std::string::npos)
      << missing.error().message();
  EXPECT_NE(missing.error().expected.find("PLY"), std::string::npos);
  std::filesystem::remove_all(dir);
}

// Scene errors name the JSON pointer: a triangle index past the vertices, an unknown key, an
// inward-facing surface for "inside", a growing dynamic sphere, a mass for a kinematic one.
TEST(SimMeshCollider, SceneErrorsNameThePointer) {
  json j = plane_scene();
  j["colliders"][0]["triangles"][1][2] = 4;
  auto bad = compile_scene(j, "s.json");
  ASSERT_FALSE(bad.has_value());
  EXPECT_EQ(bad.error().where, "s.json#/colliders/0/triangles/1/2");
  EXPECT_NE(bad.error().expected.find("[0, 4)"), std::string::npos) << bad.error().message();

  j = plane_scene();
  j["colliders"][0]["colour"] = "red";
  auto unknown = compile_scene(j, "s.json");
  ASSERT_FALSE(unknown.has_value());
  EXPECT_EQ(unknown.error().where, "s.json#/colliders/0/colour");

  j = plane_scene();
  j["colliders"][0]["inside"] = true;  // an open, flat mesh encloses nothing
  auto open = compile_scene(j, "s.json");
  ASSERT_FALSE(open.has_value());
  EXPECT_EQ(open.error().where, "s.json#/colliders/0/inside");

  j = plane_scene();
  j["colliders"][0]["vertices_um"][3] = {-50, 50};
  auto short_vertex = compile_scene(j, "s.json");
  ASSERT_FALSE(short_vertex.has_value());
  EXPECT_EQ(short_vertex.error().where, "s.json#/colliders/0/vertices_um/3");

  j = plane_scene();
  j["colliders"][0]["triangles"] = {{0, 1, 1}};
  auto degenerate = compile_scene(j, "s.json");
  ASSERT_FALSE(degenerate.has_value());
  EXPECT_EQ(degenerate.error().where, "s.json#/colliders/0/triangles");

  j = plane_scene();
  j["colliders"] = json::parse(
      R"([{"type": "sphere", "radius_um": 5, "dynamic": true, "volume_rate_um3_per_s": 10}])");
  auto grows = compile_scene(j, "s.json");
  ASSERT_FALSE(grows.has_value());
  EXPECT_EQ(grows.error().where, "s.json#/colliders/0/volume_rate_um3_per_s");

  j["colliders"] = json::parse(R"([{"type": "box", "min_um": [0, 0, 0], "max_um": [1, 1, 1],
                                    "mass_pg": 3}])");
  auto kinematic_mass = compile_scene(j, "s.json");
  ASSERT_FALSE(kinematic_mass.has_value());
  EXPECT_EQ(kinematic_mass.error().where, "s.json#/colliders/0/mass_pg");
}

// A moving cell hits a dynamic sphere (no gravity, no damping): the total linear momentum of
// the cell and the body is conserved to float round-off, the body moves off along the hit and
// the cell stays outside it.
TEST(SimRigidBody, DynamicSphereExchangesMomentumWithACell) {
  const Model model = compile(json::parse(R"({
    "boodle_scene": 1, "damping_per_s": 0,
    "cell_types": [{"name": "a", "max_clusters": 0}],
    "cells": [{"type": "a", "position_um": [-12, 0.5, 0], "velocity_um_per_s": [20, 0, 0]}],
    "colliders": [{"type": "sphere", "center_um": [0, 0, 0], "radius_um": 5, "dynamic": true,
                   "density_pg_per_um3": 1}]
  })"));
  ASSERT_TRUE(model.colliders[0].dynamic);
  EXPECT_NEAR(model.colliders[0].mass_pg, 4.0 / 3.0 * 3.14159265 * 125, 0.01);
  World world = make_world(model, 1);
  ASSERT_EQ(world.bodies.size(), 1u);
  ParallelFor pool(1);
  StepContext ctx{&pool};
  const auto p0 = linear_momentum(model, world);
  EXPECT_EQ(linear_momentum(world)[0], p0[0]);  // the body is at rest
  float min_gap = 1e30f;
  std::uint32_t max_contacts = 0;
  for (int s = 0; s < 90; ++s) {
    step(model, world, ctx);
    max_contacts = std::max(max_contacts, world.bodies.contacts[0]);
    const Particles& p = world.particles;
    for (std::size_t i = 0; i < p.size(); ++i) {
      const float d = std::hypot(p.x[i] - world.bodies.x[0], p.y[i] - world.bodies.y[0],
                                 p.z[i] - world.bodies.z[0]);
      min_gap = std::min(min_gap, d - 5 - p.radius_um[i]);
    }
  }
  EXPECT_GT(max_contacts, 0u);
  const auto p1 = linear_momentum(model, world);
  const double scale = std::abs(p0[0]);
  for (int a = 0; a < 3; ++a) EXPECT_NEAR(p1[a], p0[a], 2e-4 * scale) << a;
  EXPECT_GT(world.bodies.x[0], 2.0f);
  EXPECT_GT(world.bodies.vx[0], 1.0f);
  EXPECT_GT(linear_momentum(model, world)[0] - linear_momentum(world)[0], 0.2 * scale);
  EXPECT_GT(min_gap, -0.1f);  // the contact is a constraint, not a spring
}

// A dynamic box falls under gravity and comes to rest on cells that a kinematic floor holds:
// the cells carry the box's weight through their collider force.
TEST(SimRigidBody, DynamicBoxFallsOntoCells) {
  const Model model = compile(json::parse(R"({
    "boodle_scene": 1, "gravity_um_per_s2": [0, 0, -200], "damping_per_s": 5,
    "cell_types": [{"name": "a", "max_clusters": 0, "stiffness": 1}],
    "populate": [{"type": "a", "shape": "grid", "origin_um": [-5.5, -5.5, 5], "spacing_um": 11,
                  "counts": [2, 2, 1]}],
    "colliders": [{"type": "plane", "normal": [0, 0, 1], "offset_um": 0},
                  {"type": "box", "min_um": [-10, -10, 12], "max_um": [10, 10, 14], "dynamic": true,
                   "mass_pg": 100}]
  })"));
  World world = make_world(model, 1);
  ParallelFor pool(1);
  StepContext ctx{&pool};
  const float z0 = world.bodies.z[0];
  for (int s = 0; s < 300; ++s) step(model, world, ctx);
  EXPECT_LT(world.bodies.z[0], z0);         // it fell
  EXPECT_GT(world.bodies.z[0] - 1, 7.0f);   // onto the cells, not through them
  EXPECT_NEAR(world.bodies.vz[0], 0, 1.0);  // at rest
  double cells_mass = 0, force = 0;
  for (std::size_t i = 0; i < world.cells.size(); ++i) {
    cells_mass += model.types[0].density_pg_per_um3 * world.cells.rest_volume_um3[i];
    force += world.cells.collider_force[i];
  }
  // Each cell is pressed by the floor (its weight and its share of the box's) and the box.
  EXPECT_NEAR(force, 200 * (cells_mass + 100) + 200 * 100, 0.15 * 200 * (cells_mass + 200));
}

// Dynamic bodies fall under gravity onto kinematic colliders and rest on them: a box on a
// plane (its lowest face on it), a sphere on a two-triangle mesh floor (its centre one radius
// above it).
TEST(SimRigidBody, BodiesFallOntoStaticColliders) {
  const Model model = compile(json::parse(R"({
    "boodle_scene": 1, "gravity_um_per_s2": [0, 0, -500],
    "cell_types": [{"name": "a"}],
    "colliders": [{"type": "plane", "normal": [0, 0, 1], "offset_um": -5},
                  {"type": "box", "min_um": [-2, -3, 10], "max_um": [2, 3, 12], "dynamic": true},
                  {"type": "mesh", "translate_um": [100, 0, 0],
                   "vertices_um": [[-20, -20, 0], [20, -20, 0], [20, 20, 0], [-20, 20, 0]],
                   "triangles": [[0, 1, 2], [0, 2, 3]]},
                  {"type": "sphere", "center_um": [101, 2, 8], "radius_um": 3, "dynamic": true,
                   "velocity_um_per_s": [0, 0, 10]}]
  })"));
  World world = make_world(model, 1);
  ASSERT_EQ(world.bodies.size(), 2u);
  ParallelFor pool(1);
  StepContext ctx{&pool};
  for (int s = 0; s < 120; ++s) step(model, world, ctx);
  EXPECT_NEAR(world.bodies.z[0], -5 + 1, 1e-3);  // half height 1 above the plane
  EXPECT_NEAR(world.bodies.z[1], 3, 1e-3);       // radius 3 above the mesh floor at z = 0
  EXPECT_NEAR(world.bodies.x[1], 101, 1e-3);
  for (std::size_t k = 0; k < 2; ++k) EXPECT_NEAR(world.bodies.vz[k], 0, 1e-2) << k;
}

/// Cells in a closed mesh box with a dynamic sphere among them, under gravity: more particles
/// than one parallel chunk.
json busy_scene() {
  json j = json::parse(R"({
    "boodle_scene": 1, "gravity_um_per_s2": [0, 0, -300], "seed": 3,
    "cell_types": [{"name": "a", "max_clusters": 2}],
    "populate": [{"type": "a", "shape": "grid", "origin_um": [-22, -22, -30], "spacing_um": 11,
                  "counts": [5, 5, 3], "jitter_um": 0.5}],
    "colliders": [{"type": "sphere", "center_um": [0, 0, 12], "radius_um": 6, "dynamic": true,
                   "velocity_um_per_s": [5, 0, -20]}]
  })");
  json box = soup_json(box_soup(36));
  box["type"] = "mesh";
  box["inside"] = true;
  j["colliders"].push_back(box);
  return j;
}

TEST(SimRigidBody, MeshAndBodySceneIsDeterministicAcrossThreads) {
  const Model model = compile(busy_scene());
  auto run = [&](int threads) {
    World world = make_world(model, 7);
    EXPECT_GT(world.particles.size(), 4096u);
    ParallelFor pool(threads);
    StepContext ctx{&pool};
    std::uint32_t contacts = 0;
    for (int s = 0; s < 40; ++s) {
      step(model, world, ctx);
      contacts = std::max(contacts, world.bodies.contacts[0]);
    }
    EXPECT_GT(contacts, 0u) << "the body should land on the cells";
    return state_hash(world).hex();
  };
  const std::string one = run(1);
  EXPECT_EQ(one, run(2));
}

}  // namespace
}  // namespace boodle::sim
