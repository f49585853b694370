// The trajectory and jitter series of the Track step's plot, from one marker's history.
#include <cmath>

#include "app/studio/track_ui.h"

namespace facecap::app {

PlotSeries MakePlotSeries(const std::deque<TrackHistorySample>& history, PlotQuantity quantity) {
  PlotSeries s;
  Eigen::Vector3d previous(0, 0, 0);
  bool has_previous = false;
  for (const TrackHistorySample& h : history) {
    const std::optional<Eigen::Vector3d>& p = quantity == PlotQuantity::kHead         ? h.in_head_mm
                                              : quantity == PlotQuantity::kDivergence ? h.divergence_mm
                                                                                      : h.in_camera_mm;
    if (!p) {
      has_previous = false;  // a gap: the next step is not a jitter sample
      continue;
    }
    s.x.push_back(static_cast<float>(p->x()));
    s.y.push_back(static_cast<float>(p->y()));
    s.z.push_back(static_cast<float>(p->z()));
    s.jitter.push_back(has_previous ? static_cast<float>((*p - previous).norm()) : 0.f);
    previous = *p;
    has_previous = true;
  }
  const int n = static_cast<int>(s.jitter.size());
  const int from = std::max(1, n - s.jitter_window);
  double sum = 0;
  int count = 0;
  for (int i = from; i < n; ++i) sum += s.jitter[i] * s.jitter[i], ++count;
  s.jitter_rms_mm = count ? static_cast<float>(std::sqrt(sum / count)) : 0.f;
  for (float j : s.jitter) s.jitter_max_mm = std::max(s.jitter_max_mm, j);
  return s;
}

}  // namespace facecap::app
