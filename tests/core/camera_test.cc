#include "facecap/core/camera.h"

#include <gtest/gtest.h>

#include <cmath>

namespace facecap {
namespace {

CameraIntrinsics Webcam() {
  CameraIntrinsics c;
  c.width_px = 640;
  c.height_px = 480;
  c.fx_px = 810;
  c.fy_px = 805;
  c.cx_px = 322;
  c.cy_px = 236;
  c.dist = {-0.12, 0.05, 0.001, -0.0008, 0.0};
  return c;
}

TEST(CameraIntrinsics, ProjectThenUndistortRecoversTheRay) {
  const CameraIntrinsics c = Webcam();
  for (double x = -150; x <= 150; x += 50)
    for (double y = -100; y <= 100; y += 50) {
      const Eigen::Vector3d p(x, y, 650);
      const auto px = c.Project(p);
      ASSERT_TRUE(px.has_value());
      const Eigen::Vector2d n = c.UndistortToNormalised(*px);
      EXPECT_NEAR(n.x(), x / 650, 1e-9);
      EXPECT_NEAR(n.y(), y / 650, 1e-9);
      const Eigen::Vector2d u = c.UndistortPixel(*px);
      EXPECT_NEAR(u.x(), c.fx_px * x / 650 + c.cx_px, 1e-6);
    }
}

TEST(CameraIntrinsics, BehindTheCameraAndInvalidIntrinsics) {
  const CameraIntrinsics c = Webcam();
  EXPECT_FALSE(c.Project(Eigen::Vector3d(0, 0, -10)).has_value());
  EXPECT_FALSE(c.Project(Eigen::Vector3d(0, 0, 0)).has_value());
  EXPECT_TRUE(c.IsValid());
  CameraIntrinsics bad = c;
  bad.fx_px = 0;
  EXPECT_FALSE(bad.IsValid());
  bad = c;
  bad.fy_px = NAN;
  EXPECT_FALSE(bad.IsValid());
  EXPECT_FALSE(CameraIntrinsics{}.IsValid());
}

TEST(StereoRig, FundamentalSatisfiesTheEpipolarConstraint) {
  StereoRig rig;
  rig.left = rig.right = Webcam();
  rig.left.dist = rig.right.dist = {0, 0, 0, 0, 0};
  rig.right_from_left.R = RotationFromEulerXyz(0.01, -0.12, 0.005);
  rig.right_from_left.t_mm = Eigen::Vector3d(-120, 2, 8);
  EXPECT_NEAR(rig.BaselineMm(), std::sqrt(120.0 * 120 + 4 + 64), 1e-9);
  const Eigen::Matrix3d F = rig.Fundamental();
  for (const Eigen::Vector3d p : {Eigen::Vector3d(10, 20, 600), Eigen::Vector3d(-80, 40, 700)}) {
    const Eigen::Vector2d l = *rig.left.Project(p);
    const Eigen::Vector2d r = *rig.right.Project(rig.right_from_left * p);
    EXPECT_NEAR(r.homogeneous().dot(F * l.homogeneous()), 0.0, 1e-9);
  }
}

TEST(Rotations, EulerRoundTripAndAngleBetween) {
  const Eigen::Matrix3d R = RotationFromEulerXyz(0.3, -0.2, 0.1);
  const Eigen::Vector3d e = EulerXyzFromRotation(R);
  EXPECT_NEAR(e.x(), 0.3, 1e-12);
  EXPECT_NEAR(e.y(), -0.2, 1e-12);
  EXPECT_NEAR(e.z(), 0.1, 1e-12);
  EXPECT_NEAR(RotationAngleBetween(R, R), 0.0, 1e-7);
  EXPECT_NEAR(RotationAngleBetween(Eigen::Matrix3d::Identity(), RotationFromEulerXyz(0, 0, 0.25)), 0.25, 1e-12);
  const Rigid3d a{R, Eigen::Vector3d(1, 2, 3)};
  const Eigen::Vector3d x(4, 5, 6);
  EXPECT_LT((a.Inverse() * (a * x) - x).norm(), 1e-12);
}

}  // namespace
}  // namespace facecap
