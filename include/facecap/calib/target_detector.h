// Finds a planar target's features in an image, in the order of PlanarTarget::points_mm:
//   chessboard: cv::findChessboardCorners + cv::cornerSubPix, ordering made canonical (corner 0 is
//               the one whose outer diagonal square is black, and the grid is right-handed);
//   acircles:   cv::findCirclesGrid (asymmetric), centres refined by grey-level moments;
//   circles30:  facecap's detector (circles30_detector.cc): dark elliptical blobs, sub-pixel
//               centres from grey-level moments, grid order from the L of three large marks.
// A view is accepted only when every feature is seen and none touches the image border.
#pragma once

#include <Eigen/Core>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "facecap/core/planar_target.h"

namespace facecap::calib {

struct DetectionOptions {
  bool fast = false;            // live preview: cheaper checks (chessboard FAST_CHECK, no subpix)
  double border_margin_px = 2;  // features (blobs) closer than this to the border reject the view
  void Check() const;           // throws facecap::Error when out of range
};

// The outcome of one detection; found = false is an expected failure with a reason for the UI.
struct TargetDetection {
  bool found = false;
  std::string reason;                            // why not, e.g. "only 27 of 30 circles seen"
  std::vector<Eigen::Vector2d> image_points_px;  // one per target point when found
  int features_seen = 0;                         // circles / corners detected (even when not found)
};

// Detects `target` in a CV_8UC1 or CV_8UC3 image. Throws facecap::Error for an empty image or an
// unsupported type; not finding the target is not an error.
TargetDetection DetectTarget(const cv::Mat& image, const PlanarTarget& target, const DetectionOptions& options = {});

// The circles30 detector on its own (grey CV_8UC1 image).
TargetDetection DetectCircles30(const cv::Mat& grey, const PlanarTarget& target, const DetectionOptions& options = {});

// Sub-pixel centre of a dark blob near `guess_px` by grey-level moments: weights (paper - I) /
// (paper - ink) inside radius `radius_px` around the guess, with paper and ink levels estimated
// locally. Returns false when the window leaves the image or there is no contrast.
bool RefineDarkBlobCentre(const cv::Mat& grey, const Eigen::Vector2d& guess_px, double radius_px,
                          Eigen::Vector2d* centre_px, double* area_px = nullptr);

}  // namespace facecap::calib
