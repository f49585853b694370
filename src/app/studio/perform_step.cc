#include "app/studio/perform_step.h"

#include <imgui.h>

#include "app/studio/studio_state.h"

namespace facecap::app {

void DrawPerformStep(Studio&) {
  ImGui::TextWrapped("The Perform step's panel is on its way; facecap --help lists the command-line tools.");
}

void TickPerformStep(Studio&) {}

}  // namespace facecap::app
