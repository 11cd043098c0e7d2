#include "boodle/core/units.hpp"

#include <array>
#include <charconv>
#include <string>

namespace boodle {

Expected<double> parse_length_um(std::string_view text, std::string_view where) {
  const std::string original(text);
  while (!text.empty() && text.front() == ' ') text.remove_prefix(1);
  while (!text.empty() && text.back() == ' ') text.remove_suffix(1);
  const auto bad = [&] {
    return make_error(ErrorCode::kInvalidArgument, std::string(where),
                      "'" + original + "' is not a length",
                      "a number with an optional unit: 200um, 0.2mm, 4µm, 500nm; bare numbers "
                      "are µm");
  };
  if (text.empty()) return bad();
  double value = 0.0;
  const auto [ptr, ec] = std::from_chars(text.data(), text.data() + text.size(), value);
  if (ec != std::errc()) return bad();
  std::string_view unit(ptr, static_cast<std::size_t>(text.data() + text.size() - ptr));
  while (!unit.empty() && unit.front() == ' ') unit.remove_prefix(1);
  struct Unit {
    std::string_view name;
    double um;
  };
  static constexpr std::array<Unit, 7> kUnits{{{"", 1.0},
                                                {"um", 1.0},
                                                {"\xC2\xB5m", 1.0},  // µm
                                                {"micron", 1.0},
                                                {"nm", 1e-3},
                                                {"mm", 1e3},
                                                {"cm", 1e4}}};
  for (const auto& u : kUnits) {
    if (unit == u.name) return value * u.um;
  }
  return bad();
}

}  // namespace boodle
