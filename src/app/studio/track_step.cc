#include "app/studio/track_step.h"

#include <imgui.h>

#include "app/studio/studio_state.h"

namespace facecap::app {

void DrawTrackStep(Studio&) {
  ImGui::TextWrapped("The Track step's panel is on its way; facecap --help lists the command-line tools.");
}

void TickTrackStep(Studio&) {}

}  // namespace facecap::app
