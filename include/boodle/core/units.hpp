#pragma once
/// Lengths on the command line and in files: "200um", "0.2mm", "4µm", "1.5e3nm"; a bare number
/// is in micrometres, Boodle's length unit.

#include <string_view>

#include "boodle/core/error.hpp"

namespace boodle {

constexpr double kUmPerMm = 1000.0;

/// Parses a length into micrometres. `where` names the flag or field for the error message.
[[nodiscard]] Expected<double> parse_length_um(std::string_view text, std::string_view where);

}  // namespace boodle
