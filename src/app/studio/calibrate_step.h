// The Calibrate step of the studio's workflow: its panel (left column) and its per-frame work.
#pragma once

namespace facecap::app {

struct Studio;

// What the Calibrate step keeps between frames.
struct CalibrateStepState {};

// Draws the step's panel in the workflow column; called only while the step is shown.
void DrawCalibrateStep(Studio& studio);
// Called every UI frame whatever step is shown (finishes background work, feeds live data).
void TickCalibrateStep(Studio& studio);

}  // namespace facecap::app
