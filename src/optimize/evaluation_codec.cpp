/// The exact byte form of an Evaluation (evaluation_codec.hpp).

#include "boodle/optimize/evaluation_codec.hpp"

#include <bit>
#include <cstdint>

namespace boodle::optimize {

namespace {

constexpr std::string_view kMagic{"BEV\x01", 4};

// A reminder, not a contract: a field added to TargetScore or Evaluation must be added to
// write() and read() below and to the round-trip test (tests/unit/optimize_codec_test.cpp);
// then update these sizes. Checked only where the sizes are known (libstdc++ on 64 bits).
#if defined(__GLIBCXX__) && UINTPTR_MAX == UINT64_MAX
static_assert(sizeof(TargetScore) == 128, "a TargetScore field is missing from the codec");
static_assert(sizeof(Evaluation) == 128, "an Evaluation field is missing from the codec");
#endif

class Writer {
 public:
  explicit Writer(std::string& out) : out_(out) {}
  void u64(std::uint64_t v) {
    for (int i = 0; i < 8; ++i) out_.push_back(static_cast<char>((v >> (8 * i)) & 0xff));
  }
  void u32(std::uint32_t v) {
    for (int i = 0; i < 4; ++i) out_.push_back(static_cast<char>((v >> (8 * i)) & 0xff));
  }
  void i64(std::int64_t v) { u64(static_cast<std::uint64_t>(v)); }
  void f64(double v) { u64(std::bit_cast<std::uint64_t>(v)); }
  void boolean(bool v) { out_.push_back(v ? '\1' : '\0'); }
  void text(std::string_view s) {
    u64(s.size());
    out_.append(s);
  }
  void point(const Point3& p) {
    for (double c : p) f64(c);
  }

 private:
  std::string& out_;
};

/// Reads what Writer wrote; the first failure sticks (later reads return zeros) and says where.
class Reader {
 public:
  explicit Reader(std::string_view bytes) : bytes_(bytes) {}
  [[nodiscard]] bool ok() const { return error_.empty(); }
  [[nodiscard]] const std::string& error() const { return error_; }
  [[nodiscard]] std::size_t left() const { return bytes_.size() - at_; }
  void fail(std::string what) {
    if (error_.empty()) error_ = std::move(what) + " at byte " + std::to_string(at_);
  }
  std::uint64_t u64() { return little_endian(8); }
  std::uint32_t u32() { return static_cast<std::uint32_t>(little_endian(4)); }
  std::int64_t i64() { return static_cast<std::int64_t>(u64()); }
  double f64() { return std::bit_cast<double>(u64()); }
  bool boolean() {
    const auto b = little_endian(1);
    if (b > 1) fail("a bool of value " + std::to_string(b));
    return b == 1;
  }
  /// A count of entries of `entry_bytes` each that must fit in what is left.
  std::size_t count(std::size_t entry_bytes) {
    const std::uint64_t n = u64();
    if (ok() && n > left() / entry_bytes) fail("a count of " + std::to_string(n) + " past the end");
    return ok() ? static_cast<std::size_t>(n) : 0;
  }
  std::string text() {
    const std::size_t n = count(1);
    std::string s(bytes_.substr(at_, n));
    at_ += n;
    return s;
  }
  Point3 point() { return {f64(), f64(), f64()}; }

 private:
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

void write(Writer& w, const TargetScore& t) {
  w.f64(t.time_s);
  w.boolean(t.reached);
  w.i64(t.cells);
  w.f64(t.d_um);
  w.f64(t.size_um);
  w.f64(t.f);
  w.f64(t.count_error);
  w.u64(t.segments.size());
  for (const Segment& s : t.segments) {
    w.point(s.from);
    w.point(s.to);
    w.f64(s.length_um);
  }
  w.u64(t.hull_vertices.size());
  for (const Point3& p : t.hull_vertices) w.point(p);
  w.u64(t.hull_triangles.size());
  for (const auto& tri : t.hull_triangles)
    for (std::uint32_t v : tri) w.u32(v);
}

TargetScore read_target(Reader& r) {
  TargetScore t;
  t.time_s = r.f64();
  t.reached = r.boolean();
  t.cells = r.i64();
  t.d_um = r.f64();
  t.size_um = r.f64();
  t.f = r.f64();
  t.count_error = r.f64();
  t.segments.resize(r.count(7 * 8));
  for (Segment& s : t.segments) {
    s.from = r.point();
    s.to = r.point();
    s.length_um = r.f64();
  }
  t.hull_vertices.resize(r.count(3 * 8));
  for (Point3& p : t.hull_vertices) p = r.point();
  t.hull_triangles.resize(r.count(3 * 4));
  for (auto& tri : t.hull_triangles)
    for (std::uint32_t& v : tri) v = r.u32();
  return t;
}

}  // namespace

void encode_evaluation(const Evaluation& e, std::string& out) {
  out.append(kMagic);
  Writer w(out);
  w.u64(e.targets.size());
  for (const TargetScore& t : e.targets) write(w, t);
  w.text(e.diverged);
  w.f64(e.diverged_at_s);
  w.f64(e.shape);
  w.f64(e.count_error);
  w.f64(e.fitness);
  w.u64(e.cells_per_s.size());
  for (std::int64_t c : e.cells_per_s) w.i64(c);
  w.i64(e.steps);
  w.f64(e.wall_s);
}

Expected<Evaluation> decode_evaluation(std::string_view bytes, std::string_view where) {
  auto bad = [&](const std::string& what) {
    return make_error(ErrorCode::kFormat, std::string(where), what,
                      "an evaluation encoded by this version of boodle");
  };
  if (bytes.substr(0, kMagic.size()) != kMagic) return bad("another format or version");
  Reader r(bytes.substr(kMagic.size()));
  Evaluation e;
  // The smallest target (no segments, no hull) takes 8 * 6 + 1 + 3 * 8 bytes.
  e.targets.resize(r.count(73));
  for (TargetScore& t : e.targets) t = read_target(r);
  e.diverged = r.text();
  e.diverged_at_s = r.f64();
  e.shape = r.f64();
  e.count_error = r.f64();
  e.fitness = r.f64();
  e.cells_per_s.resize(r.count(8));
  for (std::int64_t& c : e.cells_per_s) c = r.i64();
  e.steps = r.i64();
  e.wall_s = r.f64();
  if (r.ok() && r.left() != 0) r.fail(std::to_string(r.left()) + " bytes left over");
  if (!r.ok()) return bad(r.error());
  return e;
}

}  // namespace boodle::optimize
