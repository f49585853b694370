#include "facecap/core/planar_target.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>

#include "facecap/core/error.h"

namespace facecap {
namespace {

TEST(PlanarTarget, ChessboardLayoutAndColours) {
  const PlanarTarget t = ParseTargetSpec("chessboard:9x6:25");
  EXPECT_EQ(t.kind, TargetKind::kChessboard);
  EXPECT_EQ(t.cols, 9);
  EXPECT_EQ(t.rows, 6);
  ASSERT_EQ(t.points_mm.size(), 54u);
  EXPECT_DOUBLE_EQ(t.points_mm[10].x(), 25.0);  // corner (1, 1)
  EXPECT_DOUBLE_EQ(t.points_mm[10].y(), 25.0);
  EXPECT_DOUBLE_EQ(t.points_mm[53].x(), 200.0);
  EXPECT_DOUBLE_EQ(t.points_mm[53].y(), 125.0);
  // The square beyond corner 0 is black, its neighbours white; the margin is white.
  EXPECT_EQ(t.IntensityAt(-12.5, -12.5), 0.0f);
  EXPECT_EQ(t.IntensityAt(12.5, -12.5), 1.0f);
  EXPECT_EQ(t.IntensityAt(12.5, 12.5), 0.0f);
  EXPECT_EQ(t.IntensityAt(-30, 0), 1.0f);
  EXPECT_EQ(t.IntensityAt(-60, 0), -1.0f);  // off the sheet (margin is one 25 mm square)
  EXPECT_NEAR(t.width_mm, 10 * 25 + 50, 1e-12);
}

TEST(PlanarTarget, AsymmetricCirclesMatchOpenCvLayout) {
  const PlanarTarget t = ParseTargetSpec("acircles:4x11:20");
  ASSERT_EQ(t.points_mm.size(), 44u);
  // OpenCV's sample layout: ((2j + i % 2) * s, i * s).
  EXPECT_DOUBLE_EQ(t.points_mm[4 * 3 + 2].x(), (2 * 2 + 1) * 20.0);
  EXPECT_DOUBLE_EQ(t.points_mm[4 * 3 + 2].y(), 3 * 20.0);
  EXPECT_EQ(t.IntensityAt(100, 60), 0.0f);        // that circle's centre
  EXPECT_EQ(t.IntensityAt(100 + 5.9, 60), 0.0f);  // inside radius 6
  EXPECT_EQ(t.IntensityAt(100 + 6.1, 60), 1.0f);
  EXPECT_EQ(t.IntensityAt(80, 60), 1.0f);  // between circles
}

TEST(PlanarTarget, Circles30HasThirtyPointsAndAnLOfMarks) {
  const PlanarTarget t = ParseTargetSpec("circles30");
  EXPECT_EQ(t.kind, TargetKind::kCircles30);
  ASSERT_EQ(t.points_mm.size(), 30u);
  ASSERT_EQ(t.radii_mm.size(), 30u);
  int marks = 0;
  for (double r : t.radii_mm) marks += r > t.circle_radius_mm;
  EXPECT_EQ(marks, 3);
  EXPECT_GT(t.radii_mm[0], t.circle_radius_mm);
  EXPECT_GT(t.radii_mm[1], t.circle_radius_mm);
  EXPECT_GT(t.radii_mm[t.cols], t.circle_radius_mm);
  const double big = t.radii_mm[0], small = t.circle_radius_mm;
  EXPECT_EQ(t.IntensityAt(big - 0.1, 0), 0.0f);
  EXPECT_EQ(t.IntensityAt(big + 0.1, 0), 1.0f);
  const Eigen::Vector3d p = t.points_mm[2 * t.cols + 3];
  EXPECT_EQ(t.IntensityAt(p.x() + small - 0.1, p.y()), 0.0f);
  EXPECT_EQ(t.IntensityAt(p.x() + small + 0.1, p.y()), 1.0f);
  // The sheet fits on A4 landscape (297 x 210 mm).
  EXPECT_LE(t.width_mm, 297.0);
  EXPECT_LE(t.height_mm, 210.0);
}

TEST(PlanarTarget, DegenerateGridsRejected) {
  EXPECT_THROW(MakeChessboard(1, 5, 20), Error);
  EXPECT_THROW(MakeChessboard(5, 5, 0), Error);
  EXPECT_THROW(MakeAsymmetricCircles(4, 2, 20), Error);
  EXPECT_THROW(MakeAsymmetricCircles(4, 11, -1), Error);
}

TEST(PlanarTarget, MalformedSpecsNameThePart) {
  try {
    ParseTargetSpec("chessboard:9y6:25");
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("9y6"), std::string::npos) << e.what();
  }
  try {
    ParseTargetSpec("chessboard:9x6:abc");
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("abc"), std::string::npos) << e.what();
  }
  EXPECT_THROW(ParseTargetSpec("hexagons:3x3:10"), Error);
  EXPECT_THROW(ParseTargetSpec(""), Error);
  EXPECT_THROW(ParseTargetSpec("chessboard:9x6"), Error);
}

TEST(PlanarTarget, MalformedCircles30LayoutNamesTheField) {
  const std::string dir = std::string(FACECAP_TEST_TMP) + "/planar_target";
  std::filesystem::create_directories(dir);
  const std::string path = dir + "/bad.json";
  std::ofstream(path) << R"({"cols": 6, "rows": 5, "pitch_mm": 40, "radius_mm": 7, "margin_mm": 20, "marks": []})";
  try {
    LoadCircles30(path);
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("mark_radius_mm"), std::string::npos) << e.what();
  }
  EXPECT_THROW(LoadCircles30(dir + "/missing.json"), Error);
  std::ofstream(path) << "{ not json";
  EXPECT_THROW(LoadCircles30(path), Error);
}

}  // namespace
}  // namespace facecap
