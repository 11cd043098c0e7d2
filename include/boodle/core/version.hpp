#pragma once
#include <string_view>

namespace boodle {
/// "0.1.0+<git hash>": stored with every processed scan.
std::string_view code_version();
}  // namespace boodle
