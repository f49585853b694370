// Session::LoadCharacter (issue 13): a character with its own blendshapes becomes the face; the run
// then solves its weights every frame (PerformWorker), the stream carries them by name, Export
// writes its own targets.
#include <algorithm>
#include <filesystem>

#include "facecap/core/assets.h"
#include "facecap/core/error.h"
#include "facecap/face/expressions.h"
#include "facecap/io/character_glb.h"
#include "facecap/perform/face_loading.h"
#include "facecap/session/session.h"

namespace facecap::session {
namespace {

namespace fs = std::filesystem;

std::string Lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return s;
}

}  // namespace

std::vector<std::string> ShapesBesideNeutral(const std::string& neutral_obj) {
  const fs::path p(neutral_obj);
  const fs::path folder = p.parent_path() / (p.stem().string() + "_shapes");
  std::error_code ec;
  if (Lower(p.extension().string()) != ".obj" || !fs::is_directory(folder, ec)) return {};
  try {
    return io::ListShapeObjs(folder.string());
  } catch (const std::exception&) {
    return {};
  }
}

bool IsCharacterPath(const std::string& path) {
  return io::IsCharacterGlbPath(path) || !ShapesBesideNeutral(path).empty();
}

std::vector<int> CharacterMarkerVertices(const perform::Correspondences& correspondences) {
  std::vector<int> out(correspondences.marker_count(), -1);
  for (const auto& [marker, vertex] : correspondences.Pairs()) out[marker] = vertex;
  return out;
}

JobHandle Session::LoadCharacter(const std::string& path, const std::vector<std::string>& shape_objs,
                                 const std::string& rig_path, const nlohmann::json& inline_rig) {
  return LoadCharacterThen(path, shape_objs, rig_path, inline_rig, {});
}

JobHandle Session::LoadCharacterThen(const std::string& path, const std::vector<std::string>& shape_objs,
                                     const std::string& rig_path, const nlohmann::json& inline_rig,
                                     std::function<void()> then) {
  const std::string name = "Open character " + fs::path(path).filename().string();
  std::vector<std::string> shapes = shape_objs;
  if (!io::IsCharacterGlbPath(path) && shapes.empty()) shapes = ShapesBesideNeutral(path);
  if (!io::IsCharacterGlbPath(path) && shapes.empty())
    return jobs_.Finished(name, path +
                                    ": not a character: expected a .glb with named morph targets, or a neutral "
                                    "OBJ with its shape OBJs (a '<name>_shapes' folder beside it)");
  struct Loaded {
    std::shared_ptr<perform::Character> character;
    std::shared_ptr<const face::FaceModel> model;
    std::vector<face::Expression> expressions;
  };
  auto loaded = std::make_shared<Loaded>();
  return jobs_.Submit(
      name,
      [loaded, path, shapes, rig_path, inline_rig](JobContext& context) {
        loaded->character = std::make_shared<perform::Character>(
            io::IsCharacterGlbPath(path) ? io::LoadCharacterGlb(path) : io::LoadCharacterObjs(path, shapes));
        context.progress = 0.3f;
        // The default rig carried onto the character's neutral (rig transfer), for the muscle solve
        // whose targets and ARKit channels drive the character's own shapes.
        // (Or the rig file named, or a setup's rig given inline.)
        if (rig_path.empty() && !inline_rig.is_null())
          loaded->model = std::make_shared<const face::FaceModel>(
              loaded->character->neutral, face::MuscleRigFromJsonText(inline_rig.dump(), "the setup's muscle_rig"));
        else
          loaded->model = perform::FaceModelOnMesh(loaded->character->neutral, rig_path);
        loaded->expressions = face::LoadExpressions(AssetPath("expressions/universal.json"));
      },
      [this, loaded, path, shapes, then = std::move(then)] {
        run_.running = false;
        live_feed_->Attach(nullptr, 0);
        run_.worker.reset();
        face_.mesh_path = path;
        face_.rest = loaded->character->neutral;
        face_.report = MeshLoadReport{};
        face_.report.bounds_mm = ComputeBounds(face_.rest.positions_mm);
        face_.model = loaded->model;
        face_.expressions = loaded->expressions;
        face_.rig_path = RigPathForMesh(path);
        face_.rig_edited = true;  // carried, not saved
        ++face_.revision;
        ++face_.mesh_revision;
        character_.character = loaded->character;
        character_.path = path;
        character_.shape_paths = io::IsCharacterGlbPath(path) ? std::vector<std::string>{} : shapes;
        ++character_.revision;
        ResetPose();
        const perform::Character& c = *loaded->character;
        int arkit = 0;
        for (const std::string& t : c.target_names)
          if (perform::ArkitChannelIndex(t)) ++arkit;
        log_.Info("opened character " + fs::path(path).filename().string() + ": " +
                  std::to_string(face_.rest.VertexCount()) + " vertices, " + std::to_string(c.target_names.size()) +
                  " blendshapes (" + std::to_string(arkit) + " ARKit-named), the default rig carried onto it");
        if (mapping_.correspondences.marker_count() > 0) {
          mapping_.has_alignment = false;
          UpdateAlignment();
          PairsChanged();
        }
        if (then) then();
      });
}

}  // namespace facecap::session
