#include <cstdio>

#include "commands.hpp"

namespace boodle::cli {
int report(const Error& error) {
  std::fprintf(stderr, "boodle: error: %s\n", error.message().c_str());
  return 1;
}
}  // namespace boodle::cli

int main(int argc, char** argv) {
  using namespace boodle::cli;
  CLI::App app{
      "Boodle: a biologist-in-the-loop environment for developmental biology.\n"
      "Import CT scans of embryos, mark landmarks, populate them with cells, simulate and fit.",
      "boodle"};
  app.require_subcommand(1);
  app.footer(
      "Examples:\n"
      "  boodle demo\n"
      "  boodle phantom --out demo/phantom\n"
      "  boodle import demo/phantom/stage0_dicom --project demo/project --series chick --index 0\n"
      "  boodle info --project demo/project --json\n"
      "Run 'boodle COMMAND --help' for a command's options and examples.");
  Registry registry;
  register_phantom(app, registry);
  register_import(app, registry);
  register_info(app, registry);
  register_export_scan(app, registry);
  register_demo(app, registry);
  register_landmarks(app, registry);
  register_select(app, registry);
  register_populate(app, registry);
  register_cells(app, registry);
  register_demo_project(app, registry);
  register_simulate(app, registry);
  register_optimise(app, registry);
  register_runs(app, registry);
  CLI11_PARSE(app, argc, argv);
  return registry.run_parsed();
}
