#include "app/studio/face_step.h"

#include <imgui.h>

#include "app/studio/studio_state.h"

namespace facecap::app {

void DrawFaceStep(Studio& studio) { DrawMeshSection(studio); }

void TickFaceStep(Studio&) {}

}  // namespace facecap::app
