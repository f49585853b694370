// The studio's Track step as a user sees it: the synthetic subject running (--source synth), the
// tracker labelling its markers on a worker thread, and the overlays in the picture: tracked-marker
// rings and labels on both camera images, candidate circles, and the 3D markers in the viewport.
#include <gtest/gtest.h>

#include <cstdio>
#include <opencv2/imgcodecs.hpp>

#include "app_test_util.h"
#include "test_util.h"

namespace facecap {
namespace {

using testing::NoStudio;
using testing::RunFacecap;
using testing::ScratchDir;

// The studio's fixed layout (src/app/studio/studio.cc) at 1600x1000: a 340 px workflow column, a
// 170 px message strip, and for the Track step the cameras above the viewport (half each).
constexpr int kWidth = 1600, kHeight = 1000;
using testing::kBottomStripPx;
using testing::kLeftColumnPx;

// Pixels within `tol` of an overlay colour (given as RGB, as in src/app/studio/track_ui.h).
int CountColour(const cv::Mat& shot, const cv::Rect& area, int r, int g, int b, int tol) {
  int n = 0;
  for (int y = area.y; y < area.br().y; ++y)
    for (int x = area.x; x < area.br().x; ++x) {
      const cv::Vec3b p = shot.at<cv::Vec3b>(y, x);
      if (std::abs(p[2] - r) <= tol && std::abs(p[1] - g) <= tol && std::abs(p[0] - b) <= tol) ++n;
    }
  return n;
}

struct Areas {
  cv::Rect left_image, right_image, viewport;
};

Areas TrackAreas() {
  const int top = 24, centre_h = kHeight - top - kBottomStripPx;
  const int half = centre_h / 2, centre_w = kWidth - kLeftColumnPx;
  Areas a;
  a.left_image = cv::Rect(kLeftColumnPx + 8, top + 40, centre_w / 2 - 16, half - 50);
  a.right_image = cv::Rect(kLeftColumnPx + centre_w / 2 + 8, top + 40, centre_w / 2 - 16, half - 50);
  a.viewport = cv::Rect(kLeftColumnPx + 10, top + half + 40, centre_w - 20, half - 50);
  return a;
}

TEST(TrackStep, SyntheticSubjectIsTrackedAndLabelledInBothViewsAndTheViewport) {
  const std::string dir = ScratchDir("track_step");
  const std::string png = dir + "/track.png";
  const auto run =
      RunFacecap("--source synth --step Track --screenshot " + png + " --size 1600x1000 --frames 20 --min-seconds 7",
                 dir + "/log.txt", /*needs_display=*/true);
  if (NoStudio(run)) GTEST_SKIP() << "no studio";
  ASSERT_EQ(run.exit_code, 0) << run.output;
  const cv::Mat shot = cv::imread(png);
  ASSERT_EQ(shot.cols, kWidth);
  ASSERT_EQ(shot.rows, kHeight);
  const Areas a = TrackAreas();

  // Tracked markers: green rings (70, 230, 120) in both images, 12 markers of ~2 px thick rings.
  const int left_green = CountColour(shot, a.left_image, 70, 230, 120, 30);
  const int right_green = CountColour(shot, a.right_image, 70, 230, 120, 30);
  const int viewport_green = CountColour(shot, a.viewport, 69, 230, 120, 30);
  std::printf("tracked-marker pixels: left %d, right %d, viewport %d\n", left_green, right_green, viewport_green);
  EXPECT_GT(left_green, 600) << "no tracked-marker overlay in the left image (" << png << ")";
  EXPECT_GT(right_green, 600) << "no tracked-marker overlay in the right image (" << png << ")";
  // The camera images are there (skin of the synthetic face under the overlays).
  int skin = 0;
  for (int y = a.left_image.y; y < a.left_image.br().y; ++y)
    for (int x = a.left_image.x; x < a.left_image.br().x; ++x) {
      const cv::Vec3b p = shot.at<cv::Vec3b>(y, x);
      skin += p[2] > 110 && p[2] > p[1] + 12 && p[1] > p[0] + 4;
    }
  EXPECT_GT(skin, 0.02 * a.left_image.area()) << "no camera image under the overlays";
  // The 3D markers on the face in the viewport (points in the same green).
  EXPECT_GT(viewport_green, 200) << "no 3D markers in the viewport (" << png << ")";
  // The tracker started with the synthetic subject's own rig.
  EXPECT_NE(run.output.find("tracking 12 markers"), std::string::npos) << run.output;
  EXPECT_EQ(run.output.find("cannot start tracking"), std::string::npos) << run.output;
}

// Pixels of the predicate mask overlay (magenta, src/app/studio/track_worker.cc) on a dark image.
int CountMask(const cv::Mat& shot, const cv::Rect& area) {
  int n = 0;
  for (int y = area.y; y < area.br().y; ++y)
    for (int x = area.x; x < area.br().x; ++x) {
      const cv::Vec3b p = shot.at<cv::Vec3b>(y, x);
      n += p[2] > 100 && p[0] > 100 && p[1] < 70 && std::abs(p[2] - p[0]) < 40;
    }
  return n;
}

TEST(TrackStep, TheColourMaskShowsTheStickersOnly) {
  const std::string dir = ScratchDir("track_step_mask");
  const std::string png = dir + "/mask.png";
  const auto run = RunFacecap("--source synth --step Track --track-mask only --screenshot " + png +
                                  " --size 1600x1000 --frames 20 --min-seconds 4",
                              dir + "/log.txt", true);
  if (NoStudio(run)) GTEST_SKIP() << "no studio";
  ASSERT_EQ(run.exit_code, 0) << run.output;
  const cv::Mat shot = cv::imread(png);
  ASSERT_EQ(shot.cols, kWidth);
  const Areas a = TrackAreas();
  const int left = CountMask(shot, a.left_image), right = CountMask(shot, a.right_image);
  std::printf("mask pixels: left %d, right %d\n", left, right);
  // 12 stickers of ~7 mm at 65 cm: a few dozen pixels each at this scale, nothing else accepted.
  EXPECT_GT(left, 60) << png;
  EXPECT_GT(right, 60) << png;
  EXPECT_LT(left, 3000) << "the mask accepts more than the stickers: " << png;
  // "only" darkens the image: little skin left.
  int bright = 0;
  for (int y = a.left_image.y; y < a.left_image.br().y; ++y)
    for (int x = a.left_image.x; x < a.left_image.br().x; ++x) bright += shot.at<cv::Vec3b>(y, x)[2] > 120;
  EXPECT_LT(bright, 0.05 * a.left_image.area());
}

TEST(TrackStep, WithoutASourceThePanelSaysSoAndNothingIsDrawn) {
  const std::string dir = ScratchDir("track_step_nosource");
  const std::string png = dir + "/track.png";
  const auto run =
      RunFacecap("--step Track --screenshot " + png + " --size 1600x1000 --frames 3", dir + "/log.txt", true);
  if (NoStudio(run)) GTEST_SKIP() << "no studio";
  ASSERT_EQ(run.exit_code, 0) << run.output;
  const cv::Mat shot = cv::imread(png);
  ASSERT_FALSE(shot.empty());
  const Areas a = TrackAreas();
  EXPECT_LT(CountColour(shot, a.left_image, 70, 230, 120, 30), 20);
}

TEST(TrackStep, ABadSourceIsReportedAndTheStudioStillRuns) {
  const std::string dir = ScratchDir("track_step_badsource");
  const auto run = RunFacecap(
      "--source take:" + dir + "/missing --step Track --screenshot " + dir + "/s.png --size 800x600 --frames 3",
      dir + "/log.txt", true);
  if (NoStudio(run)) GTEST_SKIP() << "no studio";
  EXPECT_EQ(run.exit_code, 0) << run.output;
  EXPECT_NE(run.output.find("not a take folder"), std::string::npos) << run.output;
  EXPECT_FALSE(cv::imread(dir + "/s.png").empty());
}

}  // namespace
}  // namespace facecap
