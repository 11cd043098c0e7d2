// Runs the real CLI: `boodle serve --port 0` prints one URL line, answers the API with its token
// (and only with it), refuses another Origin, stops on SIGINT with exit code 0, and two servers
// at once get different ports.
#include <gtest/gtest.h>

#include <csignal>
#include <string>

#include "cli_util.hpp"
#include "server_client.hpp"
#include "test_util.hpp"

namespace boodle {
namespace {

using boodle::testing::http_request;
using boodle::testing::ServeProcess;
using boodle::testing::TempDir;

TEST(ServeCli, PrintsTheUrlAnswersWithTheTokenAndStopsOnSigint) {
  const TempDir dir("serve-cli");
  ServeProcess serve(BOODLE_CLI, {"--project", (dir / "project").string(), "--port", "0",
                                  "--threads", "1"});
  ASSERT_TRUE(serve.ok()) << serve.error;
  const std::string origin = "http://127.0.0.1:" + std::to_string(serve.port);
  EXPECT_EQ(serve.line, "boodle serve: " + origin + "/?token=" + serve.token);
  EXPECT_EQ(serve.token.size(), 32u);

  auto r = http_request(serve.port, "GET", "/api/v1/version?token=" + serve.token);
  ASSERT_EQ(r.status, 200) << r.error << r.body;
  EXPECT_EQ(r.json()["api"], 1);
  r = http_request(serve.port, "GET", "/api/v1/version", "",
                   {{"Authorization", "Bearer " + serve.token}});
  EXPECT_EQ(r.status, 200);
  r = http_request(serve.port, "GET", "/api/v1/version");
  EXPECT_EQ(r.status, 401);
  EXPECT_TRUE(r.json().contains("error")) << r.body;
  r = http_request(serve.port, "GET", "/api/v1/version?token=" + serve.token, "",
                   {{"Origin", "http://evil.example"}});
  EXPECT_EQ(r.status, 403);
  r = http_request(serve.port, "GET", "/api/v1/version?token=" + serve.token, "",
                   {{"Origin", origin}});
  EXPECT_EQ(r.status, 200);

  EXPECT_EQ(serve.stop(SIGINT, std::chrono::milliseconds(5000)), 0);
}

TEST(ServeCli, TwoServersGetTwoPortsAndSigtermStopsThem) {
  const TempDir dir("serve-cli-two");
  ServeProcess a(BOODLE_CLI, {"--project", (dir / "a").string(), "--port", "0"});
  ServeProcess b(BOODLE_CLI, {"--project", (dir / "b").string(), "--port", "0"});
  ASSERT_TRUE(a.ok()) << a.error;
  ASSERT_TRUE(b.ok()) << b.error;
  EXPECT_NE(a.port, b.port);
  EXPECT_NE(a.token, b.token);
  EXPECT_EQ(http_request(a.port, "GET", "/api/v1/version?token=" + b.token).status, 403);
  EXPECT_EQ(http_request(b.port, "GET", "/api/v1/version?token=" + b.token).status, 200);
  EXPECT_EQ(a.stop(SIGTERM), 0);
  EXPECT_EQ(b.stop(SIGINT), 0);
}

TEST(ServeCli, ABusyPortIsAnErrorNamingTheAddress) {
  const TempDir dir("serve-cli-busy");
  ServeProcess a(BOODLE_CLI, {"--project", (dir / "a").string(), "--port", "0"});
  ASSERT_TRUE(a.ok()) << a.error;
  // `timeout`: should it start after all, the test fails instead of hanging.
  const auto r = testing::run_shell("timeout 20 " + std::string(BOODLE_CLI) + " serve --project " +
                                        (dir / "b").string() + " --port " + std::to_string(a.port),
                                    dir.path());
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("127.0.0.1:" + std::to_string(a.port)), std::string::npos) << r.err;
  EXPECT_EQ(a.stop(), 0);
}

}  // namespace
}  // namespace boodle
