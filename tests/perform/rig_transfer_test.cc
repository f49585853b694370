#include "facecap/perform/rig_transfer.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "facecap/core/error.h"
#include "facecap/core/mesh_io.h"
#include "facecap/face/face_model.h"
#include "facecap/face/muscle_models.h"
#include "facecap/perform/face_loading.h"

namespace facecap::perform {
namespace {

Mesh DefaultFace() { return LoadMesh(DefaultFaceMeshPath(), {MeshUnits::kMillimetres}); }

// The six expressions of assets/expressions/universal.json as DOF vectors for `rig`.
std::vector<std::pair<std::string, std::vector<double>>> SixExpressions(const face::MuscleRig& rig) {
  std::ifstream in(std::string(FACECAP_SOURCE_DIR) + "/assets/expressions/universal.json");
  const auto j = nlohmann::json::parse(in);
  std::vector<std::pair<std::string, std::vector<double>>> out;
  for (const auto& e : j["expressions"]) {
    std::vector<double> dofs(rig.DofCount(), 0.0);
    for (const auto& [name, value] : e["dofs"].items()) {
      const int d = rig.FindMuscle(name);
      EXPECT_GE(d, 0) << name;
      if (d >= 0) dofs[d] = value.get<double>();
    }
    out.emplace_back(e["name"].get<std::string>(), dofs);
  }
  return out;
}

// Triangles whose normal turned by more than 90 degrees from rest (inverted); expects no NaN.
std::vector<int> InvertedTriangles(const Mesh& rest, const std::vector<Eigen::Vector3f>& p, const std::string& what) {
  std::vector<int> inverted;
  int nan = 0;
  for (const auto& v : p) nan += !v.allFinite();
  for (int i = 0; i < rest.TriangleCount(); ++i) {
    const auto& t = rest.triangles[i];
    const Eigen::Vector3f n0 =
        (rest.positions_mm[t(1)] - rest.positions_mm[t(0)]).cross(rest.positions_mm[t(2)] - rest.positions_mm[t(0)]);
    const Eigen::Vector3f n1 = (p[t(1)] - p[t(0)]).cross(p[t(2)] - p[t(0)]);
    if (n0.norm() > 1e-9f && n0.dot(n1) <= 0.f) inverted.push_back(i);
  }
  EXPECT_EQ(nan, 0) << what;
  return inverted;
}

TEST(RigTransfer, OntoAScaledShiftedFaceTheRigFollowsTheSimilarity) {
  const Mesh source = DefaultFace();
  Mesh target = source;
  const Eigen::Vector3f shift(5, -12, 30);
  for (auto& p : target.positions_mm) p = 1.15f * p + shift;
  LandmarkPairs pairs;
  const face::MuscleRig rig = face::LoadMuscleRig(DefaultRigPath());
  const face::MuscleRig moved = TransferRigToMesh(rig, source, target, &pairs);
  EXPECT_NEAR(pairs.scale, 1.15, 0.02);
  EXPECT_GE(pairs.source_mm.size(), 40u);
  double worst = 0;
  for (size_t k = 0; k < rig.muscles.size(); ++k) {
    const auto& a = rig.muscles[k];
    const auto& b = moved.muscles[k];
    if (a.type != face::MuscleType::kSphincter) {  // linear and translate: bone and insertion
      worst = std::max(worst, static_cast<double>((b.bone_mm - (1.15f * a.bone_mm + shift)).norm()));
      worst = std::max(worst, static_cast<double>((b.insertion_mm - (1.15f * a.insertion_mm + shift)).norm()));
    } else {
      worst = std::max(worst, static_cast<double>((b.centre_mm - (1.15f * a.centre_mm + shift)).norm()));
    }
  }
  std::printf("worst rig point error %.3f mm\n", worst);
  EXPECT_LT(worst, 2.5);  // the pairs slide a little along the surface (scale estimated)
  EXPECT_LT((moved.jaw.hinge_mm - (1.15f * rig.jaw.hinge_mm + shift)).norm(), 2.0);
  // And it makes the same expressions, scaled.
  const face::FaceModel a(source, rig), b(target, moved);
  for (const auto& [name, dofs] : SixExpressions(rig)) {
    std::vector<Eigen::Vector3f> pa, pb;
    a.DeformGeometric(dofs, &pa);
    b.DeformGeometric(dofs, &pb);
    double sum = 0;
    for (size_t i = 0; i < pa.size(); ++i) sum += (pb[i] - (1.15f * pa[i] + shift)).squaredNorm();
    EXPECT_LT(std::sqrt(sum / pa.size()), 0.5) << name;
  }
}

TEST(RigTransfer, IctFaceMakesTheSixExpressionsWithoutNanOrFolds) {
  const std::string path = std::string(FACECAP_SHARED_DIR) + "/meshes/ict_neutral.obj";
  if (!std::filesystem::exists(path)) GTEST_SKIP() << path << " is not present";
  const Mesh ict = LoadMesh(path);  // centimetres, detected and scaled to mm
  const face::MuscleRig rig = face::LoadMuscleRig(DefaultRigPath());
  LandmarkPairs pairs;
  const face::MuscleRig moved = TransferRigToMesh(rig, DefaultFace(), ict, &pairs);
  std::printf("%zu landmark pairs, scale %.3f\n", pairs.source_mm.size(), pairs.scale);
  moved.Validate("transferred rig");
  const face::FaceModel model(ict, moved);
  int moving = 0;
  for (int d = 0; d < model.DofCount(); ++d) moving += !model.AffectedVertices(d).empty();
  EXPECT_EQ(moving, model.DofCount());  // every muscle and the jaw found skin to move
  // ICT has no eyeballs: the fitted static spheres pin none of its skin (warped blindly they
  // pinned 455 eyelid and crease vertices, and the sheared creases folded in joy and anger).
  int pinned = 0;
  for (const auto& p : ict.positions_mm) pinned += face::IsStatic(moved, p);
  EXPECT_EQ(pinned, 0);
  const std::vector<float>& jaw_weight = model.JawWeights();
  for (const auto& [name, dofs] : SixExpressions(moved)) {
    std::vector<Eigen::Vector3f> p;
    model.DeformGeometric(dofs, &p);
    const std::vector<int> folds = InvertedTriangles(ict, p, name);
    for (int i : folds) {
      const auto& t = ict.triangles[i];
      std::printf("  %s: inverted triangle %d at (%.1f %.1f %.1f) mm, jaw weights %.2f %.2f %.2f\n", name.c_str(), i,
                  ict.positions_mm[t(0)].x(), ict.positions_mm[t(0)].y(), ict.positions_mm[t(0)].z(), jaw_weight[t(0)],
                  jaw_weight[t(1)], jaw_weight[t(2)]);
    }
    std::printf("%-9s inverted triangles: %zu of %d\n", name.c_str(), folds.size(), ict.TriangleCount());
    EXPECT_TRUE(folds.empty()) << name;
    double max_move = 0;
    for (size_t i = 0; i < p.size(); ++i)
      max_move = std::max(max_move, static_cast<double>((p[i] - ict.positions_mm[i]).norm()));
    EXPECT_GT(max_move, 1.0) << name;  // the expression does something
    EXPECT_LT(max_move, 40.0) << name;
  }
  // The jaw alone across its whole range.
  for (int step = 1; step <= 4; ++step) {
    std::vector<double> dofs(model.DofCount(), 0.0);
    dofs[model.JawDof()] = model.DofMax(model.JawDof()) * step / 4;
    std::vector<Eigen::Vector3f> p;
    model.DeformGeometric(dofs, &p);
    EXPECT_TRUE(InvertedTriangles(ict, p, "jaw").empty()) << "jaw at " << dofs.back() << " rad";
  }
}

TEST(RigTransfer, RejectsBadInput) {
  const face::MuscleRig rig = face::LoadMuscleRig(DefaultRigPath());
  EXPECT_THROW(TransferRig(rig, {Eigen::Vector3d::Zero()}, {Eigen::Vector3d::Zero()}), Error);
  EXPECT_THROW(FindLandmarkPairs(Mesh{}, DefaultFace()), Error);
  LandmarkPairOptions bad;
  bad.grid_step_mm = -1;
  EXPECT_THROW(FindLandmarkPairs(DefaultFace(), DefaultFace(), bad), Error);
  // A grid step so fine it would cast millions of rays over the mesh is refused, not run for hours.
  LandmarkPairOptions fine;
  fine.grid_step_mm = 0.01;
  std::string why;
  EXPECT_FALSE(fine.IsValid(&why));
  EXPECT_NE(why.find("grid_step_mm"), std::string::npos) << why;
  EXPECT_TRUE(LandmarkPairOptions{}.IsValid(&why)) << why;
  // A flat square far from anything face-like: too few rays hit its "front".
  Mesh tiny;
  tiny.positions_mm = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
  tiny.triangles = {{0, 1, 2}};
  EXPECT_THROW(FindLandmarkPairs(DefaultFace(), tiny), Error);  // flat: no depth
}

}  // namespace
}  // namespace facecap::perform
