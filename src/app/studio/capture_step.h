// The Capture step of the studio's workflow: its panel (left column) and its per-frame work.
#pragma once

namespace facecap::app {

struct Studio;

// What the Capture step keeps between frames.
struct CaptureStepState {};

// Draws the step's panel in the workflow column; called only while the step is shown.
void DrawCaptureStep(Studio& studio);
// Called every UI frame whatever step is shown (finishes background work, feeds live data).
void TickCaptureStep(Studio& studio);

}  // namespace facecap::app
