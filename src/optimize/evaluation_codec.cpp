/// The exact byte form of an Evaluation (evaluation_codec.hpp).

#include "boodle/optimize/evaluation_codec.hpp"

#include <bit>
#include <cstdint>
#include <type_traits>
#include <vector>

namespace boodle::optimize {

namespace {

constexpr std::string_view kMagic{"BEV\x01", 4};

// A reminder, not a contract: a field added to TargetScore or Evaluation must be added to
// fields() below and to the round-trip test (tests/unit/optimize_codec_test.cpp);
// then update these sizes. Checked only where the sizes are known (libstdc++ on 64 bits).
#if defined(__GLIBCXX__) && UINTPTR_MAX == UINT64_MAX
static_assert(sizeof(TargetScore) == 128, "a TargetScore field is missing from the codec");
static_assert(sizeof(Evaluation) == 128, "an Evaluation field is missing from the codec");
#endif

/// Writes values little-endian. Its methods mirror Reader's, so that fields() below serves both.
class Writer {
 public:
  explicit Writer(std::string& out) : out_(out) {}
  void u64(std::uint64_t v) { little_endian(v, 8); }
  void u32(std::uint32_t v) { little_endian(v, 4); }
  void i64(std::int64_t v) { u64(static_cast<std::uint64_t>(v)); }
  void f64(double v) { u64(std::bit_cast<std::uint64_t>(v)); }
  void boolean(bool v) { little_endian(v ? 1 : 0, 1); }
  void text(std::string_view s) {
    u64(s.size());
    out_.append(s);
  }
  /// A count, then `entry(e)` per entry.
  template <class T, class Entry>
  void list(const std::vector<T>& v, std::size_t /*entry_bytes*/, const Entry& entry) {
    u64(v.size());
    for (const T& e : v) entry(e);
  }

 private:
  void little_endian(std::uint64_t v, int n) {
    for (int i = 0; i < n; ++i) out_.push_back(static_cast<char>((v >> (8 * i)) & 0xff));
  }
  std::string& out_;
};

/// Reads what Writer wrote, into its arguments; the first failure sticks (later reads give
/// zeros and empty lists) and says where.
class Reader {
 public:
  explicit Reader(std::string_view bytes) : bytes_(bytes) {}
  [[nodiscard]] bool ok() const { return error_.empty(); }
  [[nodiscard]] const std::string& error() const { return error_; }
  [[nodiscard]] std::size_t left() const { return bytes_.size() - at_; }
  void fail(std::string what) {
    if (error_.empty()) error_ = std::move(what) + " at byte " + std::to_string(at_);
  }
  void u64(std::uint64_t& v) { v = little_endian(8); }
  void u32(std::uint32_t& v) { v = static_cast<std::uint32_t>(little_endian(4)); }
  void i64(std::int64_t& v) { v = static_cast<std::int64_t>(little_endian(8)); }
  void f64(double& v) { v = std::bit_cast<double>(little_endian(8)); }
  void boolean(bool& v) {
    const std::uint64_t b = little_endian(1);
    if (b > 1) fail("a bool of value " + std::to_string(b));
    v = b == 1;
  }
  void text(std::string& s) {
    const std::size_t n = count(1);
    s.assign(bytes_.substr(at_, n));
    at_ += n;
  }
  /// A count of entries of at least `entry_bytes` each (checked against what is left, so a
  /// corrupt count allocates nothing), then `entry(e)` per entry.
  template <class T, class Entry>
  void list(std::vector<T>& v, std::size_t entry_bytes, const Entry& entry) {
    v.resize(count(entry_bytes));
    for (T& e : v) entry(e);
  }

 private:
  std::size_t count(std::size_t entry_bytes) {
    const std::uint64_t n = little_endian(8);
    if (ok() && n > left() / entry_bytes) fail("a count of " + std::to_string(n) + " past the end");
    return ok() ? static_cast<std::size_t>(n) : 0;
  }
  std::uint64_t little_endian(int n) {
    if (!ok()) return 0;
    if (left() < static_cast<std::size_t>(n)) {
      fail("a truncated message");
      return 0;
    }
    std::uint64_t v = 0;
    for (int i = 0; i < n; ++i)
      v |= static_cast<std::uint64_t>(static_cast<unsigned char>(bytes_[at_ + i])) << (8 * i);
    at_ += static_cast<std::size_t>(n);
    return v;
  }

  std::string_view bytes_;
  std::size_t at_ = 0;
  std::string error_;
};

// The fields in their order, once for both directions (Codec = Writer with const values, or
// Reader), so the writer and the reader cannot disagree.

template <class Codec, class P>
void point(Codec& c, P& p) {
  for (auto& x : p) c.f64(x);
}

template <class Codec, class T>
void fields(Codec& c, T& t) requires std::is_same_v<std::remove_const_t<T>, TargetScore> {
  c.f64(t.time_s);
  c.boolean(t.reached);
  c.i64(t.cells);
  c.f64(t.d_um);
  c.f64(t.size_um);
  c.f64(t.f);
  c.f64(t.count_error);
  c.list(t.segments, 7 * 8, [&](auto& s) {
    point(c, s.from);
    point(c, s.to);
    c.f64(s.length_um);
  });
  c.list(t.hull_vertices, 3 * 8, [&](auto& p) { point(c, p); });
  c.list(t.hull_triangles, 3 * 4, [&](auto& tri) {
    for (auto& v : tri) c.u32(v);
  });
}

/// The smallest target (no segments, no hull): 6 eight-byte values, a bool and 3 counts.
constexpr std::size_t kMinTargetBytes = 6 * 8 + 1 + 3 * 8;

template <class Codec, class E>
void fields(Codec& c, E& e) requires std::is_same_v<std::remove_const_t<E>, Evaluation> {
  c.list(e.targets, kMinTargetBytes, [&](auto& t) { fields(c, t); });
  c.text(e.diverged);
  c.f64(e.diverged_at_s);
  c.f64(e.shape);
  c.f64(e.count_error);
  c.f64(e.fitness);
  c.list(e.cells_per_s, 8, [&](auto& n) { c.i64(n); });
  c.i64(e.steps);
  c.f64(e.wall_s);
}

}  // namespace

void encode_evaluation(const Evaluation& e, std::string& out) {
  out.append(kMagic);
  Writer w(out);
  fields(w, e);
}

Expected<Evaluation> decode_evaluation(std::string_view bytes, std::string_view where) {
  auto bad = [&](const std::string& what) {
    return make_error(ErrorCode::kFormat, std::string(where), what,
                      "an evaluation encoded by this version of boodle");
  };
  if (bytes.substr(0, kMagic.size()) != kMagic) return bad("another format or version");
  Reader r(bytes.substr(kMagic.size()));
  Evaluation e;
  fields(r, e);
  if (r.ok() && r.left() != 0) r.fail(std::to_string(r.left()) + " bytes left over");
  if (!r.ok()) return bad(r.error());
  return e;
}

}  // namespace boodle::optimize
