// The landmark, selection and cell routes (docs/protocol.md) through Api::handle, without a
// network, on a small real project: round trips, undo/redo, previews that store nothing, and the
// errors a UI toast shows (bad JSON, a missing or malformed field, an unknown name).
#include <gtest/gtest.h>

#include <filesystem>
#include <memory>
#include <string>

#include "app_test_util.hpp"
#include "boodle/server/api.hpp"

namespace boodle::server {
namespace {

using nlohmann::json;
using testing::Tiny;

constexpr const char* kState = "/api/v1/states/ph/0";

// One imported phantom (set "anatomy") and an API session on it, for the whole suite: each test
// names its own sets and selections, so they do not depend on each other's order.
class ServerEdit : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    tiny_ = std::make_unique<Tiny>();
    tiny_->import_with_landmarks();
    api_ = std::make_unique<Api>(ApiOptions{tiny_->project, {}, 1});
  }
  static void TearDownTestSuite() {
    api_.reset();
    tiny_.reset();
  }

  // The response to METHOD STATE+suffix with `body` (raw text).
  static Response call(const std::string& method, const std::string& suffix,
                       const std::string& body = "") {
    return api_->handle(Request{method, kState + suffix, {}, body, "application/json"});
  }
  // The JSON answer; fails the test unless the status is `status`.
  static json call_json(const std::string& method, const std::string& suffix,
                        const json& body = json::object(), int status = 200) {
    const Response r = call(method, suffix, body.dump());
    EXPECT_EQ(r.status, status) << method << " " << suffix << ": " << r.body;
    return json::parse(r.body);
  }
  // The error of a request that must fail with `status`.
  static json error_of(const std::string& method, const std::string& suffix,
                       const std::string& body, int status) {
    const Response r = call(method, suffix, body);
    EXPECT_EQ(r.status, status) << method << " " << suffix << ": " << r.body;
    const json j = json::parse(r.body);  // valid UTF-8 JSON, whatever the request held
    EXPECT_TRUE(j.contains("error")) << r.body;
    return j["error"];
  }
  static json first_landmark_position() {
    return call_json("GET", "/landmarks/anatomy")["landmarks"][0]["points_um"][0];
  }

  static inline std::unique_ptr<Tiny> tiny_;
  static inline std::unique_ptr<Api> api_;
};

TEST_F(ServerEdit, LandmarkSetsListGetImport) {
  const json sets = call_json("GET", "/landmarks");
  ASSERT_TRUE(sets.is_array());
  const std::size_t n = tiny_->manifest.stages[0].landmarks.size();
  bool found = false;
  for (const auto& s : sets) found = found || (s["name"] == "anatomy" && s["landmarks"] == n);
  EXPECT_TRUE(found) << sets.dump();
  const json set = call_json("GET", "/landmarks/anatomy");
  EXPECT_EQ(set["name"], "anatomy");
  EXPECT_EQ(set["landmarks"].size(), n);

  const json file = {{"path", tiny_->landmarks_file().string()}};
  const json imported = call_json("POST", "/landmarks/copy/import", file);
  EXPECT_EQ(imported["name"], "copy");
  EXPECT_EQ(imported["landmarks"], set["landmarks"]);
  EXPECT_TRUE(imported["warnings"].is_array());
  EXPECT_EQ(error_of("POST", "/landmarks/copy/import", file.dump(), 409)["code"], "conflict");
  call_json("POST", "/landmarks/copy/import", {{"path", file["path"]}, {"replace", true}});
}

// A landmark file is read only from inside the allowed roots (by default the project's parent
// folder), as the import dialogue's scan is: not an absolute path elsewhere, not a ".." escape.
TEST_F(ServerEdit, LandmarkImportRefusesAPathOutsideTheAllowedRoots) {
  const std::filesystem::path root = tiny_->project.parent_path();
  for (const std::filesystem::path& outside :
       {std::filesystem::path("/etc/boodle-e2e-landmarks.fcsv"),
        root / ".." / tiny_->landmarks_file().filename()}) {
    const json e = error_of("POST", "/landmarks/outside/import",
                            json{{"path", outside.string()}}.dump(), 400);
    EXPECT_EQ(e["code"], "invalid_argument") << e.dump();
    EXPECT_EQ(e["where"], "request body#/path") << e.dump();
    EXPECT_NE(e["what"].get<std::string>().find("outside the allowed folders"), std::string::npos)
        << e.dump();
  }
  // Nothing was stored under the set's name.
  for (const auto& s : call_json("GET", "/landmarks")) EXPECT_NE(s["name"], "outside");
}

TEST_F(ServerEdit, LandmarkEditsRoundTripAndUndoRedoRestoreTheSet) {
  const json at = first_landmark_position();
  // The set "edits" does not exist: its first add makes it.
  json r = call_json("POST", "/landmarks/edits/edit",
                     {{"op", "add"}, {"label", "tip"}, {"position_um", at}});
  ASSERT_EQ(r["set"]["landmarks"].size(), 1u);
  EXPECT_EQ(r["set"]["landmarks"][0]["label"], "tip");
  EXPECT_EQ(r["undo_depth"], 1);
  EXPECT_EQ(r["changed"], true);
  const json moved_to = {at[0].get<double>() + 5.0, at[1], at[2]};
  r = call_json("POST", "/landmarks/edits/edit",
                {{"op", "move"}, {"label", "tip"}, {"position_um", moved_to}});
  EXPECT_EQ(r["set"]["landmarks"][0]["points_um"][0], moved_to);
  r = call_json("POST", "/landmarks/edits/edit",
                {{"op", "rename"}, {"id", 1}, {"new_label", "apex"}});
  EXPECT_EQ(r["set"]["landmarks"][0]["label"], "apex");
  r = call_json("POST", "/landmarks/edits/edit", {{"op", "hide"}, {"all", true}});
  EXPECT_EQ(r["set"]["landmarks"][0]["visible"], false);
  r = call_json("POST", "/landmarks/edits/edit", {{"op", "show"}, {"label", "apex"}});
  EXPECT_EQ(r["set"]["landmarks"][0]["visible"], true);
  const json before = call_json(
      "POST", "/landmarks/edits/edit",
      {{"op", "add"}, {"label", "b"}, {"position_um", at}, {"description", "second"}})["set"];
  r = call_json("POST", "/landmarks/edits/edit", {{"op", "remove"}, {"label", "b"}});
  const json after = r["set"];
  EXPECT_EQ(after["landmarks"].size(), 1u);
  EXPECT_EQ(r["undo_depth"], 7);

  json undone = call_json("POST", "/landmarks/edits/undo");
  EXPECT_EQ(undone["set"], before);
  EXPECT_EQ(undone["redo_depth"], 1);
  EXPECT_EQ(call_json("GET", "/landmarks/edits"), before);
  json redone = call_json("POST", "/landmarks/edits/redo");
  EXPECT_EQ(redone["set"], after);
  EXPECT_EQ(redone["redo_depth"], 0);
  EXPECT_EQ(error_of("POST", "/landmarks/edits/redo", "", 400)["what"], "nothing to redo");

  // An add far outside the volume is kept, with a warning.
  r = call_json("POST", "/landmarks/edits/edit",
                {{"op", "add"}, {"label", "far"}, {"position_um", {5e5, 5e5, 5e5}}});
  ASSERT_EQ(r["warnings"].size(), 1u);
}

TEST_F(ServerEdit, SelectionsCreatePreviewGetDelete) {
  const std::size_t stored_before = call_json("GET", "/selections").size();
  const json sphere = {{"mode", "sphere"}, {"set", "anatomy"}, {"radius_um", 60}};
  json preview_body = sphere;
  preview_body["preview"] = true;
  const json preview = call_json("POST", "/selections", preview_body);
  ASSERT_GT(preview["voxels"].size(), 0u);
  EXPECT_EQ(preview["stats"]["voxel_count"], preview["voxels"].size());
  EXPECT_GT(preview["stats"]["mean_grey"].get<double>(), 0.0);
  EXPECT_EQ(call_json("GET", "/selections").size(), stored_before);  // nothing stored

  json ball = sphere;
  ball["name"] = "ball";
  const json info = call_json("POST", "/selections", ball);
  EXPECT_EQ(info["name"], "ball");
  EXPECT_EQ(info["stats"], preview["stats"]);
  EXPECT_FALSE(info.contains("voxels"));
  const json got = call_json("GET", "/selections/ball");
  EXPECT_EQ(got["voxels"], preview["voxels"]);
  EXPECT_EQ(call_json("GET", "/selections").size(), stored_before + 1);

  const json near = call_json("POST", "/selections",
                              {{"name", "near"},
                               {"mode", "knn"},
                               {"set", "anatomy"},
                               {"landmarks", {"apex", 2}},
                               {"k", 40}});
  const std::size_t near_count = near["stats"]["voxel_count"].get<std::size_t>();
  EXPECT_GE(near_count, 40u);
  const auto count = [&](const std::string& mode) {
    json j = call_json("POST", "/selections",
                       {{"name", mode}, {"mode", mode}, {"a", "ball"}, {"b", "near"}});
    return j["stats"]["voxel_count"].get<std::size_t>();
  };
  const std::size_t both = count("union"), common = count("intersection"),
                    only = count("difference");
  EXPECT_EQ(both, only + near_count);
  EXPECT_LE(common, near_count);
  const json pins = {{100, 100, 100}, {300, 100, 100}, {200, 300, 100}};
  const json prism = call_json(
      "POST", "/selections",
      {{"mode", "polygon"}, {"pins_um", pins}, {"view_dir", {0, 0, 1}}, {"preview", true}});
  EXPECT_EQ(prism["stats"]["voxel_count"], prism["voxels"].size());

  EXPECT_EQ(call_json("DELETE", "/selections/ball"), json({{"deleted", "ball"}}));
  const json missing = error_of("GET", "/selections/ball", "", 404);
  EXPECT_NE(missing["message"].get<std::string>().find("ball"), std::string::npos);
  error_of("DELETE", "/selections/ball", "", 404);
}

TEST_F(ServerEdit, CellsPlacePopulatePreviewAndRemove) {
  call_json("POST", "/selections",
            {{"name", "region"}, {"mode", "sphere"}, {"set", "anatomy"}, {"radius_um", 400}});
  call_json("POST", "/cells/remove", {{"all", true}});
  const json populate = {{"selection", "region"}, {"radius_um", 20}, {"seed", 3}};
  json preview_body = populate;
  preview_body["preview"] = true;
  const json preview = call_json("POST", "/populate", preview_body);
  const std::size_t n = preview["cells"].get<std::size_t>();
  ASSERT_GT(n, 0u);
  ASSERT_EQ(preview["preview_cells"].size(), n);
  EXPECT_EQ(preview["per_type"]["cell"], n);
  EXPECT_EQ(preview["cell_types"][0]["name"], "cell");
  EXPECT_TRUE(call_json("GET", "/cells").empty());  // nothing stored

  const json populated = call_json("POST", "/populate", populate);
  EXPECT_EQ(populated["cells"], n);
  EXPECT_EQ(populated["per_type"], preview["per_type"]);
  const json cells = call_json("GET", "/cells");
  ASSERT_EQ(cells.size(), n);
  for (std::size_t i = 0; i < n; ++i)
    EXPECT_EQ(cells[i]["position_um"], preview["preview_cells"][i]["position_um"]) << i;

  // Two types by grey value, as `boodle populate --rules` reads them.
  const json rules = {
      {"cell_types", {{{"name", "low"}, {"radius_um", 20}}, {{"name", "high"}, {"radius_um", 20}}}},
      {"ranges", {{{"max_grey", 1000}, {"type", "low"}}, {{"min_grey", 1000}, {"type", "high"}}}}};
  const json typed = call_json("POST", "/populate",
                               {{"selection", "region"}, {"rules", rules}, {"preview", true}});
  std::size_t typed_total = 0;
  for (const auto& [type, k] : typed["per_type"].items()) typed_total += k.get<std::size_t>();
  EXPECT_EQ(typed_total, typed["preview_cells"].size());

  const json marker =
      call_json("POST", "/cells", {{"type", "marker"}, {"radius_um", 5}, {"voxel", 0}});
  EXPECT_EQ(marker["manual"], true);
  call_json("POST", "/cells", {{"type", "marker"}, {"at_um", first_landmark_position()}});
  EXPECT_EQ(call_json("GET", "/cells").size(), n + 2);
  const Response markers =
      api_->handle(Request{"GET", std::string(kState) + "/cells", {{"type", "marker"}}, "", ""});
  EXPECT_EQ(json::parse(markers.body).size(), 2u);
  const json types = call_json("GET", "/cell-types");
  EXPECT_EQ(types.size(), 2u);

  EXPECT_EQ(call_json("POST", "/cells/remove", {{"ids", {marker["id"]}}})["removed"], 1);
  EXPECT_EQ(call_json("POST", "/cells/remove", {{"selection", "region"}})["removed"], n);
  EXPECT_EQ(call_json("POST", "/cells/remove", {{"all", true}})["removed"], 1);
}

TEST_F(ServerEdit, ErrorsNameTheFieldOrTheMissingThing) {
  json e = error_of("POST", "/selections", "{not json", 400);
  EXPECT_EQ(e["where"], "request body");
  EXPECT_FALSE(e["message"].get<std::string>().empty());
  e = error_of("POST", "/selections", R"({"mode": "sphere", "radius_um": 10})", 400);
  EXPECT_EQ(e["where"], "request body#/name");
  e = error_of("POST", "/selections", R"({"name": "x", "mode": "cube"})", 400);
  EXPECT_EQ(e["where"], "request body#/mode");
  EXPECT_NE(e["expected"].get<std::string>().find("difference"), std::string::npos);
  e = error_of("POST", "/selections", R"({"name": "x", "mode": "sphere"})", 400);
  EXPECT_EQ(e["where"], "request body#/radius_um");
  e = error_of("POST", "/selections", R"({"name": "x", "mode": "sphere", "radius_um": "big"})",
               400);
  EXPECT_EQ(e["where"], "request body#/radius_um");
  e = error_of("POST", "/selections",
               R"({"name": "x", "mode": "sphere", "radius_um": 9, "colour": 1})", 400);
  EXPECT_EQ(e["where"], "request body#/colour");
  e = error_of("POST", "/landmarks/anatomy/edit", R"({"label": "x"})", 400);
  EXPECT_EQ(e["where"], "request body#/op");
  e = error_of("POST", "/landmarks/anatomy/edit", R"({"op": "add", "label": "x"})", 400);
  EXPECT_EQ(e["where"], "request body#/position_um");
  e = error_of("POST", "/landmarks/anatomy/edit",
               R"({"op": "add", "label": "x", "position_um": [1, 2]})", 400);
  EXPECT_EQ(e["where"], "request body#/position_um");
  e = error_of("POST", "/cells", R"({"type": "cell"})", 400);
  EXPECT_EQ(e["where"], "request body#/at_um");
  e = error_of("POST", "/populate",
               R"({"selection": "s", "rules": {"cell_types": [{"name": "a", "radius_um": -1}]}})",
               400);
  EXPECT_EQ(e["where"].get<std::string>().rfind("request body#/rules/cell_types/0", 0), 0u)
      << e.dump();

  // Unknown state, set, selection: 404 naming them.
  const Response no_state =
      api_->handle(Request{"GET", "/api/v1/states/ph/7/landmarks", {}, "", ""});
  EXPECT_EQ(no_state.status, 404);
  EXPECT_NE(no_state.body.find("ph #7"), std::string::npos);
  const Response bad_index = api_->handle(Request{"GET", "/api/v1/states/ph/x/cells", {}, "", ""});
  EXPECT_EQ(bad_index.status, 400);
  EXPECT_NE(bad_index.body.find("'x'"), std::string::npos);
  for (const auto& [method, suffix] :
       std::vector<std::pair<std::string, std::string>>{{"GET", "/landmarks/nope"},
                                                        {"POST", "/landmarks/nope/undo"},
                                                        {"GET", "/selections/nope"}}) {
    e = error_of(method, suffix, "", 404);
    EXPECT_NE(e["message"].get<std::string>().find("nope"), std::string::npos) << e.dump();
  }
  e = error_of("POST", "/populate", R"({"selection": "nope"})", 404);
  EXPECT_NE(e["message"].get<std::string>().find("nope"), std::string::npos);

  // Not UTF-8: a label in the body is refused as JSON; a name in the path is answered in JSON.
  e = error_of("POST", "/landmarks/anatomy/edit",
               "{\"op\": \"add\", \"label\": \"\xff\xfe\", \"position_um\": [0, 0, 0]}", 400);
  EXPECT_EQ(e["where"], "request body");
  error_of("GET", "/landmarks/\xff", "", 404);
  EXPECT_EQ(call_json("GET", "/landmarks/anatomy")["landmarks"].size(),
            tiny_->manifest.stages[0].landmarks.size());
}

}  // namespace
}  // namespace boodle::server
