#include <cstdio>
#include <exception>
#include <new>
#include <string>

#include <fmt/format.h>

#include <string_view>

#include "boodle/core/text.hpp"
#include "commands.hpp"

namespace boodle::cli {
int report(const Error& error) {
  std::fprintf(stderr, "boodle: error: %s\n", error.message().c_str());
  return 1;
}

namespace {
/// An exception's text as one line: a dependency's message may span several.
std::string one_line(std::string text) {
  for (char& c : text)
    if (c == '\n' || c == '\r') c = ' ';
  return text;
}

/// Every argument must be UTF-8: names, labels and paths go into the store's JSON, which
/// holds only UTF-8, and a byte that is not would fail deep inside a command instead of here.
Expected<void> check_arguments_are_utf8(int argc, char** argv) {
  for (int i = 1; i < argc; ++i) {
    const std::string_view arg(argv[i]);
    if (const auto at = text::first_invalid_utf8(arg)) {
      std::string shown;
      for (char c : arg.substr(0, 60))
        shown += static_cast<unsigned char>(c) < 0x80 && c >= ' '
                     ? std::string(1, c)
                     : fmt::format("\\x{:02X}", static_cast<unsigned char>(c));
      return make_error(ErrorCode::kInvalidArgument, fmt::format("argument {}", i),
                        fmt::format("'{}' is not valid UTF-8 (byte 0x{:02X} at offset {})", shown,
                                    static_cast<unsigned char>(arg[*at]), *at),
                        "UTF-8 text (a terminal set to a UTF-8 locale writes it)");
    }
  }
  return ok();
}

int run(int argc, char** argv) {
  if (auto r = check_arguments_are_utf8(argc, argv); !r) return report(r.error());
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
      "  boodle serve --project demo/project\n"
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
  register_report(app, registry);
  register_export(app, registry);
  register_serve(app, registry);
  register_graph(app, registry);
  CLI11_PARSE(app, argc, argv);
  return registry.run_parsed();
}
}  // namespace
}  // namespace boodle::cli

// The last resort, not the fix: every expected failure is an Error that a command reports
// itself. An exception that still gets here (a dependency's bug, an allocation that fails) ends
// the program with the same one line and exit code 1 rather than std::terminate's abort.
int main(int argc, char** argv) {
  using namespace boodle;
  try {
    return cli::run(argc, argv);
  } catch (const std::bad_alloc&) {
    return cli::report(make_error(ErrorCode::kInternal, "", "out of memory",
                                  "an input that fits in memory (see --max-memory of import)"));
  } catch (const std::exception& e) {
    return cli::report(make_error(ErrorCode::kInternal, "",
                                  "internal error: " + cli::one_line(e.what()),
                                  "no exception; please report this with the command"));
  } catch (...) {
    return cli::report(make_error(ErrorCode::kInternal, "", "internal error: an unknown exception",
                                  "no exception; please report this with the command"));
  }
}
