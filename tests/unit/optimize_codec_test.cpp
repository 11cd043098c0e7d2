// The exact byte form of an Evaluation (evaluation_codec.hpp): what MPI workers send the master.
#include <gtest/gtest.h>

#include <bit>
#include <cstdint>
#include <limits>

#include "boodle/core/rng.hpp"
#include "boodle/optimize/evaluation_codec.hpp"

namespace boodle::optimize {
namespace {

using Limits = std::numeric_limits<double>;

std::uint64_t bits_of(double v) { return std::bit_cast<std::uint64_t>(v); }

/// Doubles that a lossy codec (text, float32, a NaN canonicalised) would not keep.
const std::vector<double>& awkward() {
  static const std::vector<double> v = {
      0.1,
      -0.0,
      Limits::denorm_min(),
      Limits::max(),
      -Limits::infinity(),
      std::bit_cast<double>(std::uint64_t{0x7ff8000000000123}),  // a NaN with a payload
      1.0 / 3.0,
      6.02214076e23};
  return v;
}

double awkward_at(std::size_t i) { return awkward()[i % awkward().size()]; }

Evaluation sample_evaluation() {
  Evaluation e;
  TargetScore reached;
  reached.time_s = 20.000000000000004;
  reached.reached = true;
  reached.cells = 1296;
  reached.d_um = awkward_at(0);
  reached.size_um = awkward_at(1);
  reached.f = awkward_at(5);
  reached.count_error = awkward_at(6);
  for (std::size_t i = 0; i < 9; ++i)
    reached.segments.push_back({{awkward_at(i), awkward_at(i + 1), awkward_at(i + 2)},
                                {awkward_at(i + 3), awkward_at(i + 4), awkward_at(i + 5)},
                                awkward_at(i + 6)});
  for (std::size_t i = 0; i < 11; ++i)
    reached.hull_vertices.push_back({awkward_at(i + 2), awkward_at(i + 3), awkward_at(i + 7)});
  reached.hull_triangles = {{0, 1, 2}, {2, 3, 4}, {0xffffffffu, 0, 0x80000001u}};
  TargetScore unreached;  // a diverged genome's penalty: no segments, no hull
  unreached.time_s = 60;
  unreached.cells = std::numeric_limits<std::int64_t>::max();
  unreached.count_error = 4;
  e.targets = {reached, unreached};
  static constexpr char kWhy[] = "invalid: a \0 byte and UTF-8 \xc2\xb5m";
  e.diverged = std::string(kWhy, sizeof(kWhy) - 1);
  e.diverged_at_s = awkward_at(3);
  e.shape = awkward_at(4);
  e.count_error = awkward_at(2);
  e.fitness = 0.12345678901234568;
  e.cells_per_s = {202, 0, std::numeric_limits<std::int64_t>::min(), -1};
  e.steps = 3600;
  e.wall_s = 1.5e-7;
  return e;
}

void expect_same_bits(const Point3& a, const Point3& b) {
  for (int k = 0; k < 3; ++k) EXPECT_EQ(bits_of(a[k]), bits_of(b[k]));
}

void expect_identical(const TargetScore& a, const TargetScore& b) {
  EXPECT_EQ(bits_of(a.time_s), bits_of(b.time_s));
  EXPECT_EQ(a.reached, b.reached);
  EXPECT_EQ(a.cells, b.cells);
  EXPECT_EQ(bits_of(a.d_um), bits_of(b.d_um));
  EXPECT_EQ(bits_of(a.size_um), bits_of(b.size_um));
  EXPECT_EQ(bits_of(a.f), bits_of(b.f));
  EXPECT_EQ(bits_of(a.count_error), bits_of(b.count_error));
  ASSERT_EQ(a.segments.size(), b.segments.size());
  for (std::size_t i = 0; i < a.segments.size(); ++i) {
    expect_same_bits(a.segments[i].from, b.segments[i].from);
    expect_same_bits(a.segments[i].to, b.segments[i].to);
    EXPECT_EQ(bits_of(a.segments[i].length_um), bits_of(b.segments[i].length_um));
  }
  ASSERT_EQ(a.hull_vertices.size(), b.hull_vertices.size());
  for (std::size_t i = 0; i < a.hull_vertices.size(); ++i)
    expect_same_bits(a.hull_vertices[i], b.hull_vertices[i]);
  EXPECT_EQ(a.hull_triangles, b.hull_triangles);
}

void expect_identical(const Evaluation& a, const Evaluation& b) {
  ASSERT_EQ(a.targets.size(), b.targets.size());
  for (std::size_t k = 0; k < a.targets.size(); ++k) expect_identical(a.targets[k], b.targets[k]);
  EXPECT_EQ(a.diverged, b.diverged);
  EXPECT_EQ(bits_of(a.diverged_at_s), bits_of(b.diverged_at_s));
  EXPECT_EQ(bits_of(a.shape), bits_of(b.shape));
  EXPECT_EQ(bits_of(a.count_error), bits_of(b.count_error));
  EXPECT_EQ(bits_of(a.fitness), bits_of(b.fitness));
  EXPECT_EQ(a.cells_per_s, b.cells_per_s);
  EXPECT_EQ(a.steps, b.steps);
  EXPECT_EQ(bits_of(a.wall_s), bits_of(b.wall_s));
}

std::string encoded(const Evaluation& e) {
  std::string out;
  encode_evaluation(e, out);
  return out;
}

TEST(EvaluationCodec, RoundTripKeepsEveryFieldBitExact) {
  const Evaluation e = sample_evaluation();
  const std::string bytes = encoded(e);
  auto back = decode_evaluation(bytes, "test");
  ASSERT_TRUE(back) << back.error().message();
  expect_identical(e, *back);
  EXPECT_EQ(encoded(*back), bytes);
}

TEST(EvaluationCodec, RoundTripOfAnEmptyEvaluation) {
  const Evaluation e;
  auto back = decode_evaluation(encoded(e), "test");
  ASSERT_TRUE(back) << back.error().message();
  expect_identical(e, *back);
}

TEST(EvaluationCodec, AppendsAfterWhatTheBufferHolds) {
  std::string out = "prefix";
  encode_evaluation(sample_evaluation(), out);
  EXPECT_EQ(out.substr(0, 6), "prefix");
  EXPECT_TRUE(decode_evaluation(std::string_view(out).substr(6), "test"));
}

TEST(EvaluationCodec, RejectsEveryTruncationAndTrailingBytes) {
  const std::string bytes = encoded(sample_evaluation());
  for (std::size_t n = 0; n < bytes.size(); ++n) {
    auto r = decode_evaluation(std::string_view(bytes).substr(0, n), "rank 2");
    ASSERT_FALSE(r) << n;
    EXPECT_EQ(r.error().code, ErrorCode::kFormat);
    EXPECT_EQ(r.error().where, "rank 2");
  }
  auto longer = decode_evaluation(bytes + '\0', "test");
  ASSERT_FALSE(longer);
  EXPECT_NE(longer.error().what.find("1 bytes left over"), std::string::npos)
      << longer.error().what;
}

TEST(EvaluationCodec, RejectsAnotherVersionABadBoolAndAHugeCount) {
  std::string bytes = encoded(sample_evaluation());
  std::string version = bytes;
  version[3] = '\x02';
  EXPECT_FALSE(decode_evaluation(version, "test"));
  std::string flag = bytes;
  flag[4 + 8 + 8] = '\x02';  // the first target's "reached", after the target count and time_s
  auto b = decode_evaluation(flag, "test");
  ASSERT_FALSE(b);
  EXPECT_NE(b.error().what.find("a bool of value 2"), std::string::npos) << b.error().what;
  std::string count = bytes;
  count[4 + 7] = '\x7f';  // a target count near 2^63: rejected before any allocation
  auto c = decode_evaluation(count, "test");
  ASSERT_FALSE(c);
  EXPECT_NE(c.error().what.find("past the end"), std::string::npos) << c.error().what;
}

// The format is canonical (bools are 0 or 1, nothing may follow), so a mutated message either
// fails cleanly or decodes to an Evaluation that encodes back to exactly those bytes.
TEST(EvaluationCodec, MutatedMessagesFailCleanlyOrRoundTrip) {
  const std::string bytes = encoded(sample_evaluation());
  CounterRng rng(13);
  int decoded = 0;
  for (int trial = 0; trial < 3000; ++trial) {
    std::string m = bytes;
    const auto flips = 1 + rng.below(4);
    for (std::uint64_t f = 0; f < flips; ++f)
      m[rng.below(m.size())] = static_cast<char>(rng.below(256));
    if (rng.below(4) == 0) m.resize(rng.below(m.size()));
    auto e = decode_evaluation(m, "mutated");
    if (!e) {
      EXPECT_EQ(e.error().code, ErrorCode::kFormat);
      continue;
    }
    ++decoded;
    EXPECT_EQ(encoded(*e), m) << "trial " << trial;
  }
  EXPECT_GT(decoded, 100) << "most mutations of doubles still decode";
}

}  // namespace
}  // namespace boodle::optimize
