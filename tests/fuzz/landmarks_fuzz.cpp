// Fuzz target for every landmark format: the input is parsed as Slicer JSON, fcsv, IDAV pts, MNI
// tag, TPS and Morphologika (each parser refuses the others' text quickly). A text that parses
// is written back in its format, and the written text must parse again. Nothing may crash,
// throw or trip a sanitizer. See docs/testing.md, "Fuzzing".
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string>
#include <string_view>
#include <vector>

#include "boodle/landmarks/io.hpp"

namespace {

using boodle::landmarks::LandmarkFormat;

constexpr std::size_t kMaxInputBytes = 1 << 20;
constexpr LandmarkFormat kFormats[] = {LandmarkFormat::kSlicerJson, LandmarkFormat::kFcsv,
                                       LandmarkFormat::kPts,        LandmarkFormat::kMniTag,
                                       LandmarkFormat::kTps,        LandmarkFormat::kMorphologika};

bool has_curves(const std::vector<boodle::landmarks::LandmarkSet>& sets) {
  for (const auto& s : sets) {
    for (const auto& l : s.landmarks) {
      if (l.kind != boodle::landmarks::LandmarkKind::kPoint) return true;
    }
  }
  return false;
}

void round_trip(const std::vector<boodle::landmarks::LandmarkSet>& sets, LandmarkFormat format) {
  // The single-set formats write one set; curves only go where the format keeps them.
  const bool multi = format == LandmarkFormat::kTps || format == LandmarkFormat::kMorphologika;
  auto text = multi ? boodle::landmarks::format_landmark_specimens(sets, format)
                    : boodle::landmarks::format_landmarks(sets.front(), format);
  if (!text) {
    volatile std::size_t n = text.error().message().size();
    (void)n;
    return;
  }
  // What Boodle writes, Boodle reads (a point-only format refuses curves before writing).
  auto again = boodle::landmarks::parse_landmark_specimens(*text, format, "written");
  if (!again && !has_curves(sets)) std::abort();
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size > kMaxInputBytes) return 0;
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  for (LandmarkFormat format : kFormats) {
    std::vector<std::string> warnings;
    auto sets = boodle::landmarks::parse_landmark_specimens(text, format, "fuzz", {}, &warnings);
    if (!sets) {
      volatile std::size_t n = sets.error().message().size();  // rendering must work too
      (void)n;
      continue;
    }
    if (!sets->empty()) round_trip(*sets, format);
  }
  return 0;
}
