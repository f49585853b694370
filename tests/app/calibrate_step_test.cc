// The Calibrate wizard as a user sees it, on the synthetic calibration target: the live detection
// is drawn over both camera previews, and the automatic demo captures views, solves and reports
// errors close to the synthetic rig's truth.
#include <gtest/gtest.h>

#include <cstdio>
#include <opencv2/imgcodecs.hpp>
#include <regex>

#include "app_test_util.h"
#include "test_util.h"

namespace facecap {
namespace {

using testing::kBottomStripPx;
using testing::kLeftColumnPx;
using testing::NoStudio;
using testing::RunFacecap;
using testing::ScratchDir;

// The overlay's point colour (calibrate_overlay.cc: IM_COL32(40, 255, 120)), BGR in the picture.
int CountDetectionColour(const cv::Mat& shot, const cv::Rect& rect) {
  int n = 0;
  for (int y = rect.y; y < rect.br().y; ++y)
    for (int x = rect.x; x < rect.br().x; ++x) {
      const cv::Vec3b p = shot.at<cv::Vec3b>(y, x);
      n += std::abs(p[0] - 120) < 45 && p[1] > 200 && p[2] < 100;
    }
  return n;
}

TEST(CalibrateStep, LiveDetectionIsDrawnOverBothPreviews) {
  const std::string dir = ScratchDir("calibrate_step_live");
  const auto run = RunFacecap(
      "--step Calibrate --source synth-target --seconds 5 --size 1400x900 --screenshot " + dir + "/calibrate.png",
      dir + "/log.txt", /*needs_display=*/true);
  if (NoStudio(run)) GTEST_SKIP() << "built without the studio";
  ASSERT_EQ(run.exit_code, 0) << run.output;
  const cv::Mat shot = cv::imread(dir + "/calibrate.png");
  ASSERT_FALSE(shot.empty());
  const int centre_w = shot.cols - kLeftColumnPx;
  const int top = 60, height = shot.rows - kBottomStripPx - top - 10;
  const cv::Rect left(kLeftColumnPx + 5, top, centre_w / 2 - 10, height);
  const cv::Rect right(kLeftColumnPx + centre_w / 2 + 5, top, centre_w / 2 - 10, height);
  // 30 circles, each ringed in the detection colour: well over a few hundred pixels per image.
  EXPECT_GT(CountDetectionColour(shot, left), 300) << "no detection overlay on the left preview";
  EXPECT_GT(CountDetectionColour(shot, right), 300) << "no detection overlay on the right preview";
  // The camera image itself is there: the target's white paper.
  int paper = 0;
  for (int y = left.y; y < left.br().y; ++y)
    for (int x = left.x; x < left.br().x; ++x) {
      const cv::Vec3b p = shot.at<cv::Vec3b>(y, x);
      paper += p[0] > 190 && p[1] > 190 && p[2] > 190;
    }
  EXPECT_GT(paper, 5000) << "no target image in the left preview";
}

TEST(CalibrateStep, TheDemoCapturesViewsSolvesAndShowsResults) {
  const std::string dir = ScratchDir("calibrate_step_demo");
  const auto run = RunFacecap(
      "--step Calibrate --source synth-target --calibrate-demo --seconds 2 --size 1400x900 "
      "--screenshot " +
          dir + "/results.png",
      dir + "/log.txt", true);
  if (NoStudio(run)) GTEST_SKIP();
  ASSERT_EQ(run.exit_code, 0) << run.output;
  std::smatch m;
  const std::regex line(
      R"(calibrated \((\w+), (\d+) views\).*epipolar ([0-9.]+) px, target ([0-9.]+) \+- ([0-9.]+) mm)");
  ASSERT_TRUE(std::regex_search(run.output, m, line)) << run.output;
  EXPECT_GE(std::stoi(m[2]), 6);
  EXPECT_LT(std::stod(m[3]), 0.2) << "epipolar RMS (px)";
  EXPECT_LT(std::stod(m[4]), 0.3) << "target error mean (mm)";
  // The results page draws the per-view residual bars (ImGui's histogram colour) in the panel.
  const cv::Mat shot = cv::imread(dir + "/results.png");
  ASSERT_FALSE(shot.empty());
  int bars = 0;
  for (int y = 40; y < shot.rows - 10; ++y)
    for (int x = 5; x < kLeftColumnPx - 5; ++x) {
      const cv::Vec3b p = shot.at<cv::Vec3b>(y, x);
      bars += p[2] > 200 && p[1] > 140 && p[1] < 200 && p[0] < 40;  // (230, 179, 0) RGB
    }
  EXPECT_GT(bars, 300) << "no per-view residual bars on the results page";
}

}  // namespace
}  // namespace facecap
