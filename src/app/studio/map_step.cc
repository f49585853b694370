#include "app/studio/map_step.h"

#include <imgui.h>

#include "app/studio/studio_state.h"

namespace facecap::app {

void DrawMapStep(Studio&) {
  ImGui::TextWrapped("The Map step's panel is on its way; facecap --help lists the command-line tools.");
}

void TickMapStep(Studio&) {}

}  // namespace facecap::app
