// Loading the face a performance drives: a mesh and its muscle rig, with the project's defaults
// (assets/faces/default_face.obj and assets/rigs/default_rig.json).
#pragma once

#include <memory>
#include <string>

#include "facecap/core/mesh_io.h"
#include "facecap/face/face_model.h"

namespace facecap::perform {

std::string DefaultFaceMeshPath();  // assets/faces/default_face.obj
std::string DefaultRigPath();       // assets/rigs/default_rig.json (37 muscles + jaw, docs/face.md)
std::string PaperRigPath();         // assets/rigs/paper_17.json (the paper's 17 + jaw)
std::string DefaultLayoutPath();    // assets/markers/default_12.json

// The face model for a mesh and a rig file; "" selects the default for either. A mesh other than
// the default with no rig gets the default rig carried onto it by TransferRigToMesh
// (rig_transfer.h). `mesh_report` (optional) receives what LoadMesh found (units, scale to mm).
// Throws facecap::Error naming the file that cannot be read.
std::unique_ptr<face::FaceModel> LoadFaceModel(const std::string& mesh_path = "", const std::string& rig_path = "",
                                               MeshLoadReport* mesh_report = nullptr);
// The same for a mesh already loaded (a character's neutral): the rig file, or the default rig
// carried onto the mesh when rig_path is "".
std::unique_ptr<face::FaceModel> FaceModelOnMesh(Mesh mesh, const std::string& rig_path = "");

}  // namespace facecap::perform
