// Shared by the tissue fold tests: the default face and a count of folded (inverted) triangles
// after a static settle.
#pragma once

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>

#include "facecap/core/mesh_io.h"
#include "facecap/face/expressions.h"
#include "facecap/face/face_model.h"
#include "facecap/face/tissue_model.h"

namespace facecap::face::fold_test {

inline const std::string kAssets = std::string(FACECAP_SOURCE_DIR) + "/assets";

inline const FaceModel& Model() {
  static const FaceModel model(LoadMesh(kAssets + "/faces/default_face.obj", {MeshUnits::kMillimetres}),
                               LoadMuscleRig(kAssets + "/rigs/default_rig.json"));
  return model;
}

// Triangles whose normal has turned against the rest normal. Needles (rest area < 2 % of the
// longest edge squared: the 18 zero-area seam triangles at the eye corners, coincident eyelid
// vertices) have no rest normal to compare with and are not counted.
inline int InvertedTriangles(const std::vector<Eigen::Vector3f>& p) {
  const auto& r = Model().rest().positions_mm;
  int inverted = 0;
  for (const Eigen::Vector3i& t : Model().rest().triangles) {
    const Eigen::Vector3f n0 = (r[t[1]] - r[t[0]]).cross(r[t[2]] - r[t[0]]);
    const float longest2 = std::max(
        {(r[t[1]] - r[t[0]]).squaredNorm(), (r[t[2]] - r[t[1]]).squaredNorm(), (r[t[0]] - r[t[2]]).squaredNorm()});
    if (0.5f * n0.norm() < 0.02f * longest2) continue;
    if (!((p[t[1]] - p[t[0]]).cross(p[t[2]] - p[t[0]]).dot(n0) > 0)) ++inverted;
  }
  return inverted;
}

// Settles `dofs` from rest (to 1e-3 of the starting residual: the fold pattern is set well before
// 1e-4) and returns the inverted triangles; the energy must fall and stay finite.
inline int SettledFolds(TissueModel* tissue, const std::vector<double>& dofs, const std::string& name) {
  tissue->Reset();
  tissue->SetDofs(dofs);
  const double initial_energy = tissue->Energy();
  const TissueSettleSummary s = tissue->SolveStatic(80, 1e-3 * tissue->ResidualForce());
  EXPECT_TRUE(std::isfinite(s.final_cost)) << name;
  EXPECT_LT(tissue->Energy(), initial_energy) << name;
  const int folds = InvertedTriangles(tissue->positions_mm());
  ::testing::Test::RecordProperty(name + "_inverted_triangles", folds);
  std::printf("%s: %d inverted triangles, %s\n", name.c_str(), folds, s.message.c_str());
  return folds;
}

}  // namespace facecap::face::fold_test
