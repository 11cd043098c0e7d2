#pragma once
// Boodle's walk over a DICOM file's data elements, done before GDCM sees the file. GDCM
// allocates and zeroes whatever length an element declares (up to 4 GB per element) while ITK
// lists a series, so one damaged slice took minutes (a fuzz finding, docs/testing.md). The walk
// reads only the element headers: every defined length must fit what remains of its file, item
// or sequence, undefined lengths only where DICOM allows them (sequences, UN, encapsulated pixel
// data), items properly delimited, sequences nested at most 32 deep. Implicit and explicit VR,
// little and big endian; a deflated dataset is not walked (GDCM inflates it).

#include <filesystem>

#include "boodle/core/error.hpp"

namespace boodle::volume::detail {

/// kFormat naming `file`, the byte and the element, unless every data element of `file` fits.
[[nodiscard]] Expected<void> check_dicom_elements(const std::filesystem::path& file);

}  // namespace boodle::volume::detail
