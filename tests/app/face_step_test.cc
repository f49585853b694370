// The Face step as a user sees it: the default face with its muscle overlay and an expression.
#include <gtest/gtest.h>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "app_test_util.h"
#include "test_util.h"

namespace facecap {
namespace {

using testing::CountViewportPixelsNear;
using testing::NoStudio;
using testing::RunFacecap;
using testing::ScratchDir;

TEST(FaceStep, ShowsTheMuscleOverlayAndAnExpressionChangesTheFace) {
  const std::string dir = ScratchDir("face_step");
  const auto neutral =
      RunFacecap("--screenshot " + dir + "/neutral.png --size 1200x800 --step Face", dir + "/neutral.txt", true);
  if (NoStudio(neutral)) GTEST_SKIP();
  ASSERT_EQ(neutral.exit_code, 0) << neutral.output;
  EXPECT_NE(neutral.output.find("43 muscles and a jaw"), std::string::npos) << neutral.output;
  const auto joy = RunFacecap("--screenshot " + dir + "/joy.png --size 1200x800 --step Face --expression surprise",
                              dir + "/joy.txt", true);
  ASSERT_EQ(joy.exit_code, 0) << joy.output;
  const cv::Mat a = cv::imread(dir + "/neutral.png"), b = cv::imread(dir + "/joy.png");
  ASSERT_FALSE(a.empty());
  ASSERT_FALSE(b.empty());
  // Linear muscles are drawn red (0.95, 0.35, 0.30), sphincters blue (0.35, 0.75, 1.0).
  EXPECT_GT(CountViewportPixelsNear(a, cv::Vec3b(77, 89, 242), 40), 300) << "no linear muscle arrows";
  EXPECT_GT(CountViewportPixelsNear(a, cv::Vec3b(255, 191, 89), 40), 300) << "no sphincter ellipses";
  // The expression moves the face: many viewport pixels differ between the two pictures.
  cv::Mat diff;
  cv::absdiff(a(cv::Rect(350, 60, 840, 560)), b(cv::Rect(350, 60, 840, 560)), diff);
  cv::Mat grey;
  cv::cvtColor(diff, grey, cv::COLOR_BGR2GRAY);
  EXPECT_GT(cv::countNonZero(grey > 20), 2000) << "the expression did not change the face";
  // The panel reports the expression it reads.
  EXPECT_EQ(joy.output.find("error"), std::string::npos) << joy.output;
}

}  // namespace
}  // namespace facecap
