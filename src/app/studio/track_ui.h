// Shared bits of the Track step's files: colours, and the plot series made from a marker's history.
#pragma once

#include <imgui.h>

#include <deque>
#include <vector>

#include "app/studio/track_step.h"

namespace facecap::app {

// Panel text colour of carried markers (the other status colours are the widget kit's).
inline const ImVec4 kCarriedText(1.f, 0.62f, 0.2f, 1.f);
// Overlay colours (ImU32, ABGR): tracked markers, carried ones, candidates, the selection, clicks.
inline constexpr ImU32 kOverlayTracked = IM_COL32(70, 230, 120, 255);
inline constexpr ImU32 kOverlayCarried = IM_COL32(255, 150, 30, 255);
inline constexpr ImU32 kOverlayCandidate = IM_COL32(235, 235, 235, 200);
inline constexpr ImU32 kOverlaySelected = IM_COL32(255, 225, 40, 255);
inline constexpr ImU32 kOverlayClick = IM_COL32(60, 200, 255, 255);

// One plotted quantity of one marker over its history.
struct PlotSeries {
  std::vector<float> x, y, z;  // mm, one per sample that has the quantity
  std::vector<float> jitter;   // |p(t) - p(t-1)|, mm (first sample: 0)
  float jitter_rms_mm = 0;     // over the last `jitter_window` steps
  float jitter_max_mm = 0;
  int jitter_window = 30;
};
PlotSeries MakePlotSeries(const std::deque<TrackHistorySample>& history, PlotQuantity quantity);

}  // namespace facecap::app
