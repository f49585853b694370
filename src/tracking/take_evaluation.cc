#include "facecap/tracking/take_evaluation.h"

#include <algorithm>
#include <cstdio>

#include "facecap/core/error.h"
#include "facecap/tracking/head_frame.h"

namespace facecap {
namespace {

// Mean residual after the one rigid transform taking `estimated` onto `truth` (Kabsch).
double AlignedMeanError(const std::vector<Eigen::Vector3d>& estimated, const std::vector<Eigen::Vector3d>& truth) {
  const auto fit = FitRigid(estimated, truth);
  if (!fit) return 0;
  double sum = 0;
  for (double r : fit->residuals_mm) sum += r;
  return fit->residuals_mm.empty() ? 0 : sum / fit->residuals_mm.size();
}

}  // namespace

std::string TakeScore::Summary() const {
  char buf[400];
  std::snprintf(buf, sizeof buf,
                "%d frames: coverage %.2f %% (%d/%d), swaps %d, hidden tracked %d/%d, error %.3f mm "
                "(raw %.3f mm); sticker score >= %.0f %% of the start, light %.2f-%.2f",
                frames, 100 * coverage(), tracked_visible, visible_marker_frames, swapped_marker_frames,
                hidden_reported_tracked, hidden_marker_frames, mean_error_mm, raw_mean_error_mm,
                100 * min_colour_score_ratio, min_light_gain, max_light_gain);
  return buf;
}

std::string TakeScore::MarkerSummary() const {
  std::string out;
  char buf[40];
  for (size_t i = 0; i < marker_error_mm.size(); ++i) {
    std::snprintf(buf, sizeof buf, "%s%.3f/%.3f", i ? " " : "", marker_error_mm[i], marker_bias_mm[i]);
    out += buf;
  }
  return out;
}

void TakeEvaluator::Add(const TrackedFrame& tracked, const SyntheticTruth& truth) {
  if (!tracked.template_initialised) return;
  if (tracked.markers.size() != truth.markers.size())
    throw Error("take evaluation: frame " + std::to_string(tracked.index) + " has " +
                std::to_string(tracked.markers.size()) + " tracked markers but " +
                std::to_string(truth.markers.size()) + " in the truth");
  ++counts_.frames;
  if (tracked.colour_score_ratio > 0 &&
      (counts_.min_colour_score_ratio == 0 || tracked.colour_score_ratio < counts_.min_colour_score_ratio))
    counts_.min_colour_score_ratio = tracked.colour_score_ratio;
  counts_.min_light_gain = std::min(counts_.min_light_gain, tracked.light_gain_bgr.minCoeff());
  counts_.max_light_gain = std::max(counts_.max_light_gain, tracked.light_gain_bgr.maxCoeff());
  const int n = static_cast<int>(truth.markers.size());
  markers_ = std::max(markers_, n);
  for (int i = 0; i < n; ++i) {
    const MarkerTruth& t = truth.markers[i];
    const TrackedMarker& m = tracked.markers[i];
    const bool tracked_now = m.status == MarkerStatus::kTracked;
    const bool visible = t.left.visible && t.right.visible;
    const bool hidden = t.left.visible_fraction < 0.2 || t.right.visible_fraction < 0.2;
    counts_.visible_marker_frames += visible;
    counts_.tracked_visible += visible && tracked_now;
    counts_.hidden_marker_frames += hidden;
    counts_.hidden_reported_tracked += hidden && tracked_now;
    if (!tracked_now) continue;
    ++counts_.tracked_marker_frames;
    // A swap: in either view, the detection lies nearer another marker's true pixel than its own.
    bool swapped = false;
    for (int view = 0; view < 2 && !swapped; ++view) {
      const auto& px = view == 0 ? m.left_px : m.right_px;
      if (!px) continue;
      const Eigen::Vector2d own = view == 0 ? t.left.pixel : t.right.pixel;
      for (int k = 0; k < n && !swapped; ++k) {
        if (k == i) continue;
        const MarkerView& other = view == 0 ? truth.markers[k].left : truth.markers[k].right;
        if (!other.in_image) continue;
        swapped = (other.pixel - *px).norm() < (own - *px).norm();
      }
    }
    counts_.swapped_marker_frames += swapped;
    if (m.point_in_left_mm) {
      filtered_.push_back(*m.point_in_left_mm);
      truth_filtered_.push_back(t.position_mm);
      marker_of_filtered_.push_back(i);
    }
    if (m.raw_point_in_left_mm) raw_.push_back(*m.raw_point_in_left_mm), truth_raw_.push_back(t.position_mm);
  }
}

TakeScore TakeEvaluator::Score() const {
  TakeScore s = counts_;
  s.mean_error_mm = AlignedMeanError(filtered_, truth_filtered_);
  s.marker_error_mm.assign(markers_, 0.0);
  s.marker_bias_mm.assign(markers_, 0.0);
  if (const auto fit = FitRigid(filtered_, truth_filtered_)) {
    std::vector<Eigen::Vector3d> bias(markers_, Eigen::Vector3d::Zero());
    std::vector<int> count(markers_, 0);
    for (size_t k = 0; k < filtered_.size(); ++k) {
      const int i = marker_of_filtered_[k];
      const Eigen::Vector3d r = fit->b_from_a * filtered_[k] - truth_filtered_[k];
      s.marker_error_mm[i] += r.norm();
      bias[i] += r;
      ++count[i];
    }
    for (int i = 0; i < markers_; ++i)
      if (count[i]) s.marker_error_mm[i] /= count[i], s.marker_bias_mm[i] = (bias[i] / count[i]).norm();
  }
  s.raw_mean_error_mm = AlignedMeanError(raw_, truth_raw_);
  return s;
}

}  // namespace facecap
