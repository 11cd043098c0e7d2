// bench_serve: frames/s that a fast WebSocket client receives on loopback from a live simulation
// streamed by the real server (Api + Server in this process, the REST routes and the Hub as
// `boodle serve` has them), alone and with a second, slow client (it reads one frame a second),
// and the simulation's steps/s in both phases (latest-frame-wins: the slow client must not slow
// it). Run by bench/serve_perf.sh, which prints its rows in one table.
//
//   bench_serve --project P --series phantom --index 0 --scene S.json [--seconds 10] [--threads 0]
// Prints TSV rows: metric, value, unit.
#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <thread>

#include "boodle/server/api.hpp"
#include "boodle/server/server.hpp"
#include "server_client.hpp"

namespace {

using namespace boodle;
using Clock = std::chrono::steady_clock;
using std::chrono::milliseconds;

struct Args {
  std::string project, series = "phantom", scene;
  int index = 0, threads = 0;
  double seconds = 10;
};

Args parse(int argc, char** argv) {
  Args a;
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string k = argv[i], v = argv[i + 1];
    if (k == "--project")
      a.project = v;
    else if (k == "--series")
      a.series = v;
    else if (k == "--index")
      a.index = std::atoi(v.c_str());
    else if (k == "--scene")
      a.scene = v;
    else if (k == "--seconds")
      a.seconds = std::atof(v.c_str());
    else if (k == "--threads")
      a.threads = std::atoi(v.c_str());
    else {
      std::fprintf(stderr, "bench_serve: unknown option %s\n", k.c_str());
      std::exit(2);
    }
  }
  if (a.project.empty() || a.scene.empty()) {
    std::fprintf(stderr,
                 "usage: bench_serve --project P --scene S.json [--series s --index i "
                 "--seconds t --threads n]\n");
    std::exit(2);
  }
  return a;
}

[[noreturn]] void fail(const std::string& what) {
  std::fprintf(stderr, "bench_serve: %s\n", what.c_str());
  std::exit(1);
}

/// A WebSocket client that counts the frames (binary messages) it reads, pausing `pause` after
/// each message: none for the fast client, a second for the slow one (the server must skip frames
/// for it, not wait).
class Client {
 public:
  Client(std::uint16_t port, const std::string& token, milliseconds pause)
      : ws_(port, "/api/v1/stream?token=" + token), pause_(pause) {
    if (!ws_.ok()) fail("stream: " + ws_.error());
    thread_ = std::thread([this] { run(); });
  }
  ~Client() {
    stop_ = true;
    thread_.join();
  }
  [[nodiscard]] std::uint64_t frames() const { return frames_; }

 private:
  void run() {
    while (!stop_ && ws_.ok()) {
      if (auto m = ws_.read(milliseconds(200)); m && m->binary) ++frames_;
      for (auto slept = milliseconds(0); slept < pause_ && !stop_; slept += milliseconds(50))
        std::this_thread::sleep_for(milliseconds(50));
    }
  }
  testing::WsClient ws_;
  milliseconds pause_;
  std::atomic<bool> stop_{false};
  std::atomic<std::uint64_t> frames_{0};
  std::thread thread_;
};

nlohmann::json call(std::uint16_t port, const std::string& token, const std::string& method,
                    const std::string& path, const nlohmann::json& body = nullptr) {
  auto r = testing::http_request(
      port, method, path, body.is_null() ? "" : body.dump(),
      {{"Authorization", "Bearer " + token}, {"Content-Type", "application/json"}},
      milliseconds(600000));
  if (r.status != 200) fail(method + " " + path + ": " + std::to_string(r.status) + " " + r.body);
  return r.json();
}

struct Phase {
  double frames_per_s = 0, steps_per_s = 0, slow_frames_per_s = 0;
};

/// Frames the fast client receives and steps the simulation takes over `seconds`.
Phase measure(std::uint16_t port, const std::string& token, const Client& fast, const Client* slow,
              double seconds) {
  const auto step_of = [&] { return call(port, token, "GET", "/api/v1/simulation")["step"]; };
  const std::uint64_t f0 = fast.frames(), s0 = slow ? slow->frames() : 0;
  const auto step0 = step_of().get<std::uint64_t>();
  const auto t0 = Clock::now();
  std::this_thread::sleep_for(std::chrono::duration<double>(seconds));
  const std::uint64_t f1 = fast.frames(), s1 = slow ? slow->frames() : 0;
  const auto step1 = step_of().get<std::uint64_t>();
  const double dt = std::chrono::duration<double>(Clock::now() - t0).count();
  return {static_cast<double>(f1 - f0) / dt, static_cast<double>(step1 - step0) / dt,
          static_cast<double>(s1 - s0) / dt};
}

}  // namespace

int main(int argc, char** argv) {
  const Args args = parse(argc, argv);
  server::Api api({args.project, {}, args.threads});
  server::ServerOptions options;
  options.token = server::make_token();
  auto started = server::Server::start(
      options, [&api](const server::Request& r) { return api.handle(r); }, &api.hub());
  if (!started) fail(started.error().message());
  auto& srv = **started;
  const std::uint16_t port = srv.port();
  const std::string& token = options.token;

  const auto created = call(port, token, "POST", "/api/v1/simulation",
                            {{"state", {{"series", args.series}, {"index", args.index}}},
                             {"scene", args.scene},
                             {"speed", {{"steps_per_s", nullptr}, {"frame_every", 1}}}});
  const auto particles = created["particles"].get<std::uint64_t>();
  const auto cells = created["cells"].get<std::uint64_t>();
  Phase alone, with_slow;
  {
    Client fast(port, token, milliseconds(0));
    call(port, token, "POST", "/api/v1/simulation/start");
    std::this_thread::sleep_for(milliseconds(1000));  // past the first steps' warm-up
    alone = measure(port, token, fast, nullptr, args.seconds);
    Client slow(port, token, milliseconds(1000));
    std::this_thread::sleep_for(milliseconds(500));
    with_slow = measure(port, token, fast, &slow, args.seconds);
    call(port, token, "POST", "/api/v1/simulation/stop");
  }
  srv.stop();
  std::printf("cells\t%llu\t\n", static_cast<unsigned long long>(cells));
  std::printf("particles\t%llu\t\n", static_cast<unsigned long long>(particles));
  std::printf("frames_per_s\t%.1f\tframes/s\n", alone.frames_per_s);
  std::printf("steps_per_s\t%.1f\tsteps/s\n", alone.steps_per_s);
  std::printf("frames_per_s_slow\t%.1f\tframes/s\n", with_slow.frames_per_s);
  std::printf("steps_per_s_slow\t%.1f\tsteps/s\n", with_slow.steps_per_s);
  std::printf("slow_client_frames_per_s\t%.2f\tframes/s\n", with_slow.slow_frames_per_s);
  return 0;
}
