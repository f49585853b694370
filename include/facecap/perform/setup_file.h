// The setup file (JSON): what a user sets up once and reuses (paper sec. 6.1: "the marker
// template, marker correspondences, and RBF mapping coefficients can be archived"). Other
// modules' objects are stored through their own serialisers as JSON sub-objects (the stereo rig,
// the colour predicate, the marker layout, the tracker options, the muscle rig), or by path (the
// mesh). Format and field list: docs/perform.md.
#pragma once

#include <Eigen/Core>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "facecap/core/camera.h"
#include "facecap/perform/corrective_layer.h"
#include "facecap/perform/correspondences.h"
#include "facecap/perform/muscle_ik.h"
#include "facecap/perform/rbf.h"
#include "facecap/tracking/colour_predicate.h"

namespace facecap::perform {

enum class DeformMode { kGeometric, kPhysical };
const char* DeformModeName(DeformMode mode);                         // "geometric", "physical"
std::optional<DeformMode> ParseDeformMode(const std::string& name);  // nullopt for unknown

struct SetupFile {
  static constexpr int kVersion = 1;

  // Cameras and tracking (paper secs. 3-4).
  std::optional<StereoRig> rig;                     // "rig": capture/rig_json.h layout
  std::string rig_path;                             // where the rig came from (informative)
  std::optional<ColourPredicate> colour_predicate;  // "colour_predicate": its own JSON form
  nlohmann::json marker_layout;                     // tracking's layout JSON; null = the default 12 markers
  // The marker template (sec. 4): each marker's image position (distorted px) in the left and right
  // views when the template was initialised, layout order; MarkerTracker::InitialiseFromClicks
  // re-creates it. Empty = initialise automatically.
  std::vector<Eigen::Vector2d> template_left_px, template_right_px;
  nlohmann::json tracker_options;                   // tracking's TrackerOptions JSON; null = defaults
  std::vector<Eigen::Vector3d> neutral_in_head_mm;  // neutral reference, layout order; NaN = never seen

  // Face (sec. 5). Paths are as written; relative ones are resolved against the setup file's folder.
  std::string mesh_path;        // empty = the default face
  std::string muscle_rig_path;  // empty = the rig in `muscle_rig`, or the default rig
  nlohmann::json muscle_rig;    // face's rig JSON (MuscleRigToJsonText); null = by path
  // A character with its own blendshapes (issue 13) instead of a plain mesh: its .glb, or its
  // neutral OBJ with the shape OBJs (`character_shapes`); mesh_path is then empty. Saved as
  // "character": {"path": ..., "shapes": [...]} (null: none), paths like mesh_path.
  std::string character_path;
  std::vector<std::string> character_shapes;
  // How `muscle_rig` was fitted to the actor (rom_take.h, RomFit::ToJson: the take, its neutral and
  // holds, the IK residual before and after); null = not fitted.
  nlohmann::json actor_fit;

  // Mapping and IK (sec. 6).
  Correspondences correspondences;
  RbfOptions rbf_options;
  std::optional<Rbf3d> rbf;  // fitted coefficients (neutral markers -> vertices)
  IkOptions ik;
  DeformMode mode = DeformMode::kGeometric;
  CorrectiveOptions corrective;  // the layer after the IK (corrective_layer.h)
};

nlohmann::json SetupToJson(const SetupFile& setup);
// Throws facecap::Error naming `where` and the field ("setup.json: rbf.kernel: unknown kernel").
// Missing optional sections keep their defaults; an unknown version is rejected.
SetupFile SetupFromJson(const nlohmann::json& j, const std::string& where);

// Writes atomically: a temporary file in the same folder, flushed, then renamed over `path`, so
// a crash never leaves a half-written setup. Throws facecap::Error when it cannot be written.
void SaveSetup(const SetupFile& setup, const std::string& path);
// Throws facecap::Error naming the file for a missing file, invalid JSON (with the byte offset)
// or a malformed field.
SetupFile LoadSetup(const std::string& path);

// `relative` resolved against the folder of `setup_path` (absolute paths and "" are returned as is).
std::string ResolveSetupPath(const std::string& setup_path, const std::string& relative);

}  // namespace facecap::perform
