// A faint sticker looked for along the epipolar segment of its whole blob in the other view
// (issue 11, session 7). A sticker turned 65-80 deg from one camera on the shaded side of the
// face (light at 0.4, noise sigma 5) is a dark 2 x 5 px sliver no pixel of which passes the
// colour predicate, often a pixel or two inside the face's silhouette; the other camera sees it
// whole. There it lies on that blob's epipolar line, within the depth interval the body model's
// prediction allows: a few pixels of one line. Each pixel near that segment is read as a convex
// mix of the marker's colour and at most two local background colours (the 2-means of a ring of
// pixels around it: skin and the backdrop beyond the silhouette, or shaded and lit skin), so
// neither the backdrop nor a shading gradient reads as marker colour (against one background
// plane the dark backdrop is half a blue marker). The strongest pixel within the band must pass a
// noise floor (4 sigma of its ring's scatter along the marker's colour); its a-weighted
// component's centroid, moved onto the line, is the candidate (MarkerCandidate::faint and
// ::on_epipolar), so it triangulates with the whole blob as a two-view measurement.
#pragma once

#include <Eigen/Core>
#include <opencv2/core.hpp>
#include <optional>

#include "facecap/tracking/marker_detector.h"

namespace facecap {

struct EpipolarSearchOptions {
  double band_half_px = 1.5;   // the component's strongest pixel within this of the segment
  int ring_radius_px = 5;      // local background: the pixels at this Chebyshev distance
  double min_fraction = 0.2;   // a component pixel holds at least this fraction of marker colour ...
  double min_peak = 0.4;       // ... and its strongest pixel this much
  double peak_sigmas = 4;      // ... and this many times its ring's noise (a peak noise could make is none)
  double min_area_px = 2.5;    // sum of the component's fractions
  double max_extent_px = 6;    // the component stays this near its peak (a long edge is no sticker)
  double min_separation = 20;  // the marker's colour this far (grey levels) from the background mixes
  double max_segment_px = 40;  // a longer segment (a wide depth interval) is not searched
  void Check() const;          // throws facecap::Error when out of range
};

// Looks for a faint marker of colour marker_bgr (BGR, this view's light) near the segment
// from_px-to_px (distorted pixels of this view: the other view's blob's ray between the depths
// allowed). The candidate's centre lies on the segment's line. nullopt when the search area leaves
// the image, the segment is too long, or nothing passes. Throws facecap::Error for an image that
// is not 8-bit BGR.
std::optional<MarkerCandidate> FindFaintMarkerOnEpipolar(const cv::Mat& bgr, const Eigen::Vector2d& from_px,
                                                         const Eigen::Vector2d& to_px,
                                                         const Eigen::Vector3f& marker_bgr,
                                                         const EpipolarSearchOptions& options = {});

}  // namespace facecap
