#include "facecap/calib/tsai_camera.h"

#include <gtest/gtest.h>

#include "calib/tsai_test_util.h"
#include "facecap/core/error.h"

namespace facecap::calib {
namespace {

using testing::FireISensor;
using testing::TruthCamera;

TEST(TsaiCamera, ProjectInvertsTheDistortion) {
  const TsaiCamera c = TruthCamera(1.02);
  const Eigen::Vector3d pw(40, -30, 10);
  const Eigen::Vector2d px = *c.Project(pw);
  // Undistort the pixel with Tsai's forward formula and compare with the pinhole projection.
  const Eigen::Vector2d d = c.SensorFromPixel(px);
  const Eigen::Vector2d u = d * (1 + c.kappa1_per_mm2 * d.squaredNorm());
  const Eigen::Vector3d p = c.camera_from_world * pw;
  EXPECT_NEAR(u.x(), c.f_mm * p.x() / p.z(), 1e-12);
  EXPECT_NEAR(u.y(), c.f_mm * p.y() / p.z(), 1e-12);
  // Behind the camera.
  EXPECT_FALSE(c.Project(Eigen::Vector3d(0, 0, -5000)).has_value());
  // Barrel distortion cannot be inverted beyond its fold radius.
  TsaiCamera barrel = c;
  barrel.kappa1_per_mm2 = -0.05;
  EXPECT_FALSE(barrel.Distort(Eigen::Vector2d(5, 0)).has_value());
  EXPECT_TRUE(barrel.Distort(Eigen::Vector2d(1, 0)).has_value());
}

TEST(TsaiCamera, ToOpenCvMatchesProjections) {
  TsaiCamera c = TruthCamera(1.02);
  ConversionResidual res;
  const CameraIntrinsics k = ToOpenCv(c, 640, 480, &res);
  EXPECT_NEAR(k.fx_px, 1.02 * 4.3 / 0.0056, 1e-9);
  EXPECT_NEAR(k.fy_px, 4.3 / 0.0056, 1e-9);
  EXPECT_EQ(k.cx_px, c.cx_px);
  // First order: k1 = -kappa1 f^2.
  EXPECT_NEAR(k.dist[0], -c.kappa1_per_mm2 * c.f_mm * c.f_mm, 0.2 * std::abs(k.dist[0]));
  // kappa1 = 8e-3 / mm^2 moves the corners by ~17 px; the k1, k2 fit is within ~0.1 px.
  EXPECT_LT(res.max_px, 0.2);
  EXPECT_LT(res.rms_px, res.max_px);
  // Project the same points through both models.
  double worst = 0;
  for (double x = -150; x <= 150; x += 30)
    for (double y = -100; y <= 100; y += 25) {
      const Eigen::Vector3d pw(x, y, 0);
      const auto a = c.Project(pw);
      const auto b = k.Project(c.camera_from_world * pw);
      if (!a || !b || a->x() < 0 || a->x() > 639 || a->y() < 0 || a->y() > 479) continue;
      worst = std::max(worst, (*a - *b).norm());
    }
  EXPECT_LT(worst, 0.25);
}

TEST(TsaiCamera, ZeroDistortionConvertsExactlyBothWays) {
  TsaiCamera c = TruthCamera(1.0);
  c.kappa1_per_mm2 = 0;
  ConversionResidual res;
  const CameraIntrinsics k = ToOpenCv(c, 640, 480, &res);
  EXPECT_EQ(k.dist[0], 0);
  EXPECT_LT(res.max_px, 1e-9);
  const TsaiCamera back = FromOpenCv(k, FireISensor(), &res);
  EXPECT_NEAR(back.f_mm, c.f_mm, 1e-12);
  EXPECT_NEAR(back.sx, 1.0, 1e-12);
  EXPECT_NEAR(back.kappa1_per_mm2, 0, 1e-15);
  EXPECT_LT(res.max_px, 1e-9);
}

TEST(TsaiCamera, FromOpenCvRecoversKappaAndReportsTangentialLoss) {
  const TsaiCamera c = TruthCamera(1.0);
  CameraIntrinsics k = ToOpenCv(c, 640, 480);
  ConversionResidual res;
  TsaiCamera back = FromOpenCv(k, FireISensor(), &res);
  EXPECT_NEAR(back.kappa1_per_mm2, c.kappa1_per_mm2, 0.03 * c.kappa1_per_mm2);
  EXPECT_LT(res.max_px, 0.2);
  k.dist[2] = 2e-3;  // tangential: no Tsai equivalent
  FromOpenCv(k, FireISensor(), &res);
  EXPECT_GT(res.max_px, 0.5);
}

TEST(TsaiCamera, BadInputThrows) {
  TsaiCamera c = TruthCamera(1.0);
  EXPECT_THROW(ToOpenCv(c, 0, 480), Error);
  c.f_mm = -1;
  EXPECT_THROW(ToOpenCv(c, 640, 480), Error);
  CameraIntrinsics bad;
  EXPECT_THROW(FromOpenCv(bad, FireISensor()), Error);
  TsaiSensor s = FireISensor();
  s.dpx_mm = 0.01;  // inconsistent with dx Ncx / Nfx
  EXPECT_THROW(s.Check(), Error);
}

TEST(TsaiSensor, ParsesAndNamesBadKeys) {
  const TsaiSensor s = ParseTsaiSensor("Ncx=640,Nfx=640,dx=0.0056,dy=0.0056,dpx=0.0056,dpy=0.0056,Cx=320,Cy=240,sx=1");
  EXPECT_EQ(s.Ncx, 640);
  EXPECT_DOUBLE_EQ(s.dpx_mm, 0.0056);
  EXPECT_EQ(s.cy_px, 240);
  const TsaiSensor derived = ParseTsaiSensor("Ncx=768,Nfx=640,dx=0.005,dy=0.006,Cx=320,Cy=240");
  EXPECT_NEAR(derived.dpx_mm, 0.005 * 768 / 640, 1e-15);
  EXPECT_EQ(derived.sx, 1.0);
  auto expect_msg = [](const std::string& text, const std::string& needle) {
    try {
      ParseTsaiSensor(text);
      FAIL() << text;
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
    }
  };
  expect_msg("Ncx=640,Nfx=640,dx=0.0056,Cx=320,Cy=240", "dy");
  expect_msg("Ncx=640,Nfx=640,dx=abc,dy=0.0056,Cx=320,Cy=240", "dx='abc'");
  expect_msg("Ncx=640,Nfx=640,dx=0.0056,dy=0.0056,Cx=320,Cy=240,zz=1", "zz");
  expect_msg("Ncx=640,Nfx=640,dx=-1,dy=0.0056,Cx=320,Cy=240", "dx");
}

}  // namespace
}  // namespace facecap::calib
