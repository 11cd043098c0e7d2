// The text readers' shared pieces (src/landmarks/io_detail.hpp): the line cursor that the pts,
// tag, tps and Morphologika readers walk their files with, and the x y z reader they share.

#include <gtest/gtest.h>

#include "boodle/core/text.hpp"

#include <string>
#include <string_view>
#include <vector>

#include "io_detail.hpp"

using namespace boodle::landmarks::io_detail;
using boodle::ErrorCode;
using boodle::landmarks::ReadOptions;

namespace {

/// The (number, text) of every line the cursor hands out.
std::vector<std::pair<std::size_t, std::string>> walk(LineCursor cursor) {
  std::vector<std::pair<std::size_t, std::string>> out;
  while (const Line* line = cursor.next()) out.emplace_back(line->number, line->text);
  return out;
}

using Lines = std::vector<std::pair<std::size_t, std::string>>;

TEST(LandmarkText, CursorSkipsBlankLinesAndKeepsTheFileLineNumbers) {
  EXPECT_EQ(walk(LineCursor("a\n\n  \t\nb\n\nc")), (Lines{{1, "a"}, {4, "b"}, {6, "c"}}));
}

TEST(LandmarkText, CursorDropsCarriageReturns) {
  // Windows line ends, and a stray CR inside a line as some Slicer versions write.
  EXPECT_EQ(walk(LineCursor("a 1\r\n\r\nb\r2\r\n")), (Lines{{1, "a 1"}, {3, "b2"}}));
}

TEST(LandmarkText, CursorSkipsCommentLinesOnlyWhenAskedTo) {
  const std::string_view text = "'#1\n1 2 3\n  ' indented comment\n4 5 6\n";
  EXPECT_EQ(walk(LineCursor(text, '\'')), (Lines{{2, "1 2 3"}, {4, "4 5 6"}}));
  EXPECT_EQ(walk(LineCursor(text)).size(), 4u);
}

TEST(LandmarkText, CursorLastNumberPointsAtTheEndOfTheText) {
  EXPECT_EQ(LineCursor("a\nb\n\n").last_number(), 3u);
  EXPECT_EQ(LineCursor("a\nb").last_number(), 2u);
  EXPECT_EQ(LineCursor("").last_number(), 1u);
  EXPECT_EQ(LineCursor("").last_number(7), 7u);
}

TEST(LandmarkText, ParseXyzReadsThreeNumbers) {
  const std::vector<std::string_view> tok{"+1.5", "-2e3", "0"};
  auto p = parse_xyz(tok, "f.pts", 4, "x y z");
  ASSERT_TRUE(p.has_value());
  EXPECT_EQ(*p, Eigen::Vector3d(1.5, -2000.0, 0.0));
}

TEST(LandmarkText, ParseXyzNamesTheBadTokenAndTheLine) {
  const std::vector<std::string_view> tok{"1", "two", "3"};
  auto p = parse_xyz(tok, "f.pts", 12, "x y z (three numbers)");
  ASSERT_FALSE(p.has_value());
  EXPECT_EQ(p.error().code, ErrorCode::kFormat);
  EXPECT_EQ(p.error().where, "f.pts:12");
  EXPECT_EQ(p.error().what, "'two' is not a number");
  EXPECT_EQ(p.error().expected, "x y z (three numbers)");
}

TEST(LandmarkText, ReadersReportTheFileLineOfABadCoordinate) {
  // Blank lines, CR LF and comments before the bad line do not shift the number it reports.
  ReadOptions options;
  auto pts = parse_pts("Version 1.0\r\n\r\n2\r\nA 1 2 3\r\n\r\nB 1 x 3\r\n", "f.pts", options);
  ASSERT_FALSE(pts.has_value());
  EXPECT_EQ(pts.error().where, "f.pts:6");
  auto tps = parse_tps("LM3=2\n1 2 3\n\n1 2 nan?\n", "f.tps", options);
  ASSERT_FALSE(tps.has_value());
  EXPECT_EQ(tps.error().where, "f.tps:4");
  auto morph = parse_morphologika(
      "[individuals]\n1\n[landmarks]\n2\n[dimensions]\n3\n[rawpoints]\n'#1\n1 2 3\n' c\n1 2 z\n",
      "f.txt", options);
  ASSERT_FALSE(morph.has_value());
  EXPECT_EQ(morph.error().where, "f.txt:11");
  EXPECT_EQ(morph.error().what, "'z' is not a number");
}

}  // namespace

namespace {

TEST(LandmarkText, Utf8CheckFollowsRfc3629) {
  using boodle::text::first_invalid_utf8;
  using boodle::text::is_utf8;
  EXPECT_TRUE(is_utf8("plain ascii"));
  EXPECT_TRUE(is_utf8("caf\xC3\xA9 \xE2\x82\xAC \xF0\x9F\x90\x94"));  // é, €, a chicken
  EXPECT_FALSE(is_utf8("caf\xE9"));                                  // Latin-1 é
  EXPECT_FALSE(is_utf8("\xC0\xAF"));                                 // overlong '/'
  EXPECT_FALSE(is_utf8("\xED\xA0\x80"));                             // a surrogate
  EXPECT_FALSE(is_utf8("\xF4\x90\x80\x80"));                         // above U+10FFFF
  EXPECT_FALSE(is_utf8("\xE2\x82"));                                 // cut short
  EXPECT_EQ(first_invalid_utf8("caf\xE9"), 3u);
  EXPECT_EQ(first_invalid_utf8("\xC3\xA9t\xC3\xA9\xFF"), 5u);
  EXPECT_FALSE(first_invalid_utf8("caf\xC3\xA9").has_value());
  EXPECT_EQ(latin1_to_utf8("caf\xE9 \xFF"), "caf\xC3\xA9 \xC3\xBF");
}

TEST(LandmarkText, OnlyTheLinesThatAreNotUtf8AreDecodedEachWithAWarning) {
  std::vector<std::string> warnings;
  EXPECT_FALSE(decode_non_utf8_lines("a\n\xC3\xA9\n", "f.fcsv", &warnings));
  EXPECT_TRUE(warnings.empty());
  // Line 2 is Latin-1 (é), line 3 UTF-8 (é) and stays as it is.
  auto text = decode_non_utf8_lines("a\nb\xE9\n\xC3\xA9\nc\xE8\r\n", "f.fcsv", &warnings);
  ASSERT_TRUE(text);
  EXPECT_EQ(*text, "a\nb\xC3\xA9\n\xC3\xA9\nc\xC3\xA8\r\n");
  ASSERT_EQ(warnings.size(), 2u);
  EXPECT_NE(warnings[0].find("f.fcsv:2"), std::string::npos) << warnings[0];
  EXPECT_NE(warnings[1].find("f.fcsv:4"), std::string::npos) << warnings[1];
  EXPECT_NE(warnings[0].find("Latin-1"), std::string::npos) << warnings[0];
}

}  // namespace
