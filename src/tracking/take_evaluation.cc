#include "facecap/tracking/take_evaluation.h"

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
  char buf[320];
  std::snprintf(buf, sizeof buf,
                "%d frames: coverage %.2f %% (%d/%d), swaps %d, hidden tracked %d/%d, error %.3f mm "
                "(raw %.3f mm)",
                frames, 100 * coverage(), tracked_visible, visible_marker_frames, swapped_marker_frames,
                hidden_reported_tracked, hidden_marker_frames, mean_error_mm, raw_mean_error_mm);
  return buf;
}

void TakeEvaluator::Add(const TrackedFrame& tracked, const SyntheticTruth& truth) {
  if (!tracked.template_initialised) return;
  if (tracked.markers.size() != truth.markers.size())
    throw Error("take evaluation: frame " + std::to_string(tracked.index) + " has " +
                std::to_string(tracked.markers.size()) + " tracked markers but " +
                std::to_string(truth.markers.size()) + " in the truth");
  ++counts_.frames;
  const int n = static_cast<int>(truth.markers.size());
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
    if (m.point_in_left_mm) filtered_.push_back(*m.point_in_left_mm), truth_filtered_.push_back(t.position_mm);
    if (m.raw_point_in_left_mm) raw_.push_back(*m.raw_point_in_left_mm), truth_raw_.push_back(t.position_mm);
  }
}

TakeScore TakeEvaluator::Score() const {
  TakeScore s = counts_;
  s.mean_error_mm = AlignedMeanError(filtered_, truth_filtered_);
  s.raw_mean_error_mm = AlignedMeanError(raw_, truth_raw_);
  return s;
}

}  // namespace facecap
