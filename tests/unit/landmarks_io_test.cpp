// Landmark file formats: hand-written fixtures, round trips, malformed input and the real files.

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "boodle/landmarks/io.hpp"

namespace fs = std::filesystem;
using boodle::ErrorCode;
using namespace boodle::landmarks;

namespace {

const fs::path kFixtures = fs::path(BOODLE_SOURCE_DIR) / "tests/data/landmarks";
const fs::path kReal = fs::path(BOODLE_REAL_DATA_DIR);

/// The three fixture points (see tests/data/landmarks/README.md) in LPS µm.
const Eigen::Vector3d kNasion{1500.0, -2250.0, 3000.0};
const Eigen::Vector3d kBregma{-10000.0, 20500.0, -30125.0};
const Eigen::Vector3d kLambda{1.0, 0.0, 100000.0};

void expect_near(const Eigen::Vector3d& a, const Eigen::Vector3d& b, double tol = 1e-9) {
  EXPECT_NEAR(a.x(), b.x(), tol);
  EXPECT_NEAR(a.y(), b.y(), tol);
  EXPECT_NEAR(a.z(), b.z(), tol);
}

void expect_three_points(const LandmarkSet& set, bool labelled) {
  std::vector<const Landmark*> points;
  for (const auto& l : set.landmarks)
    if (l.kind == LandmarkKind::kPoint) points.push_back(&l);
  ASSERT_EQ(points.size(), 3u);
  expect_near(points[0]->position_um(), kNasion);
  expect_near(points[1]->position_um(), kBregma);
  expect_near(points[2]->position_um(), kLambda);
  if (labelled) {
    EXPECT_EQ(points[0]->label, "nasion");
    EXPECT_EQ(points[1]->label, "bregma");
  } else {
    EXPECT_EQ(points[0]->label, "1");
    EXPECT_EQ(points[2]->label, "3");
  }
}

/// format → parse gives the same landmarks (positions to 1e-9 µm).
void expect_round_trip(const LandmarkSet& set, LandmarkFormat format, bool keeps_labels,
                       const WriteOptions& wo = {}, const ReadOptions& ro = {}) {
  auto text = format_landmarks(set, format, wo);
  ASSERT_TRUE(text) << text.error().message();
  auto back = parse_landmarks(*text, format, "round-trip", ro);
  ASSERT_TRUE(back) << back.error().message() << "\n" << *text;
  ASSERT_EQ(back->size(), set.size()) << *text;
  for (std::size_t i = 0; i < set.size(); ++i) {
    const auto& a = set.landmarks[i];
    const auto& b = back->landmarks[i];
    EXPECT_EQ(a.kind, b.kind);
    ASSERT_EQ(a.points_um.size(), b.points_um.size());
    for (std::size_t p = 0; p < a.points_um.size(); ++p)
      expect_near(a.points_um[p], b.points_um[p]);
    if (keeps_labels) {
      EXPECT_EQ(a.label, b.label);
    }
  }
}

}  // namespace

TEST(LandmarkFormats, SlicerJsonFixture) {
  auto set = read_landmarks(kFixtures / "markups.mrk.json");
  ASSERT_TRUE(set) << set.error().message();
  EXPECT_EQ(set->name, "skull");  // the Fiducial markup's name
  ASSERT_EQ(set->size(), 5u);     // 3 defined points (1 missing skipped), a curve, a closed curve
  expect_three_points(*set, true);
  EXPECT_EQ(set->landmarks[0].description, "tip of the nose");
  EXPECT_FALSE(set->landmarks[1].visible);
  EXPECT_FALSE(set->landmarks[1].description.has_value());
  const Landmark& curve = set->landmarks[3];
  EXPECT_EQ(curve.kind, LandmarkKind::kCurve);
  EXPECT_EQ(curve.label, "midline");
  ASSERT_EQ(curve.points_um.size(), 3u);
  expect_near(curve.points_um[2], {1000.0, 1000.0, 0.0});  // declared LPS: unchanged
  const Landmark& outline = set->landmarks[4];
  EXPECT_EQ(outline.kind, LandmarkKind::kClosedCurve);
  expect_near(outline.points_um[1], {2000.0, 0.0, 5000.0});  // no coordinateSystem: LPS
  expect_round_trip(*set, LandmarkFormat::kSlicerJson, true);
  expect_round_trip(*set, LandmarkFormat::kSlicerJson, true,
                    {.coordinate_system = CoordinateSystem::kRas});
  // Slicer JSON also keeps visibility and descriptions.
  auto text = format_landmarks(*set, LandmarkFormat::kSlicerJson);
  ASSERT_TRUE(text);
  auto back = parse_landmarks(*text, LandmarkFormat::kSlicerJson, "x");
  ASSERT_TRUE(back);
  EXPECT_EQ(back->landmarks[0].description, "tip of the nose");
  EXPECT_FALSE(back->landmarks[1].visible);
  EXPECT_EQ(back->name, "skull");
}

TEST(LandmarkFormats, FcsvFixture) {
  auto set = read_landmarks(kFixtures / "points.fcsv");
  ASSERT_TRUE(set) << set.error().message();
  EXPECT_EQ(set->name, "points");
  expect_three_points(*set, true);
  EXPECT_EQ(set->landmarks[0].description, "tip, of the nose");  // quoted comma
  EXPECT_FALSE(set->landmarks[1].visible);
  EXPECT_EQ(set->landmarks[2].label, "say \"lambda\"");  // quoted quotes; extra fields ignored
  expect_round_trip(*set, LandmarkFormat::kFcsv, true);
  expect_round_trip(*set, LandmarkFormat::kFcsv, true,
                    {.coordinate_system = CoordinateSystem::kRas});
}

TEST(LandmarkFormats, FcsvLegacyRasWithCarriageReturns) {
  auto set = read_landmarks(kFixtures / "legacy_ras.fcsv");
  ASSERT_TRUE(set) << set.error().message();
  expect_three_points(*set, true);
  // CoordinateSystem = 1 means LPS; no header at all means RAS (Slicer before 4.11).
  auto lps = parse_landmarks("# CoordinateSystem = 1\na,1,2,3,0,0,0,1,1,1,0,p,,\n",
                             LandmarkFormat::kFcsv, "t");
  ASSERT_TRUE(lps);
  expect_near(lps->landmarks[0].position_um(), {1000, 2000, 3000});
  auto bare = parse_landmarks("a,1,2,3,0,0,0,1,1,1,0,p,,\n", LandmarkFormat::kFcsv, "t");
  ASSERT_TRUE(bare);
  expect_near(bare->landmarks[0].position_um(), {-1000, -2000, 3000});
}

TEST(LandmarkFormats, PtsFixture) {
  auto set = read_landmarks(kFixtures / "points.pts");
  ASSERT_TRUE(set) << set.error().message();
  expect_three_points(*set, true);
  expect_round_trip(*set, LandmarkFormat::kPts, true);
}

TEST(LandmarkFormats, MniTagFixture) {
  auto set = read_landmarks(kFixtures / "points.tag");
  ASSERT_TRUE(set) << set.error().message();
  expect_three_points(*set, true);
  expect_round_trip(*set, LandmarkFormat::kMniTag, true);
  // Two volumes: the first volume's coordinates are used.
  auto two = parse_landmarks("MNI Tag Point File\nVolumes = 2;\nPoints =\n 1 2 3 9 9 9 \"a\";\n",
                             LandmarkFormat::kMniTag, "t");
  ASSERT_TRUE(two) << two.error().message();
  expect_near(two->landmarks[0].position_um(), {-1000, -2000, 3000});
}

TEST(LandmarkFormats, TpsFixtureWithSpecimensAndCurves) {
  auto specimens = read_landmark_specimens(kFixtures / "specimens.tps");
  ASSERT_TRUE(specimens) << specimens.error().message();
  ASSERT_EQ(specimens->size(), 2u);
  const LandmarkSet& a = (*specimens)[0];
  EXPECT_EQ(a.name, "skull_a");
  expect_three_points(a, false);
  ASSERT_EQ(a.size(), 4u);
  EXPECT_EQ(a.landmarks[3].kind, LandmarkKind::kCurve);
  EXPECT_EQ(a.landmarks[3].label, "curve1");
  const LandmarkSet& b = (*specimens)[1];
  EXPECT_EQ(b.name, "skull_b");
  expect_near(b.landmarks[1].position_um(), 2.0 * kBregma);  // SCALE=2
  auto text = format_landmark_specimens(*specimens, LandmarkFormat::kTps);
  ASSERT_TRUE(text);
  auto back = parse_landmark_specimens(*text, LandmarkFormat::kTps, "rt");
  ASSERT_TRUE(back) << back.error().message();
  ASSERT_EQ(back->size(), 2u);
  EXPECT_EQ((*back)[1].name, "skull_b");
  expect_round_trip(a, LandmarkFormat::kTps, true);  // labels are 1..N and curveN anyway
  ReadOptions second;
  second.specimen = 1;
  auto picked = read_landmarks(kFixtures / "specimens.tps", second);
  ASSERT_TRUE(picked);
  EXPECT_EQ(picked->name, "skull_b");
}

TEST(LandmarkFormats, MorphologikaFixture) {
  auto specimens = read_landmark_specimens(kFixtures / "specimens.txt");
  ASSERT_TRUE(specimens) << specimens.error().message();
  ASSERT_EQ(specimens->size(), 2u);
  EXPECT_EQ((*specimens)[0].name, "skull_a");
  expect_three_points((*specimens)[0], false);
  expect_near((*specimens)[1].landmarks[2].position_um(), 2.0 * kLambda);
  auto text = format_landmark_specimens(*specimens, LandmarkFormat::kMorphologika);
  ASSERT_TRUE(text);
  auto back = parse_landmark_specimens(*text, LandmarkFormat::kMorphologika, "rt");
  ASSERT_TRUE(back) << back.error().message();
  ASSERT_EQ(back->size(), 2u);
  EXPECT_EQ((*back)[1].name, "skull_b");
  expect_round_trip((*specimens)[0], LandmarkFormat::kMorphologika, true);
}

TEST(LandmarkFormats, AllFixturesAgree) {
  // The same points through every format land on the same LPS µm positions.
  for (const char* name : {"markups.mrk.json", "points.fcsv", "legacy_ras.fcsv", "points.pts",
                           "points.tag", "specimens.tps", "specimens.txt"}) {
    SCOPED_TRACE(name);
    auto set = read_landmarks(kFixtures / name);
    ASSERT_TRUE(set) << set.error().message();
    const auto& l = set->landmarks;
    expect_near(l[0].position_um(), kNasion);
    expect_near(l[1].position_um(), kBregma);
  }
}

TEST(LandmarkFormats, UnitOverride) {
  ReadOptions um;
  um.unit_um = 1.0;
  auto set = read_landmarks(kFixtures / "points.pts", um);
  ASSERT_TRUE(set);
  expect_near(set->landmarks[0].position_um(), kNasion / 1000.0);
  WriteOptions wo;
  wo.unit_um = 1.0;
  expect_round_trip(*set, LandmarkFormat::kPts, true, wo, um);
  ReadOptions bad;
  bad.unit_um = -1.0;
  auto err = read_landmarks(kFixtures / "points.pts", bad);
  ASSERT_FALSE(err);
  EXPECT_EQ(err.error().code, ErrorCode::kInvalidArgument);
  // Slicer JSON declares its unit: only mm and um can be written.
  WriteOptions odd;
  odd.unit_um = 10.0;
  EXPECT_FALSE(format_landmarks(*set, LandmarkFormat::kSlicerJson, odd));
  auto um_json = parse_landmarks(
      R"({"markups":[{"type":"Fiducial","coordinateUnits":"um","controlPoints":[{"position":[1,2,3]}]}]})",
      LandmarkFormat::kSlicerJson, "t");
  ASSERT_TRUE(um_json) << um_json.error().message();
  expect_near(um_json->landmarks[0].position_um(), {1, 2, 3});
}

TEST(LandmarkFormats, CurvesRejectedByPointFormats) {
  auto set = read_landmarks(kFixtures / "markups.mrk.json");
  ASSERT_TRUE(set);
  for (auto f : {LandmarkFormat::kFcsv, LandmarkFormat::kPts, LandmarkFormat::kMniTag,
                 LandmarkFormat::kMorphologika, LandmarkFormat::kTps}) {
    auto text = format_landmarks(*set, f);  // TPS: the closed curve
    ASSERT_FALSE(text) << to_string(f);
    EXPECT_EQ(text.error().code, ErrorCode::kUnsupported);
  }
}

TEST(LandmarkFormats, WriteAtomicallyAndReadBack) {
  auto set = read_landmarks(kFixtures / "points.fcsv");
  ASSERT_TRUE(set);
  const fs::path dir = fs::temp_directory_path() / "boodle_landmarks_io_test";
  fs::create_directories(dir);
  for (const char* name :
       {"out.mrk.json", "out.fcsv", "out.pts", "out.tag", "out.tps", "out.txt"}) {
    SCOPED_TRACE(name);
    ASSERT_TRUE(write_landmarks(*set, dir / name));
    auto back = read_landmarks(dir / name);
    ASSERT_TRUE(back) << back.error().message();
    expect_near(back->landmarks[1].position_um(), kBregma);
  }
  fs::remove_all(dir);
}

// ----- malformed input: kFormat, "source:line", and the expected syntax -----

struct BadCase {
  LandmarkFormat format;
  const char* text;
  const char* where;  // expected "source:line" or "source#pointer"
};

TEST(LandmarkFormats, MalformedInputNamesLineAndSyntax) {
  const BadCase cases[] = {
      {LandmarkFormat::kFcsv, "# CoordinateSystem = 0\na,1,zz,3,0,0,0,1,1,1,0,p,,\n", "bad:2"},
      {LandmarkFormat::kFcsv, "# CoordinateSystem = 7\n", "bad:1"},
      {LandmarkFormat::kFcsv, "a,1,2,3\nb,1\n", "bad:2"},
      {LandmarkFormat::kFcsv, "a,1,2,3,0,0,0,1,1,1,0,\"unterminated,,\n", "bad:1"},
      {LandmarkFormat::kPts, "Version 1.0\n2\nA 1 2 3\n", "bad:3"},
      {LandmarkFormat::kPts, "Version 1.0\n1\nA 1 2\n", "bad:3"},
      {LandmarkFormat::kPts, "Versoin 1.0\n1\nA 1 2 3\n", "bad:1"},
      {LandmarkFormat::kPts, "Version 1.0\n1\nA 1 2 3\nB 4 5 6\n", "bad:4"},
      {LandmarkFormat::kMniTag, "MNI Tag Point File\nVolumes = 1;\nPoints =\n 1 2 \"a\";\n",
       "bad:4"},
      {LandmarkFormat::kMniTag, "Not a tag file\n", "bad:1"},
      {LandmarkFormat::kMniTag, "MNI Tag Point File\nVolumes = 1;\nPoints =\n 1 2 3 \"a\"\n",
       "bad:4"},
      {LandmarkFormat::kTps, "LM3=2\n1 2 3\n4 5\n", "bad:3"},
      {LandmarkFormat::kTps, "LM3=1\n1 2 3\nFOO=1\n", "bad:3"},
      {LandmarkFormat::kTps, "LM3=x\n", "bad:1"},
      {LandmarkFormat::kMorphologika,
       "[individuals]\n1\n[landmarks]\n2\n[dimensions]\n3\n[rawpoints]\n1 2 3\n", "bad:7"},
      {LandmarkFormat::kMorphologika, "[individuals]\n1\n[bogus]\n", "bad:3"},
      {LandmarkFormat::kMorphologika,
       "[individuals]\n1\n[landmarks]\n1\n[dimensions]\n3\n[rawpoints]\n1 a 3\n", "bad:8"},
      {LandmarkFormat::kSlicerJson, "{\n \"markups\": [\n  {\"type\": \"Fiducial\",,}\n ]\n}\n",
       "bad:3"},
      {LandmarkFormat::kSlicerJson,
       R"({"markups":[{"type":"Fiducial","controlPoints":[{"position":[1,2]}]}]})",
       "bad#/markups/0/controlPoints/0/position"},
      {LandmarkFormat::kSlicerJson, R"({"markups":[{"type":"Fiducial","coordinateSystem":"XYZ"}]})",
       "bad#/markups/0/coordinateSystem"},
  };
  for (const auto& c : cases) {
    SCOPED_TRACE(c.text);
    auto r = parse_landmarks(c.text, c.format, "bad");
    ASSERT_FALSE(r);
    EXPECT_EQ(r.error().code, ErrorCode::kFormat) << r.error().message();
    EXPECT_EQ(r.error().where, c.where) << r.error().message();
    EXPECT_FALSE(r.error().expected.empty()) << r.error().message();
  }
  // Valid but unsupported input is kUnsupported.
  auto lm2 = parse_landmarks("LM=1\n1 2\n", LandmarkFormat::kTps, "t");
  ASSERT_FALSE(lm2);
  EXPECT_EQ(lm2.error().code, ErrorCode::kUnsupported);
  auto plane =
      parse_landmarks(R"({"markups":[{"type":"Plane"}]})", LandmarkFormat::kSlicerJson, "t");
  ASSERT_FALSE(plane);
  EXPECT_EQ(plane.error().code, ErrorCode::kUnsupported);
}

TEST(LandmarkFormats, FormatNamesAndExtensions) {
  EXPECT_EQ(*format_from_path("a/b.mrk.json"), LandmarkFormat::kSlicerJson);
  EXPECT_EQ(*format_from_path("x.FCSV"), LandmarkFormat::kFcsv);
  EXPECT_EQ(*format_from_path("x.tag"), LandmarkFormat::kMniTag);
  EXPECT_FALSE(format_from_path("x.obj"));
  EXPECT_EQ(*parse_landmark_format("morphologika"), LandmarkFormat::kMorphologika);
  EXPECT_FALSE(parse_landmark_format("nope"));
}

// ----- the real files (../shared/data/real) -----

TEST(LandmarkRealFiles, GorillaFcsvRasAndJsonLpsAgreeExactly) {
  auto fcsv = read_landmarks(kReal / "landmarks/Gorilla_template_LM1.fcsv");
  ASSERT_TRUE(fcsv) << fcsv.error().message();
  auto json = read_landmarks(kReal / "landmarks/Gorilla_template_LM1.json");
  ASSERT_TRUE(json) << json.error().message();
  ASSERT_EQ(fcsv->size(), 41u);
  ASSERT_EQ(json->size(), 41u);
  for (std::size_t i = 0; i < 41; ++i) {
    SCOPED_TRACE(i);
    EXPECT_EQ(fcsv->landmarks[i].label, json->landmarks[i].label);
    // RAS (fcsv, CoordinateSystem = 0) and LPS (json): identical LPS positions, bit for bit.
    EXPECT_EQ(fcsv->landmarks[i].position_um(), json->landmarks[i].position_um());
  }
  EXPECT_EQ(fcsv->landmarks[0].label, "Gorilla_template_LM1-1");
  // First fcsv line: 111.987,312.757,-148.078 RAS mm.
  expect_near(fcsv->landmarks[0].position_um(), {-111987.0, -312757.0, -148078.0}, 1e-6);
}

TEST(LandmarkRealFiles, GorillaJsonRoundTrips) {
  auto json = read_landmarks(kReal / "landmarks/Gorilla_template_LM1.json");
  ASSERT_TRUE(json);
  expect_round_trip(*json, LandmarkFormat::kSlicerJson, true);
  expect_round_trip(*json, LandmarkFormat::kFcsv, true);
}

TEST(LandmarkRealFiles, Fcsv56WithExtraFieldsAndCarriageReturns) {
  auto set = read_landmarks(kReal / "landmarks/4074_S_lm1.fcsv");
  ASSERT_TRUE(set) << set.error().message();
  ASSERT_EQ(set->size(), 55u);
  EXPECT_EQ(set->landmarks[0].label, "1");
  EXPECT_EQ(set->landmarks[54].label, "55");
  EXPECT_FALSE(set->landmarks[0].description.has_value());
  // 10.2321648,3.7182600000000003,6.695488800000001 RAS mm.
  expect_near(set->landmarks[0].position_um(), {-10232.1648, -3718.26, 6695.4888}, 1e-6);
  expect_round_trip(*set, LandmarkFormat::kFcsv, true);
}

TEST(LandmarkRealFiles, IdavPts624Points) {
  auto set = read_landmarks(kReal / "mesh-landmarks/landmarks.pts");
  ASSERT_TRUE(set) << set.error().message();
  ASSERT_EQ(set->size(), 624u);
  EXPECT_EQ(set->landmarks[0].label, "S000");
  expect_near(set->landmarks[0].position_um(),
              {142828.718185425, 98075.7427215576, 10773.8571166992}, 1e-6);
  EXPECT_EQ(set->landmarks.back().label, "P007-035");
  expect_round_trip(*set, LandmarkFormat::kPts, true);
}

namespace {

// Regression (issue 11): a Latin-1 label made the store's JSON throw type_error 316. It is read
// as UTF-8 now, with one warning that names the line, in every format that has text.
TEST(LandmarkFormats, Latin1LabelsAreDecodedWithAWarningNamingTheLine) {
  const std::string fcsv =
      "# Markups fiducial file version = 4.11\n# CoordinateSystem = LPS\n"
      "# columns = id,x,y,z,ow,ox,oy,oz,vis,sel,lock,label,desc,associatedNodeID\n"
      "1,1.0,2.0,3.0,0,0,0,1,1,1,0,caf\xE9,cr\xE8me,\n";
  const fs::path dir = fs::temp_directory_path() / ("boodle-latin1-" + std::to_string(getpid()));
  fs::create_directories(dir);
  std::ofstream(dir / "latin1.fcsv", std::ios::binary) << fcsv;
  std::vector<std::string> warnings;
  auto set = read_landmarks(dir / "latin1.fcsv", {}, &warnings);
  fs::remove_all(dir);
  ASSERT_TRUE(set) << set.error().message();
  ASSERT_EQ(set->size(), 1u);
  EXPECT_EQ(set->landmarks[0].label, "caf\xC3\xA9");
  EXPECT_EQ(set->landmarks[0].description, "cr\xC3\xA8me");
  ASSERT_EQ(warnings.size(), 1u);
  EXPECT_NE(warnings[0].find("latin1.fcsv:4"), std::string::npos) << warnings[0];
  EXPECT_NO_THROW((void)to_json(*set).dump());

  struct Case {
    LandmarkFormat format;
    std::string text, label;
  };
  const std::vector<Case> cases = {
      {LandmarkFormat::kSlicerJson,
       "{\"markups\":[{\"type\":\"Fiducial\",\"controlPoints\":[{\"label\":\"\xE9\","
       "\"position\":[1,2,3]}]}]}",
       "\xC3\xA9"},
      {LandmarkFormat::kPts, "Version 1.0\n1\n\xE9 1 2 3\n", "\xC3\xA9"},
      {LandmarkFormat::kMniTag, "MNI Tag Point File\nVolumes = 1;\nPoints =\n 1 2 3 \"\xE9\";\n",
       "\xC3\xA9"},
  };
  for (const auto& c : cases) {
    std::vector<std::string> w;
    auto s = parse_landmarks(c.text, c.format, "f", {}, &w);
    ASSERT_TRUE(s) << to_string(c.format) << ": " << s.error().message();
    EXPECT_EQ(s->landmarks.at(0).label, c.label) << to_string(c.format);
    EXPECT_EQ(w.size(), 1u) << to_string(c.format);
    EXPECT_NO_THROW((void)to_json(*s).dump()) << to_string(c.format);
  }
  // TPS and Morphologika have no labels; their set names (ID=, the individual) are text.
  std::vector<std::string> w;
  auto tps = parse_landmarks("LM3=1\n1 2 3\nID=b\xE9te\n", LandmarkFormat::kTps, "f", {}, &w);
  ASSERT_TRUE(tps) << tps.error().message();
  EXPECT_NO_THROW((void)to_json(*tps).dump());
  EXPECT_EQ(w.size(), 1u);
}

// A fuzz finding (tests/fuzz/landmarks_fuzz.cpp): a number beyond double in a Slicer JSON file
// escaped as nlohmann's out_of_range 406; it is a format error naming the file.
TEST(LandmarkIo, ANumberBeyondDoubleInSlicerJsonIsAFormatError) {
  auto r = parse_landmark_specimens("[552,-92.0,1e+3838]", LandmarkFormat::kSlicerJson, "x.mrk.json");
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().code, ErrorCode::kFormat);
  EXPECT_NE(r.error().message().find("x.mrk.json"), std::string::npos);
  EXPECT_NE(r.error().message().find("number overflow"), std::string::npos);
}

}  // namespace
