// The Track step of the studio's workflow: its panel (left column) and its per-frame work.
#pragma once

namespace facecap::app {

struct Studio;

// What the Track step keeps between frames.
struct TrackStepState {};

// Draws the step's panel in the workflow column; called only while the step is shown.
void DrawTrackStep(Studio& studio);
// Called every UI frame whatever step is shown (finishes background work, feeds live data).
void TickTrackStep(Studio& studio);

}  // namespace facecap::app
