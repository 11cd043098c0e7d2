// Runs the real CLI on behaviour graphs: `boodle graph check` (summary, errors with node ids,
// --json) and `boodle graph dot`.
#include <gtest/gtest.h>

#include <fstream>
#include <nlohmann/json.hpp>

#include "cli_util.hpp"
#include "test_util.hpp"

namespace boodle {
namespace {

using boodle::testing::boodle_cli;
using boodle::testing::TempDir;
namespace fs = std::filesystem;

const std::string kTable1 = std::string(BOODLE_SOURCE_DIR) + "/scenes/graphs/table1.json";

TEST(GraphCli, ChecksTheTable1Graph) {
  const TempDir dir("graph-cli-ok");
  const auto r = boodle_cli("graph check " + kTable1, dir.path());
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find(": ok"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("instructions"), std::string::npos) << r.out;
  const auto j = boodle_cli("graph check " + kTable1 + " --json", dir.path());
  ASSERT_EQ(j.exit_code, 0) << j.err;
  const auto out = nlohmann::json::parse(j.out);
  EXPECT_TRUE(out["ok"].get<bool>());
  EXPECT_GT(out["nodes"].get<int>(), 10);
  EXPECT_GT(out["instructions"].get<int>(), 0);
  EXPECT_GT(out["genes"].size(), 5u);
}

TEST(GraphCli, ErrorsNameTheNode) {
  const TempDir dir("graph-cli-bad");
  const fs::path bad = dir.path() / "bad.json";
  std::ofstream(bad) << R"({"boodle_graph": 1, "nodes": [{"id": "ok", "type": "die"},
    {"id": "lonely", "type": "threshold"}]})";
  const auto r = boodle_cli("graph check " + bad.string(), dir.path());
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("node 'lonely', port 'x'"), std::string::npos) << r.err;
  const auto j = boodle_cli("graph check " + bad.string() + " --json", dir.path());
  EXPECT_EQ(j.exit_code, 1);
  const auto out = nlohmann::json::parse(j.out);
  EXPECT_FALSE(out["ok"].get<bool>());
  EXPECT_EQ(out["error"]["node"], "lonely");
  EXPECT_NE(out["error"]["where"].get<std::string>().find("#/nodes/1"), std::string::npos);
  std::ofstream(bad) << R"({"boodle_graph": 7, "nodes": []})";
  const auto v = boodle_cli("graph check " + bad.string(), dir.path());
  EXPECT_EQ(v.exit_code, 1);
  EXPECT_NE(v.err.find("version 7"), std::string::npos) << v.err;
  const auto missing = boodle_cli("graph check " + (dir.path() / "none.json").string(), dir.path());
  EXPECT_EQ(missing.exit_code, 1);
}

TEST(GraphCli, ChecksAPopulationGraph) {
  const TempDir dir("graph-cli-pop");
  const std::string file = std::string(BOODLE_SOURCE_DIR) + "/scenes/graphs/population_demo.json";
  const auto r = boodle_cli("graph check " + file, dir.path());
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("population graph, 6 nodes"), std::string::npos) << r.out;
  const auto j = boodle_cli("graph check " + file + " --json", dir.path());
  ASSERT_EQ(j.exit_code, 0) << j.err;
  EXPECT_EQ(nlohmann::json::parse(j.out)["kind"], "population");
  const fs::path bad = dir.path() / "bad.json";
  std::ofstream(bad) << R"({"boodle_graph": 1, "kind": "population", "nodes": [
    {"id": "t", "type": "cell_type", "params": {"type": "skip"}}, {"id": "go", "type": "grow"},
    {"id": "place", "type": "place"}], "edges": [{"from": ["t", "out"], "to": ["place", "type"]}]})";
  const auto e = boodle_cli("graph check " + bad.string() + " --json", dir.path());
  EXPECT_EQ(e.exit_code, 1);
  const auto out = nlohmann::json::parse(e.out);
  EXPECT_EQ(out["error"]["node"], "go");
  EXPECT_NE(out["error"]["what"].get<std::string>().find("population graph"), std::string::npos);
}

TEST(GraphCli, DrawsGraphviz) {
  const TempDir dir("graph-cli-dot");
  const auto r = boodle_cli("graph dot " + kTable1, dir.path());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(r.out.rfind("digraph", 0), 0u) << r.out;
  EXPECT_NE(r.out.find(" -> "), std::string::npos);
  EXPECT_EQ(r.out.back(), '\n');
}

}  // namespace
}  // namespace boodle
