// boodle info: list a project's series and simulation states.
#include <cstdio>

#include "boodle/app/state.hpp"
#include "commands.hpp"
#include "state_args.hpp"

namespace boodle::cli {

void register_info(CLI::App& root, Registry& registry) {
  struct Args {
    std::string project;
    bool json = false;
  };
  auto args = std::make_shared<Args>();
  auto* cmd = root.add_subcommand("info", "List a project's series and simulation states.");
  cmd->add_option("--project", args->project, "project folder")->required();
  cmd->add_flag("--json", args->json, "print JSON for scripts");
  cmd->footer(
      "Examples:\n"
      "  boodle info --project demo/project\n"
      "  boodle info --project demo/project --json | jq '.series[0].states | length'");
  registry.add(cmd, [args]() -> int {
    auto catalogue = app::project_info(args->project);
    if (!catalogue) return report(catalogue.error());
    if (args->json) {
      print_json(store::to_json(*catalogue));
      return 0;
    }
    std::printf("project %s (%s), schema v%d\n", catalogue->project_name.c_str(),
                catalogue->dir.string().c_str(), catalogue->schema_version);
    if (catalogue->series.empty()) std::printf("  no series yet: add one with 'boodle import'\n");
    for (const auto& series : catalogue->series) {
      std::printf("\nseries %s: %zu state(s)\n", series.name.c_str(), series.states.size());
      std::printf("  %5s %7s %-12s %12s %10s %9s %9s  %s\n", "index", "time_h", "label", "grid",
                  "kept vox", "triangles", "size MB", "source");
      for (const auto& st : series.states) {
        const auto stats = nlohmann::json::parse(st.stats_json.empty() ? "{}" : st.stats_json);
        std::string grid = "?";
        if (stats.contains("grid")) {
          const auto& s = stats["grid"]["size"];
          grid = std::to_string(s[0].get<long long>()) + "x" +
                 std::to_string(s[1].get<long long>()) + "x" +
                 std::to_string(s[2].get<long long>());
        }
        double bytes = 0.0;
        for (const auto& b : st.blobs) bytes += static_cast<double>(b.blob.size_bytes);
        const std::string time = st.time_h ? std::to_string(*st.time_h).substr(0, 6) : "-";
        std::printf("  %5d %7s %-12s %12s %10lld %9lld %9.2f  %s\n", st.index, time.c_str(),
                    st.label.empty() ? "-" : st.label.c_str(), grid.c_str(),
                    stats.value("kept_voxels", 0LL), stats.value("mesh_triangles", 0LL),
                    bytes / 1e6, st.source_path.c_str());
      }
    }
    return 0;
  });
}

}  // namespace boodle::cli
