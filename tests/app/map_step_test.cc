// The Map step as a user sees it: the synthetic take's markers auto-suggested onto the default face,
// accepted, the RBF fitted, and every pair drawn in the viewport in the accepted colour with labels.
#include <gtest/gtest.h>

#include <opencv2/imgcodecs.hpp>

#include "app_test_util.h"
#include "test_util.h"

namespace facecap {
namespace {

using testing::CountViewportPixelsNear;
using testing::NoStudio;
using testing::RunFacecap;
using testing::ScratchDir;

TEST(MapStep, AutoSuggestsAcceptsFitsAndDrawsThePairs) {
  const std::string dir = ScratchDir("map_step");
  const auto run =
      RunFacecap("--screenshot " + dir + "/map.png --size 1200x800 --step Map --markers synth", dir + "/map.txt", true);
  if (NoStudio(run)) GTEST_SKIP();
  ASSERT_EQ(run.exit_code, 0) << run.output;
  EXPECT_NE(run.output.find("auto-suggest: 12 of 12 markers proposed"), std::string::npos) << run.output;
  EXPECT_NE(run.output.find("RBF (biharmonic): 12 centres"), std::string::npos) << run.output;
  const cv::Mat shot = cv::imread(dir + "/map.png");
  ASSERT_FALSE(shot.empty());
  // Accepted pairs are drawn green (0.25, 0.9, 0.45): marker points, lines and vertex dots, and labels.
  EXPECT_GT(CountViewportPixelsNear(shot, cv::Vec3b(115, 230, 64), 45), 400) << "no accepted pairs drawn";
  // None is left in the "proposed" orange (1.0, 0.55, 0.15) after accepting all.
  EXPECT_LT(CountViewportPixelsNear(shot, cv::Vec3b(38, 140, 255), 25), 60);
}

TEST(MapStep, WithoutMarkersShowsNoPairs) {
  const std::string dir = ScratchDir("map_step_empty");
  const auto run = RunFacecap("--screenshot " + dir + "/map.png --size 1200x800 --step Map", dir + "/map.txt", true);
  if (NoStudio(run)) GTEST_SKIP();
  ASSERT_EQ(run.exit_code, 0) << run.output;
  const cv::Mat shot = cv::imread(dir + "/map.png");
  ASSERT_FALSE(shot.empty());
  EXPECT_LT(CountViewportPixelsNear(shot, cv::Vec3b(115, 230, 64), 30), 50);
}

TEST(MapStep, AMissingMarkerFileIsReportedNotFatal) {
  const std::string dir = ScratchDir("map_step_missing");
  const auto run = RunFacecap(
      "--screenshot " + dir + "/map.png --size 1200x800 --step Map --markers " + dir + "/no_such_markers.csv",
      dir + "/map.txt", true);
  if (NoStudio(run)) GTEST_SKIP();
  ASSERT_EQ(run.exit_code, 0) << run.output;
  EXPECT_NE(run.output.find("no_such_markers.csv"), std::string::npos) << run.output;
}

}  // namespace
}  // namespace facecap
