#pragma once
/// ParaView output: one .vtp per frame for the particles and one for the cells (centres with
/// volume, stress, type, and the bonds as lines) and one .vti image per morphogen field (slice
/// it in ParaView), listed in a .pvd collection. Plain VTK XML
/// (ASCII), no VTK dependency. Each file is written to a temp name and renamed.

#include <filesystem>
#include <string>
#include <vector>

#include "boodle/core/error.hpp"
#include "boodle/sim/model.hpp"
#include "boodle/sim/world.hpp"

namespace boodle::sim {

class VtkSeriesWriter {
 public:
  /// Creates `dir` if needed; files are named <prefix>_particles_<frame>.vtp etc.
  explicit VtkSeriesWriter(std::filesystem::path dir, std::string prefix = "sim");
  /// Writes the frame's files and rewrites the .pvd so it is valid after every frame.
  [[nodiscard]] Expected<void> write_frame(const Model& model, const World& world);
  [[nodiscard]] std::size_t frames() const { return times_.size(); }

 private:
  std::filesystem::path dir_;
  std::string prefix_;
  std::vector<double> times_;
  std::size_t fields_ = 0;
};

}  // namespace boodle::sim
