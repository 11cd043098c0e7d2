// Import pipeline scenario: per stage, the time and MB/s on 256³ and 512³ uint16 volumes, and the
// ratio to simply reading the raw file. Prints one table with the machine, commit and command.
//
//   build/release/bench/bench_import [--sizes 256,512] [--threads 0]
#include <sys/utsname.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>
#include <thread>
#include <vector>

#include "boodle/core/progress.hpp"
#include "boodle/core/rng.hpp"
#include "boodle/core/version.hpp"
#include "boodle/preprocess/pipeline.hpp"
#include "boodle/volume/io.hpp"

namespace fs = std::filesystem;
using namespace boodle;

namespace {

// A blobby two-density body with noise, like the demo phantom but at any size.
volume::Volume synthetic(int n) {
  volume::Volume v;
  v.geometry.size = {n, n, n};
  v.geometry.spacing_um = Eigen::Vector3d::Constant(4.0);
  v.source_pixel_type = volume::PixelType::kUInt16;
  v.values.resize(static_cast<std::size_t>(n) * n * n);
  const double c = n / 2.0;
  for (int k = 0; k < n; ++k) {
    CounterRng rng(7, static_cast<std::uint64_t>(k));
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i) {
        const double x = (i - c) / (0.35 * n), y = (j - c) / (0.25 * n), z = (k - c) / (0.3 * n);
        const double r = std::sqrt(x * x + y * y + z * z);
        float g = 400.0f;
        if (r < 1.0) g = r < 0.7 ? 2400.0f : 1400.0f;
        v.at(i, j, k) = g + static_cast<float>(80.0 * rng.normal());
      }
  }
  return v;
}

double raw_read_seconds(const fs::path& file) {
  Stopwatch w;
  std::ifstream in(file, std::ios::binary);
  std::vector<char> buf(1 << 24);
  while (in.read(buf.data(), static_cast<std::streamsize>(buf.size())) || in.gcount() > 0) {
  }
  return w.seconds();
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<int> sizes = {256, 512};
  int threads = 0;
  for (int a = 1; a + 1 < argc; a += 2) {
    if (std::strcmp(argv[a], "--sizes") == 0) {
      sizes.clear();
      std::string s = argv[a + 1];
      std::size_t pos = 0;
      while (pos < s.size()) {
        const auto comma = s.find(',', pos);
        sizes.push_back(std::stoi(s.substr(pos, comma - pos)));
        pos = comma == std::string::npos ? s.size() : comma + 1;
      }
    } else if (std::strcmp(argv[a], "--threads") == 0) {
      threads = std::stoi(argv[a + 1]);
    }
  }
  utsname u{};
  uname(&u);
  std::printf("# Boodle import scenario | %s %s, %u hardware threads | code %s\n", u.sysname,
              u.machine, std::thread::hardware_concurrency(),
              std::string(code_version()).c_str());
  std::printf("# command:");
  for (int a = 0; a < argc; ++a) std::printf(" %s", argv[a]);
  std::printf("\n# defaults: median r=1, Otsu 2 classes, components, downsample 1.5, radius "
              "outliers, mesh\n\n");
  std::printf("%6s %-12s %9s %10s %12s\n", "size", "stage", "seconds", "MB/s", "x raw read");
  const fs::path dir = fs::temp_directory_path() / ("boodle-bench-" + std::to_string(getpid()));
  fs::create_directories(dir);
  for (int n : sizes) {
    const auto v = synthetic(n);
    const fs::path raw = dir / "volume.nrrd";
    volume::WriteOptions wo;
    wo.pixel_type = volume::PixelType::kUInt16;
    wo.compress = false;
    if (!volume::write_volume(v, raw, wo)) return 1;
    const double mb = static_cast<double>(v.values.size()) * 2.0 / 1e6;  // uint16 bytes
    // Warm the page cache, then time the plain read three times and keep the best.
    raw_read_seconds(raw);
    double raw_s = 1e9;
    for (int r = 0; r < 3; ++r) raw_s = std::min(raw_s, raw_read_seconds(raw));
    std::printf("%6d %-12s %9.3f %10.0f %12.2f\n", n, "raw read", raw_s, mb / raw_s, 1.0);
    Stopwatch total;
    auto read = volume::read_volume(raw);
    const double read_s = total.seconds();
    if (!read) {
      std::fprintf(stderr, "%s\n", read.error().message().c_str());
      return 1;
    }
    preprocess::PipelineParams p;
    p.segment.tissue_classes = 2;
    p.threads = threads;
    auto scan = preprocess::run_pipeline(*read, p);
    if (!scan) {
      std::fprintf(stderr, "%s\n", scan.error().message().c_str());
      return 1;
    }
    std::printf("%6d %-12s %9.3f %10.0f %12.2f\n", n, "read (ITK)", read_s, mb / read_s,
                read_s / raw_s);
    for (const auto& t : scan->stats.timings) {
      std::printf("%6d %-12s %9.3f %10.0f %12.2f\n", n, t.stage.c_str(), t.seconds,
                  mb / t.seconds, t.seconds / raw_s);
    }
    const double all = total.seconds();
    std::printf("%6d %-12s %9.3f %10.0f %12.2f   (%lld kept voxels, %lld triangles)\n", n,
                "whole import", all, mb / all, all / raw_s,
                static_cast<long long>(scan->stats.kept_voxels),
                static_cast<long long>(scan->stats.mesh_triangles));
    std::fflush(stdout);
  }
  fs::remove_all(dir);
  return 0;
}
