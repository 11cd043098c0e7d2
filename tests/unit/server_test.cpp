// The server's network-free parts: JSON errors, the router, the hub (latest frame wins, events in
// order) and jobs (progress events, cancel).
#include <gtest/gtest.h>

#include <atomic>
#include <thread>

#include "boodle/server/api.hpp"
#include "boodle/server/http.hpp"
#include "boodle/server/hub.hpp"
#include "jobs.hpp"
#include "router.hpp"

namespace boodle::server {
namespace {

TEST(ServerHttp, ErrorResponseCarriesWhereWhatExpected) {
  auto r = error_response(make_error(ErrorCode::kNotFound, "state chick #3", "no such state", "0..2"));
  EXPECT_EQ(r.status, 404);
  auto j = nlohmann::json::parse(r.body);
  EXPECT_EQ(j["error"]["code"], "not_found");
  EXPECT_EQ(j["error"]["where"], "state chick #3");
  EXPECT_EQ(j["error"]["message"], "state chick #3: no such state (expected 0..2)");
}

TEST(ServerHttp, ParseBodyRefusesNonObjects) {
  Request r;
  r.body = "{not json";
  auto bad = parse_body(r);
  ASSERT_FALSE(bad);
  EXPECT_EQ(http_status(bad.error().code), 400);
  r.body = "[1, 2]";
  ASSERT_FALSE(parse_body(r));
  r.body = R"({"a": 1})";
  ASSERT_TRUE(parse_body(r));
}

TEST(ServerRouter, MatchesParametersAndReports404And405) {
  Router router;
  router.add("GET", "/api/v1/states/{series}/{index}", [](const Request&, const RouteArgs& a) {
    return json_response({{"series", a.at("series")}, {"index", a.at("index")}});
  });
  Request r{"GET", "/api/v1/states/chick/2", {}, "", ""};
  auto ok = router.dispatch(r);
  EXPECT_EQ(ok.status, 200);
  EXPECT_EQ(nlohmann::json::parse(ok.body)["series"], "chick");
  r.method = "DELETE";
  EXPECT_EQ(router.dispatch(r).status, 405);
  r.method = "GET";
  r.path = "/api/v1/states/chick";
  EXPECT_EQ(router.dispatch(r).status, 404);
  EXPECT_EQ(split_path("/a//b/"), (std::vector<std::string>{"a", "b"}));
}

TEST(ServerHub, LatestFrameWinsAndEventsStayInOrder) {
  Hub hub;
  int notified = 0;
  auto sub = hub.subscribe([&] { ++notified; });
  EXPECT_EQ(hub.subscribers(), 1u);
  for (int i = 0; i < 5; ++i) hub.publish_frame(std::make_shared<const std::string>(std::to_string(i)));
  hub.publish_event("e1");
  hub.publish_event("e2");
  EXPECT_EQ(notified, 1);  // only when it went from empty to pending
  auto a = sub->next(), b = sub->next(), c = sub->next();
  ASSERT_TRUE(a && b && c);
  EXPECT_FALSE(a->binary);
  EXPECT_EQ(*a->data, "e1");
  EXPECT_EQ(*b->data, "e2");
  EXPECT_TRUE(c->binary);
  EXPECT_EQ(*c->data, "4");
  EXPECT_FALSE(sub->next());
  EXPECT_EQ(sub->frames_dropped(), 4u);
  sub.reset();
  EXPECT_EQ(hub.subscribers(), 0u);
}

TEST(ServerHub, EventQueueIsBounded) {
  Hub hub;
  auto sub = hub.subscribe(nullptr);
  for (std::size_t i = 0; i < Hub::kMaxQueuedEvents + 10; ++i) hub.publish_event(std::to_string(i));
  EXPECT_EQ(sub->events_dropped(), 10u);
  EXPECT_EQ(*sub->next()->data, "10");
}

TEST(ServerJobs, ReportsProgressResultAndCancel) {
  Hub hub;
  auto sub = hub.subscribe(nullptr);
  Jobs jobs(hub);
  auto done = jobs.start("count", [](Progress& p) -> Expected<nlohmann::json> {
    p.begin("counting");
    p.end("3 counted");
    return nlohmann::json{{"count", 3}};
  });
  ASSERT_TRUE(jobs.wait(done));
  auto s = *jobs.status(done);
  EXPECT_EQ(s["state"], "done");
  EXPECT_EQ(s["result"]["count"], 3);
  EXPECT_EQ(s["stage"], "counting");

  std::atomic<bool> started{false};
  auto slow = jobs.start("wait", [&](Progress& p) -> Expected<nlohmann::json> {
    p.begin("waiting");
    started = true;
    for (int i = 0; i < 10000; ++i) {  // bounded: 10 s at most
      if (auto stop = check_stop(&p, "wait", "the next tick"); !stop) return stop.error();
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
    }
    return nlohmann::json::object();
  });
  while (!started) std::this_thread::yield();
  EXPECT_TRUE(jobs.cancel(slow));
  ASSERT_TRUE(jobs.wait(slow));
  EXPECT_EQ((*jobs.status(slow))["state"], "cancelled");
  EXPECT_FALSE(jobs.cancel("job-99"));
  EXPECT_EQ(jobs.list().size(), 2u);

  int job_events = 0;
  while (auto m = sub->next())
    if (nlohmann::json::parse(*m->data)["type"] == "job") ++job_events;
  EXPECT_GE(job_events, 6);  // start, begin, end, final; start, begin, final
}

TEST(ServerApi, VersionAndUnknownPath) {
  Api api(ApiOptions{});
  auto v = api.handle(Request{"GET", "/api/v1/version", {}, "", ""});
  EXPECT_EQ(v.status, 200);
  EXPECT_EQ(nlohmann::json::parse(v.body)["api"], 1);
  auto nf = api.handle(Request{"GET", "/api/v1/nope", {}, "", ""});
  EXPECT_EQ(nf.status, 404);
  EXPECT_EQ(nlohmann::json::parse(nf.body)["error"]["code"], "not_found");
}

}  // namespace
}  // namespace boodle::server
