// `facecap synth` and `facecap record` end to end: a small synthetic take with calibration views,
// re-recorded from the take; bad arguments fail with a message.
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "facecap/capture/synthetic_subject.h"
#include "facecap/capture/take_source.h"

namespace facecap {
namespace {

namespace fs = std::filesystem;

int RunFacecap(const std::string& args, std::string* output) {
  const std::string log = std::string(FACECAP_TEST_TMP) + "/capture_commands.log";
  const int rc = std::system((std::string(FACECAP_EXE) + " " + args + " > " + log + " 2>&1").c_str());
  std::ifstream in(log);
  std::stringstream ss;
  ss << in.rdbuf();
  *output = ss.str();
  return WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
}

TEST(CaptureCommandsTest, SynthThenRecordFromTheTake) {
  const std::string dir = std::string(FACECAP_TEST_TMP) + "/capture_commands";
  fs::remove_all(dir);
  fs::create_directories(dir);
  std::string out;
  ASSERT_EQ(
      RunFacecap("synth --out " + dir + "/synth --frames 4 --seed 9 --calib-views 2 --pattern chessboard:9x6:25", &out),
      0)
      << out;
  TakeSource take(dir + "/synth");
  ASSERT_TRUE(take.Open().ok());
  EXPECT_EQ(take.Info().frame_count, 4);
  EXPECT_TRUE(take.metadata().complete);
  ASSERT_TRUE(take.metadata().rig.has_value());
  EXPECT_NEAR(take.metadata().rig->BaselineMm(), 120.0, 1e-6);
  ASSERT_TRUE(take.Truth(3).has_value());
  const SyntheticTruth truth = SyntheticTruthFromJson(*take.Truth(3), "truth");
  EXPECT_EQ(truth.frame, 3);
  EXPECT_GE(truth.markers.size(), 12u);
  TakeSource calib(dir + "/synth/calibration");
  ASSERT_TRUE(calib.Open().ok());
  EXPECT_EQ(calib.Info().frame_count, 2);
  EXPECT_EQ((*calib.Truth(1))["left_px"].size(), 54u);

  ASSERT_EQ(RunFacecap("record --source take:" + dir + "/synth --out " + dir + "/again", &out), 0) << out;
  TakeSource again(dir + "/again");
  ASSERT_TRUE(again.Open().ok());
  ASSERT_EQ(again.Info().frame_count, 4);
  ASSERT_TRUE(take.Start().ok());
  ASSERT_TRUE(again.Start().ok());
  for (int i = 0; i < 4; ++i) {
    StereoFrame a, b;
    ASSERT_TRUE(take.Read(&a).ok());
    ASSERT_TRUE(again.Read(&b).ok());
    EXPECT_EQ(cv::norm(a.left, b.left, cv::NORM_INF), 0);
    EXPECT_EQ(cv::norm(a.right, b.right, cv::NORM_INF), 0);
  }
}

TEST(CaptureCommandsTest, BadArgumentsFailWithAMessage) {
  std::string out;
  EXPECT_NE(RunFacecap("synth --frames 3", &out), 0);
  EXPECT_NE(out.find("out"), std::string::npos) << out;
  EXPECT_NE(RunFacecap("record --source betamax:1 --out /tmp/x", &out), 0);
  EXPECT_NE(out.find("unknown source"), std::string::npos) << out;
  EXPECT_NE(RunFacecap("record --source dc1394 --out " + std::string(FACECAP_TEST_TMP) + "/no_dc1394", &out), 0);
  EXPECT_NE(out.find("no IIDC cameras found on the Firewire bus"), std::string::npos) << out;
  EXPECT_NE(
      RunFacecap("synth --out " + std::string(FACECAP_TEST_TMP) + "/bad_markers --markers /nonexistent.json", &out), 0);
  EXPECT_NE(out.find("/nonexistent.json"), std::string::npos) << out;
  // A bad calibration option is refused before any frame is rendered: no half-written take is left.
  for (const std::string bad : {"--calib-views 0", "--calib-views 2 --pattern betamax:3"}) {
    const std::string dir = std::string(FACECAP_TEST_TMP) + "/bad_calibration_views";
    fs::remove_all(dir);
    EXPECT_NE(RunFacecap("synth --out " + dir + " --frames 3 " + bad, &out), 0) << bad;
    EXPECT_NE(out.find(bad.find("pattern") != std::string::npos ? "betamax" : "--calib-views"), std::string::npos)
        << out;
    EXPECT_FALSE(fs::exists(dir)) << bad;
  }
}

}  // namespace
}  // namespace facecap
