// The Face step of the studio's workflow: its panel (left column) and its per-frame work.
#pragma once

namespace facecap::app {

struct Studio;

// What the Face step keeps between frames.
struct FaceStepState {};

// Draws the step's panel in the workflow column; called only while the step is shown.
void DrawFaceStep(Studio& studio);
// Called every UI frame whatever step is shown (finishes background work, feeds live data).
void TickFaceStep(Studio& studio);

}  // namespace facecap::app
