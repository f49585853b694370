#include "facecap/calib/printable_target.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <opencv2/imgcodecs.hpp>

#include "facecap/calib/target_detector.h"
#include "facecap/core/error.h"

namespace facecap::calib {
namespace {

std::string Dir() {
  const std::string d = std::string(FACECAP_TEST_TMP) + "/printable";
  std::filesystem::create_directories(d);
  return d;
}

TEST(PrintableTarget, PngIsAtExactScaleAndDetectable) {
  const PlanarTarget t = ParseTargetSpec("circles30");
  const cv::Mat img = RenderPrintableTarget(t, 100);  // small dpi keeps the test fast
  EXPECT_EQ(img.cols, static_cast<int>(std::lround(t.width_mm / 25.4 * 100)));
  EXPECT_EQ(img.rows, static_cast<int>(std::lround(t.height_mm / 25.4 * 100)));
  // The printed sheet itself is a fronto-parallel view: detection finds all circles where the
  // layout says they are (mm -> px at 100 dpi).
  const TargetDetection det = DetectTarget(img, t);
  ASSERT_TRUE(det.found) << det.reason;
  const double px_per_mm = 100 / 25.4;
  for (size_t i = 0; i < 30; ++i) {
    const Eigen::Vector2d expect((t.points_mm[i].x() - t.sheet_origin_mm.x()) * px_per_mm - 0.5,
                                 (t.points_mm[i].y() - t.sheet_origin_mm.y()) * px_per_mm - 0.5);
    EXPECT_LT((det.image_points_px[i] - expect).norm(), 0.05) << i;
  }
}

TEST(PrintableTarget, FilesCarryTheirScale) {
  const PlanarTarget t = ParseTargetSpec("chessboard:9x6:25");
  const std::string png = Dir() + "/board.png", svg = Dir() + "/board.svg";
  WritePrintableTarget(t, png, 150);
  const cv::Mat back = cv::imread(png, cv::IMREAD_UNCHANGED);
  EXPECT_EQ(back.cols, static_cast<int>(std::lround(t.width_mm / 25.4 * 150)));
  std::ifstream in(png, std::ios::binary);
  const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const size_t phys = bytes.find("pHYs");
  ASSERT_NE(phys, std::string::npos);
  const auto* p = reinterpret_cast<const unsigned char*>(bytes.data() + phys + 4);
  const uint32_t ppm = (p[0] << 24) | (p[1] << 16) | (p[2] << 8) | p[3];
  EXPECT_EQ(ppm, static_cast<uint32_t>(std::lround(150 / 0.0254)));
  WritePrintableTarget(t, svg);
  std::ifstream sin(svg);
  const std::string text((std::istreambuf_iterator<char>(sin)), std::istreambuf_iterator<char>());
  EXPECT_NE(text.find("width=\"300mm\""), std::string::npos) << text.substr(0, 300);
  // 10 x 7 squares, half of them black (35), plus the white sheet.
  size_t rects = 0;
  for (size_t at = text.find("<rect"); at != std::string::npos; at = text.find("<rect", at + 1)) ++rects;
  EXPECT_EQ(rects, 36u);
  const std::string circles = PrintableTargetSvg(ParseTargetSpec("circles30"));
  size_t n = 0;
  for (size_t at = circles.find("<circle"); at != std::string::npos; at = circles.find("<circle", at + 1)) ++n;
  EXPECT_EQ(n, 30u);
}

TEST(PrintableTarget, BadInputThrows) {
  const PlanarTarget t = ParseTargetSpec("circles30");
  EXPECT_THROW(RenderPrintableTarget(t, 10), Error);
  EXPECT_THROW(WritePrintableTarget(t, Dir() + "/x.pdf"), Error);
  EXPECT_THROW(WritePrintableTarget(t, "/nonexistent_dir/x.svg"), Error);
  PlanarTarget empty;
  EXPECT_THROW(RenderPrintableTarget(empty, 300), Error);
}

}  // namespace
}  // namespace facecap::calib
