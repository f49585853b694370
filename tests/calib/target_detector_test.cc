#include "facecap/calib/target_detector.h"

#include <gtest/gtest.h>

#include <cmath>

#include "facecap/calib/synthetic_views.h"
#include "facecap/capture/target_renderer.h"
#include "facecap/core/error.h"

namespace facecap::calib {
namespace {

// Max distance between detections and the true projections of the target points.
double MaxError(const TargetDetection& det, const PlanarTarget& t, const CameraIntrinsics& cam,
                const Rigid3d& camera_from_target) {
  double worst = 0;
  for (size_t i = 0; i < t.points_mm.size(); ++i)
    worst = std::max(worst, (det.image_points_px[i] - *cam.Project(camera_from_target * t.points_mm[i])).norm());
  return worst;
}

Rigid3d Pose(double rx, double ry, double rz, const PlanarTarget& t, double dist_mm) {
  Rigid3d p;
  p.R = RotationFromEulerXyz(rx, ry, rz);
  const Eigen::Vector3d centre(t.sheet_origin_mm.x() + t.width_mm / 2, t.sheet_origin_mm.y() + t.height_mm / 2, 0);
  p.t_mm = Eigen::Vector3d(0, 0, dist_mm) - p.R * centre;
  return p;
}

TEST(Circles30Detector, OrdersCorrectlyWhateverTheRotation) {
  const PlanarTarget t = ParseTargetSpec("circles30");
  const CameraIntrinsics cam = ReferenceStereoRig().left;
  double worst = 0;
  for (int k = 0; k < 12; ++k) {
    const double roll = k * M_PI / 6 + 0.1;  // every 30 degrees, all the way round
    const Rigid3d pose = Pose(0.35 * std::cos(roll), 0.3 * std::sin(2 * roll), roll, t, 620);
    const cv::Mat img = capture::RenderTarget(t, cam, pose);
    const TargetDetection det = DetectTarget(img, t);
    ASSERT_TRUE(det.found) << "roll " << roll << ": " << det.reason;
    ASSERT_EQ(det.image_points_px.size(), 30u);
    worst = std::max(worst, MaxError(det, t, cam, pose));
  }
  // Sub-pixel. What remains is mostly the perspective bias of an ellipse centre (the centre of the
  // imaged circle is not the image of its centre): f r^2 sin(2 tilt) / (2 Z^2) ~ 0.07 px for the
  // 10 mm marks at 62 cm.
  EXPECT_LT(worst, 0.1);
}

TEST(Circles30Detector, RobustToNoiseAndBlur) {
  const PlanarTarget t = ParseTargetSpec("circles30");
  const CameraIntrinsics cam = ReferenceStereoRig().left;
  const Rigid3d pose = Pose(0.4, -0.3, 2.5, t, 800);
  capture::TargetRenderOptions o;
  o.noise_sigma = 3;
  o.blur_sigma_px = 0.8;
  const TargetDetection det = DetectTarget(capture::RenderTarget(t, cam, pose, o), t);
  ASSERT_TRUE(det.found) << det.reason;
  EXPECT_LT(MaxError(det, t, cam, pose), 0.2);
  // Colour input works the same.
  o.colour = true;
  EXPECT_TRUE(DetectTarget(capture::RenderTarget(t, cam, pose, o), t).found);
}

TEST(Circles30Detector, RejectsPartialViewsWithReason) {
  const PlanarTarget t = ParseTargetSpec("circles30");
  const CameraIntrinsics cam = ReferenceStereoRig().left;
  Rigid3d pose = Pose(0.2, 0.1, 0.3, t, 600);
  pose.t_mm.x() += 150;  // slide the target off the right edge
  const TargetDetection det = DetectTarget(capture::RenderTarget(t, cam, pose), t);
  EXPECT_FALSE(det.found);
  EXPECT_NE(det.reason.find("not fully seen"), std::string::npos) << det.reason;
  EXPECT_GT(det.features_seen, 5);
  // Nothing there at all.
  const cv::Mat blank(480, 640, CV_8UC1, cv::Scalar(200));
  const TargetDetection none = DetectTarget(blank, t);
  EXPECT_FALSE(none.found);
  EXPECT_FALSE(none.reason.empty());
}

TEST(TargetDetector, ChessboardCanonicalOrder) {
  const PlanarTarget t = ParseTargetSpec("chessboard:9x6:25");
  const CameraIntrinsics cam = ReferenceStereoRig().left;
  for (double roll : {0.2, 1.8, 3.3, 4.9}) {
    const Rigid3d pose = Pose(0.3, -0.2, roll, t, 700);
    const TargetDetection det = DetectTarget(capture::RenderTarget(t, cam, pose), t);
    ASSERT_TRUE(det.found) << det.reason;
    ASSERT_EQ(det.image_points_px.size(), 54u);
    EXPECT_LT(MaxError(det, t, cam, pose), 0.15) << "roll " << roll;
  }
}

TEST(TargetDetector, AsymmetricCirclesOrder) {
  const PlanarTarget t = ParseTargetSpec("acircles:4x11:15");
  const CameraIntrinsics cam = ReferenceStereoRig().left;
  for (double roll : {0.1, 1.5, 3.0}) {
    const Rigid3d pose = Pose(-0.2, 0.3, roll, t, 600);
    const TargetDetection det = DetectTarget(capture::RenderTarget(t, cam, pose), t);
    ASSERT_TRUE(det.found) << det.reason;
    EXPECT_LT(MaxError(det, t, cam, pose), 0.1) << "roll " << roll;
  }
}

TEST(TargetDetector, BadInputThrows) {
  const PlanarTarget t = ParseTargetSpec("circles30");
  EXPECT_THROW(DetectTarget(cv::Mat(), t), Error);
  EXPECT_THROW(DetectTarget(cv::Mat(10, 10, CV_32FC1), t), Error);
  DetectionOptions o;
  o.border_margin_px = -1;
  EXPECT_THROW(DetectTarget(cv::Mat(10, 10, CV_8UC1), t, o), Error);
  EXPECT_THROW(DetectCircles30(cv::Mat(10, 10, CV_8UC1), ParseTargetSpec("chessboard:9x6:20")), Error);
}

TEST(TargetDetector, RefineDarkBlobCentreIsSubPixel) {
  const PlanarTarget t = ParseTargetSpec("circles30");
  const CameraIntrinsics cam = ReferenceStereoRig().left;
  const Rigid3d pose = Pose(0, 0, 0, t, 500);
  const cv::Mat img = capture::RenderTarget(t, cam, pose);
  const Eigen::Vector2d truth = *cam.Project(pose * t.points_mm[14]);
  Eigen::Vector2d c;
  double area = 0;
  ASSERT_TRUE(RefineDarkBlobCentre(img, truth + Eigen::Vector2d(1.5, -1.0), 18, &c, &area));
  EXPECT_LT((c - truth).norm(), 0.03);
  const double r_px = 800 * t.circle_radius_mm / 500;
  EXPECT_NEAR(area, M_PI * r_px * r_px, 0.05 * M_PI * r_px * r_px);
  // Window off the image.
  EXPECT_FALSE(RefineDarkBlobCentre(img, Eigen::Vector2d(2, 2), 18, &c));
}

}  // namespace
}  // namespace facecap::calib
