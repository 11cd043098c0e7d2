// The stored form of a selection's voxels (src/store/selection_blob.hpp): what save_selection
// writes reads back, and damaged columns are refused with one line, not a crash, an uncaught
// exception or an allocation of what a count claims. Found by tests/fuzz/store_fuzz.cpp.
#include <gtest/gtest.h>

#include <cstdint>
#include <string>

#include "selection_blob.hpp"

namespace boodle::store::detail {
namespace {

landmarks::Selection sample() {
  landmarks::Selection s;
  s.voxels = {1, 2, 5, 0xfffffffeu};
  s.sources = {{3, "nasion", {1, 2}}, {0, "", {5, 0xfffffffeu}}};
  return s;
}

std::string message(const std::string& voxels, std::int64_t count, const std::string& sources,
                    const std::string& source_voxels) {
  auto r = decode_selection(voxels, count, sources, source_voxels, "sel 'a'");
  EXPECT_FALSE(r.has_value());
  return r ? std::string() : r.error().message();
}

TEST(StoreSelectionBlob, WhatIsEncodedDecodes) {
  const SelectionColumns c = encode_selection(sample());
  EXPECT_EQ(c.voxel_count, 4);
  EXPECT_EQ(c.voxels.size(), 16U);
  auto back = decode_selection(c.voxels, c.voxel_count, c.sources_json, c.source_voxels, "sel");
  ASSERT_TRUE(back) << back.error().message();
  EXPECT_EQ(*back, sample());
}

TEST(StoreSelectionBlob, AHugeOrNegativeCountIsRefusedNotAllocated) {
  // 2^62 * 4 wraps to 0 bytes: the count must be checked against the bytes, not multiplied.
  const std::string m = message("", std::int64_t{1} << 62, "[]", "");
  EXPECT_NE(m.find("sel 'a'"), std::string::npos) << m;
  EXPECT_NE(m.find("wrong size"), std::string::npos) << m;
  EXPECT_EQ(m.find('\n'), std::string::npos) << m;
  EXPECT_NE(message("", -1, "[]", "").find("wrong size"), std::string::npos);
  EXPECT_NE(message("abc", 0, "[]", "").find("wrong size"), std::string::npos);
}

TEST(StoreSelectionBlob, SourceCountsPastTheStoredVoxelsAreRefused) {
  EXPECT_NE(message("", 0, R"([{"count": 2}])", "1234").find("truncated"), std::string::npos);
  // (offset + 2^62) * 4 wraps to 4 bytes: refused, not 2^62 indices.
  EXPECT_NE(message("", 0, R"([{"count": 1}, {"count": 4611686018427387903}])", "12345678")
                .find("truncated"),
            std::string::npos);
}

TEST(StoreSelectionBlob, WrongTypesAreErrorsNotExceptions) {
  EXPECT_NE(message("", 0, R"([{"count": "2"}])", "").find("'count' is not an unsigned"),
            std::string::npos);
  EXPECT_NE(message("", 0, R"([{"count": -1}])", "").find("'count' is not an unsigned"),
            std::string::npos);
  EXPECT_NE(message("", 0, R"([{"label": 7}])", "").find("'label' is not a string"),
            std::string::npos);
  EXPECT_NE(message("", 0, R"([{"landmark_id": 1.5}])", "").find("'landmark_id'"),
            std::string::npos);
  EXPECT_NE(message("", 0, "[3]", "").find("not an object"), std::string::npos);
  EXPECT_NE(message("", 0, R"({"count": 1})", "").find("not a JSON array"), std::string::npos);
  EXPECT_NE(message("", 0, "[", "").find("not a JSON array"), std::string::npos);
}

}  // namespace
}  // namespace boodle::store::detail
