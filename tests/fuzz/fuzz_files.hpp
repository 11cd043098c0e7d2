#pragma once
// For fuzz targets whose parsers take paths (the volume readers, the PLY reader): one scratch
// folder per process, where each input is written before the parser reads it.

#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string>
#include <string_view>
#include <system_error>

namespace boodle::fuzz {

/// A fresh folder under the system's temp folder, removed with everything in it on
/// destruction (a crash leaves it behind, with the input that crashed).
class ScratchDir {
 public:
  ScratchDir() {
    dir_ = std::filesystem::temp_directory_path() /
           ("boodle-fuzz-" + std::to_string(::getpid()));
    std::filesystem::create_directories(dir_);
  }
  ~ScratchDir() {
    std::error_code ec;
    std::filesystem::remove_all(dir_, ec);
  }
  ScratchDir(const ScratchDir&) = delete;
  ScratchDir& operator=(const ScratchDir&) = delete;

  [[nodiscard]] const std::filesystem::path& path() const { return dir_; }

  /// Writes `bytes` to `name` inside the folder (replacing it) and returns its path.
  std::filesystem::path write(const std::filesystem::path& name, std::string_view bytes) const {
    const std::filesystem::path p = dir_ / name;
    std::filesystem::create_directories(p.parent_path());
    std::ofstream(p, std::ios::binary | std::ios::trunc)
        .write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
    return p;
  }

  /// Empties the folder (the files an earlier input left must not feed this one).
  void clear() const {
    std::error_code ec;
    for (const auto& e : std::filesystem::directory_iterator(dir_, ec)) {
      std::filesystem::remove_all(e.path(), ec);
    }
  }

 private:
  std::filesystem::path dir_;
};

/// Splits an input into a header and a detached data file at the first line "@@DATA@@": the
/// volume targets write the part before as the header (.nhdr, .mhd), the part after as the file
/// "fuzz.raw" it names. No marker: the whole input is the header and there is no data file.
struct Detached {
  std::string_view header;
  std::string_view data;
  bool has_data = false;
};
inline Detached split_detached(std::string_view input) {
  constexpr std::string_view kMarker = "\n@@DATA@@\n";
  const std::size_t at = input.find(kMarker);
  if (at == std::string_view::npos) return {input, {}, false};
  return {input.substr(0, at + 1), input.substr(at + kMarker.size()), true};
}

}  // namespace boodle::fuzz
