// The pinhole camera with OpenCV's distortion model, and the calibrated stereo rig.
// World is the left camera frame, in millimetres (STYLE.md). Calibration (src/calib) fills these;
// the synthetic subject (src/capture) renders through them; tracking triangulates with them.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>
#include <optional>
#include <string>

namespace facecap {

// A rigid transform b_from_a: x_b = R x_a + t (t in mm).
struct Rigid3d {
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
  Eigen::Vector3d t_mm = Eigen::Vector3d::Zero();

  Eigen::Vector3d operator*(const Eigen::Vector3d& x) const { return R * x + t_mm; }
  Rigid3d operator*(const Rigid3d& a) const { return {R * a.R, R * a.t_mm + t_mm}; }
  Rigid3d Inverse() const { return {R.transpose(), -(R.transpose() * t_mm)}; }
};

// Intrinsics of one camera: K and OpenCV's distortion (k1, k2, p1, p2, k3), image size in pixels.
struct CameraIntrinsics {
  int width_px = 0;
  int height_px = 0;
  double fx_px = 0, fy_px = 0, cx_px = 0, cy_px = 0;
  std::array<double, 5> dist = {0, 0, 0, 0, 0};  // k1 k2 p1 p2 k3

  Eigen::Matrix3d K() const;
  // True when focal lengths are positive and finite and the image size is set.
  bool IsValid() const;
  // Normalised undistorted (x/z, y/z) -> normalised distorted coordinates.
  Eigen::Vector2d Distort(const Eigen::Vector2d& normalised) const;
  // Pixel (distorted, as seen) -> normalised undistorted coordinates, by fixed-point iteration.
  Eigen::Vector2d UndistortToNormalised(const Eigen::Vector2d& pixel) const;
  // Pixel (distorted) -> undistorted pixel under the same K.
  Eigen::Vector2d UndistortPixel(const Eigen::Vector2d& pixel) const;
  // Projects a point in this camera's frame (mm) to a distorted pixel; nullopt behind the camera.
  std::optional<Eigen::Vector2d> Project(const Eigen::Vector3d& point_in_cam_mm) const;
};

// A calibrated stereo pair. right_from_left maps the left camera frame to the right one.
struct StereoRig {
  CameraIntrinsics left;
  CameraIntrinsics right;
  Rigid3d right_from_left;

  double BaselineMm() const { return right_from_left.t_mm.norm(); }
  // Fundamental matrix for undistorted pixels: x_right^T F x_left = 0.
  Eigen::Matrix3d Fundamental() const;
};

// Rotation about a unit axis by angle (radians), and the Tsai/Euler convention R = Rz*Ry*Rx.
Eigen::Matrix3d RotationFromEulerXyz(double rx_rad, double ry_rad, double rz_rad);
Eigen::Vector3d EulerXyzFromRotation(const Eigen::Matrix3d& R);  // inverse of the above, rad
// Angle of the rotation R_a^T R_b, radians: how far apart two rotations are.
double RotationAngleBetween(const Eigen::Matrix3d& R_a, const Eigen::Matrix3d& R_b);

}  // namespace facecap
