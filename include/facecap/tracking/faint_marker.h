// A sticker the colour predicate no longer sees, found where it is predicted (issue 11): turned
// nearly edge-on to one camera, a 7 mm disc is a line under a pixel wide, blurred by the optics
// and by fast head motion into a mix of sticker and skin that no pixel's colour passes the
// predicate, while the other camera sees it whole. Around the marker's predicted pixel each pixel
// is read as a linear mix of the local background and the marker's colour in this view
// (c = bg + a (marker - bg) + e, the same model as the detector's rim weights); pixels of a
// fraction a >= min_fraction and a small residual e (not a shadow, a crease or hair: those change
// brightness, not towards the sticker's colour) form the component nearest the prediction, and
// its a-weighted centroid is the candidate (MarkerCandidate::faint). Called only for markers the
// tracker predicts in 3D (marker_tracker.h); the result still has to pass the epipolar and 3D gates.
#pragma once

#include <Eigen/Core>
#include <opencv2/core.hpp>
#include <optional>

#include "facecap/tracking/marker_detector.h"

namespace facecap {

struct FaintMarkerOptions {
  int half_window_px = 7;      // window searched around the prediction (its border: the background)
  double max_offset_px = 3.0;  // the component's strongest pixel within this of the prediction
  double min_fraction = 0.22;  // a pixel holds at least this fraction of marker colour ...
  double min_peak = 0.3;       // ... and the component's strongest pixel this much
  double min_area_px = 3.0;    // sum of the fractions (a sliver of a hidden sticker holds less)
  double min_contrast = 30;    // |marker - background| (grey levels): below, nothing to read
  void Check() const;          // throws facecap::Error when out of range
};

// Looks for a faint marker of colour marker_bgr (BGR, this view's light) within the window around
// predicted_px (distorted pixels). nullopt when the window leaves the image, the contrast is too
// low, or no component passes. Throws facecap::Error for an image that is not 8-bit BGR.
std::optional<MarkerCandidate> FindFaintMarker(const cv::Mat& bgr, const Eigen::Vector2d& predicted_px,
                                               const Eigen::Vector3f& marker_bgr,
                                               const FaintMarkerOptions& options = {});

}  // namespace facecap
