// Scores a tracked take against the synthetic subject's truth (issue 11): swaps, coverage of the
// visible marker-frames, hidden markers reported tracked, and the mean 3D error after one rigid
// alignment over the whole take (so a constant calibration offset, which changes no expression,
// does not count).
#pragma once

#include <string>
#include <vector>

#include "facecap/capture/synthetic_subject.h"
#include "facecap/tracking/marker_tracker.h"

namespace facecap {

struct TakeScore {
  int frames = 0;                 // frames scored (template initialised)
  int visible_marker_frames = 0;  // truth: fully visible in both views
  int tracked_visible = 0;        // ... and reported tracked
  int swapped_marker_frames = 0;  // tracked, but a detection lies nearer another marker's truth
  int hidden_marker_frames = 0;   // truth: under a fifth of the disc visible in either view
  int hidden_reported_tracked = 0;
  int tracked_marker_frames = 0;  // all reported tracked
  double mean_error_mm = 0;       // filtered points (point_in_left_mm), after one rigid alignment
  double raw_mean_error_mm = 0;   // raw triangulations, after one rigid alignment
  // Per marker (layout order), filtered points after the same alignment: mean error, and the norm
  // of the mean residual vector (its bias: what no smoothing removes), mm; 0 when never tracked.
  std::vector<double> marker_error_mm, marker_bias_mm;
  // Colour: the lowest stickers' predicate score against the first frames' (TrackedFrame::
  // colour_score_ratio; 0 when never known) and the range of the adapted light, per channel.
  double min_colour_score_ratio = 0;
  double min_light_gain = 1, max_light_gain = 1;
  double coverage() const { return visible_marker_frames ? double(tracked_visible) / visible_marker_frames : 0; }
  std::string Summary() const;        // one line
  std::string MarkerSummary() const;  // per marker: "error/bias" in mm, layout order
};

// Collects (tracked frame, truth) pairs; truth markers are matched to the tracked ones by index
// (the layout's order). Throws facecap::Error when the counts differ.
class TakeEvaluator {
 public:
  void Add(const TrackedFrame& tracked, const SyntheticTruth& truth);
  TakeScore Score() const;

 private:
  TakeScore counts_;
  std::vector<Eigen::Vector3d> filtered_, raw_, truth_filtered_, truth_raw_;
  std::vector<int> marker_of_filtered_;
  int markers_ = 0;
};

}  // namespace facecap
