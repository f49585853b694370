// The Live Link Face-style ARKit CSV (io/arkit_csv.h) and the curves file's extra columns.
#include "facecap/io/arkit_csv.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <random>

#include "facecap/core/error.h"
#include "facecap/io/contraction_csv.h"

namespace facecap::io {
namespace {

std::string TmpPath(const std::string& name) {
  std::filesystem::create_directories(FACECAP_TEST_TMP);
  return std::string(FACECAP_TEST_TMP) + "/" + name;
}

TEST(ArkitCsv, TimecodesAreHoursMinutesSecondsFrames) {
  EXPECT_EQ(LiveLinkTimecode(0.0, 30), "00:00:00:00.000");
  EXPECT_EQ(LiveLinkTimecode(1.0 / 30, 30), "00:00:00:01.000");
  EXPECT_EQ(LiveLinkTimecode(3661.5, 30), "01:01:01:15.000");
  EXPECT_EQ(LiveLinkTimecode(0.05, 30), "00:00:00:01.500");
}

TEST(ArkitCsv, WritesLiveLinkFacesLayoutAndReadsItBack) {
  ArkitTake take;
  take.fps = 30;
  std::mt19937 rng(4);
  std::uniform_real_distribution<double> u(0, 1);
  for (int f = 0; f < 40; ++f) {
    take.times_s.push_back(f / 30.0);
    perform::ArkitValues v;
    for (double& x : v) x = u(rng);
    take.values.push_back(v);
    take.head_yaw_pitch_roll_rad.emplace_back(0.1 * u(rng), -0.2 * u(rng), 0.05);
  }
  const std::string path = TmpPath("arkit.csv");
  WriteArkitCsv(take, path);
  std::ifstream in(path);
  std::string header, first;
  std::getline(in, header);
  std::getline(in, first);
  EXPECT_EQ(header.rfind("Timecode,BlendShapeCount,EyeBlinkLeft,EyeLookDownLeft,", 0), 0u) << header;
  EXPECT_NE(header.find(",TongueOut,HeadYaw,HeadPitch,HeadRoll,LeftEyeYaw,"), std::string::npos);
  EXPECT_EQ(first.rfind("00:00:00:00.000,61,", 0), 0u) << first;
  const ArkitTake back = ReadArkitCsv(path, 30);
  ASSERT_EQ(back.values.size(), 40u);
  for (size_t f = 0; f < 40; ++f) {
    EXPECT_NEAR(back.times_s[f], take.times_s[f], 1e-3);
    for (int c = 0; c < perform::kArkitChannelCount; ++c) EXPECT_NEAR(back.values[f][c], take.values[f][c], 1e-6);
    EXPECT_LT((back.head_yaw_pitch_roll_rad[f] - take.head_yaw_pitch_roll_rad[f]).norm(), 1e-6);
  }
}

TEST(ArkitCsv, EmptyTakeAndBadInput) {
  ArkitTake empty;
  WriteArkitCsv(empty, TmpPath("arkit_empty.csv"));
  EXPECT_TRUE(ReadArkitCsv(TmpPath("arkit_empty.csv")).values.empty());
  ArkitTake bad;
  bad.times_s = {0.0, 0.0};
  bad.values.resize(2);
  EXPECT_THROW(WriteArkitCsv(bad, TmpPath("arkit_bad.csv")), Error);  // times do not increase
  bad.times_s = {0.0};
  EXPECT_THROW(WriteArkitCsv(bad, TmpPath("arkit_bad.csv")), Error);  // sizes differ
  bad.values.resize(1);
  bad.values[0].fill(std::nan(""));
  EXPECT_THROW(WriteArkitCsv(bad, TmpPath("arkit_bad.csv")), Error);
  bad.values[0].fill(0);
  bad.fps = 0;
  EXPECT_THROW(WriteArkitCsv(bad, TmpPath("arkit_bad.csv")), Error);
  std::ofstream(TmpPath("arkit_junk.csv")) << "Timecode,EyeBlinkLeft\n00:00:00:00.000,0\n";
  EXPECT_THROW(ReadArkitCsv(TmpPath("arkit_junk.csv")), Error);  // 51 channels missing
  EXPECT_THROW(ReadArkitCsv(TmpPath("missing_arkit.csv")), Error);
}

TEST(CurvesExtraColumns, ArkitAndHeadColumnsRoundTripBesideTheDofs) {
  ContractionCurves c;
  c.dof_names = {"zygomatic_major_l", "jaw"};
  c.extra_names = CurvesExtraColumns();
  ASSERT_EQ(c.extra_names.size(), 52u + 11u);
  EXPECT_EQ(c.extra_names.front(), "arkit_eyeBlinkLeft");
  perform::ArkitValues v;
  v.fill(0.25);
  perform::HeadSample h;
  h.tracked = true;
  h.rotation = Eigen::Quaterniond(Eigen::AngleAxisd(0.2, Eigen::Vector3d::UnitY()));
  h.yaw_pitch_roll_rad = Eigen::Vector3d(0.2, 0, 0);
  h.translation_mm = Eigen::Vector3d(1, 2, 3);
  for (int f = 0; f < 3; ++f) {
    c.times_s.push_back(f / 30.0);
    c.values.push_back({0.1 * f, 0.01 * f});
    c.extra_values.push_back(CurvesExtraRow(v, h));
  }
  const std::string path = TmpPath("curves_extra.csv");
  WriteContractionCsv(c, path);
  const ContractionCurves back = ReadContractionCsv(path);
  EXPECT_EQ(back.dof_names, c.dof_names);  // the DOFs alone, as before
  ASSERT_EQ(back.extra_names, c.extra_names);
  EXPECT_NEAR(back.extra_values[2][FindExtraColumn(back, "head_yaw_rad")], 0.2, 1e-9);
  EXPECT_NEAR(back.extra_values[2][FindExtraColumn(back, "head_tz_mm")], 3.0, 1e-9);
  EXPECT_EQ(back.extra_values[1][FindExtraColumn(back, "head_tracked")], 1.0);
  EXPECT_NEAR(back.extra_values[0][FindExtraColumn(back, "arkit_jawOpen")], 0.25, 1e-9);
  EXPECT_EQ(FindExtraColumn(back, "arkit_nothing"), -1);
  c.extra_names[0] = "smile";  // not arkit_ / head_
  EXPECT_THROW(WriteContractionCsv(c, TmpPath("curves_bad.csv")), Error);
  c.extra_names[0] = "arkit_eyeBlinkLeft";
  c.extra_values.pop_back();
  EXPECT_THROW(WriteContractionCsv(c, TmpPath("curves_bad.csv")), Error);
}

}  // namespace
}  // namespace facecap::io
