// The centre of a sticker an edge cuts (issue 11): the lower lip (or a hand, or the silhouette)
// hides part of the disc, and the visible part's area centroid lies off the sticker's centre, away
// from the cut (clean seed 1's mouth_l: 26 % hidden, 0.85 px in both views, a steady ~0.7 mm in
// 3D). Model: the sticker is a disc of its expected area (the caller's: e.g. the marker's area in
// earlier frames, foreshortened by the head's turn since) less a circular segment on the
// occluder's side. The side is read from the blob's outline (traced at a quarter pixel in its
// marker-fraction map, the detector's rim model c = bg + a (marker - bg)): just outside the
// outline, the occluder is further from the marker colour than the skin around an uncut sticker
// (a negative fraction). The missing area fixes the segment, and the disc's centroid is the
// visible part's moved towards the occluder by missing / visible x the segment's centroid
// distance. Bounded: nullopt (keep the centroid) for a small blob, no colours, no clear side, or
// a move beyond the disc's radius; no move when the blob is not smaller than expected. Not yet
// called by the tracker (docs/tracking.md, "Cut stickers": the expected area is the open part).
#pragma once

#include <Eigen/Core>
#include <opencv2/core.hpp>
#include <optional>

#include "facecap/tracking/marker_detector.h"

namespace facecap {

struct CutBlobOptions {
  double min_side_strength = 0.15;     // |sum (w - mean w) u| / sum w of the outline's outward samples
  double min_occluder_fraction = 0.2;  // just outside the outline, an occluder's -fraction at least ...
  double min_occluder_share = 0.12;    // ... along this share of the outline at least
  double max_missing = 0.45;           // the missing share of the expected area is capped at this
  double min_contrast = 30;            // |marker - background| (grey levels): below, nothing to read
  void Check() const;                  // throws facecap::Error when out of range
};

struct CutBlobFit {
  Eigen::Vector2d centre_px{0, 0};   // the whole disc's centre (distorted pixels)
  Eigen::Vector2d cut_normal{0, 1};  // unit, from the blob towards the occluder
  double side_strength = 0;          // how one-sided the occluder is (0..1)
  double occluder_share = 0;         // share of the outline with an occluder just outside
};

// The cut sticker's centre for `blob` (a detector candidate with marker and background colours,
// CentroidWeighting::kContrast) in `bgr` (CV_8UC3), given the whole sticker's expected area (px;
// <= the blob's area: the centroid is kept); nullopt when the blob is too small (< 8 px), without
// colours, its occluder's side unclear or the move too large. Throws facecap::Error on a wrong
// image type or bad options.
std::optional<CutBlobFit> FitCutBlob(const cv::Mat& bgr, const MarkerCandidate& blob, double expected_area_px,
                                     const CutBlobOptions& options = {});

}  // namespace facecap
