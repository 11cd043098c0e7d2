// Runs the real CLI: `boodle report` and `boodle export --best` on a tiny optimisation run, and
// their errors.
#include <gtest/gtest.h>

#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>

#include "cli_util.hpp"
#include "test_util.hpp"

namespace boodle {
namespace {

namespace fs = std::filesystem;
using boodle::testing::boodle_cli;
using boodle::testing::TempDir;

std::string read_text(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

/// The mock experiment cut to targets at 1, 2 and 3 s and 2 generations of 4 genomes.
void write_experiment(const fs::path& file) {
  nlohmann::json e = nlohmann::json::parse(
      read_text(std::string(BOODLE_SOURCE_DIR) + "/scenes/mock-experiment.json"));
  e["scene"] = std::string(BOODLE_SOURCE_DIR) + "/scenes/mock-experiment-scene.json";
  for (std::size_t k = 0; k < 3; ++k) e["targets"][k]["time_s"] = k + 1;
  e["ga"]["population"] = 4;
  e["ga"]["generations"] = 2;
  e["fitness"]["samples"] = 500;
  std::ofstream(file) << e.dump(2);
}

TEST(ReportCli, ReportAndExportBest) {
  const TempDir dir("report-cli");
  const std::string project = (dir / "demo" / "project").string();
  auto r = boodle_cli("demo-project --out " + (dir / "demo").string() + " --size 48 --threads 1",
                      dir.path());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  write_experiment(dir / "exp.json");
  r = boodle_cli("optimise " + (dir / "exp.json").string() + " --project " + project +
                     " --run tiny --particles 1 --threads 1",
                 dir.path());
  ASSERT_EQ(r.exit_code, 0) << r.err;

  r = boodle_cli("report tiny --project " + project + " --out " + (dir / "r.html").string(),
                 dir.path());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("wrote " + (dir / "r.html").string()), std::string::npos) << r.out;
  const std::string html = read_text(dir / "r.html");
  EXPECT_NE(html.find("<h1>Run tiny</h1>"), std::string::npos);
  EXPECT_NE(html.find("class=\"segments\""), std::string::npos);

  r = boodle_cli("export tiny --project " + project + " --best --every 60 --threads 2 --out " +
                     (dir / "best").string(),
                 dir.path());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("180 steps"), std::string::npos) << r.out;
  EXPECT_TRUE(fs::exists(dir / "best" / "sim.pvd"));

  // Errors: one line each, exit code 1.
  r = boodle_cli("report nope --project " + project + " --out " + (dir / "n.html").string(),
                 dir.path());
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("no run 'nope'"), std::string::npos) << r.err;
  r = boodle_cli("report tiny --project " + project + " --out " + (dir / "no" / "r.html").string(),
                 dir.path());
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("does not exist"), std::string::npos) << r.err;
  r = boodle_cli("export tiny --project " + project + " --out " + (dir / "x").string(), dir.path());
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("--best"), std::string::npos) << r.err;
}

}  // namespace
}  // namespace boodle
