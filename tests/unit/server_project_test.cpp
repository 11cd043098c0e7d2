// Group A of the API through Api::handle (no network): the project, a state's summary, voxel
// cloud, mesh and thumbnail (the binary layouts decoded here as a browser would), picking, the
// folder browser's roots and import as a job (with the cache on re-import), plus their errors.
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cstring>
#include <set>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "binary.hpp"
#include "boodle/server/api.hpp"
#include "tiny_phantom.hpp"

namespace boodle::server {
namespace {

namespace fs = std::filesystem;
using boodle::testing::imported_phantom;
using boodle::testing::TempDir;
using nlohmann::json;

Request get(std::string path, std::vector<std::pair<std::string, std::string>> query = {}) {
  return Request{"GET", std::move(path), std::move(query), "", ""};
}
Request post(std::string path, const std::string& body) {
  return Request{"POST", std::move(path), {}, body, "application/json"};
}

// ---- the binary layouts, read back field by field as docs/protocol.md describes them ----------

class ByteReader {
 public:
  explicit ByteReader(const std::string& bytes) : bytes_(bytes) {}
  std::string magic() {
    need(4);
    std::string m = bytes_.substr(at_, 4);
    at_ += 4;
    return m;
  }
  std::uint32_t u32() {
    need(4);
    std::uint32_t v = 0;
    for (int b = 0; b < 4; ++b)
      v |= static_cast<std::uint32_t>(static_cast<unsigned char>(bytes_[at_ + b])) << (8 * b);
    at_ += 4;
    return v;
  }
  float f32() {
    const std::uint32_t u = u32();
    float f;
    std::memcpy(&f, &u, 4);
    return f;
  }
  [[nodiscard]] std::size_t at() const { return at_; }
  [[nodiscard]] std::size_t left() const { return bytes_.size() - at_; }
  std::uint8_t u8() {
    need(1);
    return static_cast<std::uint8_t>(bytes_[at_++]);
  }

 private:
  void need(std::size_t n) const {
    if (at_ + n > bytes_.size()) throw std::runtime_error("truncated binary answer");
  }
  const std::string& bytes_;
  std::size_t at_ = 0;
};

struct DecodedCloud {
  std::uint32_t count = 0, total = 0, stride = 0;
  float grey_min = 0, grey_max = 0;
  std::vector<float> positions, grey;
  std::vector<std::uint32_t> voxels;
};

DecodedCloud decode_cloud(const std::string& bytes) {
  ByteReader r(bytes);
  DecodedCloud c;
  EXPECT_EQ(r.magic(), "BCLD");
  EXPECT_EQ(r.u32(), 1u);
  c.count = r.u32();
  c.total = r.u32();
  c.grey_min = r.f32();
  c.grey_max = r.f32();
  c.stride = r.u32();
  EXPECT_EQ(r.u32(), 0u);
  EXPECT_EQ(r.at(), kCloudHeaderBytes);
  EXPECT_EQ(r.left(), std::size_t{c.count} * 20);
  for (std::uint32_t i = 0; i < 3 * c.count; ++i) c.positions.push_back(r.f32());
  for (std::uint32_t i = 0; i < c.count; ++i) c.grey.push_back(r.f32());
  for (std::uint32_t i = 0; i < c.count; ++i) c.voxels.push_back(r.u32());
  return c;
}

preprocess::TriangleMesh decode_mesh(const std::string& bytes) {
  ByteReader r(bytes);
  EXPECT_EQ(r.magic(), "BMSH");
  EXPECT_EQ(r.u32(), 1u);
  const std::uint32_t v = r.u32(), t = r.u32();
  EXPECT_EQ(r.at(), kMeshHeaderBytes);
  EXPECT_EQ(r.left(), 12 * (std::size_t{v} + t));
  preprocess::TriangleMesh m;
  for (std::uint32_t i = 0; i < v; ++i) m.vertices_um.push_back({r.f32(), r.f32(), r.f32()});
  for (std::uint32_t i = 0; i < t; ++i) m.triangles.push_back({r.u32(), r.u32(), r.u32()});
  return m;
}

app::Thumbnail decode_image(const std::string& bytes) {
  ByteReader r(bytes);
  EXPECT_EQ(r.magic(), "BIMG");
  EXPECT_EQ(r.u32(), 1u);
  app::Thumbnail image;
  image.width = r.u32();
  image.height = r.u32();
  EXPECT_EQ(r.at(), kImageHeaderBytes);
  EXPECT_EQ(r.left(), std::size_t{image.width} * image.height);
  while (r.left() > 0) image.pixels.push_back(r.u8());
  return image;
}

TEST(ServerBinary, EncodersWriteTheDocumentedLayouts) {
  app::VoxelCloudView cloud;
  cloud.total = 5;
  cloud.stride = 2;
  cloud.grey_min = -3.5F;
  cloud.grey_max = 9.25F;
  cloud.positions_um = {1, 2, 3, 4, 5, 6, 7, 8, 9};
  cloud.grey = {-3.5F, 0.5F, 9.25F};
  cloud.voxels = {0, 2, 4};
  const std::string bytes = encode_cloud(cloud);
  ASSERT_EQ(bytes.size(), 32u + 3 * 20);
  EXPECT_EQ(bytes.substr(0, 4), "BCLD");
  const auto c = decode_cloud(bytes);
  EXPECT_EQ(c.count, 3u);
  EXPECT_EQ(c.total, 5u);
  EXPECT_EQ(c.stride, 2u);
  EXPECT_EQ(c.grey_min, -3.5F);
  EXPECT_EQ(c.grey_max, 9.25F);
  EXPECT_EQ(c.positions, cloud.positions_um);
  EXPECT_EQ(c.grey, cloud.grey);
  EXPECT_EQ(c.voxels, cloud.voxels);

  preprocess::TriangleMesh mesh;
  mesh.vertices_um = {{0, 0, 0}, {1.5F, 0, 0}, {0, 2, -1}};
  mesh.triangles = {{0, 1, 2}};
  const auto m = decode_mesh(encode_mesh(mesh));
  EXPECT_EQ(m.vertices_um, mesh.vertices_um);
  EXPECT_EQ(m.triangles, mesh.triangles);
  EXPECT_EQ(encode_mesh({}).size(), kMeshHeaderBytes);

  app::Thumbnail image{"s", 3, 2, {0, 1, 2, 253, 254, 255}};
  const auto i = decode_image(encode_image(image));
  EXPECT_EQ(i.width, 3u);
  EXPECT_EQ(i.height, 2u);
  EXPECT_EQ(i.pixels, image.pixels);
}

// ---- the routes on the shared imported phantom (state "ph #0") --------------------------------

class ServerProject : public ::testing::Test {
 protected:
  static ApiOptions options() {
    ApiOptions o;
    o.project = imported_phantom().project;
    o.allowed_roots = {imported_phantom().dir.path()};
    o.threads = 1;
    return o;
  }
  json get_json(const std::string& path, int status = 200) {
    auto r = api_.handle(get(path));
    EXPECT_EQ(r.status, status) << path << ": " << r.body;
    EXPECT_EQ(r.content_type, "application/json");
    return json::parse(r.body);
  }
  json summary() { return get_json("/api/v1/states/ph/0"); }
  Api api_{options()};
};

TEST_F(ServerProject, ProjectAnswersTheCatalogue) {
  const auto j = get_json("/api/v1/project");
  EXPECT_EQ(j["project"], imported_phantom().project.string());
  EXPECT_TRUE(j["exists"]);
  ASSERT_EQ(j["catalogue"]["series"].size(), 1u);
  EXPECT_EQ(j["catalogue"]["series"][0]["name"], "ph");
  EXPECT_EQ(j["catalogue"]["series"][0]["states"][0]["index"], 0);
}

TEST_F(ServerProject, StateAnswersItsRecordAndItsScansFigures) {
  const auto s = summary();
  EXPECT_EQ(s["series"], "ph");
  EXPECT_EQ(s["index"], 0);
  EXPECT_EQ(s["name"], "ph #0");
  EXPECT_GT(s["voxels"].get<std::size_t>(), 1000u);
  EXPECT_EQ(s["voxels"], s["stats"]["kept_voxels"]);
  EXPECT_GT(s["mesh"]["triangles"].get<std::size_t>(), 100u);
  EXPECT_EQ(s["grid"]["size"].size(), 3u);
  EXPECT_EQ(s["grid"]["axes"].size(), 3u);
  EXPECT_LT(s["grey"]["min"].get<double>(), s["grey"]["max"].get<double>());
  for (int a = 0; a < 3; ++a)
    EXPECT_LT(s["bounds_um"]["min"][a].get<double>(), s["bounds_um"]["max"][a].get<double>());
}

TEST_F(ServerProject, AnUnknownStateIs404NamingItAndABadIndexIs400) {
  for (const char* route : {"", "/cloud", "/mesh", "/thumbnail"}) {
    const auto e = get_json(std::string("/api/v1/states/ph/9") + route, 404);
    EXPECT_EQ(e["error"]["code"], "not_found");
    EXPECT_NE(e["error"]["message"].get<std::string>().find("ph #9"), std::string::npos) << route;
  }
  const auto bad = get_json("/api/v1/states/ph/first", 400);
  EXPECT_EQ(bad["error"]["where"], "path {index}");
}

TEST_F(ServerProject, TheCloudMatchesTheStatesVoxelsAndGreyRange) {
  const auto s = summary();
  auto r = api_.handle(get("/api/v1/states/ph/0/cloud"));
  ASSERT_EQ(r.status, 200) << r.body;
  EXPECT_EQ(r.content_type, "application/octet-stream");
  const auto c = decode_cloud(r.body);
  EXPECT_EQ(c.total, s["voxels"].get<std::uint32_t>());
  EXPECT_EQ(c.count, c.total);  // below the default 1 000 000 points: every voxel
  EXPECT_EQ(c.stride, 1u);
  EXPECT_EQ(c.grey_min, *std::min_element(c.grey.begin(), c.grey.end()));
  EXPECT_EQ(c.grey_max, *std::max_element(c.grey.begin(), c.grey.end()));
  EXPECT_EQ(c.grey_min, s["grey"]["min"].get<float>());
  EXPECT_EQ(c.grey_max, s["grey"]["max"].get<float>());

  auto sub = api_.handle(get("/api/v1/states/ph/0/cloud", {{"max_points", "100"}}));
  ASSERT_EQ(sub.status, 200);
  const auto d = decode_cloud(sub.body);
  EXPECT_EQ(d.stride, (c.total + 99) / 100);
  EXPECT_LE(d.count, 100u);
  for (std::uint32_t i = 0; i < d.count; ++i) {
    ASSERT_EQ(d.voxels[i], i * d.stride);
    EXPECT_EQ(d.grey[i], c.grey[d.voxels[i]]);
    EXPECT_EQ(d.positions[3 * i], c.positions[3 * d.voxels[i]]);
  }
  const auto bad =
      json::parse(api_.handle(get("/api/v1/states/ph/0/cloud", {{"max_points", "0"}})).body);
  EXPECT_EQ(bad["error"]["where"], "query ?max_points");
}

TEST_F(ServerProject, MeshAndThumbnailDecode) {
  const auto s = summary();
  auto r = api_.handle(get("/api/v1/states/ph/0/mesh"));
  ASSERT_EQ(r.status, 200);
  const auto m = decode_mesh(r.body);
  EXPECT_EQ(m.vertices_um.size(), s["mesh"]["vertices"].get<std::size_t>());
  EXPECT_EQ(m.triangles.size(), s["mesh"]["triangles"].get<std::size_t>());
  for (const auto& t : m.triangles)
    for (auto v : t) ASSERT_LT(v, m.vertices_um.size());

  auto thumb = api_.handle(get("/api/v1/states/ph/0/thumbnail", {{"size", "48"}, {"axis", "y"}}));
  ASSERT_EQ(thumb.status, 200) << thumb.body;
  const auto image = decode_image(thumb.body);
  EXPECT_EQ(std::max(image.width, image.height), 48u);
  EXPECT_EQ(*std::max_element(image.pixels.begin(), image.pixels.end()), 255);
  const auto normal = decode_image(api_.handle(get("/api/v1/states/ph/0/thumbnail")).body);
  EXPECT_EQ(std::max(normal.width, normal.height), 96u);
  for (auto query :
       std::vector<std::pair<std::string, std::string>>{{"size", "2"}, {"axis", "w"}}) {
    auto e = api_.handle(get("/api/v1/states/ph/0/thumbnail", {query}));
    EXPECT_EQ(e.status, 400);
    EXPECT_EQ(json::parse(e.body)["error"]["where"], "query ?" + query.first);
  }
}

TEST_F(ServerProject, PickHitsTheTopmostVoxelFromAboveAndMissesPointingAway) {
  const auto s = summary();
  const auto c = decode_cloud(api_.handle(get("/api/v1/states/ph/0/cloud")).body);
  ASSERT_GT(c.count, 0u);
  // The voxel with the largest z is the first tissue a ray straight down its column meets.
  std::uint32_t top = 0;
  for (std::uint32_t i = 1; i < c.count; ++i)
    if (c.positions[3 * i + 2] > c.positions[3 * top + 2]) top = i;
  const double x = c.positions[3 * top], y = c.positions[3 * top + 1], z = c.positions[3 * top + 2];
  const json state = {{"series", "ph"}, {"index", 0}};
  auto down = api_.handle(post(
      "/api/v1/pick",
      json{{"state", state}, {"origin_um", {x, y, z + 1000}}, {"direction", {0, 0, -2}}}.dump()));
  ASSERT_EQ(down.status, 200) << down.body;
  const auto hit = json::parse(down.body);
  ASSERT_TRUE(hit["hit"]);
  EXPECT_EQ(hit["voxel"], c.voxels[top]);
  EXPECT_EQ(hit["grey"].get<float>(), c.grey[top]);
  EXPECT_EQ(hit["position_um"][2].get<float>(), static_cast<float>(z));
  ASSERT_EQ(s["grid"]["axes"], json({{1.0, 0.0, 0.0}, {0.0, 1.0, 0.0}, {0.0, 0.0, 1.0}}));
  const double half_voxel = s["grid"]["spacing_um"][2].get<double>() / 2;
  EXPECT_NEAR(hit["distance_um"].get<double>(), 1000 - half_voxel, 1e-3);

  auto up = api_.handle(post(
      "/api/v1/pick",
      json{{"state", state}, {"origin_um", {x, y, z + 1000}}, {"direction", {0, 0, 1}}}.dump()));
  ASSERT_EQ(up.status, 200);
  const auto miss = json::parse(up.body);
  EXPECT_FALSE(miss["hit"]);
  EXPECT_TRUE(miss["voxel"].is_null());
}

TEST_F(ServerProject, PickRefusesBadBodiesNamingTheField) {
  struct Case {
    std::string body, where;
  };
  const std::string state = R"("state": {"series": "ph", "index": 0})";
  for (const auto& [body, where] : std::vector<Case>{
           {"{not json", "request body"},
           {"[1]", "request body"},
           {"{" + state + R"(, "origin_um": [0, 0, 0]})", "request body#/direction"},
           {"{" + state + R"(, "origin_um": [0, 0], "direction": [0, 0, 1]})",
            "request body#/origin_um"},
           {"{" + state + R"(, "origin_um": [0, 0, 0], "direction": [0, 0, 0]})",
            "request body#/direction"},
           {"{" + state + R"(, "origin_um": [0, 0, 0], "direction": [0, 0, 1], "radius": 2})",
            "request body#/radius"},
           {R"({"state": {"series": "ph"}, "origin_um": [0, 0, 0], "direction": [0, 0, 1]})",
            "request body#/state/index"},
       }) {
    auto r = api_.handle(post("/api/v1/pick", body));
    EXPECT_EQ(r.status, 400) << body;
    const auto e = json::parse(r.body)["error"];
    EXPECT_EQ(e["where"], where) << body;
    EXPECT_FALSE(e["message"].get<std::string>().empty());
  }
  auto unknown = api_.handle(post(
      "/api/v1/pick",
      R"({"state": {"series": "ph", "index": 4}, "origin_um": [0, 0, 0], "direction": [0, 0, 1]})"));
  EXPECT_EQ(unknown.status, 404);
  EXPECT_NE(unknown.body.find("ph #4"), std::string::npos);
}

TEST_F(ServerProject, BrowseListsInsideTheRootsAndRefusesOutside) {
  const auto& t = imported_phantom();
  const auto root = get_json("/api/v1/browse");
  EXPECT_EQ(root["path"], fs::canonical(t.dir.path()).string());
  EXPECT_TRUE(root["parent"].is_null());
  std::vector<std::string> names;
  for (const auto& e : root["entries"]) names.push_back(e["name"]);
  EXPECT_EQ(names, (std::vector<std::string>{"phantom", "project"}));
  EXPECT_EQ(root["entries"][0]["kind"], "dir");

  auto r = api_.handle(get("/api/v1/browse", {{"path", (t.dir / "phantom").string()}}));
  ASSERT_EQ(r.status, 200) << r.body;
  const auto phantom = json::parse(r.body);
  EXPECT_EQ(phantom["parent"], fs::canonical(t.dir.path()).string());
  bool nrrd = false;
  for (const auto& e : phantom["entries"]) nrrd = nrrd || e["format"] == "nrrd";
  EXPECT_TRUE(nrrd) << phantom.dump();

  auto outside = api_.handle(get("/api/v1/browse", {{"path", "/"}}));
  EXPECT_EQ(outside.status, 400);
  const auto e = json::parse(outside.body)["error"];
  EXPECT_NE(e["what"].get<std::string>().find("'/'"), std::string::npos);
  EXPECT_NE(e["expected"].get<std::string>().find(fs::canonical(t.dir.path()).string()),
            std::string::npos);
}

// ---- import as a job, into a fresh project -----------------------------------------------------

json wait_for_job(Api& api, const std::string& id) {
  for (int i = 0; i < 2400; ++i) {
    const auto status = json::parse(api.handle(get("/api/v1/jobs/" + id)).body);
    if (status["state"] != "running") return status;
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  ADD_FAILURE() << "job " << id << " still running after 120 s";
  return {};
}

std::string start_import(Api& api, const json& body) {
  auto r = api.handle(post("/api/v1/import", body.dump()));
  EXPECT_EQ(r.status, 202) << r.body;
  return json::parse(r.body).value("job", "");
}

TEST(ServerImport, RefusesBadFieldsAndPathsOutsideTheRoots) {
  const auto& t = imported_phantom();
  TempDir dir("import");
  Api api({dir / "project", {t.dir.path()}, 1});
  const std::string source = t.source().string();
  struct Case {
    json body;
    std::string where;
  };
  for (const auto& [body, where] : std::vector<Case>{
           {{{"series", "s"}, {"index", 0}}, "request body#/path"},
           {{{"path", "/etc/passwd"}, {"series", "s"}, {"index", 0}}, "request body#/path"},
           {{{"path", source}, {"index", 0}}, "request body#/series"},
           {{{"path", source}, {"series", "s"}, {"index", -1}}, "request body#/index"},
           {{{"path", source}, {"series", "s"}, {"index", 0.5}}, "request body#/index"},
           {{{"path", source}, {"series", "s"}, {"index", 0}, {"downsample", 3}},
            "request body#/downsample"},
           {{{"path", source}, {"series", "s"}, {"index", 0}, {"downsample", 1.1}},
            "request body#/downsample"},
           {{{"path", source}, {"series", "s"}, {"index", 0}, {"replace", "yes"}},
            "request body#/replace"},
           {{{"path", source}, {"series", "s"}, {"index", 0}, {"classes", 2}},
            "request body#/classes"},
       }) {
    auto r = api.handle(post("/api/v1/import", body.dump()));
    EXPECT_EQ(r.status, 400) << body.dump();
    EXPECT_EQ(json::parse(r.body)["error"]["where"], where) << body.dump();
  }
  auto not_json = api.handle(post("/api/v1/import", "path=x"));
  EXPECT_EQ(not_json.status, 400);
  EXPECT_NE(
      json::parse(not_json.body)["error"]["message"].get<std::string>().find("not valid JSON"),
      std::string::npos);
  EXPECT_EQ(json::parse(api.handle(get("/api/v1/jobs")).body).size(), 0u);  // none started
}

TEST(ServerImport, RunsAsAJobWithStageEventsAndReimportIsCached) {
  const auto& t = imported_phantom();
  TempDir dir("import");
  Api api({dir / "project", {t.dir.path()}, 1});
  auto events = api.hub().subscribe(nullptr);
  const json body = {{"path", t.source().string()},
                     {"series", "s"},
                     {"index", 0},
                     {"time_h", 12.5},
                     {"label", "first"},
                     {"downsample", 2.0}};
  const auto first = wait_for_job(api, start_import(api, body));
  ASSERT_EQ(first["state"], "done") << first.dump();
  EXPECT_EQ(first["kind"], "import");
  EXPECT_FALSE(first["result"]["cached"]);
  EXPECT_EQ(first["result"]["series"], "s");
  EXPECT_GT(first["result"]["kept_voxels"].get<std::int64_t>(), 0);
  std::set<std::string> stages;
  while (auto m = events->next()) {
    const auto e = json::parse(*m->data);
    if (e["type"] == "job" && !e["stage"].get<std::string>().empty()) stages.insert(e["stage"]);
  }
  EXPECT_GE(stages.size(), 4u);  // one per pipeline stage at least

  auto state = api.handle(get("/api/v1/states/s/0"));
  ASSERT_EQ(state.status, 200) << state.body;
  const auto s = json::parse(state.body);
  EXPECT_EQ(s["time_h"], 12.5);
  EXPECT_EQ(s["label"], "first");
  EXPECT_EQ(s["voxels"], first["result"]["kept_voxels"]);

  json again = body;
  again["index"] = 1;
  const auto second = wait_for_job(api, start_import(api, again));
  ASSERT_EQ(second["state"], "done") << second.dump();
  EXPECT_TRUE(second["result"]["cached"]);
  const auto project = json::parse(api.handle(get("/api/v1/project")).body);
  EXPECT_EQ(project["catalogue"]["series"][0]["states"].size(), 2u);
}

// The dialogue's segmentation settings: checked field by field, then used by the pipeline (the
// given thresholds are the ones it segments with, and a changed setting is a new cache key).
TEST(ServerImport, TakesTheSegmentationSettingsOfTheDialogue) {
  const auto& t = imported_phantom();
  TempDir dir("import");
  Api api({dir / "project", {t.dir.path()}, 1});
  const json base = {{"path", t.source().string()}, {"series", "s"}, {"index", 0}};
  struct Case {
    json fields;
    std::string where;
  };
  for (const auto& [fields, where] : std::vector<Case>{
           {{{"tissue_classes", 0}}, "request body#/tissue_classes"},
           {{{"tissue_classes", 5}}, "request body#/tissue_classes"},
           {{{"filter", "gauss"}}, "request body#/filter"},
           {{{"thresholds", {900, "x"}}}, "request body#/thresholds/1"},
           {{{"thresholds", {1900, 900}}}, "request body#/thresholds"},
           {{{"min_component_voxels", -1}}, "request body#/min_component_voxels"},
       }) {
    json body = base;
    body.update(fields);
    auto r = api.handle(post("/api/v1/import", body.dump()));
    EXPECT_EQ(r.status, 400) << body.dump();
    EXPECT_EQ(json::parse(r.body)["error"]["where"], where) << body.dump() << r.body;
  }

  json otsu = base;
  otsu.update({{"filter", "none"}, {"tissue_classes", 1}, {"min_component_voxels", 0}});
  const auto first = wait_for_job(api, start_import(api, otsu));
  ASSERT_EQ(first["state"], "done") << first.dump();
  const auto& found = first["result"]["thresholds"];
  ASSERT_EQ(found.size(), 1u) << first.dump();
  json given = base;
  given.update({{"index", 1}, {"filter", "none"}, {"thresholds", {found[0].get<double>() + 1}}});
  const auto second = wait_for_job(api, start_import(api, given));
  ASSERT_EQ(second["state"], "done") << second.dump();
  EXPECT_FALSE(second["result"]["cached"]);
  EXPECT_EQ(second["result"]["thresholds"], json::array({found[0].get<double>() + 1}));
}

TEST(ServerImport, ARealCtSeriesImportsAndItsCloudDecodes) {
  const fs::path real = boodle::testing::real_data("");
  if (!fs::exists(real / "dicom-ct-philips")) GTEST_SKIP() << "no real data at " << real;
  TempDir dir("import");
  Api api({dir / "project", {real}, 2});
  const auto job =
      wait_for_job(api, start_import(api, {{"path", (real / "dicom-ct-philips").string()},
                                           {"series", "ct"},
                                           {"index", 0},
                                           {"downsample", 2.2}}));
  ASSERT_EQ(job["state"], "done") << job.dump();
  EXPECT_EQ(job["result"]["input_voxels"].get<std::int64_t>(), 512LL * 512 * 6);
  auto r = api.handle(get("/api/v1/states/ct/0/cloud", {{"max_points", "20000"}}));
  ASSERT_EQ(r.status, 200) << r.body;
  const auto c = decode_cloud(r.body);
  EXPECT_EQ(c.total, job["result"]["kept_voxels"].get<std::uint32_t>());
  EXPECT_EQ(c.stride, (c.total + 19999) / 20000);
  EXPECT_EQ(c.count, (c.total + c.stride - 1) / c.stride);
  EXPECT_LE(c.count, 20000u);
  // HU: the series spans -1024..770; the filtered, downsampled tissue stays inside.
  EXPECT_GE(c.grey_min, -1024.0F);
  EXPECT_LE(c.grey_max, 770.0F);
  EXPECT_LT(c.grey_min, c.grey_max);
  for (float g : c.grey) {
    ASSERT_GE(g, c.grey_min);
    ASSERT_LE(g, c.grey_max);
  }
  const auto s = json::parse(api.handle(get("/api/v1/states/ct/0")).body);
  EXPECT_EQ(s["grey"]["min"].get<float>(), c.grey_min);
  EXPECT_EQ(s["stats"]["source_format"], "dicom");
}

}  // namespace
}  // namespace boodle::server
