#include "app/studio/calibrate_step.h"

#include <imgui.h>

#include "app/studio/studio_state.h"

namespace facecap::app {

void DrawCalibrateStep(Studio&) {
  ImGui::TextWrapped("The Calibrate step's panel is on its way; facecap --help lists the command-line tools.");
}

void TickCalibrateStep(Studio&) {}

}  // namespace facecap::app
