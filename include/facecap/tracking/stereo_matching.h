// Stereo correspondence helpers: epipolar distances between candidates, the epipolar curve of a
// selected marker (for the Track panel overlay), and matching of unlabelled candidates by
// epipolar geometry and scan order (before the marker template exists; paper, sec. 4).
#pragma once

#include <Eigen/Core>
#include <utility>
#include <vector>

#include "facecap/core/camera.h"

namespace facecap {

// Symmetric epipolar distance (px, the larger of the two point-to-line distances) between a left
// and a right pixel, both distorted as detected. Throws facecap::Error for an invalid rig.
double EpipolarDistancePx(const StereoRig& rig, const Eigen::Vector2d& left_px, const Eigen::Vector2d& right_px);
// The same for pixels already undistorted, with the rig's fundamental matrix (StereoRig::Fundamental).
double UndistortedEpipolarDistancePx(const Eigen::Matrix3d& fundamental, const Eigen::Vector2d& left_undist_px,
                                     const Eigen::Vector2d& right_undist_px);

// The epipolar line of left_px drawn in the right image as a polyline of distorted pixels,
// sampling depths min_depth_mm..max_depth_mm along the left ray (a curve when lenses distort).
// Samples that fall behind the right camera are skipped.
std::vector<Eigen::Vector2d> EpipolarCurveInRight(const StereoRig& rig, const Eigen::Vector2d& left_px,
                                                  double min_depth_mm = 300, double max_depth_mm = 1500,
                                                  int samples = 32);

// Options for MatchStereoCandidates.
struct StereoMatchOptions {
  double max_epipolar_px = 2.0;  // reject pairs farther than this from each other's epipolar line
  double min_depth_mm = 250;     // the triangulated point must lie in this depth range
  double max_depth_mm = 2000;
  void Check() const;  // throws facecap::Error when out of range
};

// Pairs (left index, right index) of unlabelled candidates: gated one-to-one assignment on the
// epipolar distance, restricted to the depth range; pairs that share an epipolar band are then
// ordered by scan order (left-to-right in both images), which resolves the ambiguity of
// markers lying on the same epipolar line.
std::vector<std::pair<int, int>> MatchStereoCandidates(const StereoRig& rig,
                                                       const std::vector<Eigen::Vector2d>& left_px,
                                                       const std::vector<Eigen::Vector2d>& right_px,
                                                       const StereoMatchOptions& options = {});

}  // namespace facecap
