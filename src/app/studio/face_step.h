// The Face step: the muscle rig on the loaded mesh. Sliders per muscle and the jaw, geometric or
// physical (layered tissue) mode, the six expressions with an intensity, the muscle overlay with
// hover highlighting, and a muscle editor (move points by clicking the surface, add, remove, save).
#pragma once

#include "facecap/session/jobs.h"

namespace facecap::app {

struct Studio;

// Which point of the selected muscle a click on the surface moves.
enum class MusclePoint { kBone, kInsertion, kCentre };

// The Face view's own state; the mesh, the rig and the pose are the session's.
struct FaceStepState {
  session::JobHandle build_job;  // the last rig edit or mode change being built
  int expression = 0;            // the expression the intensity slider scales
  float intensity = 0.8f;
  bool show_muscles = true;
  int hovered_dof = -1;          // the slider under the mouse this frame
  int surface_hovered_dof = -1;  // the muscle moving the vertex under the mouse in the viewport
  int selected_muscle = -1;
  MusclePoint edit_point = MusclePoint::kInsertion;
  bool editing = false;  // clicks on the surface move the selected point
};

void DrawFaceStep(Studio& studio);

}  // namespace facecap::app
