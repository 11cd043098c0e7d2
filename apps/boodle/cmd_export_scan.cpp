// boodle export-scan: write a state's voxel cloud, mesh and grids for ParaView / MeshLab / Slicer.
#include <cstdio>

#include "boodle/app/scans.hpp"
#include "commands.hpp"

namespace boodle::cli {

void register_export_scan(CLI::App& root, Registry& registry) {
  struct Args {
    std::string project, series = "default", out, format = "both";
    int index = 0;
  };
  auto args = std::make_shared<Args>();
  auto* cmd = root.add_subcommand(
      "export-scan", "Write a state's voxel cloud and mesh (PLY, .vtp) and grids (NRRD).");
  cmd->add_option("--project", args->project, "project folder")->required();
  cmd->add_option("--series", args->series, "series name")->capture_default_str();
  cmd->add_option("--index", args->index, "state index")->required();
  cmd->add_option("--out", args->out, "output folder")->required();
  cmd->add_option("--format", args->format, "ply, vtp or both")->capture_default_str();
  cmd->footer(
      "Examples:\n"
      "  boodle export-scan --project demo/project --series phantom --index 0 --out /tmp/s0\n"
      "  paraview /tmp/s0/mesh.vtp /tmp/s0/cloud.vtp    # or: meshlab /tmp/s0/mesh.ply");
  registry.add(cmd, [args]() -> int {
    auto format = app::parse_export_format(args->format);
    if (!format) return report(format.error());
    auto written = app::export_scan({{args->project, args->series, args->index}, args->out, *format});
    if (!written) return report(written.error());
    for (const auto& f : written->files) std::printf("wrote %s\n", f.string().c_str());
    return 0;
  });
}

}  // namespace boodle::cli
