// boodle export-scan: write a state's voxel cloud, mesh and grids for ParaView / MeshLab / Slicer.
#include <cstdio>

#include "boodle/scans/scans.hpp"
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
    scans::ExportFormat format = scans::ExportFormat::kBoth;
    if (args->format == "ply") format = scans::ExportFormat::kPly;
    else if (args->format == "vtp") format = scans::ExportFormat::kVtp;
    else if (args->format != "both")
      return report(make_error(ErrorCode::kInvalidArgument, "--format",
                               "unknown format '" + args->format + "'", "ply, vtp or both"));
    auto project = store::Project::open(args->project, store::OpenMode::kOpenExisting);
    if (!project) return report(project.error());
    auto files = scans::export_scan(*project, args->series, args->index, args->out, format);
    if (!files) return report(files.error());
    for (const auto& f : *files) std::printf("wrote %s\n", f.string().c_str());
    return 0;
  });
}

}  // namespace boodle::cli
