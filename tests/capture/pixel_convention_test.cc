// Pins the pixel convention shared by both CPU renderers and OpenCV: integer coordinates are pixel
// centres, pixel (u, v) covers [u - 0.5, u + 0.5] x [v - 0.5, v + 0.5] (docs/capture.md). Features
// found in the renders (OpenCV's chessboard corners; marker disc centroids) must sit on the truth
// projection through the same intrinsics: a mean offset of ~0 px, not +-0.5 px.
#include <gtest/gtest.h>

#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

#include "facecap/capture/marker_layout.h"
#include "facecap/capture/synthetic_subject.h"
#include "facecap/capture/target_renderer.h"
#include "facecap/capture/test_head_mesh.h"
#include "facecap/core/error.h"
#include "facecap/core/planar_target.h"

namespace facecap {
namespace {

CameraIntrinsics Camera() {
  CameraIntrinsics c;
  c.width_px = 320;
  c.height_px = 240;
  c.fx_px = 400;
  c.fy_px = 401;
  c.cx_px = 161.37;  // deliberately fractional
  c.cy_px = 118.81;
  c.dist = {-0.1, 0.04, 0, 0, 0};
  return c;
}

// Mean (detected - projected) over OpenCV chessboard corners in four tilted poses rendered
// through `render_camera`; the truth projects through `truth_camera`.
Eigen::Vector2d ChessboardOffset(const CameraIntrinsics& render_camera, const CameraIntrinsics& truth_camera) {
  const PlanarTarget board = ParseTargetSpec("chessboard:7x5:12");
  Eigen::Vector2d sum = Eigen::Vector2d::Zero();
  int n = 0;
  const double tilts[4][3] = {{0.3, -0.2, 0.1}, {-0.35, 0.25, -0.2}, {0.1, 0.4, 0.3}, {-0.2, -0.3, -0.05}};
  for (const auto& t : tilts) {
    Rigid3d pose;
    pose.R = RotationFromEulerXyz(t[0], t[1], t[2]);
    pose.t_mm = Eigen::Vector3d(3.3 * t[2], 2.1 * t[0], 330) - pose.R * Eigen::Vector3d(36, 24, 0);
    const cv::Mat img = capture::RenderTarget(board, render_camera, pose);
    std::vector<cv::Point2f> corners;
    EXPECT_TRUE(cv::findChessboardCorners(img, cv::Size(board.cols, board.rows), corners,
                                          cv::CALIB_CB_ADAPTIVE_THRESH | cv::CALIB_CB_NORMALIZE_IMAGE));
    if (corners.size() != board.points_mm.size()) continue;
    cv::cornerSubPix(img, corners, cv::Size(4, 4), cv::Size(-1, -1),
                     cv::TermCriteria(cv::TermCriteria::EPS + cv::TermCriteria::COUNT, 50, 1e-4));
    for (const Eigen::Vector3d& p : board.points_mm) {  // nearest corner: order does not matter
      const Eigen::Vector2d truth = *truth_camera.Project(pose * p);
      Eigen::Vector2d best(1e9, 1e9);
      for (const auto& c : corners)
        if ((Eigen::Vector2d(c.x, c.y) - truth).norm() < (best - truth).norm()) best = {c.x, c.y};
      sum += best - truth;
      ++n;
    }
  }
  return n ? Eigen::Vector2d(sum / n) : Eigen::Vector2d(1e9, 1e9);
}

TEST(PixelConvention, TargetRendererCornersSitOnTheProjection) {
  const Eigen::Vector2d offset = ChessboardOffset(Camera(), Camera());
  RecordProperty("offset_x_px", std::to_string(offset.x()));
  RecordProperty("offset_y_px", std::to_string(offset.y()));
  EXPECT_LT(std::abs(offset.x()), 0.02) << offset.transpose();
  EXPECT_LT(std::abs(offset.y()), 0.02) << offset.transpose();
}

TEST(PixelConvention, HalfPixelShiftIsSeen) {
  // A renderer with pixel centres at +0.5 is the same as a principal point moved by -0.5 px.
  CameraIntrinsics shifted = Camera();
  shifted.cx_px -= 0.5;
  shifted.cy_px -= 0.5;
  const Eigen::Vector2d offset = ChessboardOffset(shifted, Camera());
  EXPECT_NEAR(offset.x(), -0.5, 0.02);
  EXPECT_NEAR(offset.y(), -0.5, 0.02);
}

// Area centroid of the disc's projected rim (shoelace), distorted pixels.
Eigen::Vector2d DiscCentroid(const CameraIntrinsics& cam, const Eigen::Vector3d& c, const Eigen::Vector3d& n,
                             double r_mm) {
  const Eigen::Vector3d e1 = n.unitOrthogonal(), e2 = n.cross(e1);
  const int k = 256;
  double area = 0;
  Eigen::Vector2d acc = Eigen::Vector2d::Zero();
  for (int i = 0; i < k; ++i) {
    const double a0 = 2 * M_PI * i / k, a1 = 2 * M_PI * (i + 1) / k;
    const Eigen::Vector2d p = *cam.Project(c + r_mm * (std::cos(a0) * e1 + std::sin(a0) * e2));
    const Eigen::Vector2d q = *cam.Project(c + r_mm * (std::cos(a1) * e1 + std::sin(a1) * e2));
    const double cross = p.x() * q.y() - q.x() * p.y();
    area += cross;
    acc += cross * (p + q);
  }
  return acc / (3 * area);
}

// Mean (coverage-weighted centroid - truth area centroid) of the visible marker discs, both cameras.
// The marker's coverage is the difference between renders with and without markers.
Eigen::Vector2d MarkerOffset(int* count) {
  SyntheticOptions o;
  o.blur_sigma_px = 0;
  o.noise_sigma = 0;
  o.skin_texture = 0;  // a flat skin under each disc: the difference image is coverage x contrast
  o.marker_diameter_mm = 9;
  o.ambient = 1.0;  // and unshaded: no brightness gradient across a disc
  o.diffuse = 0.0;
  const Mesh head = MakeTestHead();
  const auto markers = DefaultMarkerLayoutFor(head);
  const SyntheticFrame with = SyntheticSubject(head, markers, o).Render(0);
  o.draw_markers = false;
  const SyntheticFrame without = SyntheticSubject(head, markers, o).Render(0);
  const StereoRig rig = MakeVirtualRig(o.rig).rig;
  Eigen::Vector2d sum = Eigen::Vector2d::Zero();
  *count = 0;
  for (int cam = 0; cam < 2; ++cam) {
    const CameraIntrinsics& intr = cam == 0 ? rig.left : rig.right;
    const Rigid3d cam_from_left = cam == 0 ? Rigid3d{} : rig.right_from_left;
    cv::Mat a, b, diff;
    (cam == 0 ? with.frame.left : with.frame.right).convertTo(a, CV_32FC3);
    (cam == 0 ? without.frame.left : without.frame.right).convertTo(b, CV_32FC3);
    cv::absdiff(a, b, diff);
    cv::Mat1f weight;
    cv::transform(diff, weight, cv::Matx13f(1, 1, 1));
    for (const MarkerTruth& m : with.truth.markers) {
      const MarkerView& view = cam == 0 ? m.left : m.right;
      if (!view.visible) continue;
      const Eigen::Vector3d c = cam_from_left * m.position_mm, n = cam_from_left.R * m.normal;
      const Eigen::Vector2d truth = DiscCentroid(intr, c, n, o.marker_diameter_mm / 2);
      const int r = 9;  // the disc is ~6 px across at 650 mm
      const int u0 = static_cast<int>(std::lround(truth.x())), v0 = static_cast<int>(std::lround(truth.y()));
      if (u0 - r < 0 || v0 - r < 0 || u0 + r >= intr.width_px || v0 + r >= intr.height_px) continue;
      double w = 0, wu = 0, wv = 0;
      for (int v = v0 - r; v <= v0 + r; ++v)
        for (int u = u0 - r; u <= u0 + r; ++u) w += weight(v, u), wu += weight(v, u) * u, wv += weight(v, u) * v;
      if (!(w > 0)) continue;
      sum += Eigen::Vector2d(wu / w, wv / w) - truth;
      ++*count;
    }
  }
  return *count ? Eigen::Vector2d(sum / *count) : Eigen::Vector2d(1e9, 1e9);
}

TEST(PixelConvention, MarkerRendererCentroidsSitOnTheProjection) {
  int count = 0;
  const Eigen::Vector2d offset = MarkerOffset(&count);
  RecordProperty("offset_x_px", std::to_string(offset.x()));
  RecordProperty("offset_y_px", std::to_string(offset.y()));
  RecordProperty("discs", std::to_string(count));
  EXPECT_GE(count, 12);
  EXPECT_LT(std::abs(offset.x()), 0.02) << offset.transpose();
  EXPECT_LT(std::abs(offset.y()), 0.02) << offset.transpose();
}

TEST(PixelConvention, EdgeSupersampleOutOfRangeIsRejected) {
  capture::TargetRenderOptions o;
  o.edge_supersample = 0;
  EXPECT_THROW(o.Check(), Error);
  o.edge_supersample = 33;
  EXPECT_THROW(o.Check(), Error);
}

}  // namespace
}  // namespace facecap
