// Two-view triangulation for a calibrated stereo rig (Hartley & Zisserman 2003): linear DLT on
// undistorted pixels (sec. 12.2), then Gauss-Newton on the 3D point minimising the reprojection
// error in both images (the "gold standard" cost of sec. 12.3, with the point as the only unknown).
#pragma once

#include <Eigen/Core>
#include <optional>

#include "facecap/calib/summary.h"
#include "facecap/core/camera.h"

namespace facecap {

// Options for TriangulateStereo.
struct TriangulationOptions {
  double min_ray_angle_rad = 1e-3;  // reject nearly parallel rays
  double min_depth_mm = 50.0;       // reject points behind or too close to either camera
  int max_iterations = 10;          // Gauss-Newton refinement
  bool refine = true;               // false: DLT only
  void Check() const;               // throws facecap::Error when out of range
};

struct StereoPoint {
  Eigen::Vector3d point_in_left_mm{0, 0, 0};
  double reprojection_error_px = 0;  // RMS over both views of the undistorted-pixel residuals
  calib::Summary summary;            // the refinement
};

// Triangulates one marker seen at left_px / right_px (distorted pixels, as detected; they are
// undistorted here). Returns nullopt for nearly parallel rays or a point behind either camera.
// Throws facecap::Error for an invalid rig or non-finite pixels.
std::optional<StereoPoint> TriangulateStereo(const StereoRig& rig, const Eigen::Vector2d& left_px,
                                             const Eigen::Vector2d& right_px, const TriangulationOptions& options = {});

// The same, for pixels already undistorted (e.g. reused across calls).
std::optional<StereoPoint> TriangulateUndistorted(const StereoRig& rig, const Eigen::Vector2d& left_undist_px,
                                                  const Eigen::Vector2d& right_undist_px,
                                                  const TriangulationOptions& options = {});

}  // namespace facecap
