// Shared by the face tests: the default face's mesh and landmarks (assets/faces), loaded once per
// test program, and a count of the triangles a deformation folds over.
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "facecap/core/mesh.h"
#include "facecap/core/mesh_io.h"
#include "facecap/face/landmarks.h"

namespace facecap::face::testing {

struct DefaultFaceAssets {
  Mesh mesh = LoadMesh(std::string(FACECAP_SOURCE_DIR) + "/assets/faces/default_face.obj", {MeshUnits::kMillimetres});
  FaceLandmarks landmarks =
      LoadLandmarks(std::string(FACECAP_SOURCE_DIR) + "/assets/faces/default_face_landmarks.json");
};

inline const DefaultFaceAssets& F() {
  static const DefaultFaceAssets f;
  return f;
}

// Triangles whose normal flips against its rest normal (a fold).
inline int InvertedTriangles(const Mesh& rest, const std::vector<Eigen::Vector3f>& p) {
  int count = 0;
  for (const Eigen::Vector3i& t : rest.triangles) {
    const Eigen::Vector3f n0 =
        (rest.positions_mm[t[1]] - rest.positions_mm[t[0]]).cross(rest.positions_mm[t[2]] - rest.positions_mm[t[0]]);
    const Eigen::Vector3f n1 = (p[t[1]] - p[t[0]]).cross(p[t[2]] - p[t[0]]);
    if (!(n0.dot(n1) > 0)) ++count;
  }
  return count;
}

}  // namespace facecap::face::testing
