// The centre of a sticker an edge cuts (issue 11): the lower lip (or a hand, or the silhouette)
// hides part of the disc, and the visible part's area centroid lies off the sticker's centre, away
// from the cut (clean seed 1's mouth_l: 8-28 % hidden, 0.4-0.9 px in both views). No expected
// area is needed. The sticker is a disc, so its image is an ellipse (a disc foreshortened), and
// the chords of an ellipse parallel to one direction have squared lengths quadratic in their
// offset, longest through the centre (the longest chord in a direction is a diameter), with their
// midpoints on a line (the conjugate diameter). The blob's outline is traced at a quarter pixel in
// its marker-fraction map (the detector's rim model c = bg + a (marker - bg)); where, just outside
// it, the colour is further from the marker's than the skin is (a negative fraction), the
// occluder is there, which gives the cut's side (its normal). The chords parallel to the cut edge
// that the occluder leaves whole (from the far apex to short of the nearest occluded outline
// points; a chord's length is the sum of the marker fraction along it, which blur keeps) are
// fitted with that quadratic and that line: the maximum is the centre. Bounded: nullopt (keep
// the centroid) for a small blob, no colours, no clear occluder side, too few whole chords, a
// poor fit, a maximum not among the whole chords (a sticker cut by more than half), too little
// missing, or a move away from the occluder, under min_shift_px or beyond half the sticker's
// smaller half-extent.
#pragma once

#include <Eigen/Core>
#include <opencv2/core.hpp>
#include <optional>

#include "facecap/tracking/marker_detector.h"

namespace facecap {

struct CutBlobOptions {
  double min_area_px = 8;              // smaller blobs: too few chords to fit
  double min_side_strength = 0.15;     // |sum (w - mean w) u| / sum w of the outline's outward samples
  double min_occluder_fraction = 0.2;  // just outside the outline, an occluder's -fraction at least ...
  double min_occluder_share = 0.05;    // ... along this share of the outline at least
  double exclude_px = 1.0;             // chords this near the nearest occluded outline points are not used
  double max_rms_px = 0.25;            // the chord lengths' RMS residual about the fit at most
  double min_missing = 0.01;           // the fitted ellipse's share beyond the visible outline: at least ...
  double max_missing = 0.5;            // ... and at most
  double min_shift_px = 0.25;          // a smaller move across the cut is left alone (noise)
  double min_contrast = 30;            // |marker - background| (grey levels): below, nothing to read
  void Check() const;                  // throws facecap::Error when out of range
};

struct CutBlobFit {
  Eigen::Vector2d centre_px{0, 0};             // the whole sticker's centre (distorted pixels)
  Eigen::Vector2d centre_across_cut_px{0, 0};  // the centroid moved across the cut only (to the centre's chord)
  Eigen::Vector2d cut_normal{0, 1};            // unit, from the blob towards the occluder
  Eigen::Vector2d half_extents_px{0, 0};       // the ellipse's half chord along the cut, half extent across it
  double missing = 0;                          // the fitted ellipse's share beyond the visible outline
  double rms_px = 0;                           // the chord lengths' RMS residual about the fit
  double side_strength = 0;                    // how one-sided the occluder is (0..1)
  double occluder_share = 0;                   // share of the outline with an occluder just outside
  double uncut_share = 0;                      // share of the blob's extent across the cut in whole chords
};

// The cut sticker's centre for `blob` (a detector candidate with marker and background colours,
// CentroidWeighting::kContrast) in `bgr` (CV_8UC3); nullopt when it is not judged cut or cannot
// be read (see above): the caller keeps the centroid. Throws facecap::Error on a wrong image type
// or bad options.
std::optional<CutBlobFit> FitCutBlob(const cv::Mat& bgr, const MarkerCandidate& blob,
                                     const CutBlobOptions& options = {});

}  // namespace facecap
