#include "app/studio/capture_step.h"

#include <imgui.h>

#include "app/studio/studio_state.h"

namespace facecap::app {

void DrawCaptureStep(Studio&) {
  ImGui::TextWrapped("The Capture step's panel is on its way; facecap --help lists the command-line tools.");
}

void TickCaptureStep(Studio&) {}

}  // namespace facecap::app
