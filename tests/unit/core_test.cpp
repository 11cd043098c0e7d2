#include <gtest/gtest.h>

#include <atomic>
#include <filesystem>
#include <stdexcept>
#include <vector>

#include "boodle/core/error.hpp"
#include "boodle/core/fs.hpp"
#include "boodle/core/hash.hpp"
#include "boodle/core/parallel.hpp"
#include "boodle/core/rng.hpp"
#include "boodle/core/units.hpp"

namespace boodle {
namespace {

TEST(Units, ParsesSuffixesAndBareMicrometres) {
  EXPECT_DOUBLE_EQ(*parse_length_um("200um", "--r"), 200.0);
  EXPECT_DOUBLE_EQ(*parse_length_um("0.2mm", "--r"), 200.0);
  EXPECT_DOUBLE_EQ(*parse_length_um("4\xC2\xB5m", "--r"), 4.0);
  EXPECT_DOUBLE_EQ(*parse_length_um("500nm", "--r"), 0.5);
  EXPECT_DOUBLE_EQ(*parse_length_um("12.5", "--r"), 12.5);
  auto bad = parse_length_um("12 parsecs", "--radius");
  ASSERT_FALSE(bad);
  EXPECT_NE(bad.error().message().find("--radius"), std::string::npos);
  EXPECT_NE(bad.error().message().find("expected"), std::string::npos);
}

TEST(Hash, ChunkingDoesNotChangeTheDigest) {
  std::vector<unsigned char> data(100000);
  for (std::size_t i = 0; i < data.size(); ++i) data[i] = static_cast<unsigned char>(i * 31);
  Hasher h;
  h.update(data.data(), 1234);
  h.update(data.data() + 1234, data.size() - 1234);
  EXPECT_EQ(h.digest(), hash_bytes(data.data(), data.size()));
  data[500] ^= 1;
  EXPECT_NE(h.digest(), hash_bytes(data.data(), data.size()));
  EXPECT_EQ(h.digest().hex().size(), 32u);
}

TEST(Fs, AtomicWriteReplacesWholeFile) {
  const auto dir = std::filesystem::temp_directory_path() / "boodle_core_test";
  std::filesystem::create_directories(dir);
  const auto f = dir / "a.txt";
  ASSERT_TRUE(write_file_atomic(f, "first"));
  ASSERT_TRUE(write_file_atomic(f, "second"));
  EXPECT_EQ(*read_file(f), "second");
  for (const auto& e : std::filesystem::directory_iterator(dir)) {
    EXPECT_EQ(e.path().filename().string().rfind(".tmp-", 0), std::string::npos);
  }
  std::filesystem::remove_all(dir);
}

TEST(Rng, CounterBasedAndDeterministic) {
  CounterRng a(42, 7, 3), b(42, 7, 3), c(42, 8, 3);
  for (int i = 0; i < 100; ++i) {
    const auto x = a.next_u64();
    EXPECT_EQ(x, b.next_u64());
    EXPECT_NE(x, c.next_u64());
  }
  CounterRng u(1);
  double sum = 0.0;
  for (int i = 0; i < 10000; ++i) {
    const double x = u.uniform();
    ASSERT_GE(x, 0.0);
    ASSERT_LT(x, 1.0);
    sum += x;
  }
  EXPECT_NEAR(sum / 10000.0, 0.5, 0.02);
}

TEST(ParallelFor, FixedChunksCoverTheRangeOnce) {
  for (int threads : {1, 2}) {
    ParallelFor pool(threads);
    std::vector<std::atomic<int>> hits(1003);
    pool.run(hits.size(), 64, [&](std::size_t b, std::size_t e) {
      EXPECT_EQ(b % 64, 0u);
      for (std::size_t i = b; i < e; ++i) hits[i]++;
    });
    for (const auto& h : hits) EXPECT_EQ(h.load(), 1);
  }
}

// Both implementations (TBB; the std::thread pool under ThreadSanitizer): an exception in a
// body reaches the caller, a run inside a run finishes, and the pool is reusable after either.
TEST(ParallelFor, ExceptionsReachTheCallerAndNestedRunsFinish) {
  for (int threads : {2, 3}) {
    ParallelFor pool(threads);
    EXPECT_THROW(pool.run(100, 1,
                          [&](std::size_t b, std::size_t) {
                            if (b == 57) throw std::runtime_error("chunk 57");
                          }),
                 std::runtime_error);
    std::vector<std::atomic<int>> hits(40 * 50);
    pool.run(40, 1, [&](std::size_t b, std::size_t e) {
      for (std::size_t i = b; i < e; ++i)
        pool.run(50, 7, [&](std::size_t b2, std::size_t e2) {
          for (std::size_t j = b2; j < e2; ++j) hits[i * 50 + j]++;
        });
    });
    for (const auto& h : hits) EXPECT_EQ(h.load(), 1);
    std::atomic<std::size_t> sum{0};
    for (int k = 0; k < 200; ++k)
      pool.run(9, 1, [&](std::size_t b, std::size_t e) { sum += e - b; });
    EXPECT_EQ(sum.load(), 200u * 9u);
  }
}

TEST(Expected, CarriesValueOrError) {
  Expected<int> v = 3;
  ASSERT_TRUE(v);
  EXPECT_EQ(*v, 3);
  Expected<int> e = make_error(ErrorCode::kFormat, "a.nrrd:3", "bad field", "a number");
  ASSERT_FALSE(e);
  EXPECT_EQ(e.error().message(), "a.nrrd:3: bad field (expected a number)");
}

}  // namespace
}  // namespace boodle
