// The studio as a user sees it: render it under Xvfb, write a screenshot, and check the picture.
#include <gtest/gtest.h>

#include <opencv2/imgcodecs.hpp>

#include "app_test_util.h"
#include "test_util.h"

namespace facecap {
namespace {

using testing::IsSkin;
using testing::kBottomStripPx;
using testing::kLeftColumnPx;
using testing::NoStudio;
using testing::RunFacecap;
using testing::ScratchDir;

TEST(StudioScreenshot, ShowsTheDefaultFaceInTheViewportAndThePanels) {
  const std::string dir = ScratchDir("studio_screenshot");
  const auto run = RunFacecap("--screenshot " + dir + "/studio.png --size 1200x800 --frames 3", dir + "/log.txt",
                              /*needs_display=*/true);
  if (NoStudio(run)) GTEST_SKIP() << "built without the studio";
  ASSERT_EQ(run.exit_code, 0) << run.output;
  EXPECT_NE(run.output.find("screenshot written"), std::string::npos) << run.output;
  const cv::Mat shot = cv::imread(dir + "/studio.png");
  ASSERT_EQ(shot.cols, 1200);
  ASSERT_EQ(shot.rows, 800);

  // The face fills a good part of the viewport, in skin tones, and is centred in it.
  const cv::Rect viewport(kLeftColumnPx + 10, 60, shot.cols - kLeftColumnPx - 20, shot.rows - kBottomStripPx - 70);
  int skin = 0;
  double sum_x = 0;
  for (int y = viewport.y; y < viewport.br().y; ++y)
    for (int x = viewport.x; x < viewport.br().x; ++x)
      if (IsSkin(shot.at<cv::Vec3b>(y, x))) {
        ++skin;
        sum_x += x;
      }
  const double fraction = static_cast<double>(skin) / viewport.area();
  EXPECT_GT(fraction, 0.08) << "too little face in the viewport";
  EXPECT_LT(fraction, 0.9) << "the viewport is all skin: no framing";
  ASSERT_GT(skin, 0);
  EXPECT_NEAR(sum_x / skin, viewport.x + viewport.width / 2.0, viewport.width * 0.1);

  // The workflow column is drawn: its dark background and light text (the step names).
  int text = 0, background = 0;
  for (int y = 40; y < 200; ++y)
    for (int x = 5; x < kLeftColumnPx - 5; ++x) {
      const cv::Vec3b p = shot.at<cv::Vec3b>(y, x);
      if (p[0] > 170 && p[1] > 170 && p[2] > 170) ++text;
      if (std::abs(p[2] - 28) < 8 && std::abs(p[1] - 31) < 8 && std::abs(p[0] - 36) < 8) ++background;
    }
  EXPECT_GT(text, 200) << "no step names in the workflow column";
  EXPECT_GT(background, 10000) << "the workflow column is not drawn";
}

TEST(StudioScreenshot, AMissingMeshIsReportedAndTheStudioStillRuns) {
  const std::string dir = ScratchDir("studio_missing_mesh");
  const auto run =
      RunFacecap("--mesh " + dir + "/nope.obj --screenshot " + dir + "/s.png --size 800x600", dir + "/log.txt", true);
  if (NoStudio(run)) GTEST_SKIP();
  EXPECT_EQ(run.exit_code, 0) << run.output;
  EXPECT_NE(run.output.find("nope.obj: no such file"), std::string::npos) << run.output;
  EXPECT_FALSE(cv::imread(dir + "/s.png").empty());
}

TEST(StudioScreenshot, BadStudioOptionsAreRejected) {
  const std::string dir = ScratchDir("studio_bad_options");
  auto run = RunFacecap("--size 12x7 --screenshot " + dir + "/s.png", dir + "/log.txt");
  EXPECT_EQ(run.exit_code, 1);
  EXPECT_NE(run.output.find("--size"), std::string::npos) << run.output;
  run = RunFacecap("--frobnicate", dir + "/log.txt");
  EXPECT_NE(run.exit_code, 0);
  EXPECT_NE(run.output.find("--frobnicate"), std::string::npos) << run.output;
  run = RunFacecap("no-such-command", dir + "/log.txt");
  EXPECT_EQ(run.exit_code, 2);
  EXPECT_NE(run.output.find("unknown command"), std::string::npos);
}

}  // namespace
}  // namespace facecap
