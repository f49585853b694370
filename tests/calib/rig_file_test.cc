#include "facecap/calib/rig_file.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <opencv2/core.hpp>

#include "facecap/core/error.h"

namespace facecap::calib {
namespace {

std::string Dir() {
  const std::string d = std::string(FACECAP_TEST_TMP) + "/rig_file";
  std::filesystem::create_directories(d);
  return d;
}

RigFile SampleRig() {
  RigFile r;
  CameraIntrinsics k;
  k.width_px = 640, k.height_px = 480, k.fx_px = 801.5, k.fy_px = 799.25, k.cx_px = 321.1, k.cy_px = 238.7;
  k.dist = {-0.05, 0.01, 1e-4, -2e-4, 0};
  r.rig.left = k;
  k.fx_px = 805, k.cx_px = 318;
  r.rig.right = k;
  r.rig.right_from_left.R = RotationFromEulerXyz(0.01, -0.09, 0.003);
  r.rig.right_from_left.t_mm = Eigen::Vector3d(-119.5, 0.8, 4.1);
  r.method = "zhang";
  r.target = "circles30";
  r.errors.left_rms_px = 0.05;
  r.errors.epipolar_rms_px = 0.03;
  r.errors.target_error_mean_mm = 0.12;
  r.errors.views_used = 14;
  r.errors.views_rejected = 2;
  return r;
}

TEST(RigFile, RoundTripsAndIsReadableByOpenCv) {
  const std::string path = Dir() + "/rig.yml";
  SaveRig(path, SampleRig());
  const RigFile back = LoadRig(path);
  const RigFile ref = SampleRig();
  EXPECT_DOUBLE_EQ(back.rig.left.fx_px, ref.rig.left.fx_px);
  EXPECT_DOUBLE_EQ(back.rig.right.cx_px, 318);
  EXPECT_EQ(back.rig.left.dist, ref.rig.left.dist);
  EXPECT_LT((back.rig.right_from_left.R - ref.rig.right_from_left.R).norm(), 1e-12);
  EXPECT_LT((back.rig.right_from_left.t_mm - ref.rig.right_from_left.t_mm).norm(), 1e-12);
  EXPECT_EQ(back.method, "zhang");
  EXPECT_EQ(back.target, "circles30");
  EXPECT_EQ(back.date.size(), 20u);  // filled at save time
  EXPECT_EQ(back.errors.views_used, 14);
  EXPECT_DOUBLE_EQ(back.errors.target_error_mean_mm, 0.12);
  EXPECT_DOUBLE_EQ(back.errors.right_rms_px, -1);
  // Plain OpenCV reading, as an OpenCV user would.
  cv::FileStorage fs(path, cv::FileStorage::READ);
  cv::Mat K1, T;
  fs["K1"] >> K1;
  fs["T"] >> T;
  EXPECT_DOUBLE_EQ(K1.at<double>(0, 0), 801.5);
  EXPECT_DOUBLE_EQ(T.at<double>(0), -119.5);
}

void ExpectLoadError(const std::string& text, const std::string& needle) {
  const std::string path = Dir() + "/bad.yml";
  std::ofstream(path) << text;
  try {
    LoadRig(path);
    FAIL() << "accepted: " << needle;
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
  }
}

TEST(RigFile, MalformedFilesNameTheField) {
  const std::string path = Dir() + "/good.yml";
  SaveRig(path, SampleRig());
  std::ifstream in(path);
  const std::string good((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  auto without = [&](const std::string& key) {
    // Drop the key's block: from "key:" to the next top-level key.
    const size_t a = good.find("\n" + key + ":");
    size_t b = good.find("\n", a + 1);
    while (b != std::string::npos && b + 1 < good.size() && good[b + 1] == ' ') b = good.find("\n", b + 1);
    return good.substr(0, a) + good.substr(b);
  };
  ExpectLoadError(without("K2"), "'K2'");
  ExpectLoadError(without("D1"), "'D1'");
  ExpectLoadError(without("image_width"), "image_width");
  ExpectLoadError(without("R"), "'R'");
  std::string bad_r = good;
  bad_r.replace(bad_r.find("R: !!opencv-matrix\n   rows: 3"), 29, "R: !!opencv-matrix\n   rows: 1");
  ExpectLoadError(bad_r, "'R'");
  ExpectLoadError("%YAML:1.0\n---\nimage_width: [1, 2\n", "rig");
  // Files on which OpenCV 4.6's YAML parser never returns (fuzz/rig_yaml): refused first.
  ExpectLoadError("%YAML:1.0\n  1 (\n", "line 2: expected 'key: value'");
  ExpectLoadError("%YAML:1.0\n  x (  \r\n-", "line 2: expected 'key: value'");
  ExpectLoadError("%YAML:1.0\n s: 3\n1 (-\n", "line 3: expected 'key: value'");
  EXPECT_THROW(LoadRig(Dir() + "/missing.yml"), Error);
}

TEST(RigFile, InvalidRigNotSaved) {
  RigFile r = SampleRig();
  r.rig.right.fx_px = 0;
  EXPECT_THROW(SaveRig(Dir() + "/x.yml", r), Error);
  r = SampleRig();
  r.rig.right.width_px = 320;
  EXPECT_THROW(SaveRig(Dir() + "/x.yml", r), Error);
  EXPECT_THROW(SaveRig("/nonexistent_dir/x.yml", SampleRig()), Error);
}

}  // namespace
}  // namespace facecap::calib
