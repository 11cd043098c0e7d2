// `boodle optimise` killed with -9 in the middle of a run, then `--resume`d, ends with the same
// history as a run that was never interrupted; `boodle runs list/show` and the CLI's errors.
#include <gtest/gtest.h>
#include <signal.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>
#include <thread>

#include "cli_util.hpp"
#include "test_util.hpp"
#include "optimise_test_util.hpp"

namespace boodle {
namespace {

namespace fs = std::filesystem;
using json = nlohmann::json;
using testing::boodle_cli;
using testing::TempDir;

json experiment_json() {
  return {
      {"boodle_experiment", 1},
      {"name", "cli"},
      {"scene", testing::mock_scene_path()},
      {"initial", {{"series", "phantom"}, {"index", 0}}},
      {"targets",
       {{{"series", "phantom"}, {"index", 1}, {"time_s", 0.5}, {"cells", 554}},
        {{"series", "phantom"}, {"index", 3}, {"time_s", 1.0}, {"cells", 1296}}}},
      {"genome", testing::frozen_morphogen_genome()},
      {"ga", {{"population", 4}, {"generations", 8}, {"tournament_size", 2}, {"seed", 5}}},
      {"fitness", {{"samples", 300}}}};
}

/// The generations of `run` without their timing fields.
json history(const fs::path& project, const std::string& run, const TempDir& dir) {
  const auto shown = boodle_cli("runs show " + run + " --project " + project.string() + " --json",
                                dir.path());
  EXPECT_EQ(shown.exit_code, 0) << shown.err;
  json g = json::parse(shown.out)["generations"];
  for (json& gen : g) {
    gen.erase("wall_s");
    for (json& genome : gen["genomes"]) genome.erase("wall_s");
  }
  return g;
}

std::int64_t generations_done(const fs::path& project, const std::string& run,
                              const TempDir& dir) {
  const auto list = boodle_cli("runs list --project " + project.string() + " --json", dir.path());
  if (list.exit_code != 0) return -1;
  for (const json& r : json::parse(list.out))
    if (r["name"] == run) return r["generations_done"].get<std::int64_t>();
  return -1;
}

TEST(OptimiseCli, KilledAndResumedEndsLikeAnUninterruptedRun) {
  const TempDir dir("optimise-cli");
  const fs::path project = dir / "demo" / "project";
  const auto built = boodle_cli("demo-project --out " + (dir / "demo").string() +
                                    " --size 48 --threads 1",
                                dir.path());
  ASSERT_EQ(built.exit_code, 0) << built.err;
  const fs::path exp = dir / "exp.json";
  std::ofstream(exp) << experiment_json().dump(2);
  const std::string common = " --project " + project.string() + " --particles 1 --threads 1";

  const auto whole = boodle_cli("optimise " + exp.string() + common + " --run whole", dir.path());
  ASSERT_EQ(whole.exit_code, 0) << whole.err;
  EXPECT_NE(whole.out.find("best"), std::string::npos);  // the generation table

  // Start the same run in the background and kill it (-9) once a generation is stored.
  const fs::path pid_file = dir / "pid";
  const std::string cmd = std::string(BOODLE_CLI) + " optimise " + exp.string() + common +
                          " --run killed > " + (dir / "killed.log").string() +
                          " 2>&1 & echo $! > " + pid_file.string();
  ASSERT_EQ(std::system(cmd.c_str()), 0);
  pid_t pid = 0;
  for (int i = 0; i < 100 && pid == 0; ++i) {  // bounded: 5 s
    std::ifstream(pid_file) >> pid;
    if (pid == 0) std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  ASSERT_GT(pid, 0);
  std::int64_t done = -1;
  for (int i = 0; i < 600 && done < 1; ++i) {  // bounded: 60 s
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
    done = generations_done(project, "killed", dir);
  }
  ASSERT_EQ(kill(pid, SIGKILL), 0);
  std::this_thread::sleep_for(std::chrono::milliseconds(200));
  done = generations_done(project, "killed", dir);
  ASSERT_GE(done, 1);
  if (done >= 8) GTEST_SKIP() << "the run finished before it could be killed";

  const auto resumed = boodle_cli("optimise --resume killed --project " + project.string() +
                                      " --threads 2",
                                  dir.path());
  ASSERT_EQ(resumed.exit_code, 0) << resumed.err;
  EXPECT_EQ(generations_done(project, "killed", dir), 8);
  EXPECT_EQ(history(project, "killed", dir).dump(), history(project, "whole", dir).dump());

  // Errors: a run that does not exist, and a name already used.
  const auto missing = boodle_cli("optimise --resume nope --project " + project.string(),
                                  dir.path());
  EXPECT_EQ(missing.exit_code, 1);
  EXPECT_NE(missing.err.find("no run 'nope'"), std::string::npos) << missing.err;
  const auto twice = boodle_cli("optimise " + exp.string() + common + " --run whole", dir.path());
  EXPECT_EQ(twice.exit_code, 1);
  EXPECT_NE(twice.err.find("already has a run 'whole'"), std::string::npos) << twice.err;
  const auto show = boodle_cli("runs show whole --project " + project.string(), dir.path());
  EXPECT_EQ(show.exit_code, 0);
  EXPECT_NE(show.out.find("8 generations"), std::string::npos) << show.out;
}

}  // namespace
}  // namespace boodle
