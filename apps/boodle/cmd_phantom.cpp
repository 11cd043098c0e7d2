/// `boodle phantom`: writes the deterministic demo micro-CT series and its ground truth.

#include <cstdio>
#include <memory>
#include <string>

#include "boodle/core/units.hpp"
#include "boodle/app/phantom.hpp"
#include "commands.hpp"

namespace boodle::cli {

namespace {

struct PhantomArgs {
  std::string out;
  int stages = 4;
  int size = 128;
  std::uint64_t seed = 1;
  std::string format;
  std::string spacing = "4um";
};

int run_phantom(const PhantomArgs& args) {
  phantom::PhantomOptions options;
  options.stages = args.stages;
  options.size = args.size;
  options.seed = args.seed;
  if (!args.format.empty()) {
    auto format = volume::parse_format(args.format);
    if (!format) return report(format.error());
    options.format = *format;
  }
  auto spacing = parse_length_um(args.spacing, "--spacing");
  if (!spacing) return report(spacing.error());
  options.spacing_um = *spacing;
  auto progress = make_console_progress(stderr);
  auto manifest = app::write_phantom({args.out, options}, progress.get());
  if (!manifest) return report(manifest.error());

  std::printf("%-5s  %-6s  %-22s  %16s  %14s\n", "stage", "format", "path", "tissue (µm³)",
              "expected cells");
  for (const auto& s : manifest->stages) {
    std::printf("%-5d  %-6s  %-22s  %16.0f  %14d\n", s.index, volume::to_string(s.format),
                s.path.c_str(), s.tissue_volume_um3, s.expected_cells);
  }
  std::printf("cell radius %.2f µm; ground truth in %s\n", manifest->cell_radius_um,
              (manifest->root / "phantom.json").string().c_str());
  return 0;
}

}  // namespace

void register_phantom(CLI::App& root, Registry& registry) {
  auto args = std::make_shared<PhantomArgs>();
  CLI::App* sub = root.add_subcommand(
      "phantom",
      "Write the demo data: a deterministic synthetic micro-CT series of a growing two-tissue "
      "body (like the paper's chick-embryo region, 219 : 554 : 889 : 1296 cells, 12 h apart), "
      "with noise, speckles and a detached blob, plus Slicer landmarks and phantom.json "
      "(the ground truth).");
  sub->add_option("--out", args->out, "Output folder (created if missing)")->required();
  sub->add_option("--stages", args->stages, "Number of stages, 12 h apart")
      ->capture_default_str()
      ->check(CLI::Range(1, phantom::kMaxStages));
  sub->add_option("--size", args->size, "Voxels along each axis")
      ->capture_default_str()
      ->check(CLI::Range(phantom::kMinSize, phantom::kMaxSize));
  sub->add_option("--seed", args->seed, "Seed of the noise and outlier positions")
      ->capture_default_str();
  sub->add_option("--format", args->format,
                  "Write every stage in one format: dicom, nrrd, nifti, meta, tiff "
                  "(default: stage 0 DICOM, 1 NRRD, 2 NIfTI, 3 TIFF, then cycling)");
  sub->add_option("--spacing", args->spacing, "Isotropic voxel size, e.g. 4um or 0.004mm")
      ->capture_default_str();
  sub->footer(
      "Examples:\n"
      "  boodle phantom --out demo/phantom\n"
      "  boodle phantom --out /tmp/ph --size 64 --seed 7 --format nrrd\n"
      "Writes stage0_dicom/, stage1.nrrd, stage2.nii.gz, stage3.tif, stage<k>.mrk.json and "
      "phantom.json.");
  registry.add(sub, [args] { return run_phantom(*args); });
}

}  // namespace boodle::cli
