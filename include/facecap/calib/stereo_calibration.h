// Stereo rig calibration from views of a planar target (the paper's sec. 3.1, done better):
//   Zhang:  cv::calibrateCamera per camera (Zhang 2000), then cv::stereoCalibrate refining all;
//   Tsai:   Tsai's model per camera over all views (CalibrateTsaiMultiView), converted to OpenCV's
//           model, right_from_left averaged from both Tsai poses of each shared view, then refined
//           jointly by cv::stereoCalibrate (intrinsic and extrinsic guesses).
// For circle targets the perspective bias of ellipse centres is then removed (the imaged circle's
// area centroid is predicted from the first solution and the difference subtracted) and the
// solve repeated. Reported: per-camera reprojection RMS, stereo RMS, epipolar RMS, and the paper's
// metric check: every view's target points triangulated and compared (after a rigid fit) with the
// known layout, mean/std in mm.
#pragma once

#include <functional>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "facecap/calib/rig_file.h"
#include "facecap/calib/summary.h"
#include "facecap/calib/target_detector.h"
#include "facecap/calib/tsai_camera.h"
#include "facecap/core/camera.h"
#include "facecap/core/planar_target.h"

namespace facecap::calib {

enum class CalibrationMethod { kZhang, kTsai };
// "zhang" | "tsai"; throws facecap::Error otherwise.
CalibrationMethod ParseCalibrationMethod(const std::string& name);
std::string MethodName(CalibrationMethod method);

// One stereo view: what each camera's detector reported (found or not, with reasons).
struct StereoObservation {
  std::string name;  // e.g. the image file names, for the report
  TargetDetection left, right;
};

struct StereoCalibrationOptions {
  CalibrationMethod method = CalibrationMethod::kZhang;
  bool fix_k3 = true;               // k3 = 0 (webcam lenses rarely need it)
  bool zero_tangential = false;     // p1 = p2 = 0
  bool correct_circle_bias = true;  // circle targets: remove the ellipse-centre bias (one pass)
  TsaiSensor tsai_sensor;           // Tsai: sensor constants; all zero = 5.6 um square pixels, centre
  int min_views = 3;                // fewer usable views is an error
  void Check() const;               // throws facecap::Error when out of range
};

// Per view: whether it was used, why not, and its residuals (px) and triangulation error (mm).
struct ViewReport {
  std::string name;
  bool used = false;
  std::string reason;
  double left_rms_px = -1, right_rms_px = -1, epipolar_rms_px = -1;
  double target_error_mean_mm = -1;
};

struct StereoCalibrationResult {
  RigFile rig;                            // cameras, right_from_left, method, errors
  std::vector<ViewReport> views;          // one per observation, in input order
  std::vector<Rigid3d> left_from_target;  // per used view
  Summary summary;                        // converged / message of the stereo refinement; rms_px = stereo RMS
};

// Called with (fraction done in [0, 1], stage); return false to cancel (throws facecap::Error
// "cancelled"). May be called from the solving thread.
using ProgressCallback = std::function<bool(double fraction, const std::string& stage)>;

// Calibrates from detections. Views where either side was not found are listed as rejected with
// the detector's reason. Throws facecap::Error for mismatched image sizes, fewer than
// options.min_views usable views, or a failed solve.
StereoCalibrationResult CalibrateStereo(const std::vector<StereoObservation>& observations, const PlanarTarget& target,
                                        cv::Size image_size, const StereoCalibrationOptions& options = {},
                                        const ProgressCallback& progress = {});

// Detects the target in image pairs (CV_8UC1/CV_8UC3, same size) and calibrates. names[i] labels
// pair i in the report (may be empty).
StereoCalibrationResult CalibrateStereoImages(const std::vector<cv::Mat>& left_images,
                                              const std::vector<cv::Mat>& right_images, const PlanarTarget& target,
                                              const StereoCalibrationOptions& options = {},
                                              const std::vector<std::string>& names = {},
                                              const ProgressCallback& progress = {});

// The metric check on its own: triangulates each view's points (linear, undistorted) with `rig`,
// fits the layout rigidly (Kabsch) and returns the per-point distances (mm), all views together.
std::vector<double> TargetTriangulationErrors(const StereoRig& rig, const PlanarTarget& target,
                                              const std::vector<std::vector<Eigen::Vector2d>>& left_px,
                                              const std::vector<std::vector<Eigen::Vector2d>>& right_px);

// RMS distance (px) of undistorted right points to the epipolar lines of their left points.
double EpipolarRmsPx(const StereoRig& rig, const std::vector<std::vector<Eigen::Vector2d>>& left_px,
                     const std::vector<std::vector<Eigen::Vector2d>>& right_px);

// Area centroid of the image of a circle (target frame centre, radius mm) through a camera at
// camera_from_target: what a moment-based detector measures.
Eigen::Vector2d ImagedCircleCentroid(const CameraIntrinsics& camera, const Rigid3d& camera_from_target,
                                     const Eigen::Vector3d& centre_mm, double radius_mm);

}  // namespace facecap::calib
