// Zero-phase smoothing of a recorded take (issue 11, `facecap track` default): each tracked
// marker's head-frame position and the head pose are replaced by a local quadratic fit over a
// centred window of frames (Savitzky & Golay 1964, with the window cut at gaps and at the take's
// ends), so a smile or a head turn is not delayed as by a causal filter. Filtering happens in the
// head frame (divergences), never on camera-frame positions that head motion moves; camera-frame
// positions are recomposed from the smoothed pose and head-frame positions. The raw triangulation
// (raw_point_in_left_mm) is kept.
#pragma once

#include <vector>

#include "facecap/tracking/marker_tracker.h"

namespace facecap {

// Smooths `frames` in place (the tracker's output, in order, tracked with a pass-through filter:
// kNone or kCentred). Windows never cross a frame where the template or the neutral reference
// changed state. half_window: frames each side (1..15). Throws facecap::Error for a bad
// half_window or frames whose marker counts differ.
void SmoothTakeZeroPhase(std::vector<TrackedFrame>* frames, int half_window);

}  // namespace facecap
