#pragma once
// Helpers shared by the tests: temp folders and small synthetic volumes.

#include <gtest/gtest.h>

#include <filesystem>
#include <random>
#include <string>

#include "boodle/volume/volume.hpp"

namespace boodle::testing {

/// A fresh, empty folder under the system temp dir, removed at scope exit.
class TempDir {
 public:
  explicit TempDir(const std::string& name) {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    std::string tag = name;
    if (info != nullptr) tag += std::string("-") + info->test_suite_name() + "-" + info->name();
    path_ = std::filesystem::temp_directory_path() /
            ("boodle-" + tag + "-" + std::to_string(std::random_device{}()));
    std::filesystem::remove_all(path_);
    std::filesystem::create_directories(path_);
  }
  ~TempDir() {
    std::error_code ec;
    std::filesystem::remove_all(path_, ec);
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  [[nodiscard]] const std::filesystem::path& path() const { return path_; }
  std::filesystem::path operator/(const std::string& name) const { return path_ / name; }

 private:
  std::filesystem::path path_;
};

inline std::filesystem::path real_data(const std::string& relative) {
  return std::filesystem::path(BOODLE_REAL_DATA_DIR) / relative;
}

/// A ball of radius r (µm) at the grid centre: grey `inside` within, `outside` elsewhere, with
/// partial-volume values at the surface (8 sub-samples per axis) so segmentation is unbiased.
inline volume::Volume make_ball(int n, double spacing_um, double radius_um, float inside,
                                float outside) {
  volume::Volume v;
  v.geometry.size = {n, n, n};
  v.geometry.spacing_um = Eigen::Vector3d::Constant(spacing_um);
  v.geometry.origin_um = Eigen::Vector3d(100.0, -50.0, 20.0);
  v.values.resize(static_cast<std::size_t>(n) * n * n);
  const double c = (n - 1) / 2.0;
  constexpr int kSub = 4;
  for (int k = 0; k < n; ++k)
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i) {
        const double d = std::sqrt((i - c) * (i - c) + (j - c) * (j - c) + (k - c) * (k - c)) *
                         spacing_um;
        double frac;
        if (d < radius_um - spacing_um) {
          frac = 1.0;
        } else if (d > radius_um + spacing_um) {
          frac = 0.0;
        } else {
          int in = 0;
          for (int a = 0; a < kSub; ++a)
            for (int b = 0; b < kSub; ++b)
              for (int e = 0; e < kSub; ++e) {
                const double x = (i - c + (a + 0.5) / kSub - 0.5) * spacing_um;
                const double y = (j - c + (b + 0.5) / kSub - 0.5) * spacing_um;
                const double z = (k - c + (e + 0.5) / kSub - 0.5) * spacing_um;
                in += (x * x + y * y + z * z <= radius_um * radius_um) ? 1 : 0;
              }
          frac = in / double(kSub * kSub * kSub);
        }
        v.at(i, j, k) = static_cast<float>(outside + frac * (inside - outside));
      }
  return v;
}

}  // namespace boodle::testing
