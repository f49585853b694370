#include <gtest/gtest.h>

#include <cmath>

#include "facecap/core/error.h"
#include "facecap/core/mesh_io.h"
#include "facecap/face/expressions.h"
#include "facecap/face/face_model.h"
#include "facecap/face/landmarks.h"
#include "facecap/face/tissue_model.h"

namespace facecap::face {
namespace {

const std::string kAssets = std::string(FACECAP_SOURCE_DIR) + "/assets";

// A coarse, quick default face model shared by the tests.
const FaceModel& Model() {
  static const FaceModel model(LoadMesh(kAssets + "/faces/default_face.obj", {MeshUnits::kMillimetres}),
                               LoadMuscleRig(kAssets + "/rigs/default_rig.json"));
  return model;
}
const std::vector<Expression>& Expressions() {
  static const std::vector<Expression> e = LoadExpressions(kAssets + "/expressions/universal.json");
  return e;
}

TEST(Expressions, SixUniversalExpressionsMovePlausibly) {
  ASSERT_EQ(Expressions().size(), 6u);
  for (const char* name : {"joy", "sadness", "anger", "fear", "disgust", "surprise"}) {
    const Expression& e = FindExpression(Expressions(), name);
    const std::vector<double> dofs = ExpressionDofs(Model().rig(), e, 1.0);
    std::vector<Eigen::Vector3f> p;
    Model().DeformGeometric(dofs, &p);
    float max_mm = 0;
    for (int v = 0; v < Model().rest().VertexCount(); ++v)
      max_mm = std::max(max_mm, (p[v] - Model().rest().positions_mm[v]).norm());
    EXPECT_GT(max_mm, 2.0f) << name;   // visibly moves
    EXPECT_LT(max_mm, 40.0f) << name;  // millimetres, not metres
  }
  EXPECT_THROW(FindExpression(Expressions(), "boredom"), Error);
}

TEST(Expressions, IntensityScalesAndBlends) {
  const MuscleRig& rig = Model().rig();
  const Expression& joy = FindExpression(Expressions(), "joy");
  const int zyg = rig.FindMuscle("zygomatic_major_l");
  EXPECT_DOUBLE_EQ(ExpressionDofs(rig, joy, 0.5)[zyg], 0.5);
  EXPECT_DOUBLE_EQ(ExpressionDofs(rig, joy, 3.0)[zyg], 1.0);  // clamped to the range
  EXPECT_DOUBLE_EQ(ExpressionDofs(rig, joy, 0.0)[zyg], 0.0);
  const Expression& surprise = FindExpression(Expressions(), "surprise");
  const std::vector<double> blend = BlendExpressions(rig, {{&joy, 0.5}, {&surprise, 0.5}});
  EXPECT_DOUBLE_EQ(blend[zyg], 0.5);
  EXPECT_DOUBLE_EQ(blend[rig.FindMuscle("frontalis_outer_l")], 0.5);
  EXPECT_THROW(ExpressionDofs(rig, joy, -1.0), Error);
  Expression bad{"bad", {{"no_such_muscle", 1.0}}};
  EXPECT_THROW(ExpressionDofs(rig, bad, 1.0), Error);
}

TEST(Expressions, EstimateFindsTheNearestWithConfidence) {
  const MuscleRig& rig = Model().rig();
  for (const Expression& e : Expressions()) {
    const ExpressionEstimate est = EstimateExpression(rig, Expressions(), ExpressionDofs(rig, e, 0.7));
    EXPECT_EQ(est.name, e.name);
    EXPECT_NEAR(est.intensity, 0.7, 0.05) << e.name;
    EXPECT_GT(est.confidence, 0.5) << e.name;
  }
  const ExpressionEstimate rest = EstimateExpression(rig, Expressions(), Model().RestDofs());
  EXPECT_EQ(rest.name, "neutral");
  EXPECT_NEAR(rest.confidence, 1.0, 1e-9);
  // An even blend of two is less certain than either alone.
  const std::vector<double> mix = BlendExpressions(
      rig, {{&FindExpression(Expressions(), "joy"), 0.5}, {&FindExpression(Expressions(), "sadness"), 0.5}});
  const ExpressionEstimate m = EstimateExpression(rig, Expressions(), mix);
  EXPECT_LT(m.confidence,
            EstimateExpression(rig, Expressions(), ExpressionDofs(rig, Expressions()[0], 0.7)).confidence);
  EXPECT_THROW(EstimateExpression(rig, Expressions(), {1.0}), Error);
}

TEST(Tissue, RestIsEquilibriumExactly) {
  TissueModel tissue(Model());
  tissue.SetDofs(Model().RestDofs());
  const TissueFrameSummary s = tissue.StepFrame();
  EXPECT_EQ(s.residual_force, 0.0);
  EXPECT_EQ(tissue.positions_mm(), Model().rest().positions_mm);
  EXPECT_GE(tissue.SubstepsPerFrame(), 1);
}

TEST(Tissue, ConstantLoadConvergesAndEnergyNeverGrows) {
  TissueModel tissue(Model());
  const Expression& joy = FindExpression(Expressions(), "joy");
  tissue.SetDofs(ExpressionDofs(Model().rig(), joy, 1.0));
  double energy = tissue.Energy();
  const double initial_residual = tissue.ResidualForce();
  int growth = 0, settled_at = -1, settle_frames = 0;
  double peak_kinetic = 0;
  std::vector<Eigen::Vector3f> at_frame_30;
  // Dynamics while the smile rises, then (held for settle_after_frames) the static settle.
  for (int frame = 0; frame < 160; ++frame) {
    tissue.SetDofs(ExpressionDofs(Model().rig(), joy, 1.0));  // the same DOFs again: still held
    const TissueFrameSummary s = tissue.StepFrame();
    peak_kinetic = std::max(peak_kinetic, s.kinetic_energy);
    settle_frames += s.settling;
    if (frame < TissueOptions().settle_after_frames) {
      EXPECT_FALSE(s.settling) << frame;
    }
    if (frame == 29) at_frame_30 = tissue.positions_mm();
    const double e = tissue.Energy();
    if (e > energy + 1e-6 * std::abs(energy) + 1e-3) ++growth;
    energy = e;
    if (settled_at < 0 && s.residual_force < 1e-4 * initial_residual) settled_at = frame + 1;
  }
  EXPECT_EQ(growth, 0);  // over all 160 frames, dynamic and settle
  EXPECT_GT(settle_frames, 0);
  // The residual force falls to 1e-4 of its start (was 5e-3 in 600 frames with dynamics alone).
  EXPECT_GT(settled_at, 0) << "residual " << tissue.ResidualForce() / initial_residual << " of its start";
  EXPECT_LT(tissue.ResidualForce(), 1e-4 * initial_residual);
  EXPECT_EQ(tissue.StepFrame().kinetic_energy, 0.0);  // settled: at rest
  EXPECT_GT(peak_kinetic, 0.0);                       // the face moved dynamically on the way
  // The face followed the contraction frame by frame: by frame 30 the corner was well on its way.
  const int corner = LoadLandmarks(kAssets + "/faces/default_face_landmarks.json").Get("mouth_l").vertex;
  const float dy = tissue.positions_mm()[corner].y() - Model().rest().positions_mm[corner].y();
  EXPECT_GT(dy, 1.0f);
  EXPECT_LT(dy, 20.0f);
  EXPECT_GT(at_frame_30[corner].y() - Model().rest().positions_mm[corner].y(), 0.3f * dy);
  // Changing the DOFs returns to the dynamic integrator.
  tissue.SetDofs(ExpressionDofs(Model().rig(), joy, 0.5));
  EXPECT_FALSE(tissue.StepFrame().settling);
}

// Held loads reach a static equilibrium: the residual force falls to 1e-4 of its start with
// SolveStatic, the energy falls, and the skin stays within millimetres of the geometric mode. (Every
// expression and the jaw across its range are settled, more coarsely, in tissue_folds_test.cc.)
TEST(Tissue, HeldLoadsSettleToEquilibrium) {
  std::vector<double> open = Model().RestDofs();
  open[Model().JawDof()] = Model().DofMax(Model().JawDof());
  const std::vector<std::pair<std::string, std::vector<double>>> loads = {
      {"surprise", ExpressionDofs(Model().rig(), FindExpression(Expressions(), "surprise"), 1.0)}, {"jaw open", open}};
  TissueModel tissue(Model());
  std::vector<Eigen::Vector3f> geometric;
  for (const auto& [name, dofs] : loads) {
    tissue.Reset();
    tissue.SetDofs(dofs);
    const double initial_residual = tissue.ResidualForce();
    const double initial_energy = tissue.Energy();
    const TissueSettleSummary s = tissue.SolveStatic(200, 1e-4 * initial_residual);
    EXPECT_TRUE(s.converged) << name << ": " << s.message;
    EXPECT_LT(s.final_cost, 1e-4 * initial_residual) << name;
    EXPECT_LT(tissue.Energy(), initial_energy) << name;
    Model().DeformGeometric(dofs, &geometric);
    float worst_mm = 0;
    for (int v = 0; v < Model().rest().VertexCount(); ++v)
      worst_mm = std::max(worst_mm, (tissue.positions_mm()[v] - geometric[v]).norm());
    EXPECT_LT(worst_mm, 15.0f) << name;  // millimetres from the geometric mode, not centimetres
  }
}

// SetDofs updates the held forces by the change of the muscle loads, the skull anchors and the
// jaw-carried skin reference instead of a new force pass: the result matches a fresh pass.
TEST(Tissue, ChangedDofsUpdateTheHeldForcesExactly) {
  TissueModel tissue(Model());
  std::vector<double> dofs = ExpressionDofs(Model().rig(), FindExpression(Expressions(), "joy"), 0.6);
  tissue.SetDofs(dofs);
  for (int frame = 0; frame < 10; ++frame) tissue.StepFrame();  // leaves the forces at pos_ held
  EXPECT_EQ(tissue.HeldForceDrift(), 0.0);
  for (int change = 0; change < 3; ++change) {
    dofs = ExpressionDofs(Model().rig(), FindExpression(Expressions(), change == 1 ? "anger" : "surprise"), 0.9);
    dofs[Model().JawDof()] = 0.05 * (change + 1);
    tissue.SetDofs(dofs);
    const double fresh = tissue.RecomputedResidualForce();
    EXPECT_GT(fresh, 1.0) << change;                             // a real change of load
    EXPECT_LT(tissue.HeldForceDrift(), 1e-4 * fresh) << change;  // node by node
    EXPECT_NEAR(tissue.ResidualForce(), fresh, 1e-4 * fresh) << change;
    tissue.StepFrame();
  }
}

TEST(Tissue, ExtremeContractionsStayFinite) {
  TissueModel tissue(Model());
  std::vector<double> dofs(Model().DofCount(), 1e6);  // far beyond every range (clamped)
  tissue.SetDofs(dofs);
  for (int frame = 0; frame < 30; ++frame) {
    const TissueFrameSummary s = tissue.StepFrame();
    ASSERT_TRUE(s.finite);
  }
  float max_mm = 0;
  for (int v = 0; v < Model().rest().VertexCount(); ++v) {
    ASSERT_TRUE(tissue.positions_mm()[v].allFinite());
    max_mm = std::max(max_mm, (tissue.positions_mm()[v] - Model().rest().positions_mm[v]).norm());
  }
  EXPECT_LT(max_mm, 100.0f);
  // Alternating the extremes every frame does not pump energy in without bound.
  for (int frame = 0; frame < 30; ++frame) {
    std::vector<double> d(Model().DofCount(), frame % 2 ? 1.0 : 0.0);
    tissue.SetDofs(d);
    ASSERT_TRUE(tissue.StepFrame().finite);
  }
  EXPECT_LT(tissue.Energy(), 1e9);
  TissueOptions bad;
  bad.damping_per_s = 0;
  EXPECT_THROW(TissueModel(Model(), bad), Error);
  bad = TissueOptions();
  bad.k_volume = -1;
  EXPECT_THROW(TissueModel(Model(), bad), Error);
  bad = TissueOptions();
  bad.k_bend = std::nan("");
  EXPECT_THROW(TissueModel(Model(), bad), Error);
  bad = TissueOptions();
  bad.area_floor = 1.0;  // rest (s = 1) must lie above the floor, or rest is no equilibrium
  EXPECT_THROW(TissueModel(Model(), bad), Error);
  bad = TissueOptions();
  bad.k_area = -1;
  EXPECT_THROW(TissueModel(Model(), bad), Error);
  bad = TissueOptions();
  bad.k_smooth = std::nan("");
  EXPECT_THROW(TissueModel(Model(), bad), Error);
  bad = TissueOptions();
  bad.k_dermis_offset = -1;
  EXPECT_THROW(TissueModel(Model(), bad), Error);
}

TEST(Tissue, JawRotatesTheSkullAndTheChinFollows) {
  TissueModel tissue(Model());
  std::vector<double> dofs = Model().RestDofs();
  dofs[Model().JawDof()] = 0.25;
  tissue.SetDofs(dofs);
  tissue.Settle(400, 1e-2);
  const auto lm = LoadLandmarks(kAssets + "/faces/default_face_landmarks.json");
  const int chin = lm.Get("chin").vertex, forehead = lm.Get("forehead").vertex;
  std::vector<Eigen::Vector3f> geometric;
  Model().DeformGeometric(dofs, &geometric);
  EXPECT_LT(tissue.positions_mm()[chin].y(), Model().rest().positions_mm[chin].y() - 10.0f);
  // The skin over the jaw follows most of the way the rigid (geometric) rotation takes it.
  const float tissue_mm = (tissue.positions_mm()[chin] - Model().rest().positions_mm[chin]).norm();
  const float geometric_mm = (geometric[chin] - Model().rest().positions_mm[chin]).norm();
  EXPECT_GT(tissue_mm, 0.6f * geometric_mm);
  EXPECT_LT(tissue_mm, 1.1f * geometric_mm);
  EXPECT_LT((tissue.positions_mm()[forehead] - Model().rest().positions_mm[forehead]).norm(), 0.1f);
}

}  // namespace
}  // namespace facecap::face
