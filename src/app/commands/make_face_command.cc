// `facecap make-face`: writes the project's procedural default face and its landmarks.
#include <filesystem>
#include <iostream>

#include "app/command.h"
#include "facecap/core/error.h"
#include "facecap/core/mesh_io.h"
#include "facecap/face/face_generator.h"

namespace facecap::app {
namespace {

std::string DefaultLandmarkPath(const std::string& obj_path) {
  std::filesystem::path p(obj_path);
  return (p.parent_path() / (p.stem().string() + "_landmarks.json")).string();
}

int Run(const std::vector<std::string>& argv) {
  Args args(argv, {"out", "landmarks", "columns", "rows"}, {});
  const std::string out = args.Require("out");
  face::FaceGeneratorOptions options;
  options.columns = args.GetInt("columns", options.columns);
  options.rows = args.GetInt("rows", options.rows);
  const face::GeneratedFace generated = face::GenerateDefaultFace(options);
  SaveObj(generated.mesh, out);
  const std::string landmarks = args.Get("landmarks", DefaultLandmarkPath(out));
  face::SaveLandmarks(generated.landmarks, "default_face", landmarks);
  const Bounds b = ComputeBounds(generated.mesh.positions_mm);
  std::cout << "wrote " << out << ": " << generated.mesh.VertexCount() << " vertices, "
            << generated.mesh.TriangleCount() << " triangles, " << b.Size().x() << " x " << b.Size().y()
            << " x " << b.Size().z() << " mm\n"
            << "wrote " << landmarks << ": " << generated.landmarks.by_name.size() << " landmarks\n";
  return 0;
}

FACECAP_COMMAND({"make-face", "write the procedural default face mesh (OBJ, mm) and its landmarks",
                 "usage: facecap make-face --out FACE.obj [--landmarks FACE_landmarks.json]\n"
                 "                         [--columns N] [--rows N]\n"
                 "Builds the project's own default human face (forehead, brows, eyes behind open\n"
                 "lids, nose, cheeks, lips with an open mouth slit, chin, jaw, front of the neck)\n"
                 "in millimetres, +Y up, +Z out of the face, origin near the head's centre.\n"
                 "Landmarks default to the OBJ's name with _landmarks.json.\n",
                 Run});

}  // namespace
}  // namespace facecap::app
