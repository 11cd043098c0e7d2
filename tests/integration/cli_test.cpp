// Runs the real CLI: import of every format, the cache, bad input, crash consistency, exports.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <chrono>
#include <cstdio>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <thread>

#include "boodle/io/mesh_io.hpp"
#include "boodle/phantom/phantom.hpp"
#include "boodle/store/project.hpp"
#include "cli_util.hpp"
#include "test_util.hpp"

namespace boodle {
namespace {

using boodle::testing::real_data;
using boodle::testing::TempDir;
namespace fs = std::filesystem;

using Run = boodle::testing::CliRun;
using boodle::testing::boodle_cli;

std::string last_line(const std::string& s) {
  std::string t = s;
  while (!t.empty() && t.back() == '\n') t.pop_back();
  const auto nl = t.rfind('\n');
  return nl == std::string::npos ? t : t.substr(nl + 1);
}

// A small phantom shared by the tests in this file (48³ voxels keeps ASan runs quick).
const fs::path& small_phantom() {
  static const fs::path dir = [] {
    const fs::path d = fs::temp_directory_path() / ("boodle-cli-phantom-" + std::to_string(getpid()));
    phantom::PhantomOptions o;
    o.size = 48;
    auto m = phantom::write_phantom(d, o);
    EXPECT_TRUE(m) << m.error().message();
    return d;
  }();
  return dir;
}

class CliTest : public ::testing::Test {
 protected:
  static void TearDownTestSuite() {
    std::error_code ec;
    fs::remove_all(small_phantom(), ec);
  }
};

TEST_F(CliTest, EveryCommandHasHelpWithExamples) {
  TempDir dir("cli");
  auto top = boodle_cli("--help", dir.path());
  EXPECT_EQ(top.exit_code, 0);
  for (const char* command : {"phantom", "import", "info", "export-scan", "demo"}) {
    EXPECT_NE(top.out.find(command), std::string::npos) << command;
    auto help = boodle_cli(std::string(command) + " --help", dir.path());
    EXPECT_EQ(help.exit_code, 0) << command;
    EXPECT_NE(help.out.find("Examples"), std::string::npos) << command;
  }
  auto explain = boodle_cli("import --explain", dir.path());
  EXPECT_EQ(explain.exit_code, 0);
  for (const char* stage : {"filter", "segment", "components", "downsample", "outliers", "mesh"}) {
    EXPECT_NE(explain.out.find(stage), std::string::npos) << stage;
  }
}

TEST_F(CliTest, ImportsEveryPhantomFormatWithTheCache) {
  TempDir dir("cli");
  const auto project = dir / "project";
  auto manifest = phantom::read_manifest(small_phantom() / "phantom.json");
  ASSERT_TRUE(manifest) << manifest.error().message();
  for (const auto& stage : manifest->stages) {
    const std::string args = "import " + (small_phantom() / stage.path).string() + " --project " +
                             project.string() + " --series chick --index " +
                             std::to_string(stage.index) + " --time-h " +
                             std::to_string(stage.time_h) + " --classes 2 --json";
    auto r = boodle_cli(args, dir.path());
    ASSERT_EQ(r.exit_code, 0) << stage.path << ": " << r.err;
    const auto j = nlohmann::json::parse(r.out);
    EXPECT_FALSE(j["cached"].get<bool>());
    // The kept tissue matches the phantom's ground truth.
    EXPECT_NEAR(j["tissue_volume_um3"].get<double>() / stage.tissue_volume_um3, 1.0, 0.08)
        << stage.path;
    EXPECT_GE(j["components_removed"].get<int>(), 1) << "the detached blob and speckles";
    // Progress went to stderr, stage by stage.
    EXPECT_NE(r.err.find("[segment]"), std::string::npos);
  }
  auto info = boodle_cli("info --project " + project.string() + " --json", dir.path());
  ASSERT_EQ(info.exit_code, 0) << info.err;
  const auto catalogue = nlohmann::json::parse(info.out);
  ASSERT_EQ(catalogue["series"].size(), 1u);
  EXPECT_EQ(catalogue["series"][0]["name"], "chick");
  ASSERT_EQ(catalogue["series"][0]["states"].size(), 4u);
  EXPECT_EQ(catalogue["series"][0]["states"][2]["time_h"].get<double>(), 24.0);

  // The same data and parameters again: a cache hit, no processing.
  const auto stage1 = (small_phantom() / manifest->stages[1].path).string();
  auto again = boodle_cli("import " + stage1 + " --project " + project.string() +
                              " --series chick --index 1 --classes 2 --json",
                          dir.path());
  ASSERT_EQ(again.exit_code, 0) << again.err;
  EXPECT_TRUE(nlohmann::json::parse(again.out)["cached"].get<bool>());
  EXPECT_NE(again.err.find("no processing"), std::string::npos);
  EXPECT_EQ(again.err.find("[filter]"), std::string::npos);
  // The same data into a new index reuses the scan too.
  auto reuse = boodle_cli("import " + stage1 + " --project " + project.string() +
                              " --series copy --index 0 --classes 2 --json",
                          dir.path());
  ASSERT_EQ(reuse.exit_code, 0) << reuse.err;
  EXPECT_TRUE(nlohmann::json::parse(reuse.out)["cached"].get<bool>());
  // Different parameters: a new entry.
  auto other = boodle_cli("import " + stage1 + " --project " + project.string() +
                              " --series copy --index 1 --classes 2 --downsample 2.0 --json",
                          dir.path());
  ASSERT_EQ(other.exit_code, 0) << other.err;
  const auto o = nlohmann::json::parse(other.out);
  EXPECT_FALSE(o["cached"].get<bool>());
  EXPECT_NE(o["scan_id"], nlohmann::json::parse(reuse.out)["scan_id"]);

  // Human-readable listing.
  auto table = boodle_cli("info --project " + project.string(), dir.path());
  EXPECT_EQ(table.exit_code, 0);
  EXPECT_NE(table.out.find("series chick: 4 state(s)"), std::string::npos) << table.out;
}

std::string catalogue_dump(const fs::path& project) {
  auto p = store::Project::open(project, store::OpenMode::kOpenExisting);
  if (!p) return "no project";
  auto c = p->list();
  if (!c) return c.error().message();
  return store::to_json(*c).dump();
}

TEST_F(CliTest, BadInputGivesOneClearLineAndChangesNothing) {
  TempDir dir("cli");
  const auto project = dir / "project";
  const auto stage1 = (small_phantom() / "stage1.nrrd").string();
  ASSERT_EQ(boodle_cli("import " + stage1 + " --project " + project.string() + " --index 0",
                       dir.path())
                .exit_code,
            0);
  const std::string before = catalogue_dump(project);
  {
    std::ofstream(dir / "junk.nrrd") << "NRRD0004\ntype: short\ndimension: 3\nsizes: 9 9 9\n"
                                        "encoding: raw\n\nshort";
    std::ofstream(dir / "notes.txt") << "hello";
  }
  struct Case {
    std::string args, fragment;
  };
  const std::vector<Case> cases = {
      {"import " + (dir / "missing.nii.gz").string() + " --index 1", "no such file"},
      {"import " + (dir / "junk.nrrd").string() + " --index 1", "junk.nrrd"},
      {"import " + (dir / "notes.txt").string() + " --index 1", "unrecognised file format"},
      {"import " + stage1 + " --index 1 --downsample 3.0", "between 1.2 and 2.2"},
      {"import " + stage1 + " --index 1 --downsample 1.0", "between 1.2 and 2.2"},
      {"import " + (small_phantom() / "stage2.nii.gz").string() + " --index 0",
       "already has a state at index 0"},
      // Issue 11: a name that is not UTF-8 (a Latin-1 'é') would have failed inside the store's
      // JSON as an internal error; every argument is checked first.
      {"import " + stage1 + " --index 1 --series caf\xE9", "not valid UTF-8 (byte 0xE9 at offset 3)"},
      {"landmarks add --series default --index 0 --label caf\xE9 --at 1,2,3", "caf\\xE9"},
  };
  for (const auto& c : cases) {
    auto r = boodle_cli(c.args + " --project " + project.string(), dir.path());
    EXPECT_NE(r.exit_code, 0) << c.args;
    EXPECT_NE(r.err.find("boodle: error: "), std::string::npos) << r.err;
    EXPECT_NE(last_line(r.err).find(c.fragment), std::string::npos) << r.err;
    EXPECT_NE(last_line(r.err).find("expected"), std::string::npos) << r.err;
    EXPECT_EQ(catalogue_dump(project), before) << c.args;
  }
  // A failed import into a new project does not even create it.
  auto r = boodle_cli("import " + (dir / "junk.nrrd").string() + " --index 0 --project " +
                          (dir / "fresh").string(),
                      dir.path());
  EXPECT_NE(r.exit_code, 0);
  EXPECT_FALSE(fs::exists(dir / "fresh"));
  // Info on a folder that is not a project.
  auto info = boodle_cli("info --project " + (dir / "nowhere").string(), dir.path());
  EXPECT_NE(info.exit_code, 0);
  EXPECT_NE(info.err.find("not a Boodle project"), std::string::npos) << info.err;
}

// Regressions of issue 11, through the real CLI: headers that crashed ITK (NDims = 0), hung it
// (NDims = 1e308) or made it allocate 175 TB (a NRRD size of 2^32 + 1) end with exit code 1
// and one error line naming the file, never a signal, and leave the project as it was. The
// memory budget is the user's to set with --max-memory.
TEST_F(CliTest, HostileHeadersExitOneWithOneLineAndChangeNothing) {
  TempDir dir("cli");
  const auto project = dir / "project";
  // The project holds stage 2; stage 1 (NRRD) is not in its cache, so its import reads it.
  const auto stage1 = (small_phantom() / "stage1.nrrd").string();
  const std::string imported = "import " + (small_phantom() / "stage2.nii.gz").string();
  ASSERT_EQ(boodle_cli(imported + " --index 0 --project " + project.string(), dir.path()).exit_code,
            0);
  const std::string before = catalogue_dump(project);
  {
    const std::string local =
        "BinaryData = True\nElementType = MET_UCHAR\nElementDataFile = LOCAL\n";
    std::ofstream(dir / "ndims0.mha") << "NDims = 0\nDimSize = 4 4 4\n" << local
                                      << std::string(64, '\0');
    std::ofstream(dir / "ndims1e308.mha") << "NDims = 1e308\nDimSize = 4 4 4\n" << local
                                          << std::string(64, '\0');
    std::ofstream(dir / "wrap.nrrd") << "NRRD0004\ntype: short\ndimension: 3\n"
                                        "sizes: 4294967297 100 200\nencoding: raw\n\n";
  }
  struct Case {
    std::string args, fragment;
  };
  const std::vector<Case> cases = {
      {"import " + (dir / "ndims0.mha").string(), "'NDims' is '0'"},
      {"import " + (dir / "ndims1e308.mha").string(), "'NDims' is '1e308'"},
      {"import " + (dir / "wrap.nrrd").string(), "4294967297"},
      {"import " + stage1 + " --max-memory 0.000001", "budget of 0.0 GB"},
      {"import " + stage1 + " --max-memory -2", "--max-memory"},
  };
  for (const auto& c : cases) {
    const auto start = std::chrono::steady_clock::now();
    auto r = boodle_cli(c.args + " --index 1 --project " + project.string(), dir.path());
    const double seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    EXPECT_EQ(r.exit_code, 1) << c.args << "\n" << r.err;  // -1: killed by a signal
    EXPECT_LT(seconds, 30.0) << c.args;
    const std::string line = last_line(r.err);
    EXPECT_EQ(line.rfind("boodle: error: ", 0), 0u) << r.err;
    EXPECT_EQ(r.err.find("boodle: error: "), r.err.rfind("boodle: error: ")) << r.err;
    EXPECT_NE(line.find(c.fragment), std::string::npos) << r.err;
    EXPECT_NE(line.find("expected"), std::string::npos) << r.err;
    EXPECT_EQ(catalogue_dump(project), before) << c.args;
  }
  // Raised, the budget lets the same file through.
  auto raised = boodle_cli("import " + stage1 + " --max-memory 64 --index 1 --project " +
                               project.string(),
                           dir.path());
  EXPECT_EQ(raised.exit_code, 0) << raised.err;
}

TEST_F(CliTest, KilledImportLeavesAConsistentProject) {
  TempDir dir("cli");
  const auto project = dir / "project";
  const auto stage3 = (small_phantom() / "stage3.tif").string();
  const auto stage1 = (small_phantom() / "stage1.nrrd").string();
  ASSERT_EQ(boodle_cli("import " + stage1 + " --project " + project.string() + " --index 0",
                       dir.path())
                .exit_code,
            0);
  // Kill imports at several points of their run, from reading to committing.
  int index = 1;
  for (int delay_ms : {30, 150, 400, 800, 1500, 2500}) {
    const pid_t pid = fork();
    ASSERT_GE(pid, 0);
    if (pid == 0) {
      const std::string idx = std::to_string(index);
      const std::string proj = project.string();
      execl(BOODLE_CLI, BOODLE_CLI, "import", stage3.c_str(), "--project", proj.c_str(),
            "--index", idx.c_str(), "--downsample", delay_ms % 2 == 0 ? "1.3" : "1.7",
            static_cast<char*>(nullptr));
      _exit(127);
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(delay_ms));
    kill(pid, SIGKILL);
    int status = 0;
    waitpid(pid, &status, 0);
    auto p = store::Project::open(project, store::OpenMode::kOpenExisting);
    ASSERT_TRUE(p) << p.error().message();
    auto integrity = p->check_integrity(store::BlobCheck::kContent);
    EXPECT_TRUE(integrity) << integrity.error().message();
    auto first = p->find_state("default", 0);
    ASSERT_TRUE(first && first->has_value()) << "the committed state survived";
    ++index;
  }
  // The project still takes imports.
  auto after = boodle_cli("import " + stage3 + " --project " + project.string() + " --index 99",
                          dir.path());
  EXPECT_EQ(after.exit_code, 0) << after.err;
}

TEST_F(CliTest, ExportScanWritesFilesOtherToolsOpen) {
  TempDir dir("cli");
  const auto project = dir / "project";
  const auto stage0 = (small_phantom() / "stage0_dicom").string();
  ASSERT_EQ(boodle_cli("import " + stage0 + " --project " + project.string() + " --index 0",
                       dir.path())
                .exit_code,
            0);
  auto r = boodle_cli("export-scan --project " + project.string() + " --index 0 --out " +
                          (dir / "out").string(),
                      dir.path());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  for (const char* f : {"cloud.ply", "mesh.ply", "cloud.vtp", "mesh.vtp", "grey.nrrd",
                        "labels.nrrd"}) {
    EXPECT_TRUE(fs::exists(dir / "out" / f)) << f;
  }
  std::ifstream ply(dir / "out" / "cloud.ply");
  std::string magic;
  std::getline(ply, magic);
  EXPECT_EQ(magic, "ply");
  auto mesh = io::read_mesh_ply(dir / "out" / "mesh.ply");
  ASSERT_TRUE(mesh) << mesh.error().message();
  EXPECT_GT(mesh->triangles.size(), 100u);
  EXPECT_GT(mesh->enclosed_volume_um3(), 0.0);
}

TEST_F(CliTest, ImportsRealScannerFiles) {
  TempDir dir("cli");
  const auto project = dir / "project";
  auto dicom = boodle_cli("import " + real_data("dicom-ct-philips").string() + " --project " +
                              project.string() + " --series ct --index 0 --downsample 2.0 --json",
                          dir.path());
  ASSERT_EQ(dicom.exit_code, 0) << dicom.err;
  const auto j = nlohmann::json::parse(dicom.out);
  EXPECT_EQ(j["input_voxels"].get<long long>(), 512LL * 512 * 6);
  EXPECT_GT(j["kept_voxels"].get<long long>(), 0);
  auto mha = boodle_cli("import " + real_data("metaimage/CT_3D_lung_fixed_mask.mha").string() +
                            " --project " + project.string() + " --series lung --index 0 --json",
                        dir.path());
  ASSERT_EQ(mha.exit_code, 0) << mha.err;
  EXPECT_EQ(nlohmann::json::parse(mha.out)["input_voxels"].get<long long>(), 115LL * 157 * 129);
}

}  // namespace
}  // namespace boodle
