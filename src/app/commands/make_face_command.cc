// `facecap make-face`: writes the project's procedural default face, its landmarks and (optionally)
// the paper's 12-marker layout placed on it.
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>

#include "app/command.h"
#include "facecap/core/error.h"
#include "facecap/core/file_io.h"
#include "facecap/core/mesh_io.h"
#include "facecap/face/default_rig.h"
#include "facecap/face/face_generator.h"

namespace facecap::app {
namespace {

std::string DefaultLandmarkPath(const std::string& obj_path) {
  std::filesystem::path p(obj_path);
  return (p.parent_path() / (p.stem().string() + "_landmarks.json")).string();
}

// The paper's 12 markers (sec. 4, Fig. 1): 4 anchors where the skin barely moves (forehead, beside
// each eye's outer corner, below the nose) and 8 expressive markers, all on the face's surface.
void WriteMarkerLayout(const face::FaceLandmarks& lm, const std::string& path) {
  struct Site {
    const char* marker;
    const char* landmark;
    bool anchor;
  };
  const Site sites[] = {{"forehead", "forehead", true},
                        {"eye_outer_l", "eye_outer_skin_l", true},
                        {"eye_outer_r", "eye_outer_skin_r", true},
                        {"nose_base", "nose_base", true},
                        {"brow_l", "brow_marker_l", false},
                        {"brow_r", "brow_marker_r", false},
                        {"cheek_l", "cheek_marker_l", false},
                        {"cheek_r", "cheek_marker_r", false},
                        {"mouth_l", "mouth_marker_l", false},
                        {"mouth_r", "mouth_marker_r", false},
                        {"upper_lip", "upper_lip_marker", false},
                        {"lower_lip", "lower_lip_marker", false}};
  nlohmann::ordered_json j;
  j["name"] = "default-12";
  j["units"] = "mm";
  j["frame"] = "default_face";
  j["markers"] = nlohmann::ordered_json::array();
  for (const Site& s : sites) {
    const Eigen::Vector3f p = lm.Position(s.landmark);
    auto r = [](float v) { return std::round(v * 100.0) / 100.0; };
    j["markers"].push_back({{"name", s.marker},
                            {"anchor", s.anchor},
                            {"colour", "blue"},
                            {"position_mm", {r(p.x()), r(p.y()), r(p.z())}}});
  }
  WriteFileAtomically(path, j.dump(2) + "\n");
}

int Run(const std::vector<std::string>& argv) {
  Args args(argv, {"out", "landmarks", "markers", "rig", "seal-rig", "columns", "rows"}, {});
  const std::string out = args.Require("out");
  face::FaceGeneratorOptions options;
  options.columns = args.GetInt("columns", options.columns, 3, 4000);
  options.rows = args.GetInt("rows", options.rows, 3, 4000);
  const face::GeneratedFace generated = face::GenerateDefaultFace(options);
  SaveObj(generated.mesh, out);
  const std::string landmarks = args.Get("landmarks", DefaultLandmarkPath(out));
  face::SaveLandmarks(generated.landmarks, "default_face", landmarks);
  const Bounds b = ComputeBounds(generated.mesh.positions_mm);
  std::cout << "wrote " << out << ": " << generated.mesh.VertexCount() << " vertices, "
            << generated.mesh.TriangleCount() << " triangles, " << b.Size().x() << " x " << b.Size().y() << " x "
            << b.Size().z() << " mm\n"
            << "wrote " << landmarks << ": " << generated.landmarks.by_name.size() << " landmarks\n";
  if (args.Has("markers")) {
    WriteMarkerLayout(generated.landmarks, args.Get("markers"));
    std::cout << "wrote " << args.Get("markers") << ": 12 markers (4 anchors)\n";
  }
  if (args.Has("rig")) {
    const face::MuscleRig rig = face::MakeDefaultRig(generated.mesh, generated.landmarks);
    face::SaveMuscleRig(rig, args.Get("rig"));
    std::cout << "wrote " << args.Get("rig") << ": " << rig.muscles.size() << " muscles + jaw\n";
  }
  if (args.Has("seal-rig")) {  // issue 12 session 8: + the lips' seal (opt-in)
    const face::MuscleRig rig = face::MakeDefaultRig(generated.mesh, generated.landmarks, {-1.0, true});
    face::SaveMuscleRig(rig, args.Get("seal-rig"));
    std::cout << "wrote " << args.Get("seal-rig") << ": " << rig.muscles.size() << " muscles + jaw\n";
  }
  return 0;
}

FACECAP_COMMAND({"make-face", "write the procedural default face mesh (OBJ, mm) and its landmarks",
                 "usage: facecap make-face --out FACE.obj [--landmarks FACE_landmarks.json]\n"
                 "                         [--markers LAYOUT.json] [--rig RIG.json] [--seal-rig RIG.json]\n"
                 "                         [--columns N] [--rows N]\n"
                 "Builds the project's own default human face (forehead, brows, eyes behind open\n"
                 "lids, nose, cheeks, lips with an open mouth slit, chin, jaw, front of the neck)\n"
                 "in millimetres, +Y up, +Z out of the face, origin near the head's centre.\n"
                 "Landmarks default to the OBJ's name with _landmarks.json. --markers also writes\n"
                 "the paper's 12-marker layout (4 anchors) placed on this face; --rig writes the\n"
                 "default 43-muscle + jaw rig placed from the landmarks; --seal-rig the same with\n"
                 "the lips' seal over an open jaw (docs/face.md, session 8).\n",
                 Run});

}  // namespace
}  // namespace facecap::app
