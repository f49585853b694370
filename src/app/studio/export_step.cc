#include "app/studio/export_step.h"

#include <imgui.h>

#include "app/studio/studio_state.h"

namespace facecap::app {

void DrawExportStep(Studio&) {
  ImGui::TextWrapped("The Export step's panel is on its way; facecap --help lists the command-line tools.");
}

void TickExportStep(Studio&) {}

}  // namespace facecap::app
