// Loading the face a performance drives: a mesh and its muscle rig, with the project's defaults
// (assets/faces/default_face.obj and assets/rigs/default_rig.json).
#pragma once

#include <memory>
#include <string>

#include "facecap/face/face_model.h"

namespace facecap::perform {

std::string DefaultFaceMeshPath();  // assets/faces/default_face.obj
std::string DefaultRigPath();       // assets/rigs/default_rig.json (37 muscles + jaw, docs/face.md)
std::string PaperRigPath();         // assets/rigs/paper_17.json (the paper's 17 + jaw)
std::string DefaultLayoutPath();    // assets/markers/default_12.json

// The face model for a mesh and a rig file; "" selects the default for either. A mesh other than
// the default with no rig gets the default rig carried onto it by TransferRigToMesh
// (rig_transfer.h). Throws facecap::Error naming the file that cannot be read.
std::unique_ptr<face::FaceModel> LoadFaceModel(const std::string& mesh_path = "",
                                               const std::string& rig_path = "");

}  // namespace facecap::perform
