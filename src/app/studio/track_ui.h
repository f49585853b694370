// Shared bits of the Track step's files: colours, and the plot series made from a marker's history.
#pragma once

#include <imgui.h>

#include <deque>
#include <vector>

#include "app/studio/track_step.h"

namespace facecap::app {

// Panel text colours.
inline const ImVec4 kTrackGood(0.45f, 0.85f, 0.55f, 1.f);
inline const ImVec4 kTrackWarn(1.f, 0.78f, 0.3f, 1.f);
inline const ImVec4 kTrackBad(1.f, 0.45f, 0.4f, 1.f);
inline const ImVec4 kTrackDim(0.62f, 0.65f, 0.70f, 1.f);
inline const ImVec4 kTrackLabel(0.55f, 0.85f, 1.f, 1.f);
inline const ImVec4 kTrackCarriedText(1.f, 0.62f, 0.2f, 1.f);
// Overlay colours (ImU32, ABGR): tracked markers, carried ones, candidates, the selection, clicks.
inline constexpr ImU32 kOverlayTracked = IM_COL32(70, 230, 120, 255);
inline constexpr ImU32 kOverlayCarried = IM_COL32(255, 150, 30, 255);
inline constexpr ImU32 kOverlayCandidate = IM_COL32(235, 235, 235, 200);
inline constexpr ImU32 kOverlaySelected = IM_COL32(255, 225, 40, 255);
inline constexpr ImU32 kOverlayClick = IM_COL32(60, 200, 255, 255);

// One plotted quantity of one marker over its history.
struct PlotSeries {
  std::vector<float> x, y, z;    // mm, one per sample that has the quantity
  std::vector<float> jitter;     // |p(t) - p(t-1)|, mm (first sample: 0)
  float jitter_rms_mm = 0;       // over the last `jitter_window` steps
  float jitter_max_mm = 0;
  int jitter_window = 30;
};
// quantity: 0 head frame, 1 divergence, 2 camera frame.
PlotSeries MakePlotSeries(const std::deque<TrackHistorySample>& history, int quantity);

}  // namespace facecap::app
