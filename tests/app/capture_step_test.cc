// The Capture step as a user sees it: the synthetic subject opened with --source, rendered under
// Xvfb, and the picture checked: both camera images are in the central area and show the face.
#include <gtest/gtest.h>

#include <filesystem>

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

// Share of skin pixels in a rectangle of the screenshot.
double SkinFraction(const cv::Mat& shot, const cv::Rect& rect) {
  int skin = 0;
  for (int y = rect.y; y < rect.br().y; ++y)
    for (int x = rect.x; x < rect.br().x; ++x) skin += IsSkin(shot.at<cv::Vec3b>(y, x));
  return static_cast<double>(skin) / rect.area();
}

TEST(CaptureStep, TheSyntheticSubjectShowsInBothCameraPreviews) {
  const std::string dir = ScratchDir("capture_step_synth");
  const auto run = RunFacecap(
      "--step Capture --source synth --seconds 6 --frames 5 --size 1400x900 --screenshot " + dir + "/capture.png",
      dir + "/log.txt", /*needs_display=*/true);
  if (NoStudio(run)) GTEST_SKIP() << "built without the studio";
  ASSERT_EQ(run.exit_code, 0) << run.output;
  EXPECT_NE(run.output.find("opened Synthetic subject"), std::string::npos) << run.output;
  const cv::Mat shot = cv::imread(dir + "/capture.png");
  ASSERT_EQ(shot.cols, 1400);
  // The central area holds the two camera images side by side, each with the face in it.
  const int centre_w = shot.cols - kLeftColumnPx;
  const int top = 60, height = shot.rows - kBottomStripPx - top - 10;
  const cv::Rect left(kLeftColumnPx + 10, top, centre_w / 2 - 20, height);
  const cv::Rect right(kLeftColumnPx + centre_w / 2 + 10, top, centre_w / 2 - 20, height);
  EXPECT_GT(SkinFraction(shot, left), 0.04) << "no face in the left camera preview";
  EXPECT_GT(SkinFraction(shot, right), 0.04) << "no face in the right camera preview";
  // The panel is not empty and the workflow column has no skin (the images stay in the centre).
  EXPECT_LT(SkinFraction(shot, cv::Rect(5, 40, kLeftColumnPx - 10, shot.rows - 80)), 0.01);
}

// A typo on the command line is refused with the spec's grammar before a window opens (like every
// other bad start-up option); a source that is well formed but cannot open is reported in the
// running studio (below).
TEST(CaptureStep, AMalformedSourceSpecIsRefusedBeforeAWindowOpens) {
  const std::string dir = ScratchDir("capture_step_bad_source");
  const auto run = RunFacecap("--step Capture --source frobnicate:3 --size 800x600 --screenshot " + dir + "/s.png",
                              dir + "/log.txt", true);
  if (NoStudio(run)) GTEST_SKIP();
  EXPECT_NE(run.exit_code, 0) << run.output;
  EXPECT_NE(run.output.find("--source 'frobnicate:3'"), std::string::npos) << run.output;
  EXPECT_NE(run.output.find("expected synth[:SEED]"), std::string::npos) << run.output;
  EXPECT_FALSE(std::filesystem::exists(dir + "/s.png"));
}

TEST(CaptureStep, AMissingTakeIsReportedNotFatal) {
  const std::string dir = ScratchDir("capture_step_missing_take");
  const auto run = RunFacecap(
      "--step Capture --source take:" + dir + "/nope --size 800x600 --screenshot " + dir + "/s.png --seconds 1",
      dir + "/log.txt", true);
  if (NoStudio(run)) GTEST_SKIP();
  EXPECT_EQ(run.exit_code, 0) << run.output;
  EXPECT_NE(run.output.find("not a take folder"), std::string::npos) << run.output;
}

}  // namespace
}  // namespace facecap
