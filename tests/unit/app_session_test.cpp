// The UI's saved session: stored atomically beside the project's store, read back ({} when
// none), refused when it is not an object, and a save reports what the project holds.
#include <gtest/gtest.h>

#include <fstream>

#include "boodle/app/json.hpp"
#include "boodle/app/session.hpp"
#include "test_util.hpp"

namespace boodle {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

TEST(AppSession, RoundTripIsAtomicAndOverwrites) {
  const testing::TempDir dir("app-session");
  const fs::path project = dir / "project";
  auto none = app::read_ui_session(project);
  ASSERT_TRUE(none) << none.error().message();
  EXPECT_EQ(*none, json::object());
  const json first = {{"menu", "simulate"}, {"camera", {1, 2, 3}}};
  ASSERT_TRUE(app::write_ui_session(project, first));
  EXPECT_EQ(*app::read_ui_session(project), first);
  const json second = {{"menu", "landmarks"}};
  ASSERT_TRUE(app::write_ui_session(project, second));
  EXPECT_EQ(*app::read_ui_session(project), second);
  std::size_t files = 0;
  for (const auto& e : fs::directory_iterator(project)) files += e.is_regular_file() ? 1 : 0;
  EXPECT_EQ(files, 1u);  // no temp file left beside it
}

TEST(AppSession, RefusesNonObjectsAndReportsACorruptFile) {
  const testing::TempDir dir("app-session-bad");
  const fs::path project = dir / "project";
  auto bad = app::write_ui_session(project, json::array());
  ASSERT_FALSE(bad);
  EXPECT_EQ(bad.error().code, ErrorCode::kInvalidArgument);
  fs::create_directories(project);
  std::ofstream(project / app::kUiSessionFile) << "[1, 2";
  auto corrupt = app::read_ui_session(project);
  ASSERT_FALSE(corrupt);
  EXPECT_EQ(corrupt.error().code, ErrorCode::kFormat);
  EXPECT_NE(corrupt.error().where.find(app::kUiSessionFile), std::string::npos);
}

TEST(AppSession, SaveStoresTheSessionAndCountsAnEmptyProject) {
  const testing::TempDir dir("app-session-save");
  const fs::path project = dir / "project";
  auto saved = app::save_session(project, json{{"menu", "import"}});
  ASSERT_TRUE(saved) << saved.error().message();
  EXPECT_EQ(saved->session_file, project / app::kUiSessionFile);
  EXPECT_EQ(saved->states, 0u);
  const json j = app::to_json(*saved);
  EXPECT_EQ(j["saved"], true);
  EXPECT_EQ(j["project"], project.string());
  EXPECT_EQ((*app::read_ui_session(project))["menu"], "import");
  auto again = app::save_session(project, std::nullopt);  // keeps the stored session
  ASSERT_TRUE(again);
  EXPECT_EQ((*app::read_ui_session(project))["menu"], "import");
}

}  // namespace
}  // namespace boodle
