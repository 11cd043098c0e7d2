// The scene spec (Spec -> Model -> World): compile checks a spec built in code as it checks a
// scene file, a genome-style edit compiles to the model of the equivalent JSON, the optimisable
// parameters, stored states and the tissue collider through the spec, the lifted limits.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "boodle/sim/scene.hpp"
#include "boodle/sim/spec.hpp"
#include "boodle/sim/state_cells.hpp"
#include "boodle/sim/step.hpp"

namespace boodle::sim {
namespace {

using json = nlohmann::json;

/// A valid two-type spec built in code: a field, cells, a plane.
SceneSpec small_spec() {
  SceneSpec s;
  s.damping_per_s = 5;
  FieldSpec f;
  f.name = "m";
  f.dims = {8, 8, 8};
  s.fields.push_back(f);
  CellTypeSpec a;
  a.name = "a";
  a.particles = 1;
  a.stress_division = true;
  a.emission_rate = 5;
  a.behaviours.push_back({"migration", {{"speed_um_per_s", 2, ""}}});
  CellTypeSpec b = a;
  b.name = "b";
  b.behaviours.clear();
  s.cell_types = {a, b};
  s.cells.push_back({"a", {0, 0, 0}, {0, 0, 0}, 0});
  s.cells.push_back({"b", {9, 0, 0}, {0, 0, 0}, 0});
  ColliderSpec plane;
  plane.kind = ColliderKind::kPlane;
  plane.normal = {0, 0, 2};
  plane.offset_um = -20;
  s.colliders.push_back(plane);
  return s;
}

Error compile_error(const SceneSpec& s) {
  auto m = compile(s);
  EXPECT_FALSE(m.has_value());
  return m ? Error{} : m.error();
}

Hash128 hash_after(const Model& m, int steps) {
  World w = make_world(m, 3);
  ParallelFor pool(1);
  StepContext ctx{&pool};
  for (int i = 0; i < steps; ++i) step(m, w, ctx);
  return state_hash(w);
}

TEST(SimSpec, ASpecBuiltInCodeCompiles) {
  auto m = compile(small_spec());
  ASSERT_TRUE(m.has_value()) << m.error().message();
  EXPECT_EQ(m->types.size(), 2u);
  EXPECT_EQ(m->cells.size(), 2u);
  EXPECT_EQ(m->cells[1].type, 1u);
  EXPECT_FLOAT_EQ(m->colliders[0].normal[2], 1.0f);  // normalised by compile
  EXPECT_FLOAT_EQ(m->instance(0, "migration")->params[param::migration::kSpeed], 2.0f);
  EXPECT_EQ(m->max_cells, Model{}.max_cells);  // one default for scenes and models
}

TEST(SimSpec, ABadTable1ValueIsRefusedNamingTheField) {
  SceneSpec s = small_spec();
  s.cell_types[1].stiffness = 2;
  const Error e = compile_error(s);
  EXPECT_EQ(e.where, "spec#/cell_types/1/stiffness");
  EXPECT_EQ(e.what, "value 2 is out of range");
  EXPECT_EQ(e.expected, "a number in [0.01, 1]");
  s = small_spec();
  s.origin = "genome 7";
  s.cell_types[0].max_clusters = 40;
  EXPECT_EQ(compile_error(s).where, "genome 7#/cell_types/0/max_clusters");
}

TEST(SimSpec, AnUnstableDiffusionIsRefused) {
  SceneSpec s = small_spec();
  s.fields[0].diffusion_um2_per_s = 1e9;
  s.fields[0].spacing_um = 1;
  const Error e = compile_error(s);
  EXPECT_EQ(e.where, "spec#/fields/0/diffusion_um2_per_s");
  EXPECT_EQ(e.expected, "diffusion_um2_per_s * dt_s / spacing_um^2 <= 1500");
}

TEST(SimSpec, AReactionAcrossGridsIsRefused) {
  SceneSpec s = small_spec();
  FieldSpec g = s.fields[0];
  g.name = "g";
  g.dims = {4, 8, 8};
  s.fields.push_back(g);
  s.reactions.push_back({"m", "g", std::nullopt, 1});
  const Error e = compile_error(s);
  EXPECT_EQ(e.where, "spec#/reactions/0/b");
  EXPECT_NE(e.what.find("not on the grid"), std::string::npos) << e.message();
  s.reactions[0] = {"m", "nope", std::nullopt, 1};
  EXPECT_EQ(compile_error(s).where, "spec#/reactions/0/b");
}

TEST(SimSpec, NamesMustResolveAndBeUnique) {
  SceneSpec s = small_spec();
  s.cells[0].type = "c";
  EXPECT_EQ(compile_error(s).where, "spec#/cells/0/type");
  s = small_spec();
  s.cell_types[1].name = "a";
  EXPECT_EQ(compile_error(s).what, "duplicate cell type 'a'");
  s = small_spec();
  s.cell_types[0].behaviours[0].set("speeed", 1);
  EXPECT_EQ(compile_error(s).where, "spec#/cell_types/0/behaviours/0/speeed");
  s = small_spec();
  s.cell_types[0].behaviours.push_back({"stress_division", {}});
  EXPECT_NE(compile_error(s).what.find("enabled twice"), std::string::npos);
}

TEST(SimSpec, ColliderPastTheLimitIsRefusedInSpecAndModel) {
  SceneSpec s = small_spec();
  while (s.colliders.size() <= kMaxColliders) s.colliders.push_back(s.colliders[0]);
  const Error e = compile_error(s);
  EXPECT_EQ(e.where, "spec#/colliders");
  EXPECT_EQ(e.expected, "at most 16 colliders");
  // A Model edited in code is refused by compile_model, never truncated by step.
  auto m = compile(small_spec());
  ASSERT_TRUE(m.has_value());
  while (m->colliders.size() <= kMaxColliders) m->colliders.push_back(m->colliders[0]);
  auto r = compile_model(*m);
  ASSERT_FALSE(r.has_value());
  EXPECT_NE(r.error().expected.find("16"), std::string::npos);
}

TEST(SimSpec, PopulationGeneratorsExpandAtCompile) {
  SceneSpec s = small_spec();
  PopulateSpec grid;
  grid.type = "b";
  grid.shape = PopulateShape::kGrid;
  grid.counts = {3, 2, 1};
  grid.spacing_um = 12;
  s.populate.push_back(grid);
  auto m = compile(s);
  ASSERT_TRUE(m.has_value()) << m.error().message();
  EXPECT_EQ(m->cells.size(), 8u);
  s.max_cells = 5;
  EXPECT_EQ(compile_error(s).where, "spec#/populate/0/counts");
}

const char* kGenomeScene = R"({
  "boodle_scene": 1, "damping_per_s": 5, "dt_s": 0.02, "substeps": 2,
  "fields": [{"name": "m", "dims": [8, 8, 8], "spacing_um": 5, "diffusion_um2_per_s": 20}],
  "cell_types": [{"name": "epithelium", "particles": 1, "stiffness": 0.5,
                  "stress_division": true, "emission_rate": 3,
                  "behaviours": [{"name": "migration", "speed_um_per_s": 1}]}],
  "populate": [{"type": "epithelium", "shape": "grid", "counts": [3, 3, 2],
                "spacing_um": 11, "jitter_um": 1}]
})";

TEST(SimSpec, AGenomeEditCompilesToTheModelOfTheEquivalentJson) {
  auto spec = read_scene_spec(json::parse(kGenomeScene), "test");
  ASSERT_TRUE(spec.has_value()) << spec.error().message();
  const std::string t = "cell_types/epithelium/";
  ASSERT_TRUE(set_parameter(*spec, t + "stiffness", 0.8));
  ASSERT_TRUE(set_parameter(*spec, t + "cohesion_distance", 70));
  ASSERT_TRUE(set_parameter(*spec, t + "stress_level", 1.45));
  ASSERT_TRUE(set_parameter(*spec, t + "morphogen_reactivity", 1));
  ASSERT_TRUE(set_parameter(*spec, t + "morphogen_reaction", 1));
  ASSERT_TRUE(set_parameter(*spec, t + "behaviours/migration/speed_um_per_s", 2.5));
  ASSERT_TRUE(set_parameter(*spec, t + "behaviours/migration/persistence_s", 4));
  EXPECT_EQ(*get_parameter(*spec, t + "stiffness"), 0.8);
  EXPECT_EQ(*get_parameter(*spec, t + "behaviours/migration/bias"), 0);  // the default
  auto edited = compile(*spec);
  ASSERT_TRUE(edited.has_value()) << edited.error().message();

  json j = json::parse(kGenomeScene);
  json& type = j["cell_types"][0];
  type["stiffness"] = 0.8;
  type["cohesion_distance"] = 70;
  type["stress_level"] = 1.45;
  type["morphogen_reactivity"] = true;
  type["morphogen_reaction"] = "repulsion";
  type["behaviours"][0]["speed_um_per_s"] = 2.5;
  type["behaviours"][0]["persistence_s"] = 4;
  auto from_json = compile_scene(j, "test");
  ASSERT_TRUE(from_json.has_value()) << from_json.error().message();

  const CellType& a = edited->types[0];
  const CellType& b = from_json->types[0];
  EXPECT_EQ(a.stiffness, b.stiffness);
  EXPECT_EQ(a.edge_compliance, b.edge_compliance);
  EXPECT_EQ(a.cohesion_distance_um, b.cohesion_distance_um);
  ASSERT_EQ(a.behaviours.size(), b.behaviours.size());
  for (std::size_t i = 0; i < a.behaviours.size(); ++i) {
    EXPECT_EQ(a.behaviours[i].behaviour, b.behaviours[i].behaviour);
    EXPECT_EQ(a.behaviours[i].params, b.behaviours[i].params);
  }
  EXPECT_FLOAT_EQ(edited->instance(0, "chemotaxis")->params[param::chemotaxis::kAttraction], 0);
  ASSERT_EQ(edited->cells.size(), from_json->cells.size());
  EXPECT_EQ(edited->cells.back().position_um, from_json->cells.back().position_um);
  EXPECT_EQ(hash_after(*edited, 5).hex(), hash_after(*from_json, 5).hex());
  // A value out of range is compile's to refuse, naming the field.
  ASSERT_TRUE(set_parameter(*spec, t + "stress_level", 2));
  EXPECT_EQ(compile_error(*spec).where, "test#/cell_types/0/stress_level");
}

TEST(SimSpec, OptimisableParametersListTable1PerTypeWithThePapersRanges) {
  const SceneSpec s = small_spec();
  const std::vector<SpecParameter> params = optimisable_parameters(s);
  auto find = [&](const std::string& path) -> const SpecParameter* {
    for (const SpecParameter& p : params) {
      if (p.path == path) return &p;
    }
    return nullptr;
  };
  struct Range {
    const char* key;
    SpecParameterKind kind;
    double min, max;
  };
  const Range table1[] = {
      {"cohesion_distance", SpecParameterKind::kReal, 54, 85},
      {"cohesion_threshold", SpecParameterKind::kReal, 43, 58},
      {"stiffness", SpecParameterKind::kReal, 0.01, 1},
      {"max_clusters", SpecParameterKind::kInteger, 1, 16},
      {"stress_division", SpecParameterKind::kBool, 0, 1},
      {"stress_level", SpecParameterKind::kReal, 1.2, 1.5},
      {"bidirectional_division", SpecParameterKind::kBool, 0, 1},
      {"chemical_division", SpecParameterKind::kBool, 0, 1},
      {"division_signal_strength", SpecParameterKind::kReal, 5, 36},
      {"emission_rate", SpecParameterKind::kReal, 0, 127},
      {"morphogen_reactivity", SpecParameterKind::kBool, 0, 1},
      {"morphogen_reaction", SpecParameterKind::kChoice, 0, 1},
  };
  for (const char* type : {"a", "b"}) {
    for (const Range& r : table1) {
      const SpecParameter* p = find(std::string("cell_types/") + type + "/" + r.key);
      ASSERT_NE(p, nullptr) << type << " " << r.key;
      EXPECT_EQ(p->kind, r.kind) << r.key;
      EXPECT_EQ(p->min, r.min) << r.key;
      EXPECT_EQ(p->max, r.max) << r.key;
    }
  }
  EXPECT_EQ(find("cell_types/a/stress_division")->value, 1);
  EXPECT_EQ(find("cell_types/a/emission_rate")->value, 5);
  // The behaviours list adds its genes (ParamSpec::gene), not bias_x or fields.
  const SpecParameter* speed = find("cell_types/a/behaviours/migration/speed_um_per_s");
  ASSERT_NE(speed, nullptr);
  EXPECT_EQ(speed->value, 2);
  EXPECT_EQ(speed->max, 1000);
  EXPECT_EQ(find("cell_types/a/behaviours/migration/bias_x"), nullptr);
  EXPECT_EQ(find("cell_types/b/behaviours/migration/speed_um_per_s"), nullptr);
  EXPECT_EQ(params.size(), 2 * std::size(table1) + 3);  // migration: speed, persistence, bias
  // Every listed parameter reads back and writes.
  SceneSpec edit = s;
  for (const SpecParameter& p : params) {
    auto v = get_parameter(edit, p.path);
    ASSERT_TRUE(v.has_value()) << p.path;
    EXPECT_EQ(*v, p.value) << p.path;
    EXPECT_TRUE(set_parameter(edit, p.path, p.min).has_value()) << p.path;
  }
  EXPECT_FALSE(set_parameter(edit, "cell_types/c/stiffness", 1).has_value());
  EXPECT_FALSE(set_parameter(edit, "cell_types/a/radius_um", 1).has_value());
  EXPECT_FALSE(set_parameter(edit, "cell_types/a/behaviours/growth/rate_per_s", 1).has_value());
  EXPECT_FALSE(set_parameter(edit, "cell_types/a/behaviours/migration/field", 1).has_value());
  EXPECT_FALSE(set_parameter(edit, "fields/m/diffusion", 1).has_value());
}

/// A closed, outward cube of side 2h centred at the origin.
MeshFile cube(float h) {
  MeshFile m;
  for (int k = 0; k < 8; ++k)
    m.vertices_um.push_back({k & 1 ? h : -h, k & 2 ? h : -h, k & 4 ? h : -h});
  m.triangles = {{0, 2, 1}, {1, 2, 3}, {4, 5, 6}, {5, 7, 6}, {0, 1, 4}, {1, 5, 4},
                 {2, 6, 3}, {3, 6, 7}, {0, 4, 2}, {2, 4, 6}, {1, 3, 5}, {3, 7, 5}};
  return m;
}

TEST(SimSpec, AStoredStateWithItsTissueColliderCompilesThroughTheSpec) {
  const json scene = json::parse(R"({"boodle_scene": 1, "damping_per_s": 5,
      "cell_types": [{"name": "a", "particles": 1, "radius_um": 4}]})");
  auto spec = read_scene_spec(scene, "scene.json");
  ASSERT_TRUE(spec.has_value());
  // A stored type as app::stored_type_spec reads it, and two stored cells.
  const json stored_type = {{"name", "stored"}, {"particles", 1}, {"radius_um", 3},
                            {"stiffness", 0.2}};
  auto type = read_cell_type_spec(stored_type, "p, state s, cell type 'stored'");
  ASSERT_TRUE(type.has_value()) << type.error().message();
  const std::vector<CellTypeSpec> types = {*type};
  std::vector<CellSpec> cells(2);
  cells[0].type = "a";
  cells[0].position_um = {1, 0, 0};
  cells[0].radius_um = 9;
  cells[1].type = "stored";
  cells[1].position_um = {-5, 0, 0};
  cells[1].radius_um = 2.5;
  auto model = compile_with_state(*spec, types, cells, "p, state s", cube(30));
  ASSERT_TRUE(model.has_value()) << model.error().message();
  ASSERT_EQ(model->colliders.size(), 1u);
  EXPECT_EQ(model->colliders[0].kind, ColliderKind::kMesh);
  EXPECT_TRUE(model->colliders[0].inside);
  EXPECT_GT(model->meshes[0].enclosed_volume_um3, 0);
  EXPECT_FLOAT_EQ(model->types[1].stiffness, 0.2f);
  EXPECT_EQ(model->cells[0].radius_um, 0);     // a scene type keeps the scene's radius
  EXPECT_EQ(model->cells[1].radius_um, 2.5f);  // a stored type its stored one

  // The same as the scene written out with the stored type, the cells (a scene type's cell
  // without its stored radius) and an inline mesh collider.
  json merged = scene;
  merged["cell_types"].push_back(stored_type);
  merged["cells"] = json::array(
      {{{"type", "a"}, {"position_um", {1, 0, 0}}},
       {{"type", "stored"}, {"position_um", {-5, 0, 0}}, {"radius_um", 2.5}}});
  const MeshFile c = cube(30);
  json tissue = {{"type", "mesh"},
                 {"inside", true},
                 {"vertices_um", json::array()},
                 {"triangles", json::array()}};
  for (const Vec3f& v : c.vertices_um) tissue["vertices_um"].push_back({v[0], v[1], v[2]});
  for (const auto& t : c.triangles) tissue["triangles"].push_back({t[0], t[1], t[2]});
  merged["colliders"] = json::array({tissue});
  auto reference = compile_scene(merged, "scene.json");
  ASSERT_TRUE(reference.has_value()) << reference.error().message();
  EXPECT_EQ(hash_after(*model, 4).hex(), hash_after(*reference, 4).hex());

  // An inward-facing surface is refused, and the error says it is the tissue collider.
  MeshFile inward = cube(30);
  for (auto& t : inward.triangles) std::swap(t[1], t[2]);
  auto bad = compile_with_state(*spec, types, cells, "p, state s", inward);
  ASSERT_FALSE(bad.has_value());
  EXPECT_EQ(bad.error().where, "scene.json#/colliders/0/inside");
  EXPECT_NE(bad.error().what.find("tissue surface"), std::string::npos) << bad.error().message();
  // The collider limit counts the tissue collider.
  SceneSpec full = *spec;
  ColliderSpec plane;
  plane.kind = ColliderKind::kPlane;
  full.colliders.assign(kMaxColliders, plane);
  auto over = compile_with_state(full, types, cells, "p, state s", cube(30));
  ASSERT_FALSE(over.has_value());
  EXPECT_EQ(over.error().where, "scene.json#/colliders");
}

TEST(SimSpec, StatsTotalEveryField) {
  SceneSpec s = small_spec();
  for (int f = 1; f < 6; ++f) {
    FieldSpec g = s.fields[0];
    g.name = "f" + std::to_string(f);
    g.production_per_s = static_cast<float>(f);
    s.fields.push_back(g);
  }
  auto m = compile(s);
  ASSERT_TRUE(m.has_value()) << m.error().message();
  World w = make_world(*m, 1);
  ParallelFor pool(1);
  StepContext ctx{&pool};
  step(*m, w, ctx);
  StepStats st;
  compute_stats(*m, w, st);
  ASSERT_EQ(st.field_total.size(), 6u);
  EXPECT_GT(st.field_total[5], st.field_total[4]);  // production 5 > 4, past the old 4 slots
  EXPECT_GT(st.field_total[4], 0);
}

void run_nothing(const BehaviourContext&, std::uint32_t) {}

TEST(SimSpec, TheRegistryChecksTheAccessFlags) {
  BehaviourRegistry r = BehaviourRegistry::builtin();
  // A division request from kAct would be dropped by the engine.
  auto late = r.add({"late", "", Phase::kAct, 0, kAccessDivision, {}, {}, run_nothing});
  ASSERT_FALSE(late.has_value());
  EXPECT_NE(late.error().what.find("kAct"), std::string::npos);
  EXPECT_FALSE(r.add({"f",
                      "",
                      Phase::kAct,
                      0,
                      kAccessVelocity,
                      {{"field", ParamKind::kField, 0, 255, 0, "", "", false}},
                      {},
                      run_nothing})
                   .has_value());
  EXPECT_FALSE(
      r.add({"attr", "", Phase::kAct, 0, 0, {}, {{"x", 0, OnDivision::kCopy, ""}}, run_nothing})
          .has_value());
  EXPECT_TRUE(r.add({"ok",
                     "",
                     Phase::kDecide,
                     kAccessMorphogen,
                     kAccessDivision,
                     {{"field", ParamKind::kField, 0, 255, 0, "", "", false}},
                     {},
                     run_nothing})
                  .has_value());
}

}  // namespace
}  // namespace boodle::sim
