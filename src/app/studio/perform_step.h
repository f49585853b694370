// The Perform step of the studio's workflow: its panel (left column) and its per-frame work.
#pragma once

namespace facecap::app {

struct Studio;

// What the Perform step keeps between frames.
struct PerformStepState {};

// Draws the step's panel in the workflow column; called only while the step is shown.
void DrawPerformStep(Studio& studio);
// Called every UI frame whatever step is shown (finishes background work, feeds live data).
void TickPerformStep(Studio& studio);

}  // namespace facecap::app
