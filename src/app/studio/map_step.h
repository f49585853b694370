// The Map step of the studio's workflow: its panel (left column) and its per-frame work.
#pragma once

namespace facecap::app {

struct Studio;

// What the Map step keeps between frames.
struct MapStepState {};

// Draws the step's panel in the workflow column; called only while the step is shown.
void DrawMapStep(Studio& studio);
// Called every UI frame whatever step is shown (finishes background work, feeds live data).
void TickMapStep(Studio& studio);

}  // namespace facecap::app
