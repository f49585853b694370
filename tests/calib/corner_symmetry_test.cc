#include "facecap/calib/corner_symmetry.h"

#include <gtest/gtest.h>

#include <cmath>
#include <opencv2/imgproc.hpp>

#include "facecap/capture/target_renderer.h"
#include "facecap/core/error.h"
#include "facecap/core/planar_target.h"

namespace facecap::calib {
namespace {

TEST(CornerSymmetry, RenderedCornersWithinAHundredthOfAPixel) {
  CameraIntrinsics cam;
  cam.width_px = 320, cam.height_px = 240, cam.fx_px = 400, cam.fy_px = 401;
  cam.cx_px = 161.37, cam.cy_px = 118.81;
  cam.dist = {-0.1, 0.04, 0, 0, 0};
  const PlanarTarget board = ParseTargetSpec("chessboard:7x5:12");
  Rigid3d pose;
  pose.R = RotationFromEulerXyz(0.35, -0.25, 0.2);  // strong perspective: non-right-angle corners
  pose.t_mm = Eigen::Vector3d(0, 0, 330) - pose.R * Eigen::Vector3d(36, 24, 0);
  const cv::Mat img = capture::RenderTarget(board, cam, pose);
  std::vector<Eigen::Vector2d> truth, corners;
  for (const auto& p : board.points_mm) {
    truth.push_back(*cam.Project(pose * p));
    corners.push_back(truth.back() + Eigen::Vector2d(0.6, -0.4));  // a rough detection
  }
  const std::vector<bool> ok = RefineCornersBySymmetry(img, &corners, {1.2, 5});
  double s2 = 0;
  for (size_t i = 0; i < corners.size(); ++i) {
    EXPECT_TRUE(ok[i]);
    s2 += (corners[i] - truth[i]).squaredNorm();
  }
  const double rms = std::sqrt(s2 / corners.size());
  RecordProperty("rms_px", std::to_string(rms));
  EXPECT_LT(rms, 0.02);
}

TEST(CornerSymmetry, FlatWindowFailsAndKeepsTheGuess) {
  const cv::Mat flat(60, 60, CV_8UC1, cv::Scalar(128));
  std::vector<Eigen::Vector2d> corners = {{30.2, 29.7}, {1.0, 1.0}};  // flat; and too near the border
  const std::vector<bool> ok = RefineCornersBySymmetry(flat, &corners);
  EXPECT_FALSE(ok[0]);
  EXPECT_FALSE(ok[1]);
  EXPECT_EQ(corners[0], Eigen::Vector2d(30.2, 29.7));
}

TEST(CornerSymmetry, BadInputThrows) {
  std::vector<Eigen::Vector2d> corners = {{5, 5}};
  EXPECT_THROW(RefineCornersBySymmetry(cv::Mat(), &corners), Error);
  EXPECT_THROW(RefineCornersBySymmetry(cv::Mat(20, 20, CV_32F, cv::Scalar(0)), &corners), Error);
  EXPECT_THROW(RefineCornersBySymmetry(cv::Mat(20, 20, CV_8UC1, cv::Scalar(0)), nullptr), Error);
  CornerSymmetryOptions o;
  o.radius_px = 1;
  EXPECT_THROW(o.Check(), Error);
}

}  // namespace
}  // namespace facecap::calib
