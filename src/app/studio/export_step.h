// The Export step of the studio's workflow: its panel (left column) and its per-frame work.
#pragma once

namespace facecap::app {

struct Studio;

// What the Export step keeps between frames.
struct ExportStepState {};

// Draws the step's panel in the workflow column; called only while the step is shown.
void DrawExportStep(Studio& studio);
// Called every UI frame whatever step is shown (finishes background work, feeds live data).
void TickExportStep(Studio& studio);

}  // namespace facecap::app
