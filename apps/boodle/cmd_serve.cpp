// boodle serve: the web UI and its API (docs/protocol.md) for one project, on 127.0.0.1.
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>

#include "boodle/server/api.hpp"
#include "boodle/server/server.hpp"
#include "commands.hpp"

extern char** environ;

namespace boodle::cli {
namespace {

namespace fs = std::filesystem;

struct ServeArgs {
  std::string project = ".";
  int port = 0;
  std::string host = "127.0.0.1";
  std::string ui = BOODLE_UI_DIST;
  bool open = false;
  int threads = 0;
};

/// `name` found on PATH, or none.
std::optional<fs::path> find_on_path(std::string_view name) {
  const char* path = std::getenv("PATH");
  std::string_view dirs = path != nullptr ? path : "";
  while (!dirs.empty()) {
    const auto colon = dirs.find(':');
    const fs::path candidate = fs::path(dirs.substr(0, colon)) / name;
    dirs = colon == std::string_view::npos ? std::string_view{} : dirs.substr(colon + 1);
    if (access(candidate.c_str(), X_OK) == 0) return candidate;
  }
  return std::nullopt;
}

/// Starts xdg-open on `url` with an empty signal mask (the server's SIGINT/SIGTERM block would
/// otherwise pass to the browser); the pid, or none with a note on stderr.
std::optional<pid_t> open_browser(const std::string& url) {
  const auto xdg_open = find_on_path("xdg-open");
  if (!xdg_open) {
    std::fprintf(stderr, "boodle serve: could not open a browser (no xdg-open); open the URL above\n");
    return std::nullopt;
  }
  posix_spawnattr_t attr;
  posix_spawnattr_init(&attr);
  sigset_t none;
  sigemptyset(&none);
  posix_spawnattr_setsigmask(&attr, &none);
  posix_spawnattr_setflags(&attr, POSIX_SPAWN_SETSIGMASK);
  std::string program = xdg_open->string();
  std::string argument = url;
  char* argv[] = {program.data(), argument.data(), nullptr};
  pid_t pid = 0;
  const int rc = posix_spawn(&pid, program.c_str(), nullptr, &attr, argv, environ);
  posix_spawnattr_destroy(&attr);
  if (rc != 0) {
    std::fprintf(stderr, "boodle serve: could not open a browser (xdg-open failed); open the URL above\n");
    return std::nullopt;
  }
  return pid;
}

/// The folders the import dialogue may browse: the project's parent and the current directory.
std::vector<fs::path> allowed_roots(const fs::path& project) {
  std::error_code ec;
  std::vector<fs::path> roots = {project.parent_path()};
  const fs::path cwd = fs::current_path(ec);
  if (!ec && cwd != roots.front()) roots.push_back(cwd);
  return roots;
}

int run_serve(const ServeArgs& args) {
  // SIGINT/SIGTERM are blocked before any thread starts (every thread inherits the mask) and
  // taken synchronously by sigwait below: no handler, so no global state for one to reach.
  sigset_t stop_signals;
  sigemptyset(&stop_signals);
  sigaddset(&stop_signals, SIGINT);
  sigaddset(&stop_signals, SIGTERM);
  pthread_sigmask(SIG_BLOCK, &stop_signals, nullptr);

  std::error_code ec;
  const fs::path project = fs::weakly_canonical(fs::absolute(args.project), ec);
  server::Api api(server::ApiOptions{project, allowed_roots(project), args.threads});
  server::ServerOptions options;
  options.host = args.host;
  options.port = static_cast<std::uint16_t>(args.port);
  options.token = server::make_token();
  options.static_root = args.ui;
  options.io_threads = 4;  // a slow request (a large voxel cloud) leaves the others answering
  auto server = server::Server::start(
      options, [&api](const server::Request& r) { return api.handle(r); }, &api.hub());
  if (!server) return report(server.error());

  const std::uint16_t port = (*server)->port();
  std::printf("boodle serve: %s\n", (*server)->url().c_str());
  std::fflush(stdout);
  std::fprintf(stderr,
               "boodle serve: project %s; Ctrl-C to stop.\n"
               "  On a remote workstation, tunnel first: ssh -L %u:127.0.0.1:%u HOST, then open "
               "the URL on your machine.\n",
               project.c_str(), unsigned{port}, unsigned{port});
  if (!fs::is_regular_file(fs::path(args.ui) / "index.html", ec))
    std::fprintf(stderr, "  The UI is not built (%s): run `npm ci && npm run build` in ui/.\n",
                 args.ui.c_str());
  std::optional<pid_t> browser;
  if (args.open) browser = open_browser((*server)->url());

  int signal_number = 0;
  sigwait(&stop_signals, &signal_number);
  std::fprintf(stderr, "boodle serve: stopping (%s)\n", signal_number == SIGINT ? "SIGINT" : "SIGTERM");
  (*server)->stop();
  if (browser) waitpid(*browser, nullptr, WNOHANG);  // reap xdg-open if it is done
  return 0;
}

}  // namespace

void register_serve(CLI::App& root, Registry& registry) {
  auto args = std::make_shared<ServeArgs>();
  auto* cmd = add_command(root, registry, args, &run_serve,
                          "Examples:\n"
                          "  boodle serve --project demo-out/project\n"
                          "  boodle serve --project demo-out/project --port 8765 --open\n"
                          "  ssh -L 8765:127.0.0.1:8765 workstation   # then open the printed URL\n"
                          "Prints one line, 'boodle serve: http://127.0.0.1:PORT/?token=TOKEN', and "
                          "serves until Ctrl-C.",
                          "serve", "Serve the web UI and its API for a project on 127.0.0.1.");
  cmd->add_option("--project", args->project, "project folder (created on first import)")
      ->capture_default_str();
  cmd->add_option("--port", args->port, "TCP port; 0: the system picks a free one (printed)")
      ->check(CLI::Range(0, 65535))
      ->capture_default_str();
  cmd->add_option("--host", args->host,
                  "address to bind; anything but loopback exposes the session to the network")
      ->capture_default_str();
  cmd->add_option("--ui", args->ui, "the UI's build folder (index.html and assets)")
      ->capture_default_str();
  cmd->add_flag("--open", args->open, "open the URL in a browser (xdg-open)");
  cmd->add_option("--threads", args->threads, "threads for simulations and GA runs; 0: all cores")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
}

}  // namespace boodle::cli
