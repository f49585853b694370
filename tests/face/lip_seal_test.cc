// Issue 12, session 8: the jaw arc (the lips sealed over an open jaw, `orbicularis_oris_seal`) and the
// commissures' jaw weight (Jaw::corner_weight), both opt-in (DefaultRigOptions, default_seal.json).
#include <gtest/gtest.h>

#include <cmath>

#include "facecap/core/error.h"
#include "facecap/core/mesh_io.h"
#include "facecap/face/default_rig.h"
#include "facecap/face/face_model.h"
#include "facecap/face/landmarks.h"
#include "facecap/face/muscle_models.h"
#include "facecap/face/muscle_rig.h"

#include "default_face_assets.h"

namespace facecap::face {
namespace {

using testing::F;
using testing::InvertedTriangles;

constexpr double kPi = 3.14159265358979323846;

const FaceModel& SealModel() {
  static const FaceModel model(F().mesh, MakeDefaultRig(F().mesh, F().landmarks, {-1.0, true}));
  return model;
}

// Position of landmark `name`'s vertex for the DOFs.
Eigen::Vector3f At(const FaceModel& m, const std::vector<double>& dofs, const std::string& landmark) {
  std::vector<Eigen::Vector3f> out;
  m.DeformVertices(dofs, {F().landmarks.Get(landmark).vertex}, &out);
  return out[0];
}

TEST(LipSeal, TheDefaultRigIsUnchangedAndTheSealRigAppendsOneDof) {
  const MuscleRig plain = MakeDefaultRig(F().mesh, F().landmarks);
  EXPECT_EQ(MuscleRigToJsonText(plain), MuscleRigToJsonText(MakeDefaultRig(F().mesh, F().landmarks, {})));
  EXPECT_EQ(plain.jaw.corner_radius_mm, 0.0);
  const MuscleRig& seal = SealModel().rig();
  ASSERT_EQ(seal.muscles.size(), plain.muscles.size() + 1);
  for (size_t k = 0; k < plain.muscles.size(); ++k) EXPECT_EQ(seal.muscles[k].name, plain.muscles[k].name);
  EXPECT_EQ(seal.muscles.back().name, "orbicularis_oris_seal");
  EXPECT_EQ(seal.muscles.back().type, MuscleType::kJawArc);
  // The committed file is what make-face --seal-rig writes (the landmark file keeps 3 decimals).
  const MuscleRig committed = LoadMuscleRig(std::string(FACECAP_SOURCE_DIR) + "/assets/rigs/default_seal.json");
  ASSERT_EQ(committed.muscles.size(), seal.muscles.size());
  for (size_t k = 0; k < seal.muscles.size(); ++k) {
    EXPECT_EQ(committed.muscles[k].name, seal.muscles[k].name);
    EXPECT_EQ(committed.muscles[k].type, seal.muscles[k].type);
    EXPECT_NEAR(committed.muscles[k].falloff_end_mm, seal.muscles[k].falloff_end_mm, 0.01) << seal.muscles[k].name;
  }
  EXPECT_NEAR(committed.muscles.back().arc_angle_rad, seal.muscles.back().arc_angle_rad, 1e-6);
  EXPECT_EQ(committed.jaw.corner_radius_mm, 0.0);
}

TEST(LipSeal, LiftsTheLowerLipBackOverAnOpenJaw) {
  const FaceModel& m = SealModel();
  const int seal = m.FindDof("orbicularis_oris_seal"), jaw = m.JawDof();
  ASSERT_GE(seal, 0);
  const std::vector<double> rest = m.RestDofs();
  std::vector<double> sealed = rest, open = rest, open_sealed = rest;
  sealed[seal] = 1.0;
  open[jaw] = m.DofMax(jaw);
  open_sealed[jaw] = m.DofMax(jaw);
  open_sealed[seal] = 1.0;
  const Eigen::Vector3f lip0 = At(m, rest, "lower_lip"), chin0 = At(m, rest, "chin");
  // Alone: the lower lip up (and forward), the upper lip and the forehead still.
  const Eigen::Vector3f lift = At(m, sealed, "lower_lip") - lip0;
  EXPECT_GT(lift.y(), 15.0f);
  EXPECT_GT(lift.z(), 0.0f);
  EXPECT_LT((At(m, sealed, "upper_lip") - At(m, rest, "upper_lip")).norm(), 0.5f);
  EXPECT_EQ((At(m, sealed, "forehead") - At(m, rest, "forehead")).norm(), 0.0f);
  EXPECT_LT((At(m, sealed, "chin") - chin0).norm(), 0.3f * lift.norm());  // fades down the chin
  // With the jaw open: the lips close (the lip's edge back but for the condyle's glide, 20 mm/rad,
  // its outer face most of the way), the chin stays down.
  const float lip_open = (At(m, open, "lower_lip") - lip0).norm();
  const float chin_open = (At(m, open, "chin") - chin0).norm();
  const Eigen::Vector3f edge0 = At(m, rest, "lower_lip_inner");
  EXPECT_GT(lip_open, 40.0f);
  EXPECT_LT((At(m, open_sealed, "lower_lip_inner") - edge0).norm(),
            0.25f * (At(m, open, "lower_lip_inner") - edge0).norm());
  EXPECT_LT((At(m, open_sealed, "lower_lip") - lip0).norm(), 0.4f * lip_open);
  EXPECT_GT((At(m, open_sealed, "chin") - chin0).norm(), 0.8f * chin_open);
  // Nothing folds while the seal does not pass the jaw's opening (alone, with the jaw shut, it pushes
  // the lower lip up through the upper one, as ICT's mouthClose shape does on its own).
  std::vector<Eigen::Vector3f> p;
  for (double c : {0.25, 0.5, 1.0}) {
    std::vector<double> d = rest;
    d[seal] = c;
    d[jaw] = c * m.DofMax(jaw);
    m.DeformGeometric(d, &p);
    EXPECT_EQ(InvertedTriangles(F().mesh, p), 0) << "seal " << c;
    d[jaw] = m.DofMax(jaw);
    m.DeformGeometric(d, &p);
    EXPECT_EQ(InvertedTriangles(F().mesh, p), 0) << "seal " << c << ", jaw open";
  }
}

TEST(LipSeal, TheArcFadesFromTheSlitAndTheJacobianIsExact) {
  const FaceModel& m = SealModel();
  const Muscle& seal = m.rig().muscles.back();
  const Jaw& jaw = m.rig().jaw;
  // On the slit: the full angle about the hinge (distance from the hinge kept).
  const Eigen::Vector3f on_slit = jaw.mouth_centre_mm - Eigen::Vector3f(0, 0.5f, 0);
  const Eigen::Vector3f moved = on_slit + JawArcDisplacement(seal, jaw, on_slit);
  EXPECT_NEAR((moved - jaw.hinge_mm).norm(), (on_slit - jaw.hinge_mm).norm(), 1e-3);
  EXPECT_GT(moved.y(), on_slit.y());
  // Zero at and beyond the reach, small just inside it (no crease: (1 - d/reach)^2).
  const Eigen::Vector3f down(0, -1, 0);
  EXPECT_EQ(JawArcDisplacement(seal, jaw, jaw.mouth_centre_mm + static_cast<float>(seal.falloff_end_mm) * down).norm(),
            0.0f);
  EXPECT_LT(
      JawArcDisplacement(seal, jaw, jaw.mouth_centre_mm + static_cast<float>(0.99 * seal.falloff_end_mm) * down).norm(),
      0.01f);
  EXPECT_EQ(MuscleDisplacement(seal, on_slit).norm(), 0.0f);  // needs the jaw
  EXPECT_NEAR(JawSlitDistance(jaw, jaw.mouth_centre_mm + Eigen::Vector3f(0, -3, 4)), 5.0, 1e-4);
  // The Jacobian's seal column against finite differences, with the jaw open.
  const int k = m.FindDof("orbicularis_oris_seal");
  std::vector<double> d = m.RestDofs();
  d[m.JawDof()] = 0.3;
  d[k] = 0.4;
  const std::vector<int> ids = {F().landmarks.Get("lower_lip").vertex, F().landmarks.Get("chin").vertex};
  const Eigen::MatrixXd J = m.Jacobian(d, ids);
  std::vector<Eigen::Vector3f> a, b;
  std::vector<double> hi = d, lo = d;
  hi[k] += 1e-3;
  lo[k] -= 1e-3;
  m.DeformVertices(hi, ids, &a);
  m.DeformVertices(lo, ids, &b);
  for (size_t i = 0; i < ids.size(); ++i)
    EXPECT_LT((J.block<3, 1>(3 * i, k) - ((a[i] - b[i]) / 2e-3f).cast<double>()).norm(), 0.05) << i;
}

TEST(LipSeal, JsonWarpAndBadFields) {
  const MuscleRig rig = SealModel().rig();
  const std::string text = MuscleRigToJsonText(rig);
  EXPECT_NE(text.find("\"jaw_arc\""), std::string::npos);
  const MuscleRig back = MuscleRigFromJsonText(text, "seal.json");
  ASSERT_EQ(back.muscles.size(), rig.muscles.size());
  EXPECT_EQ(back.muscles.back().type, MuscleType::kJawArc);
  EXPECT_EQ(back.muscles.back().mask, MuscleMask::kLowerLip);
  EXPECT_NEAR(back.muscles.back().arc_angle_rad, rig.jaw.max_angle_rad, 1e-6);
  EXPECT_NEAR(back.muscles.back().falloff_end_mm, rig.muscles.back().falloff_end_mm, 1e-3);
  // WarpRig: the reach scales with the mouth's width, the angle is kept.
  const MuscleRig twice = WarpRig(rig, [](const Eigen::Vector3f& p) { return Eigen::Vector3f(2.0f * p); });
  EXPECT_NEAR(twice.muscles.back().falloff_end_mm, 2.0 * rig.muscles.back().falloff_end_mm, 1e-3);
  EXPECT_NEAR(twice.muscles.back().arc_angle_rad, rig.muscles.back().arc_angle_rad, 1e-9);
  auto fails_with = [&](const std::function<void(Muscle*)>& edit, const std::string& field) {
    MuscleRig bad = rig;
    edit(&bad.muscles.back());
    try {
      bad.Validate("seal.json");
      ADD_FAILURE() << "no error for " << field;
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find(field), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find("orbicularis_oris_seal"), std::string::npos) << e.what();
    }
  };
  fails_with([](Muscle* m) { m->arc_angle_rad = 0; }, "angle_deg");
  fails_with([](Muscle* m) { m->arc_angle_rad = 1.2; }, "angle_deg");
  fails_with([](Muscle* m) { m->falloff_end_mm = 0; }, "falloff_end_mm");
  fails_with([](Muscle* m) { m->mask = MuscleMask::kNone; }, "mask");
  fails_with([](Muscle* m) { m->mask = MuscleMask::kUpperLip; }, "mask");
  fails_with([](Muscle* m) { m->max_contraction = 1.5; }, "range");
  // A file missing the angle names it.
  std::string missing = text;
  missing.replace(missing.find("\"angle_deg\""), 11, "\"angle_xxx\"");
  EXPECT_THROW(MuscleRigFromJsonText(missing, "seal.json"), Error);
}

TEST(Commissure, TheCornersFollowTheJawByTheirWeight) {
  MuscleRig rig = MakeDefaultRig(F().mesh, F().landmarks, {0.5, false});
  const Jaw& jaw = rig.jaw;
  ASSERT_GT(jaw.corner_radius_mm, 0.0);
  EXPECT_NEAR(jaw.corner_radius_mm, 0.5 * jaw.mouth_half_width_mm, 1e-9);
  Jaw sharp = jaw;
  sharp.corner_radius_mm = 0.0;
  // At a corner: exactly its weight; beyond the radius: the sharp divide's; between: in between.
  EXPECT_FLOAT_EQ(JawMouthWeight(jaw, jaw.corner_l_mm), 0.5f);
  EXPECT_FLOAT_EQ(JawMouthWeight(jaw, jaw.corner_r_mm), 0.5f);
  for (const Eigen::Vector3f& p :
       {Eigen::Vector3f(jaw.mouth_centre_mm + Eigen::Vector3f(0, -3, 0)), F().landmarks.Position("chin"),
        F().landmarks.Position("upper_lip"), Eigen::Vector3f(jaw.corner_l_mm + Eigen::Vector3f(0, 0, 15))})
    EXPECT_EQ(JawMouthWeight(jaw, p), JawMouthWeight(sharp, p));
  const Eigen::Vector3f below =
      jaw.corner_l_mm + Eigen::Vector3f(0, -0.5f * static_cast<float>(jaw.corner_radius_mm), 0);
  EXPECT_GT(JawMouthWeight(jaw, below), 0.5f);
  EXPECT_LT(JawMouthWeight(jaw, below), JawMouthWeight(sharp, below) + 1e-6f);
  // The JSON keeps the fields; a rig without them writes none; WarpRig scales the radius.
  const std::string text = MuscleRigToJsonText(rig);
  EXPECT_NE(text.find("corner_weight"), std::string::npos);
  const Jaw back = MuscleRigFromJsonText(text, "c.json").jaw;
  EXPECT_NEAR(back.corner_weight, 0.5, 1e-9);
  EXPECT_NEAR(back.corner_radius_mm, jaw.corner_radius_mm, 1e-3);
  EXPECT_LT((back.corner_r_mm - jaw.corner_r_mm).norm(), 1e-3f);
  EXPECT_EQ(MuscleRigToJsonText(MakeDefaultRig(F().mesh, F().landmarks)).find("corner_weight"), std::string::npos);
  const MuscleRig twice = WarpRig(rig, [](const Eigen::Vector3f& p) { return Eigen::Vector3f(2.0f * p); });
  EXPECT_NEAR(twice.jaw.corner_radius_mm, 2.0 * jaw.corner_radius_mm, 1e-3);
  EXPECT_TRUE(twice.jaw.corner_l_mm.isApprox(2.0f * jaw.corner_l_mm));
  // Bad values are named.
  MuscleRig bad = rig;
  bad.jaw.corner_weight = 1.5;
  EXPECT_THROW(bad.Validate("c.json"), Error);
  bad = rig;
  bad.jaw.corner_radius_mm = -1;
  EXPECT_THROW(bad.Validate("c.json"), Error);
  bad = rig;
  bad.jaw.corner_l_mm.x() = std::nanf("");
  try {
    bad.Validate("c.json");
    ADD_FAILURE();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("corner_l_mm"), std::string::npos) << e.what();
  }
  // On the default face it does not fold the mouth across the jaw's range.
  const FaceModel model(F().mesh, rig);
  std::vector<Eigen::Vector3f> p;
  for (double deg : {10.0, 20.0, 28.0}) {
    std::vector<double> d = model.RestDofs();
    d[model.JawDof()] = deg * kPi / 180;
    model.DeformGeometric(d, &p);
    EXPECT_EQ(InvertedTriangles(F().mesh, p), 0) << deg << " deg";
  }
}

}  // namespace
}  // namespace facecap::face
