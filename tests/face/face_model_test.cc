#include "facecap/face/face_model.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <filesystem>
#include <fstream>

#include "facecap/core/error.h"
#include "facecap/core/mesh_io.h"
#include "facecap/face/default_rig.h"
#include "facecap/face/expressions.h"
#include "facecap/face/muscle_models.h"

#include "default_face_assets.h"

namespace facecap::face {
namespace {

using testing::InvertedTriangles;

constexpr double kPi = 3.14159265358979323846;

// A flat 201 x 201 grid in z = 0, 0.5 mm apart, centred at the origin.
Mesh FlatGrid(int n = 101, float step = 1.0f) {
  Mesh m;
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) m.positions_mm.emplace_back((i - n / 2) * step, (j - n / 2) * step, 0.0f);
  for (int j = 0; j + 1 < n; ++j)
    for (int i = 0; i + 1 < n; ++i) {
      const int a = j * n + i;
      m.triangles.emplace_back(a, a + 1, a + n + 1);
      m.triangles.emplace_back(a, a + n + 1, a + n);
    }
  return m;
}

// A rig on the flat grid: one linear muscle from (-30,0,-5) to (0,0,0), one sphincter at (20,20),
// a jaw hinged at (0, 0, -50) about +X with its region below y = -20.
MuscleRig TestRig() {
  MuscleRig rig;
  rig.name = "test";
  Muscle lin;
  lin.name = "lin";
  lin.bone_mm = Eigen::Vector3f(-30, 0, -5);
  lin.insertion_mm = Eigen::Vector3f(0, 0, 0);
  lin.zone_half_angle_rad = 30 * kPi / 180;
  lin.falloff_start_mm = 20;
  lin.falloff_end_mm = 40;
  lin.strength_mm = 5;
  rig.muscles.push_back(lin);
  Muscle sph;
  sph.name = "sph";
  sph.type = MuscleType::kSphincter;
  sph.centre_mm = Eigen::Vector3f(20, 20, 0);
  sph.semi_axes_mm = Eigen::Vector3f(12, 8, 10);
  sph.squeeze = 0.4;
  sph.pucker_mm = 2;
  rig.muscles.push_back(sph);
  rig.jaw.hinge_mm = Eigen::Vector3f(0, 0, -50);
  rig.jaw.axis = Eigen::Vector3f::UnitX();
  rig.jaw.mouth_centre_mm = Eigen::Vector3f(0, -20, 0);
  rig.jaw.slit_blend_mm = 0.5;
  rig.jaw.blend_growth = 0.0;
  rig.jaw.neck_point_mm = Eigen::Vector3f(0, -200, 0);
  rig.jaw.neck_blend_mm = 5;
  return rig;
}

TEST(LinearMuscle, OutsideZoneDoesNotMove) {
  const Muscle m = TestRig().muscles[0];
  EXPECT_EQ(LinearMuscleDisplacement(m, Eigen::Vector3f(-30, 30, 0)).norm(), 0.0f);  // 80 deg off axis
  EXPECT_EQ(LinearMuscleDisplacement(m, Eigen::Vector3f(15, 0, 0)).norm(), 0.0f);    // beyond falloff_end
  EXPECT_EQ(LinearMuscleDisplacement(m, Eigen::Vector3f(-30, 0, -5)).norm(), 0.0f);  // at the bone
  // A grid vertex outside the zone keeps its rest position exactly under full contraction.
  FaceModel model(FlatGrid(), TestRig());
  std::vector<double> dofs = model.RestDofs();
  dofs[0] = 1.0;
  std::vector<Eigen::Vector3f> p;
  model.DeformGeometric(dofs, &p);
  const std::vector<int>& affected = model.AffectedVertices(0);
  int moved_outside = 0;
  for (int v = 0; v < model.rest().VertexCount(); ++v)
    if (!std::binary_search(affected.begin(), affected.end(), v) && p[v] != model.rest().positions_mm[v])
      ++moved_outside;
  EXPECT_EQ(moved_outside, 0);
  EXPECT_GT(affected.size(), 100u);
}

TEST(LinearMuscle, PullsTowardTheBoneWithKnownMagnitude) {
  const Muscle m = TestRig().muscles[0];
  // On the axis at the falloff start: angular factor 1, radial factor 1 -> exactly strength_mm.
  const Eigen::Vector3f axis = (m.insertion_mm - m.bone_mm).normalized();
  const Eigen::Vector3f p = m.bone_mm + 20.0f * axis;
  const Eigen::Vector3f d = LinearMuscleDisplacement(m, p);
  EXPECT_NEAR(d.norm(), 5.0f, 1e-4f);
  EXPECT_NEAR(d.normalized().dot(-axis), 1.0f, 1e-5f);
  // Off axis: the displacement points at the bone.
  const Eigen::Vector3f q(-5, 6, 0);
  const Eigen::Vector3f dq = LinearMuscleDisplacement(m, q);
  ASSERT_GT(dq.norm(), 0.1f);
  EXPECT_NEAR(dq.normalized().dot((m.bone_mm - q).normalized()), 1.0f, 1e-5f);
  // Halfway between falloff start and end, on the axis: cos(pi/4) * strength.
  EXPECT_NEAR(LinearMuscleDisplacement(m, m.bone_mm + 30.0f * axis).norm(), 5.0f * std::cos(kPi / 4), 1e-4f);
}

TEST(LinearMuscle, ContinuousAtTheZoneEdges) {
  const Muscle m = TestRig().muscles[0];
  const Eigen::Vector3f axis = (m.insertion_mm - m.bone_mm).normalized();
  // Radial edge: just inside falloff_end the displacement is ~0.
  EXPECT_LT(LinearMuscleDisplacement(m, m.bone_mm + 39.99f * axis).norm(), 0.01f);
  // Angular edge: rotate a point at distance 20 toward 30 degrees.
  const Eigen::Vector3f side = axis.cross(Eigen::Vector3f::UnitZ()).normalized();
  auto at_angle = [&](double deg) {
    const double a = deg * kPi / 180;
    return LinearMuscleDisplacement(m, m.bone_mm + 20.0f * (float(std::cos(a)) * axis + float(std::sin(a)) * side));
  };
  EXPECT_LT(at_angle(29.99).norm(), 0.01f);
  EXPECT_EQ(at_angle(30.01).norm(), 0.0f);
  // No jumps along a fine sweep across the whole zone.
  float worst = 0;
  for (double deg = 0; deg < 40; deg += 0.05) worst = std::max(worst, (at_angle(deg + 0.05) - at_angle(deg)).norm());
  EXPECT_LT(worst, 0.02f);
}

TEST(FaceModel, DisplacementGrowsMonotonicallyWithContraction) {
  FaceModel model(FlatGrid(), TestRig());
  const std::vector<int> ids = {model.AffectedVertices(0)[model.AffectedVertices(0).size() / 2]};
  double last = -1;
  for (double c = 0; c <= 1.0001; c += 0.1) {
    std::vector<double> dofs = model.RestDofs();
    dofs[0] = c;
    std::vector<Eigen::Vector3f> p;
    model.DeformVertices(dofs, ids, &p);
    const double disp = (p[0] - model.rest().positions_mm[ids[0]]).norm();
    EXPECT_GT(disp, last - 1e-9);
    last = disp;
  }
  EXPECT_GT(last, 0.01);
}

TEST(FaceModel, ZeroContractionIsRestExactlyAndClamps) {
  FaceModel model(FlatGrid(), TestRig());
  std::vector<Eigen::Vector3f> p;
  model.DeformGeometric(model.RestDofs(), &p);
  EXPECT_EQ(p, model.rest().positions_mm);
  // Contractions beyond the range act as the range's end.
  std::vector<double> over = model.RestDofs(), at_max = model.RestDofs();
  over[0] = 7.0;
  at_max[0] = 1.0;
  std::vector<Eigen::Vector3f> a, b;
  model.DeformGeometric(over, &a);
  model.DeformGeometric(at_max, &b);
  EXPECT_EQ(a, b);
  EXPECT_EQ(model.ClampDofs({-3, 0.5, 9})[0], 0.0);
  EXPECT_DOUBLE_EQ(model.ClampDofs({-3, 0.5, 9})[2], model.rig().jaw.max_angle_rad);
  EXPECT_THROW(model.DeformGeometric({0.1}, &p), Error);                  // wrong DOF count
  EXPECT_THROW(model.DeformVertices(model.RestDofs(), {-1}, &p), Error);  // bad vertex
}

TEST(Sphincter, MovesVerticesTowardItsCentre) {
  const Muscle m = TestRig().muscles[1];
  for (const Eigen::Vector3f& q :
       {Eigen::Vector3f(26, 20, 0), Eigen::Vector3f(20, 24, 0), Eigen::Vector3f(16, 17, 0)}) {
    const Eigen::Vector3f d = SphincterDisplacement(m, q);
    const Eigen::Vector3f in_plane(d.x(), d.y(), 0);
    EXPECT_GT(in_plane.normalized().dot((m.centre_mm - q).normalized()), 0.999f);
    EXPECT_GT(d.z(), 0.0f);  // pucker, out of the face
  }
  EXPECT_EQ(SphincterDisplacement(m, Eigen::Vector3f(33, 20, 0)).norm(), 0.0f);  // outside the ellipsoid
  // Exact value at (26, 20): rho = 0.5, f = 0.5625, in-plane offset 6 mm -> 0.4 * 0.5625 * 6.
  EXPECT_NEAR(SphincterDisplacement(m, Eigen::Vector3f(26, 20, 0)).x(), -0.4f * 0.5625f * 6.0f, 1e-5f);
  // Never past the centre even at full contraction.
  for (float x = 20.1f; x < 32; x += 0.3f) EXPECT_LT(SphincterDisplacement(m, {x, 20, 0}).x(), 0.0f);
  for (float x = 20.1f; x < 32; x += 0.3f) EXPECT_GT(x + SphincterDisplacement(m, {x, 20, 0}).x(), 20.0f);
}

// TestRig's jaw with the condyle's slide and the geodesic neck fade (from y <= -45 up over 15 mm).
MuscleRig SlidingJawRig() {
  MuscleRig rig = TestRig();
  rig.jaw.slide_mm_per_rad = Eigen::Vector3f(0, -3, 12);
  rig.jaw.neck_point_mm = Eigen::Vector3f(0, -45, 0);
  rig.jaw.neck_fade_mm = 15;
  return rig;
}

TEST(Jaw, RigidRegionPreservesDistancesAndUpperFaceStays) {
  FaceModel model(FlatGrid(), SlidingJawRig());
  std::vector<double> dofs = model.RestDofs();
  dofs[model.JawDof()] = 0.3;
  std::vector<Eigen::Vector3f> p;
  model.DeformGeometric(dofs, &p);
  std::vector<int> rigid, still;
  for (int v = 0; v < model.rest().VertexCount(); ++v) {
    if (model.JawWeights()[v] == 1.0f) rigid.push_back(v);
    if (model.JawWeights()[v] == 0.0f) still.push_back(v);
  }
  ASSERT_GT(rigid.size(), 1000u);
  ASSERT_GT(still.size(), 1000u);
  float worst = 0;
  for (size_t i = 0; i < rigid.size(); i += 37)
    for (size_t k = i + 1; k < rigid.size(); k += 53) {
      const float rest = (model.rest().positions_mm[rigid[i]] - model.rest().positions_mm[rigid[k]]).norm();
      worst = std::max(worst, std::abs((p[rigid[i]] - p[rigid[k]]).norm() - rest));
    }
  EXPECT_LT(worst, 1e-3f);
  for (int v : still) ASSERT_EQ(p[v], model.rest().positions_mm[v]);
  // The chin side moves down: the rotation about +X by +0.3 rad lowers points in front of the hinge.
  EXPECT_LT(p[rigid[0]].y(), model.rest().positions_mm[rigid[0]].y());
  // Rotation by exactly the known angle about the hinge, plus the hinge's slide, for a weight-1 vertex.
  const Eigen::Vector3f r = model.rest().positions_mm[rigid[0]] - model.rig().jaw.hinge_mm;
  const Eigen::Vector3f expected = model.rig().jaw.hinge_mm + 0.3f * Eigen::Vector3f(0, -3, 12) +
                                   Eigen::AngleAxisf(0.3f, Eigen::Vector3f::UnitX()) * r;
  EXPECT_LT((p[rigid[0]] - expected).norm(), 1e-3f);
  // The geodesic fade: 0 beyond the neck plane, 1 from 15 mm along the surface above it, smooth between.
  for (int v = 0; v < model.rest().VertexCount(); ++v) {
    const Eigen::Vector3f& q = model.rest().positions_mm[v];
    if (q.y() <= -45.0f) {
      ASSERT_EQ(model.JawWeights()[v], 0.0f);
    } else if (q.y() >= -29.5f && q.y() < -21.0f) {
      ASSERT_EQ(model.JawWeights()[v], 1.0f) << q.transpose();
    } else if (q.y() < -30.5f) {
      ASSERT_GT(model.JawWeights()[v], 0.0f);
    }
  }
}

TEST(FaceModel, AnalyticJacobianMatchesFiniteDifferences) {
  for (const MuscleRig& rig : {TestRig(), SlidingJawRig()}) {
    FaceModel model(FlatGrid(), rig);
    const std::vector<double> dofs = {0.4, 0.3, 0.1};
    std::vector<int> ids;
    for (int v = 0; v < model.rest().VertexCount(); v += 97) ids.push_back(v);
    const Eigen::MatrixXd J = model.Jacobian(dofs, ids);
    for (int k = 0; k < model.DofCount(); ++k) {
      std::vector<double> plus = dofs, minus = dofs;
      plus[k] += 1e-3;
      minus[k] -= 1e-3;
      std::vector<Eigen::Vector3f> a, b;
      model.DeformVertices(plus, ids, &a);
      model.DeformVertices(minus, ids, &b);
      for (size_t i = 0; i < ids.size(); ++i) {
        const Eigen::Vector3d fd = (a[i] - b[i]).cast<double>() / 2e-3;
        EXPECT_LT((fd - J.block<3, 1>(3 * i, k)).norm(), 2e-2 + 1e-3 * fd.norm())
            << "dof " << k << " vertex " << ids[i];
      }
    }
  }
}

TEST(FaceModel, DeformVerticesEqualsFullDeformation) {
  FaceModel model(FlatGrid(), TestRig());
  const std::vector<double> dofs = {0.7, 0.5, 0.2};
  std::vector<Eigen::Vector3f> all, some;
  model.DeformGeometric(dofs, &all);
  std::vector<int> ids = {0, 5000, 5050, 7000, 10200};
  model.DeformVertices(dofs, ids, &some);
  for (size_t i = 0; i < ids.size(); ++i) EXPECT_LT((all[ids[i]] - some[i]).norm(), 1e-5f);
  EXPECT_EQ(model.DofsAffectingVertex(5100), (std::vector<int>{0}));  // the insertion (0, 0): linear muscle only
}

// The default face and its committed rig.
struct DefaultFace {
  Mesh mesh = LoadMesh(std::string(FACECAP_SOURCE_DIR) + "/assets/faces/default_face.obj", {MeshUnits::kMillimetres});
  FaceLandmarks landmarks =
      LoadLandmarks(std::string(FACECAP_SOURCE_DIR) + "/assets/faces/default_face_landmarks.json");
  MuscleRig rig = LoadMuscleRig(std::string(FACECAP_SOURCE_DIR) + "/assets/rigs/default_rig.json");
};

TEST(DefaultRig, PaperRigIsTheSeventeenPlusJaw) {
  const DefaultFace f;
  const MuscleRig paper = LoadMuscleRig(std::string(FACECAP_SOURCE_DIR) + "/assets/rigs/paper_17.json");
  const MuscleRig fresh = MakePaperRig(f.mesh, f.landmarks);
  ASSERT_EQ(paper.muscles.size(), 17u);
  ASSERT_EQ(fresh.muscles.size(), 17u);
  for (size_t k = 0; k < fresh.muscles.size(); ++k) {
    EXPECT_EQ(fresh.muscles[k].name, paper.muscles[k].name);
    EXPECT_EQ(fresh.muscles[k].name, f.rig.muscles[k].name);  // the default rig starts with the paper's 17
    EXPECT_LT((fresh.muscles[k].bone_mm - paper.muscles[k].bone_mm).norm(), 0.01f) << fresh.muscles[k].name;
  }
  EXPECT_NEAR(paper.jaw.max_angle_rad, 20.0 * kPi / 180, 1e-6);
}

TEST(DefaultRig, FortyThreeMusclesAndAJawThatOpensTheMouthTo28Degrees) {
  const DefaultFace f;
  EXPECT_EQ(f.rig.muscles.size(),
            43u);  // 37 until session 6 (issue 12: + the medial frontalis, lip elevator sheets, zygomatic minor)
  EXPECT_NEAR(f.rig.jaw.max_angle_rad, 28.0 * kPi / 180, 1e-6);
  // The committed rig equals the one made from the landmarks now.
  // The committed rig equals the one made from the landmarks now (the landmark file keeps 3 decimals).
  const MuscleRig fresh = MakeDefaultRig(f.mesh, f.landmarks);
  ASSERT_EQ(fresh.muscles.size(), f.rig.muscles.size());
  for (size_t k = 0; k < fresh.muscles.size(); ++k) {
    EXPECT_EQ(fresh.muscles[k].name, f.rig.muscles[k].name);
    EXPECT_LT((fresh.muscles[k].bone_mm - f.rig.muscles[k].bone_mm).norm(), 0.01f) << fresh.muscles[k].name;
    EXPECT_LT((fresh.muscles[k].insertion_mm - f.rig.muscles[k].insertion_mm).norm(), 0.01f) << fresh.muscles[k].name;
    EXPECT_LT((fresh.muscles[k].centre_mm - f.rig.muscles[k].centre_mm).norm(), 0.01f) << fresh.muscles[k].name;
  }
  FaceModel model(f.mesh, f.rig);
  for (int k = 0; k < model.DofCount(); ++k) EXPECT_GT(model.AffectedVertices(k).size(), 50u) << model.DofName(k);
  std::vector<double> dofs = model.RestDofs();
  dofs[model.JawDof()] = 15.0 * kPi / 180;
  std::vector<Eigen::Vector3f> p;
  model.DeformGeometric(dofs, &p);
  const int up = f.landmarks.Get("upper_lip_inner").vertex, lo = f.landmarks.Get("lower_lip_inner").vertex;
  const float rest_gap = f.mesh.positions_mm[up].y() - f.mesh.positions_mm[lo].y();
  const float open_gap = p[up].y() - p[lo].y();
  EXPECT_GT(open_gap - rest_gap, 10.0f);                      // mouth opens by centimetres ...
  EXPECT_LT(open_gap - rest_gap, 40.0f);                      // ... not decimetres
  EXPECT_LT((p[up] - f.mesh.positions_mm[up]).norm(), 0.5f);  // the upper lip stays
  const int forehead = f.landmarks.Get("forehead").vertex;
  EXPECT_EQ(p[forehead], f.mesh.positions_mm[forehead]);
  // The eyeballs never move, even with the eye sphincters fully contracted.
  dofs[model.FindDof("orbicularis_oculi_l")] = 1.0;
  model.DeformGeometric(dofs, &p);
  const int pupil = f.landmarks.Get("pupil_l").vertex;
  EXPECT_EQ(p[pupil], f.mesh.positions_mm[pupil]);
}

TEST(DefaultRig, MusclesMoveTheirLandmarksTheRightWay) {
  const DefaultFace f;
  FaceModel model(f.mesh, f.rig);
  auto moved = [&](const std::string& muscle, const std::string& landmark) {
    std::vector<double> dofs = model.RestDofs();
    dofs[model.FindDof(muscle)] = 1.0;
    std::vector<Eigen::Vector3f> p;
    model.DeformVertices(dofs, {f.landmarks.Get(landmark).vertex}, &p);
    return Eigen::Vector3f(p[0] - f.landmarks.Position(landmark));
  };
  EXPECT_GT(moved("frontalis_inner_l", "brow_inner_l").y(), 2.0f);    // brow up
  EXPECT_GT(moved("zygomatic_major_l", "mouth_l").y(), 2.0f);         // corner up ...
  EXPECT_GT(moved("zygomatic_major_l", "mouth_l").x(), 2.0f);         // ... and out (+X)
  EXPECT_LT(moved("zygomatic_major_r", "mouth_r").x(), -2.0f);        // mirrored
  EXPECT_LT(moved("depressor_anguli_oris_l", "mouth_l").y(), -1.0f);  // corner down
  {                                                                   // upper lip up, at the levator's insertion
    const int k = model.FindDof("levator_labii_superioris_l");
    int nearest = 0;
    for (int v = 0; v < f.mesh.VertexCount(); ++v)
      if ((f.mesh.positions_mm[v] - f.rig.muscles[k].insertion_mm).norm() <
          (f.mesh.positions_mm[nearest] - f.rig.muscles[k].insertion_mm).norm())
        nearest = v;
    std::vector<double> dofs = model.RestDofs();
    dofs[k] = 1.0;
    std::vector<Eigen::Vector3f> p;
    model.DeformVertices(dofs, {nearest}, &p);
    EXPECT_GT(p[0].y() - f.mesh.positions_mm[nearest].y(), 2.0f);
  }
  EXPECT_LT(moved("corrugator_l", "brow_inner_l").x(), -0.5f);        // brows together
  EXPECT_LT(moved("orbicularis_oris", "mouth_l").x(), -1.0f);         // lips purse inward
  EXPECT_LT(moved("orbicularis_oculi_l", "upper_lid_l").y(), -0.5f);  // lid down
  EXPECT_LT(moved("zygomatic_major_l", "mouth_l").norm(), 20.0f);     // millimetres, not metres
}

TEST(MuscleRigFile, RoundTripAndWarp) {
  const MuscleRig rig = TestRig();
  const MuscleRig back = MuscleRigFromJsonText(MuscleRigToJsonText(rig), "test");
  EXPECT_EQ(MuscleRigToJsonText(back), MuscleRigToJsonText(rig));
  EXPECT_EQ(back.FindMuscle("sph"), 1);
  EXPECT_EQ(back.FindMuscle("jaw"), 2);
  EXPECT_EQ(back.FindMuscle("nope"), -1);
  // Warping by a similarity (x2, shifted) scales lengths and keeps angles.
  const MuscleRig warped =
      WarpRig(rig, [](const Eigen::Vector3f& p) { return Eigen::Vector3f(2 * p + Eigen::Vector3f(1, 2, 3)); });
  EXPECT_NEAR(warped.muscles[0].falloff_end_mm, 80.0, 1e-4);
  EXPECT_NEAR(warped.muscles[0].zone_half_angle_rad, rig.muscles[0].zone_half_angle_rad, 1e-9);
  EXPECT_NEAR(warped.muscles[1].semi_axes_mm.x(), 24.0f, 1e-4f);
  EXPECT_NEAR((warped.jaw.hinge_mm - Eigen::Vector3f(1, 2, -97)).norm(), 0.0f, 1e-4f);
  EXPECT_NEAR(warped.jaw.axis.dot(Eigen::Vector3f::UnitX()), 1.0f, 1e-5f);
}

void ExpectRigError(const std::string& text, const std::string& must_mention_1, const std::string& must_mention_2) {
  try {
    MuscleRigFromJsonText(text, "rig.json");
    ADD_FAILURE() << "no error for " << text;
  } catch (const Error& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("rig.json"), std::string::npos) << what;
    EXPECT_NE(what.find(must_mention_1), std::string::npos) << what;
    EXPECT_NE(what.find(must_mention_2), std::string::npos) << what;
  }
}

TEST(MuscleRigFile, BadFieldsAreNamed) {
  const std::string good = MuscleRigToJsonText(TestRig());
  auto with = [&](const std::string& from, const std::string& to) {
    std::string s = good;
    const size_t at = s.find(from);
    EXPECT_NE(at, std::string::npos) << from;
    return s.replace(at, from.size(), to);
  };
  ExpectRigError(with("\"insertion_mm\"", "\"insertion\""), "'lin'", "insertion_mm");
  ExpectRigError(with("\"falloff_end_mm\": 40.0", "\"falloff_end_mm\": 10.0"), "'lin'", "falloff_end_mm");
  ExpectRigError(with("\"type\": \"sphincter\"", "\"type\": \"round\""), "'sph'", "type");
  ExpectRigError(with("\"squeeze\": 0.4", "\"squeeze\": 3"), "'sph'", "squeeze");
  ExpectRigError(with("\"hinge_mm\"", "\"hinge\""), "jaw", "hinge_mm");
  ExpectRigError(with("\"name\": \"sph\"", "\"name\": \"lin\""), "'lin'", "duplicate");
  ExpectRigError("{\"muscles\": 3}", "muscles", "array");
  ExpectRigError("{oops", "JSON", "");
  EXPECT_THROW(LoadMuscleRig("/no/such/rig.json"), Error);
  MuscleRig bad = TestRig();
  bad.muscles[0].insertion_mm = bad.muscles[0].bone_mm;
  EXPECT_THROW(FaceModel(FlatGrid(), bad), Error);
  EXPECT_THROW(FaceModel(Mesh{}, TestRig()), Error);
}

TEST(DefaultRig, JawOpensAcrossItsRangeWithoutFolds) {
  const DefaultFace f;
  FaceModel model(f.mesh, f.rig);
  std::vector<Eigen::Vector3f> p;
  const int jaw = model.JawDof();
  for (double angle = model.DofMin(jaw); angle <= model.DofMax(jaw) + 1e-9; angle += 1.0 * kPi / 180) {
    std::vector<double> dofs = model.RestDofs();
    dofs[jaw] = angle;
    model.DeformGeometric(dofs, &p);
    EXPECT_EQ(InvertedTriangles(f.mesh, p), 0) << "jaw at " << angle * 180 / kPi << " deg";
  }
  for (const Expression& e : LoadExpressions(std::string(FACECAP_SOURCE_DIR) + "/assets/expressions/universal.json")) {
    model.DeformGeometric(ExpressionDofs(f.rig, e, 1.0), &p);
    EXPECT_EQ(InvertedTriangles(f.mesh, p), 0) << e.name;
  }
  // The chin opens with the slide: at full open it moves forward (+Z) relative to a pure hinge.
  std::vector<double> open = model.RestDofs();
  open[jaw] = model.DofMax(jaw);
  const int chin = f.landmarks.Get("chin").vertex;
  model.DeformVertices(open, {chin}, &p);
  const Eigen::Vector3f r = f.mesh.positions_mm[chin] - f.rig.jaw.hinge_mm;
  const Eigen::Vector3f hinge_only =
      f.rig.jaw.hinge_mm +
      Eigen::AngleAxisf(static_cast<float>(open[jaw] * model.JawWeights()[chin]), f.rig.jaw.axis) * r;
  EXPECT_GT(p[0].z() - hinge_only.z(), 3.0f);
  EXPECT_LT(p[0].z() - hinge_only.z(), 10.0f);
}

}  // namespace
}  // namespace facecap::face
