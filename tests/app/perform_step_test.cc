// The Perform step as a user sees it: the synthetic take performed through map -> IK -> deform,
// then two recorded frames shown on the face: the neutral one and one mid-expression differ.
#include <gtest/gtest.h>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <regex>

#include "app_test_util.h"
#include "test_util.h"

namespace facecap {
namespace {

using testing::NoStudio;
using testing::RunFacecap;
using testing::ScratchDir;

TEST(PerformStep, APlayedPerformanceMovesTheFace) {
  const std::string dir = ScratchDir("perform_step");
  const std::string common = " --size 1200x800 --step Perform --markers synth --perform-frame ";
  const auto neutral = RunFacecap("--screenshot " + dir + "/f2.png" + common + "2", dir + "/f2.txt", true);
  if (NoStudio(neutral)) GTEST_SKIP();
  ASSERT_EQ(neutral.exit_code, 0) << neutral.output;
  // 8 neutral + 120 performed frames, solved to a small residual (synthetic markers, 0.05 mm noise).
  std::smatch m;
  ASSERT_TRUE(std::regex_search(neutral.output, m, std::regex("performed 128 frames: IK residual ([0-9.]+) mm")))
      << neutral.output;
  EXPECT_LT(std::stod(m[1]), 0.5);
  // Frame 18: the first expression near its peak.
  const auto joy = RunFacecap("--screenshot " + dir + "/f18.png" + common + "18", dir + "/f18.txt", true);
  ASSERT_EQ(joy.exit_code, 0) << joy.output;
  const cv::Mat a = cv::imread(dir + "/f2.png"), b = cv::imread(dir + "/f18.png");
  ASSERT_FALSE(a.empty());
  ASSERT_FALSE(b.empty());
  const cv::Rect viewport(350, 60, 840, 560);
  cv::Mat diff, grey;
  cv::absdiff(a(viewport), b(viewport), diff);
  cv::cvtColor(diff, grey, cv::COLOR_BGR2GRAY);
  EXPECT_GT(cv::countNonZero(grey > 20), 1500) << "the face did not change between the two frames";
  // The curves panel (left column) differs too: its timeline cursor moved.
  cv::absdiff(a(cv::Rect(0, 60, 340, 700)), b(cv::Rect(0, 60, 340, 700)), diff);
  cv::cvtColor(diff, grey, cv::COLOR_BGR2GRAY);
  EXPECT_GT(cv::countNonZero(grey > 40), 50);
}

}  // namespace
}  // namespace facecap

namespace facecap {
namespace {

TEST(PerformStep, RunStreamsTheTakeThroughTheWorkerAndRecordsEveryFrame) {
  const std::string dir = testing::ScratchDir("perform_step_run");
  const auto run = testing::RunFacecap(
      "--screenshot " + dir + "/run.png --size 1200x800 --step Perform --markers synth --perform-run", dir + "/run.txt",
      true);
  if (NoStudio(run)) GTEST_SKIP();
  ASSERT_EQ(run.exit_code, 0) << run.output;
  EXPECT_NE(run.output.find("performing: first frame on the face"), std::string::npos) << run.output;
  // The virtual camera plays all 128 frames at 30 Hz: each is recorded or counted as dropped.
  std::smatch m;
  ASSERT_TRUE(std::regex_search(run.output, m,
                                std::regex("recorded ([0-9]+) frames \\([0-9.]+ s\\), ([0-9]+) dropped; "
                                           "capture -> display latency median ([0-9.]+) ms, worst ([0-9.]+) ms")))
      << run.output;
  EXPECT_EQ(std::stoi(m[1]) + std::stoi(m[2]), 128) << run.output;
  EXPECT_GT(std::stoi(m[1]), 100) << run.output;
  // Each shown frame's latency from its emission by the take to the face on screen: a few UI frames.
  EXPECT_LE(std::stod(m[3]), std::stod(m[4]));
  EXPECT_LT(std::stod(m[3]), 500.0) << run.output;
  EXPECT_EQ(run.output.find("error"), std::string::npos) << run.output;
}

}  // namespace
}  // namespace facecap
