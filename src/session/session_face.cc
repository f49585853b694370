// The Session's face loading as the command-line tools ask for it: a mesh with a named rig file, or
// the default rig carried onto it (perform/face_loading.h), instead of the rig file beside the mesh.
#include <filesystem>

#include "facecap/core/assets.h"
#include "facecap/core/mesh_io.h"
#include "facecap/face/expressions.h"
#include "facecap/perform/face_loading.h"
#include "facecap/session/session.h"

namespace facecap::session {

JobHandle Session::LoadMeshAndRig(const std::string& mesh_path, const std::string& rig_path,
                                  const nlohmann::json& inline_rig) {
  return LoadFace(mesh_path, rig_path, inline_rig, {});
}

JobHandle Session::LoadFace(const std::string& mesh_path, const std::string& rig_path, const nlohmann::json& inline_rig,
                            std::function<void()> then) {
  struct Loaded {
    std::shared_ptr<const face::FaceModel> model;
    MeshLoadReport report;
    std::vector<face::Expression> expressions;
  };
  auto loaded = std::make_shared<Loaded>();
  const std::string shown_path = mesh_path.empty() ? DefaultFacePath() : mesh_path;
  return jobs_.Submit(
      "Open mesh " + std::filesystem::path(shown_path).filename().string(),
      [loaded, mesh_path, rig_path, inline_rig](JobContext& context) {
        if (rig_path.empty() && !inline_rig.is_null()) {  // a setup's rig, on its mesh
          Mesh mesh = mesh_path.empty() ? facecap::LoadMesh(perform::DefaultFaceMeshPath(), {MeshUnits::kMillimetres},
                                                            &loaded->report)
                                        : facecap::LoadMesh(mesh_path, {}, &loaded->report);
          loaded->model = std::make_shared<const face::FaceModel>(
              std::move(mesh), face::MuscleRigFromJsonText(inline_rig.dump(), "the setup's muscle_rig"));
        } else {
          loaded->model = perform::LoadFaceModel(mesh_path, rig_path, &loaded->report);
        }
        context.progress = 0.8f;
        loaded->expressions = face::LoadExpressions(AssetPath("expressions/universal.json"));
      },
      [this, loaded, shown_path, mesh_path, rig_path, from_inline = !inline_rig.is_null(), then = std::move(then)] {
        run_.running = false;
        run_.worker.reset();
        face_.mesh_path = shown_path;
        face_.rest = loaded->model->rest();
        face_.report = loaded->report;
        face_.model = loaded->model;
        face_.expressions = loaded->expressions;
        // A mesh other than the default with no rig file named carries the default rig (unsaved).
        const bool carried = rig_path.empty() && !mesh_path.empty() && !from_inline;
        face_.rig_path = rig_path.empty() ? RigPathForMesh(shown_path) : rig_path;
        face_.rig_edited = carried;
        ++face_.revision;
        ++face_.mesh_revision;
        ResetPose();
        log_.Info("opened " + shown_path + ": " + std::to_string(face_.rest.VertexCount()) + " vertices, " +
                  std::to_string(face_.model->DofCount() - 1) + " muscles and a jaw" +
                  (carried ? " (the default rig carried onto it)" : ""));
        if (mapping_.correspondences.marker_count() > 0) {
          mapping_.has_alignment = false;
          UpdateAlignment();
          PairsChanged();
        }
        if (character_.character) character_ = CharacterPart{{}, {}, {}, character_.revision + 1};  // a plain mesh now
        if (then) then();
      });
}

}  // namespace facecap::session
