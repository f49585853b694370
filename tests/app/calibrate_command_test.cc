// End-to-end: `facecap calibrate` and `facecap make-target` on synthetic data with known truth.
#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <random>
#include <set>

#include "facecap/calib/rig_file.h"
#include "facecap/calib/synthetic_views.h"
#include "facecap/calib/tsai.h"
#include "facecap/capture/target_renderer.h"

namespace {

std::string RunFacecap(const std::string& args, int* status) {
  const std::string cmd = std::string(FACECAP_EXE) + " " + args + " 2>/dev/null";
  FILE* p = popen(cmd.c_str(), "r");
  std::string out;
  char buf[4096];
  while (size_t n = fread(buf, 1, sizeof(buf), p)) out.append(buf, n);
  *status = pclose(p);
  return out;
}

std::set<std::string> Keys(const nlohmann::json& j) {
  std::set<std::string> k;
  for (auto it = j.begin(); it != j.end(); ++it) k.insert(it.key());
  return k;
}

TEST(CalibrateCommand, StereoFromImagePairsJson) {
  const std::string dir = std::string(FACECAP_TEST_TMP) + "/calibrate_command";
  std::filesystem::create_directories(dir);
  const auto rig = facecap::calib::ReferenceStereoRig();
  const auto target = facecap::ParseTargetSpec("circles30");
  const auto poses = facecap::calib::RandomTargetPoses(rig, target, 8, 21);
  facecap::capture::TargetRenderOptions o;
  o.supersample = 3;
  o.noise_sigma = 1.5;
  for (size_t i = 0; i < poses.size(); ++i) {
    o.noise_seed = 2 * i;
    cv::imwrite(dir + "/left_" + std::to_string(i) + ".png",
                facecap::capture::RenderTarget(target, rig.left, poses[i], o));
    o.noise_seed = 2 * i + 1;
    cv::imwrite(dir + "/right_" + std::to_string(i) + ".png",
                facecap::capture::RenderTarget(target, rig.right, rig.right_from_left * poses[i], o));
  }
  int status = 0;
  const std::string out =
      RunFacecap("calibrate --method zhang --pattern circles30 --left '" + dir + "/left_*.png' --right '" + dir +
                     "/right_*.png' --out " + dir + "/rig.yml --json",
                 &status);
  ASSERT_EQ(status, 0) << out;
  const auto j = nlohmann::json::parse(out);
  EXPECT_EQ(Keys(j), (std::set<std::string>{"left", "right", "baseline_mm", "T_mm", "epipolar_rms_px", "views_used",
                                            "views_rejected", "target_error_mm"}));
  EXPECT_EQ(Keys(j["left"]), (std::set<std::string>{"fx_px", "fy_px", "cx_px", "cy_px", "dist", "rms_px"}));
  EXPECT_NEAR(j["baseline_mm"].get<double>(), 120.0, 0.5);
  EXPECT_NEAR(j["left"]["fx_px"].get<double>(), 800.0, 2.0);
  EXPECT_EQ(j["views_used"].get<int>(), 8);
  EXPECT_LT(j["target_error_mm"]["mean"].get<double>(), 0.3);
  const auto saved = facecap::calib::LoadRig(dir + "/rig.yml");
  EXPECT_NEAR(saved.rig.BaselineMm(), j["baseline_mm"].get<double>(), 1e-9);
  // Bad input: no files.
  RunFacecap("calibrate --method zhang --pattern circles30 --left '" + dir + "/none_*.png' --right x --out y", &status);
  EXPECT_NE(status, 0);
  RunFacecap("calibrate --method dlt --pattern circles30 --left '" + dir + "/left_*.png' --right '" + dir +
                 "/right_*.png' --out " + dir + "/r.yml",
             &status);
  EXPECT_NE(status, 0);
}

TEST(CalibrateCommand, SingleCameraTsaiFromPointFile) {
  const std::string dir = std::string(FACECAP_TEST_TMP) + "/calibrate_command";
  std::filesystem::create_directories(dir);
  facecap::calib::TsaiCamera c;
  c.sensor.Ncx = c.sensor.Nfx = 640;
  c.sensor.dx_mm = c.sensor.dy_mm = c.sensor.dpx_mm = c.sensor.dpy_mm = 0.0056;
  c.f_mm = 4.3, c.kappa1_per_mm2 = 5e-3, c.cx_px = 322, c.cy_px = 241, c.sx = 1;
  c.camera_from_world.R = facecap::RotationFromEulerXyz(0.5, -0.2, 0.1);
  c.camera_from_world.t_mm = Eigen::Vector3d(-80, -60, 600);
  std::vector<facecap::calib::TsaiPoint> pts;
  for (int j = 0; j < 8; ++j)
    for (int i = 0; i < 10; ++i) {
      const Eigen::Vector3d w(i * 20.0, j * 20.0, 0);
      pts.push_back({w, *c.Project(w)});
    }
  facecap::calib::SaveTsaiPoints(dir + "/points.txt", pts);
  int status = 0;
  const std::string out = RunFacecap(
      "calibrate --method tsai --points " + dir +
          "/points.txt --sensor Ncx=640,Nfx=640,dx=0.0056,dy=0.0056,dpx=0.0056,dpy=0.0056,Cx=320,Cy=240,sx=1 --json",
      &status);
  ASSERT_EQ(status, 0) << out;
  const auto j = nlohmann::json::parse(out);
  EXPECT_EQ(Keys(j),
            (std::set<std::string>{"f_mm", "kappa1", "sx", "cx_px", "cy_px", "T_mm", "R_deg", "coplanar", "rms_px"}));
  EXPECT_NEAR(j["f_mm"].get<double>(), 4.3, 1e-6);
  EXPECT_NEAR(j["kappa1"].get<double>(), 5e-3, 1e-8);
  EXPECT_NEAR(j["R_deg"][0].get<double>(), 0.5 * 180 / M_PI, 1e-5);
  EXPECT_NEAR(j["T_mm"][2].get<double>(), 600, 1e-4);
  EXPECT_TRUE(j["coplanar"].get<bool>());
  RunFacecap("calibrate --method tsai --points " + dir + "/points.txt --sensor Ncx=640", &status);
  EXPECT_NE(status, 0);
}

TEST(MakeTargetCommand, WritesPngAndSvg) {
  const std::string dir = std::string(FACECAP_TEST_TMP) + "/calibrate_command";
  std::filesystem::create_directories(dir);
  int status = 0;
  RunFacecap("make-target --pattern circles30 --out " + dir + "/t.svg", &status);
  EXPECT_EQ(status, 0);
  EXPECT_GT(std::filesystem::file_size(dir + "/t.svg"), 500u);
  RunFacecap("make-target --pattern circles30 --out " + dir + "/t.png --dpi 100", &status);
  EXPECT_EQ(status, 0);
  const cv::Mat png = cv::imread(dir + "/t.png");
  EXPECT_EQ(png.cols, static_cast<int>(std::lround(230 / 25.4 * 100)));
  RunFacecap("make-target --pattern circles30 --out " + dir + "/t.pdf", &status);
  EXPECT_NE(status, 0);
}

}  // namespace
