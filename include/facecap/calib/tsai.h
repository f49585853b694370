// Tsai's camera calibration (R. Y. Tsai, "A versatile camera calibration technique for
// high-accuracy 3D machine vision metrology using off-the-shelf TV cameras and lenses", IEEE J.
// Robotics and Automation 3(4), 1987), implemented here (no cv::calibrateCamera):
//   stage 1 (closed form, radial alignment constraint, eq. 8/17): R, Tx, Ty, and sx (non-coplanar);
//   stage 2 (linear, eq. 15): f and Tz ignoring distortion;
//   stage 3 (LM): f, Tz, kappa1 on the exact model (eq. 16) with R, Tx, Ty fixed;
//   stage 4 (LM): everything, including Cx, Cy, and sx where determinable (non-coplanar).
// Stage 1 is solved in its homogeneous form (eq. 8 multiplied through by Ty) on centred, scaled
// world points, which stays well conditioned when Ty is near zero.
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "facecap/calib/levenberg_marquardt.h"
#include "facecap/calib/summary.h"
#include "facecap/calib/tsai_camera.h"

namespace facecap::calib {

// One calibration point: world position (mm) and its observed frame-buffer pixel.
struct TsaiPoint {
  Eigen::Vector3d world_mm;
  Eigen::Vector2d image_px;
};

// Point files: plain text, one point per line "xw yw zw Xf Yf"; '#' starts a comment; blank lines
// ignored. Throws facecap::Error naming the file and line of a malformed line, or an empty file.
std::vector<TsaiPoint> LoadTsaiPoints(const std::string& path);
void SaveTsaiPoints(const std::string& path, const std::vector<TsaiPoint>& points);

enum class TsaiVariant { kAuto, kCoplanar, kNonCoplanar };  // kAuto: coplanar when all zw = 0

struct TsaiOptions {
  TsaiVariant variant = TsaiVariant::kAuto;
  bool optimise_centre = true;  // stage 4 frees Cx, Cy
  bool optimise_sx = true;      // stage 4 frees sx (non-coplanar only: a plane cannot fix it)
  double min_tilt_deg = 5.0;    // coplanar: reject a target this close to parallel to the image
  LmOptions lm;
  void Check() const;  // throws facecap::Error for out-of-range options
};

struct TsaiResult {
  TsaiCamera camera;
  bool coplanar = false;
  Summary stage3;   // f, Tz, kappa1
  Summary summary;  // the full optimisation; rms_px is the final reprojection RMS (2D, px)
};

// Calibrates one camera from >= 5 coplanar (zw = 0) or >= 7 non-coplanar points. Throws
// facecap::Error for degenerate input: too few points, collinear world or image points, a
// coplanar target (nearly) parallel to the image plane, non-coplanar variant on coplanar points,
// or points that give a negative focal length or depth.
TsaiResult CalibrateTsai(const std::vector<TsaiPoint>& points, const TsaiSensor& sensor,
                         const TsaiOptions& options = {});

// Reprojection RMS (px, 2D) of a Tsai camera on points; points that do not project count as 1e3 px.
double TsaiRmsPx(const TsaiCamera& camera, const std::vector<TsaiPoint>& points);

// Tsai's model over several views of one planar target (a multi-view extension): per-view coplanar
// Tsai for the start, then LM over the shared f, kappa1, Cx, Cy and every view's pose. sx stays at
// the sensor's value. views[i] are the points of view i (target frame, zw = 0).
struct TsaiMultiViewResult {
  TsaiCamera camera;                        // intrinsics; camera_from_world = view 0's pose
  std::vector<Rigid3d> camera_from_target;  // per view
  std::vector<double> view_rms_px;
  Summary summary;
};
TsaiMultiViewResult CalibrateTsaiMultiView(const std::vector<std::vector<TsaiPoint>>& views, const TsaiSensor& sensor,
                                           const TsaiOptions& options = {}, const IterationCallback& callback = {});

}  // namespace facecap::calib
