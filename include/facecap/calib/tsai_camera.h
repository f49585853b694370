// Tsai's camera model (Tsai 1987, sec. II) and its conversion to and from OpenCV's pinhole model
// with distortion (facecap::CameraIntrinsics).
//
// World (mm) -> camera: p_cam = R p_w + T. Undistorted sensor plane (mm): Xu = f x / z, Yu = f y / z.
// Radial distortion maps the *distorted* point to the undistorted one (eq. 3-4):
//   Xu = Xd (1 + kappa1 r^2),  Yu = Yd (1 + kappa1 r^2),  r^2 = Xd^2 + Yd^2   (kappa1 in 1/mm^2).
// Frame buffer (pixels, eq. 5): Xf = sx Xd / dpx + Cx,  Yf = Yd / dpy + Cy,  dpx = dx Ncx / Nfx.
// OpenCV distorts the undistorted point instead, so kappa1 has no exact k1, k2 equivalent: the
// conversion fits the nearest polynomial and reports the residual.
#pragma once

#include <Eigen/Core>
#include <optional>
#include <string>

#include "facecap/core/camera.h"

namespace facecap::calib {

// The sensor constants of a camera (from its data sheet), and the a-priori image centre and scale.
struct TsaiSensor {
  double Ncx = 0;               // sensor elements in X
  double Nfx = 0;               // pixels in a frame-grabber line
  double dx_mm = 0;             // centre-to-centre distance of sensor elements in X
  double dy_mm = 0;             // ... in Y
  double dpx_mm = 0;            // effective X pixel size, dx * Ncx / Nfx
  double dpy_mm = 0;            // effective Y pixel size (= dy)
  double cx_px = 0, cy_px = 0;  // initial image centre (usually the frame centre)
  double sx = 1.0;              // initial horizontal scale factor
  // Throws facecap::Error naming the bad constant (non-positive, or dpx inconsistent with dx Ncx/Nfx).
  void Check() const;
};

// Parses "Ncx=..,Nfx=..,dx=..,dy=..,dpx=..,dpy=..,Cx=..,Cy=..,sx=.." (dpx, dpy, sx optional:
// derived / 1). Throws facecap::Error naming a missing or malformed key.
TsaiSensor ParseTsaiSensor(const std::string& text);

// A calibrated Tsai camera: sensor, intrinsics and the pose of the world in the camera.
struct TsaiCamera {
  TsaiSensor sensor;
  double f_mm = 0;
  double kappa1_per_mm2 = 0;
  double cx_px = 0, cy_px = 0;
  double sx = 1.0;
  Rigid3d camera_from_world;  // (R, T) of Tsai's eq. 1, T in mm

  // World point (mm) -> distorted frame-buffer pixel (Xf, Yf); nullopt behind the camera or
  // outside the region where the distortion is invertible (barrel kappa1 at very large radius).
  std::optional<Eigen::Vector2d> Project(const Eigen::Vector3d& point_in_world_mm) const;
  // Frame-buffer pixel -> distorted sensor coordinates (Xd, Yd) in mm.
  Eigen::Vector2d SensorFromPixel(const Eigen::Vector2d& pixel) const;
  // Undistorted sensor point (Xu, Yu) mm -> distorted (Xd, Yd); nullopt when not invertible.
  std::optional<Eigen::Vector2d> Distort(const Eigen::Vector2d& undistorted_mm) const;
};

// How far the converted model is from the original: over a 21 x 16 grid of image pixels, the
// distance between the two models' undistorted pixel positions.
struct ConversionResidual {
  double max_px = 0;
  double rms_px = 0;
};

// Tsai -> OpenCV: fx = sx f / dpx, fy = f / dpy, (cx, cy) = (Cx, Cy); k1, k2 fitted by linear least
// squares to Tsai's radial mapping out to the image corners (p1 = p2 = k3 = 0; to first order
// k1 = -kappa1 f^2). Throws facecap::Error when the image size is not positive or f is not.
CameraIntrinsics ToOpenCv(const TsaiCamera& camera, int width_px, int height_px,
                          ConversionResidual* residual = nullptr);

// OpenCV -> Tsai, given the sensor constants: f = fy dpy, sx = fx dpx / f, kappa1 fitted to the
// radial part (tangential p1, p2 have no Tsai equivalent; they show up in the residual). The pose
// is left at identity. Throws facecap::Error for invalid intrinsics or sensor.
TsaiCamera FromOpenCv(const CameraIntrinsics& intrinsics, const TsaiSensor& sensor,
                      ConversionResidual* residual = nullptr);

}  // namespace facecap::calib
