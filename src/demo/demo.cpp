#include "boodle/demo/demo.hpp"

#include <cmath>
#include <numbers>

#include "boodle/population/populate.hpp"

namespace boodle::demo {

population::PopulationRules demo_rules(const phantom::GreyLevels& grey, double radius_um) {
  population::PopulationRules rules;
  rules.cell_types = {{"epithelium", radius_um, 64, nlohmann::json::object()},
                      {"mesenchyme", radius_um, 64, nlohmann::json::object()}};
  const double split = 0.5 * (grey.epithelium + grey.mesenchyme);
  population::GreyRange low;
  low.max_grey = split;
  low.type = "epithelium";
  population::GreyRange high;
  high.min_grey = split;
  high.type = "mesenchyme";
  rules.ranges = {low, high};
  return rules;
}

double radius_for_cell_count(double tissue_volume_um3, double cells) {
  // cell_volume_um3(r) = (π/6)·r³/φ  ⇒  r = ∛(6·φ·V / (π·N)).
  return std::cbrt(6.0 * population::kRsaSaturationDensity * tissue_volume_um3 /
                   (std::numbers::pi * cells));
}

}  // namespace boodle::demo
