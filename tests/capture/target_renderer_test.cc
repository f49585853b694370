#include "facecap/capture/target_renderer.h"

#include <gtest/gtest.h>

#include <cmath>

#include "facecap/core/error.h"

namespace facecap::capture {
namespace {

CameraIntrinsics TestCamera(bool distorted) {
  CameraIntrinsics c;
  c.width_px = 320;
  c.height_px = 240;
  c.fx_px = c.fy_px = 400;
  c.cx_px = 160.3;
  c.cy_px = 119.6;
  if (distorted) c.dist = {-0.2, 0.05, 0, 0, 0};
  return c;
}

Rigid3d FrontoParallel(const Eigen::Vector3d& target_origin_in_cam_mm) {
  Rigid3d p;
  p.t_mm = target_origin_in_cam_mm;
  return p;
}

// Darkness-weighted centroid and total darkness (in px^2) in a window.
void DarkMoments(const cv::Mat& img, const TargetRenderOptions& o, cv::Rect roi, Eigen::Vector2d* centroid,
                 double* area_px) {
  double sum = 0, su = 0, sv = 0;
  for (int v = roi.y; v < roi.y + roi.height; ++v)
    for (int u = roi.x; u < roi.x + roi.width; ++u) {
      const double d = (o.paper_level - img.at<uchar>(v, u)) / (o.paper_level - o.ink_level);
      sum += d;
      su += d * u;
      sv += d * v;
    }
  *centroid = Eigen::Vector2d(su / sum, sv / sum);
  *area_px = sum;
}

TEST(TargetRenderer, FlatRegionsHaveTheirLevels) {
  const PlanarTarget board = ParseTargetSpec("chessboard:5x4:20");
  const CameraIntrinsics cam = TestCamera(false);
  // Corner 0 at the principal point: 20 mm at 400 mm is 20 px per square.
  const cv::Mat img = RenderTarget(board, cam, FrontoParallel({0, 0, 400}));
  ASSERT_EQ(img.type(), CV_8UC1);
  ASSERT_EQ(img.cols, 320);
  TargetRenderOptions o;
  EXPECT_EQ(img.at<uchar>(110, 150), o.ink_level);     // square (-1, -1): black
  EXPECT_EQ(img.at<uchar>(110, 170), o.paper_level);   // square (0, -1): white
  EXPECT_EQ(img.at<uchar>(130, 170), o.ink_level);     // square (0, 0): black
  EXPECT_EQ(img.at<uchar>(5, 5), o.background_level);  // off the sheet
}

TEST(TargetRenderer, AntiAliasedCircleHasExactAreaAndCentre) {
  const PlanarTarget t = ParseTargetSpec("circles30");
  const CameraIntrinsics cam = TestCamera(false);
  const double z = 500;
  TargetRenderOptions o;
  o.supersample = 8;
  // Put circle (2, 2) (radius 7 mm) near the image centre.
  const Eigen::Vector3d c = t.points_mm[2 * t.cols + 2];
  const Rigid3d pose = FrontoParallel(Eigen::Vector3d(-c.x() + 3.3, -c.y() - 2.1, z));
  const cv::Mat img = RenderTarget(t, cam, pose, o);
  const Eigen::Vector2d truth = *cam.Project(pose * c);
  Eigen::Vector2d centroid;
  double area = 0;
  DarkMoments(img, o, cv::Rect(static_cast<int>(truth.x()) - 12, static_cast<int>(truth.y()) - 12, 25, 25), &centroid,
              &area);
  const double radius_px = cam.fx_px * t.circle_radius_mm / z;  // 5.6 px
  EXPECT_NEAR(area, M_PI * radius_px * radius_px, 0.01 * M_PI * radius_px * radius_px);
  EXPECT_NEAR((centroid - truth).norm(), 0.0, 0.02);
  // Without supersampling (edge pixels included) the centre is still close but the edge is quantised.
  o.supersample = 1;
  o.edge_supersample = 1;
  const cv::Mat hard = RenderTarget(t, cam, pose, o);
  int grey_edge_pixels = 0;
  for (int v = 0; v < hard.rows; ++v)
    for (int u = 0; u < hard.cols; ++u) {
      const int g = hard.at<uchar>(v, u);
      grey_edge_pixels += g != o.ink_level && g != o.paper_level && g != o.background_level;
    }
  EXPECT_EQ(grey_edge_pixels, 0);
}

TEST(TargetRenderer, DistortionMovesFeaturesWhereProjectSaysTheyAre) {
  const PlanarTarget t = ParseTargetSpec("circles30");
  const CameraIntrinsics cam = TestCamera(true);
  TargetRenderOptions o;
  o.supersample = 6;
  Rigid3d pose;
  pose.R = RotationFromEulerXyz(0.2, -0.3, 0.4);
  pose.t_mm = Eigen::Vector3d(-90, -70, 520);
  const cv::Mat img = RenderTarget(t, cam, pose, o);
  // The outermost circle (far from the centre, where distortion is largest).
  for (int idx : {7, 29}) {
    const Eigen::Vector2d truth = *cam.Project(pose * t.points_mm[idx]);
    Eigen::Vector2d centroid;
    double area = 0;
    DarkMoments(img, o, cv::Rect(static_cast<int>(truth.x()) - 9, static_cast<int>(truth.y()) - 9, 19, 19), &centroid,
                &area);
    // Centroid vs projected centre: perspective/distortion bias of a 5 px ellipse is < 0.1 px.
    EXPECT_LT((centroid - truth).norm(), 0.1) << "circle " << idx << " at " << truth.transpose();
    const Eigen::Vector2d undistorted_guess =
        cam.K().topLeftCorner<2, 2>() * (pose * t.points_mm[idx]).head<2>() / (pose * t.points_mm[idx]).z() +
        Eigen::Vector2d(cam.cx_px, cam.cy_px);
    if (idx == 29) {
      EXPECT_GT((undistorted_guess - truth).norm(), 0.5);  // distortion is visible
    }
  }
}

TEST(TargetRenderer, NoiseIsSeededAndHasItsSigma) {
  const PlanarTarget t = ParseTargetSpec("chessboard:5x4:20");
  const CameraIntrinsics cam = TestCamera(false);
  TargetRenderOptions o;
  o.noise_sigma = 4.0;
  o.noise_seed = 7;
  const cv::Mat a = RenderTarget(t, cam, FrontoParallel({0, 0, 400}), o);
  const cv::Mat b = RenderTarget(t, cam, FrontoParallel({0, 0, 400}), o);
  EXPECT_EQ(cv::norm(a, b, cv::NORM_INF), 0.0);
  cv::Scalar mean, stddev;
  cv::meanStdDev(a(cv::Rect(0, 0, 40, 40)), mean, stddev);  // background only
  EXPECT_NEAR(mean[0], o.background_level, 1.0);
  EXPECT_NEAR(stddev[0], 4.0, 0.4);
  o.noise_seed = 8;
  EXPECT_GT(cv::norm(a, RenderTarget(t, cam, FrontoParallel({0, 0, 400}), o), cv::NORM_INF), 0.0);
}

TEST(TargetRenderer, BlurSpreadsEdges) {
  const PlanarTarget t = ParseTargetSpec("chessboard:5x4:20");
  const CameraIntrinsics cam = TestCamera(false);
  TargetRenderOptions o;
  const cv::Mat sharp = RenderTarget(t, cam, FrontoParallel({0, 0, 400}), o);
  o.blur_sigma_px = 2.0;
  const cv::Mat blurred = RenderTarget(t, cam, FrontoParallel({0, 0, 400}), o);
  // Two pixels from a vertical edge (x = 160.3 + 20 px) the blurred value is between the levels.
  EXPECT_EQ(sharp.at<uchar>(130, 178), o.ink_level);
  EXPECT_GT(blurred.at<uchar>(130, 178), o.ink_level + 10);
  EXPECT_LT(blurred.at<uchar>(130, 178), o.paper_level - 10);
}

TEST(TargetRenderer, CompositesOverAnImageByCoverage) {
  const PlanarTarget t = ParseTargetSpec("chessboard:5x4:20");
  const CameraIntrinsics cam = TestCamera(false);
  cv::Mat scene(cam.height_px, cam.width_px, CV_8UC3, cv::Scalar(10, 200, 60));
  RenderTargetInto(t, cam, FrontoParallel({0, 0, 400}), scene);
  EXPECT_EQ(scene.at<cv::Vec3b>(5, 5), cv::Vec3b(10, 200, 60));     // untouched
  EXPECT_EQ(scene.at<cv::Vec3b>(110, 150), cv::Vec3b(25, 25, 25));  // ink
  cv::Mat wrong(10, 10, CV_8UC1, cv::Scalar(0));
  EXPECT_THROW(RenderTargetInto(t, cam, FrontoParallel({0, 0, 400}), wrong), Error);
  cv::Mat wrong_type(cam.height_px, cam.width_px, CV_32FC1);
  EXPECT_THROW(RenderTargetInto(t, cam, FrontoParallel({0, 0, 400}), wrong_type), Error);
}

TEST(TargetRenderer, TargetBehindOrEdgeOnShowsOnlyBackground) {
  const PlanarTarget t = ParseTargetSpec("chessboard:5x4:20");
  const CameraIntrinsics cam = TestCamera(false);
  TargetRenderOptions o;
  const cv::Mat behind = RenderTarget(t, cam, FrontoParallel({-40, -30, -400}), o);
  EXPECT_EQ(cv::countNonZero(behind != o.background_level), 0);
  Rigid3d edge_on;  // the plane contains the optical centre
  edge_on.R = RotationFromEulerXyz(M_PI / 2, 0, 0);
  edge_on.t_mm = Eigen::Vector3d(0, 0, 400);
  const cv::Mat e = RenderTarget(t, cam, edge_on, o);
  EXPECT_LE(cv::countNonZero(e != o.background_level), 0);
}

TEST(TargetRenderer, BadInputThrows) {
  const PlanarTarget t = ParseTargetSpec("chessboard:5x4:20");
  CameraIntrinsics bad = TestCamera(false);
  bad.fx_px = 0;
  EXPECT_THROW(RenderTarget(t, bad, FrontoParallel({0, 0, 400})), Error);
  TargetRenderOptions o;
  o.supersample = 0;
  EXPECT_THROW(RenderTarget(t, TestCamera(false), FrontoParallel({0, 0, 400}), o), Error);
  o = {};
  o.noise_sigma = -1;
  EXPECT_THROW(o.Check(), Error);
}

}  // namespace
}  // namespace facecap::capture
