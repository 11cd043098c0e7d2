#pragma once
/// The CLI's command registry. Each command lives in its own cmd_<name>.cpp and registers a
/// CLI11 subcommand plus the function that runs it. Commands call the library API only.

#include <CLI/CLI.hpp>
#include <functional>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "boodle/core/error.hpp"

namespace boodle::cli {

using Runner = std::function<int()>;

class Registry {
 public:
  void add(CLI::App* command, Runner run) { commands_.emplace_back(command, std::move(run)); }
  /// Runs the parsed command; returns its exit code, or -1 when none was parsed.
  int run_parsed() const {
    for (const auto& [command, run] : commands_) {
      if (command->parsed()) return run();
    }
    return -1;
  }

 private:
  std::vector<std::pair<CLI::App*, Runner>> commands_;
};

/// Adds the subcommand `name` with its `help` and `examples` (the --help footer) that runs
/// `run(*args)` when parsed; returns it for its options. `args` holds the parsed options.
template <class Args>
CLI::App* add_command(CLI::App& root, Registry& registry, std::shared_ptr<Args> args,
                      int (*run)(const Args&), const char* examples, const std::string& name,
                      const std::string& help) {
  auto* cmd = root.add_subcommand(name, help);
  cmd->footer(examples);
  registry.add(cmd, [args = std::move(args), run] { return run(*args); });
  return cmd;
}

/// Prints "boodle: error: <message>" to stderr and returns exit code 1.
int report(const Error& error);

void register_phantom(CLI::App& root, Registry& registry);
void register_import(CLI::App& root, Registry& registry);
void register_info(CLI::App& root, Registry& registry);
void register_export_scan(CLI::App& root, Registry& registry);
void register_demo(CLI::App& root, Registry& registry);
void register_landmarks(CLI::App& root, Registry& registry);
void register_select(CLI::App& root, Registry& registry);
void register_populate(CLI::App& root, Registry& registry);
void register_cells(CLI::App& root, Registry& registry);
void register_demo_project(CLI::App& root, Registry& registry);
void register_simulate(CLI::App& root, Registry& registry);
void register_optimise(CLI::App& root, Registry& registry);
void register_runs(CLI::App& root, Registry& registry);
void register_report(CLI::App& root, Registry& registry);
void register_export(CLI::App& root, Registry& registry);
void register_serve(CLI::App& root, Registry& registry);
void register_graph(CLI::App& root, Registry& registry);

}  // namespace boodle::cli
