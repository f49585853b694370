#include "facecap/perform/face_loading.h"
#include "facecap/core/assets.h"

#include <filesystem>

#include "facecap/core/error.h"
#include "facecap/core/mesh_io.h"
#include "facecap/perform/rig_transfer.h"

namespace facecap::perform {

std::string DefaultFaceMeshPath() { return AssetPath("faces/default_face.obj"); }
std::string DefaultRigPath() { return AssetPath("rigs/default_rig.json"); }
std::string PaperRigPath() { return AssetPath("rigs/paper_17.json"); }
std::string DefaultLayoutPath() { return AssetPath("markers/default_12.json"); }

std::unique_ptr<face::FaceModel> LoadFaceModel(const std::string& mesh_path, const std::string& rig_path,
                                               MeshLoadReport* mesh_report) {
  const bool default_mesh = mesh_path.empty();
  Mesh mesh = LoadMesh(default_mesh ? DefaultFaceMeshPath() : mesh_path,
                       default_mesh ? MeshLoadOptions{MeshUnits::kMillimetres} : MeshLoadOptions{}, mesh_report);
  face::MuscleRig rig;
  if (!rig_path.empty()) {
    rig = face::LoadMuscleRig(rig_path);
  } else if (default_mesh) {
    rig = face::LoadMuscleRig(DefaultRigPath());
  } else {
    const Mesh default_face = LoadMesh(DefaultFaceMeshPath(), {MeshUnits::kMillimetres});
    rig = TransferRigToMesh(face::LoadMuscleRig(DefaultRigPath()), default_face, mesh);
  }
  return std::make_unique<face::FaceModel>(std::move(mesh), std::move(rig));
}

std::unique_ptr<face::FaceModel> FaceModelOnMesh(Mesh mesh, const std::string& rig_path) {
  face::MuscleRig rig;
  if (!rig_path.empty()) {
    rig = face::LoadMuscleRig(rig_path);
  } else {
    const Mesh default_face = LoadMesh(DefaultFaceMeshPath(), {MeshUnits::kMillimetres});
    rig = TransferRigToMesh(face::LoadMuscleRig(DefaultRigPath()), default_face, mesh);
  }
  return std::make_unique<face::FaceModel>(std::move(mesh), std::move(rig));
}

}  // namespace facecap::perform
