// The stereo rig file: YAML through cv::FileStorage, so OpenCV users can read it with
// cv::FileStorage fs("rig.yml", READ); fs["K1"] >> K1; ... (keys follow OpenCV's stereo samples).
//   image_width, image_height        int
//   K1, D1 / K2, D2                  3x3 camera matrix, 1x5 distortion (k1 k2 p1 p2 k3) of the
//                                    left / right camera (left image size = right image size)
//   R, T                             right_from_left: x_right = R x_left + T, T in millimetres
//   method, date                     "tsai" | "zhang" ..., ISO 8601 time of the calibration
//   errors                           map of the measured errors (see RigErrors); -1 = not measured
// World = the left camera frame, millimetres.
#pragma once

#include <string>

#include "facecap/core/camera.h"

namespace facecap::calib {

struct RigErrors {
  double left_rms_px = -1;  // reprojection RMS of the left camera
  double right_rms_px = -1;
  double stereo_rms_px = -1;         // joint stereo reprojection RMS
  double epipolar_rms_px = -1;       // distance of right points to their epipolar lines
  double target_error_mean_mm = -1;  // triangulated target points vs the known layout
  double target_error_std_mm = -1;
  int views_used = 0;
  int views_rejected = 0;
};

struct RigFile {
  StereoRig rig;
  std::string method;  // "tsai", "zhang", ...
  std::string date;    // ISO 8601; SaveRig fills the current UTC time when empty
  std::string target;  // the target spec used
  RigErrors errors;
};

// Writes the rig; throws facecap::Error when the file cannot be written or the rig is invalid.
void SaveRig(const std::string& path, const RigFile& rig);
// Reads a rig; throws facecap::Error naming the file and the field that is missing, of the wrong
// size, or invalid ("rig.yml: 'K2' (right camera matrix) must be 3x3, got 2x3").
RigFile LoadRig(const std::string& path);

// What about a rig would make tracking find nothing, for an error message: the right camera to the
// left of the left one (swapped images), cameras looking away from each other. Empty when none.
std::string RigDoubts(const StereoRig& rig);

// Current UTC time as "YYYY-MM-DDTHH:MM:SSZ".
std::string UtcTimestamp();

}  // namespace facecap::calib
