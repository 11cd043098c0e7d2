// Boodle's walk over a DICOM file's data elements before GDCM parses it (dicom_walk.hpp).

#include "dicom_walk.hpp"

#include <fmt/format.h>

#include <array>
#include <fstream>
#include <string>

namespace boodle::volume::detail {
namespace fs = std::filesystem;

namespace {

constexpr std::uint32_t kUndefined = 0xFFFFFFFFu;
constexpr std::uint16_t kItemGroup = 0xFFFE;
constexpr std::uint16_t kItem = 0xE000, kItemEnd = 0xE00D, kSequenceEnd = 0xE0DD;
constexpr int kMaxDepth = 32;  ///< nested sequences; real files use a handful

constexpr const char* kExpected =
    "a DICOM file whose every data element fits the file (a damaged or truncated slice?)";

/// The value representations whose length field is 4 bytes after 2 reserved ones (PS3.5 7.1.2).
bool long_vr(const char vr[2]) {
  static constexpr std::array<const char*, 13> kLong = {"OB", "OD", "OF", "OL", "OV", "OW", "SQ",
                                                        "SV", "UC", "UN", "UR", "UT", "UV"};
  for (const char* v : kLong)
    if (vr[0] == v[0] && vr[1] == v[1]) return true;
  return false;
}

bool letter(char c) { return c >= 'A' && c <= 'Z'; }

/// How the dataset after the file meta group is encoded, from its transfer syntax UID.
struct Encoding {
  bool explicit_vr = true;
  bool big_endian = false;
  bool deflated = false;  ///< the rest is zlib data: not walked
};

Encoding encoding_of(std::string uid) {
  while (!uid.empty() && (uid.back() == '\0' || uid.back() == ' ')) uid.pop_back();
  if (uid == "1.2.840.10008.1.2") return {false, false, false};
  if (uid == "1.2.840.10008.1.2.2") return {true, true, false};
  if (uid == "1.2.840.10008.1.2.1.99") return {true, false, true};
  return {};
}

/// One pass over a file, reading only element headers (and the transfer syntax UID).
class Walk {
 public:
  Walk(const fs::path& file, std::uint64_t size) : file_(file), in_(file, std::ios::binary), size_(size) {}

  Expected<void> run() {
    if (!in_) return fail(0, "cannot be opened");
    char magic[4] = {};
    in_.seekg(128);
    in_.read(magic, 4);
    // Without the preamble and "DICM" GDCM reads the file from byte 0 as a dataset.
    std::uint64_t at = (in_.gcount() == 4 && std::string(magic, 4) == "DICM") ? 132 : 0;
    in_.clear();
    if (at == 132) {
      // The file meta group is always explicit VR little endian.
      if (auto r = meta_group(at); !r) return r.error();
    }
    if (encoding_.deflated) return ok();
    auto end = dataset(at, size_, 0, /*until_item_end=*/false);
    if (!end) return end.error();
    return ok();
  }

 private:
  struct Header {
    std::uint16_t group = 0, element = 0;
    char vr[2] = {0, 0};
    bool has_vr = false;
    std::uint32_t length = 0;
    std::uint64_t value_at = 0;  ///< where the value starts
  };

  Error fail(std::uint64_t at, const std::string& what) const {
    return make_error(ErrorCode::kFormat, file_.string(),
                      fmt::format("DICOM data at byte {} {}", at, what), kExpected);
  }

  bool read(std::uint64_t at, void* out, std::size_t n) {
    if (at + n > size_) return false;
    in_.seekg(static_cast<std::streamoff>(at));
    in_.read(static_cast<char*>(out), static_cast<std::streamsize>(n));
    return static_cast<std::size_t>(in_.gcount()) == n;
  }

  std::uint16_t u16(const unsigned char* p, bool big) const {
    return big ? static_cast<std::uint16_t>(p[0] << 8 | p[1])
               : static_cast<std::uint16_t>(p[1] << 8 | p[0]);
  }
  std::uint32_t u32(const unsigned char* p, bool big) const {
    return big ? (std::uint32_t{p[0]} << 24 | std::uint32_t{p[1]} << 16 | std::uint32_t{p[2]} << 8 | p[3])
               : (std::uint32_t{p[3]} << 24 | std::uint32_t{p[2]} << 16 | std::uint32_t{p[1]} << 8 | p[0]);
  }

  /// The element header at `at`, in the given encoding (items and delimiters are always
  /// 4-byte tag + 4-byte length).
  Expected<Header> header(std::uint64_t at, bool explicit_vr, bool big) {
    unsigned char b[12];
    if (!read(at, b, 8)) return fail(at, "ends inside an element header");
    Header h;
    h.group = u16(b, big);
    h.element = u16(b + 2, big);
    if (h.group == kItemGroup || !explicit_vr) {
      h.length = u32(b + 4, big);
      h.value_at = at + 8;
      return h;
    }
    h.vr[0] = static_cast<char>(b[4]);
    h.vr[1] = static_cast<char>(b[5]);
    h.has_vr = letter(h.vr[0]) && letter(h.vr[1]);
    if (!h.has_vr) {
      // An implicit element in an explicit dataset, as some writers leave them: GDCM reads it
      // with a 4-byte length, and so does the walk.
      h.length = u32(b + 4, big);
      h.value_at = at + 8;
      return h;
    }
    if (long_vr(h.vr)) {
      if (!read(at + 8, b + 8, 4)) return fail(at, "ends inside an element header");
      h.length = u32(b + 8, big);
      h.value_at = at + 12;
    } else {
      h.length = u16(b + 6, big);
      h.value_at = at + 8;
    }
    return h;
  }

  Expected<void> meta_group(std::uint64_t& at) {
    while (at + 8 <= size_) {
      unsigned char g[2];
      if (!read(at, g, 2) || u16(g, false) != 0x0002) break;
      auto h = header(at, true, false);
      if (!h) return h.error();
      if (h->length == kUndefined || h->length > size_ - h->value_at)
        return too_long(at, *h, size_);
      // GDCM reads the group to the end its length (0002,0000) declares and asserts (aborts)
      // when the file ends first (a volume_read fuzz finding).
      if (h->element == 0x0000 && h->length == 4) {
        unsigned char v[4];
        if (!read(h->value_at, v, 4)) return fail(at, "ends inside a value");
        const std::uint64_t group_length = u32(v, false);
        if (group_length > size_ - (h->value_at + 4))
          return fail(at, fmt::format("declares a File Meta group (0002,0000) of {} bytes, but "
                                      "only {} bytes remain",
                                      group_length, size_ - (h->value_at + 4)));
      }
      if (h->element == 0x0010 && h->length <= 64) {
        std::string uid(h->length, '\0');
        if (!read(h->value_at, uid.data(), uid.size())) return fail(at, "ends inside a value");
        encoding_ = encoding_of(uid);
      }
      at = h->value_at + h->length;
    }
    return ok();
  }

  Error too_long(std::uint64_t at, const Header& h, std::uint64_t end) const {
    return fail(at, fmt::format("declares element ({:04X},{:04X}) of {} bytes, but only {} bytes "
                                "remain",
                                h.group, h.element, h.length, end - h.value_at));
  }

  /// Elements from `at` to `end` (or, with `until_item_end`, to an item delimiter). Returns where
  /// the walk stopped.
  Expected<std::uint64_t> dataset(std::uint64_t at, std::uint64_t end, int depth,
                                  bool until_item_end) {
    if (depth > kMaxDepth) return fail(at, fmt::format("nests sequences deeper than {}", kMaxDepth));
    while (at < end) {
      // A few stray bytes at the very end are padding some writers leave; GDCM ignores them.
      if (depth == 0 && end - at < 8) return end;
      auto h = header(at, encoding_.explicit_vr, encoding_.big_endian);
      if (!h) return h.error();
      if (h->group == kItemGroup) {
        if (until_item_end && h->element == kItemEnd) return h->value_at;
        return fail(at, fmt::format("holds a stray item tag (FFFE,{:04X})", h->element));
      }
      const bool sequence = (h->has_vr && h->vr[0] == 'S' && h->vr[1] == 'Q') ||
                            (h->length == kUndefined && (!encoding_.explicit_vr || !h->has_vr));
      if (h->length == kUndefined) {
        const bool pixels = h->group == 0x7FE0 && h->element == 0x0010;
        if (!sequence && !pixels && !(h->has_vr && h->vr[0] == 'U' && h->vr[1] == 'N'))
          return fail(at, fmt::format("gives element ({:04X},{:04X}) an undefined length",
                                      h->group, h->element));
        auto next = items(h->value_at, end, depth + 1, /*fragments=*/pixels);
        if (!next) return next.error();
        at = *next;
        continue;
      }
      if (h->length > end - h->value_at) return too_long(at, *h, end);
      if (sequence) {
        auto next = items(h->value_at, h->value_at + h->length, depth + 1, false);
        if (!next) return next.error();
      }
      at = h->value_at + h->length;
    }
    if (until_item_end) return fail(at, "ends an item without its delimiter");
    return at;
  }

  /// A sequence's items (or encapsulated pixel data's fragments) from `at`, to `end` or a
  /// sequence delimiter. Returns where it stopped.
  Expected<std::uint64_t> items(std::uint64_t at, std::uint64_t end, int depth, bool fragments) {
    if (depth > kMaxDepth) return fail(at, fmt::format("nests sequences deeper than {}", kMaxDepth));
    while (at < end) {
      auto h = header(at, false, encoding_.big_endian);
      if (!h) return h.error();
      if (h->group != kItemGroup)
        return fail(at, fmt::format("holds element ({:04X},{:04X}) where a sequence item belongs",
                                    h->group, h->element));
      if (h->element == kSequenceEnd) return h->value_at;
      if (h->element != kItem)
        return fail(at, fmt::format("holds a stray item tag (FFFE,{:04X})", h->element));
      if (h->length == kUndefined) {
        if (fragments) return fail(at, "gives a pixel data fragment an undefined length");
        auto next = dataset(h->value_at, end, depth, /*until_item_end=*/true);
        if (!next) return next.error();
        at = *next;
        continue;
      }
      if (h->length > end - h->value_at) return too_long(at, *h, end);
      if (!fragments) {
        auto next = dataset(h->value_at, h->value_at + h->length, depth, false);
        if (!next) return next.error();
      }
      at = h->value_at + h->length;
    }
    return at;
  }

  const fs::path& file_;
  std::ifstream in_;
  std::uint64_t size_;
  Encoding encoding_;
};

}  // namespace

Expected<void> check_dicom_elements(const fs::path& file) {
  std::error_code ec;
  const std::uint64_t size = fs::file_size(file, ec);
  if (ec) return make_error(ErrorCode::kIo, file.string(), "cannot read its size: " + ec.message());
  Walk walk(file, size);
  return walk.run();
}

}  // namespace boodle::volume::detail
