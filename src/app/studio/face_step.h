// The Face step: the muscle rig on the loaded mesh. Sliders per muscle and the jaw, geometric or
// physical (layered tissue) mode, the six expressions with an intensity, the muscle overlay with
// hover highlighting, and a muscle editor (move points by clicking the surface, add, remove, save).
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "facecap/face/expressions.h"
#include "facecap/face/face_model.h"
#include "facecap/face/tissue_model.h"

namespace facecap::app {

struct Studio;

// Which point of the selected muscle a click on the surface moves.
enum class MusclePoint { kBone, kInsertion, kCentre };

struct FaceStepState {
  // The rig on the current mesh; rebuilt when the mesh or the rig changes. Other steps (Perform)
  // write `dofs` and set dofs_dirty to drive the face.
  std::shared_ptr<face::FaceModel> model;
  std::string model_mesh_path;     // the mesh the model was built for
  std::string rig_path;            // where the rig came from / is saved to
  std::vector<double> dofs;        // muscles then jaw (rad)
  bool dofs_dirty = false;
  bool building = false;
  // Physical mode: the layered tissue, stepped once per UI frame (60 Hz).
  bool physical = false;
  std::unique_ptr<face::TissueModel> tissue;
  // Expressions.
  std::vector<face::Expression> expressions;
  int expression = 0;
  float intensity = 0.8f;
  // Overlay and editor.
  bool show_muscles = true;
  int hovered_dof = -1;           // the slider under the mouse this frame
  int surface_hovered_dof = -1;   // the muscle moving the vertex under the mouse in the viewport
  std::string start_expression;   // applied once the model is built (studio --expression)
  int selected_muscle = -1;
  MusclePoint edit_point = MusclePoint::kInsertion;
  bool editing = false;           // clicks on the surface move the selected point
  bool rig_edited = false;
};

void DrawFaceStep(Studio& studio);
void TickFaceStep(Studio& studio);

// The rig file used for a mesh: assets/rigs/default_rig.json for the default face, else
// "<mesh stem>_rig.json" beside the mesh.
std::string RigPathForMesh(const std::string& mesh_path);

}  // namespace facecap::app
