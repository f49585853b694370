// The calibration wizard's view bookkeeping (no GUI): decides whether a stereo view is worth
// keeping — target fully seen in both images, sharp, and in a new pose — and keeps a coverage map
// of where the target's points have fallen in each image. Pair with DetectTarget (fast = true for
// the live preview, full precision for the views kept) and CalibrateStereo (run on a worker thread,
// its ProgressCallback drives the progress bar; ViewReport gives the per-view residual bars).
#pragma once

#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "facecap/calib/stereo_calibration.h"
#include "facecap/calib/target_detector.h"
#include "facecap/core/planar_target.h"

namespace facecap::calib {

struct ViewCollectorOptions {
  double min_sharpness = 0.2;                // contrast-normalised edge gradient (1/px); a Gaussian blur of
                                             // sigma gives ~0.4 / sigma, so 0.2 rejects sigma > ~2 px
  double min_pose_change = 0.08;             // mean point displacement vs every kept view, as a fraction of
                                             // the image diagonal (left image)
  int coverage_cols = 8, coverage_rows = 6;  // coverage map cells
  void Check() const;                        // throws facecap::Error when out of range
};

struct ViewVerdict {
  bool accepted = false;
  std::string reason;      // why not ("left: target not fully seen: ...", "blurry (0.12 < 0.2)", "same pose as view 3")
  double sharpness = 0;    // the lower of the two images
  double pose_change = 0;  // to the nearest kept view (fraction of the diagonal); 1 when none kept
};

// Contrast-normalised sharpness of the target region: the 98th-percentile gradient magnitude divided
// by the 95th-5th percentile grey range, over the detected points' bounding box. 0 when not found.
double TargetSharpness(const cv::Mat& image, const TargetDetection& detection);

class ViewCollector {
 public:
  // Throws facecap::Error for a non-positive image size or invalid options.
  ViewCollector(PlanarTarget target, cv::Size image_size, ViewCollectorOptions options = {});

  // Judges a stereo view without keeping it (for automatic capture).
  ViewVerdict Evaluate(const cv::Mat& left, const cv::Mat& right, const TargetDetection& left_det,
                       const TargetDetection& right_det) const;
  // Judges and, when accepted, keeps the view (its detections and name).
  ViewVerdict Offer(const cv::Mat& left, const cv::Mat& right, const TargetDetection& left_det,
                    const TargetDetection& right_det, const std::string& name = "");
  // Drops kept view i (throws facecap::Error when out of range).
  void Remove(size_t i);

  const std::vector<StereoObservation>& views() const { return views_; }
  // Count of kept points per cell (rows x cols, CV_32S) for each image.
  const cv::Mat& left_coverage() const { return left_coverage_; }
  const cv::Mat& right_coverage() const { return right_coverage_; }
  // Fraction of cells (both images together) holding at least one point.
  double CoverageFraction() const;
  const PlanarTarget& target() const { return target_; }
  cv::Size image_size() const { return size_; }

 private:
  void Recount();
  PlanarTarget target_;
  cv::Size size_;
  ViewCollectorOptions options_;
  std::vector<StereoObservation> views_;
  cv::Mat left_coverage_, right_coverage_;
};

}  // namespace facecap::calib
