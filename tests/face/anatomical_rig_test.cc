// Issue 12's rig: the glide (translate) muscles, the masks, the sphincter's per-axis squeeze, and
// the anatomical muscles of the default rig, each moving the part of the face it should.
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

constexpr double kPi = 3.14159265358979323846;

const FaceModel& Model() {
  static const FaceModel model(F().mesh, MakeDefaultRig(F().mesh, F().landmarks));
  return model;
}

// Displacement of landmark `name`'s vertex when DOF `dof` takes `value`.
Eigen::Vector3f Moves(const std::string& dof, double value, const std::string& landmark) {
  const FaceModel& m = Model();
  std::vector<double> dofs = m.RestDofs();
  const int k = m.FindDof(dof);
  EXPECT_GE(k, 0) << dof;
  dofs[k] = value;
  const int v = F().landmarks.Get(landmark).vertex;
  std::vector<Eigen::Vector3f> out;
  m.DeformVertices(dofs, {v}, &out);
  return out[0] - m.rest().positions_mm[v];
}

TEST(AnatomicalRig, EachMuscleMovesItsPartOfTheFace) {
  // Jaw glides: the chin goes sideways / forward by about the glide's 10 / 8 mm; the brow stays.
  EXPECT_GT(Moves("jaw_sideways_l", 1, "chin").x(), 8.0f);
  EXPECT_LT(Moves("jaw_sideways_r", 1, "chin").x(), -8.0f);
  EXPECT_GT(Moves("jaw_forward", 1, "chin").z(), 6.0f);
  EXPECT_EQ(Moves("jaw_sideways_l", 1, "brow_l").norm(), 0.0f);
  // Rolls: one lip each.
  EXPECT_GT(Moves("orbicularis_oris_roll_upper", 1, "upper_lip").norm(), 2.0f);
  EXPECT_LT(Moves("orbicularis_oris_roll_upper", 1, "lower_lip").norm(), 0.01f);  // the divide's smooth edge
  EXPECT_GT(Moves("orbicularis_oris_roll_lower", 1, "lower_lip").norm(), 2.0f);
  EXPECT_LT(Moves("orbicularis_oris_roll_lower", 1, "upper_lip").norm(), 0.01f);
  EXPECT_LT(Moves("orbicularis_oris_roll_lower", 1, "lower_lip").z(), 0.0f);  // turned in
  // Funnel: lips forward and apart; press: together and back.
  EXPECT_GT(Moves("orbicularis_oris_funnel", 1, "upper_lip").z(), 2.0f);
  EXPECT_GT(Moves("orbicularis_oris_funnel", 1, "upper_lip").y(), 0.3f);
  EXPECT_LT(Moves("orbicularis_oris_funnel", 1, "lower_lip").y(), -0.3f);
  EXPECT_LT(Moves("orbicularis_oris_press_l", 1, "mouth_marker_l").z(), 0.0f);
  // Lower-lip depressor, mentalis, sneer, procerus, cheek puff, eyelid.
  EXPECT_LT(Moves("depressor_labii_inferioris_l", 1, "lower_lip").y(), -1.0f);
  EXPECT_GT(Moves("mentalis", 1, "chin").y(), 1.0f);
  EXPECT_GT(Moves("levator_labii_superioris_alaeque_nasi_l", 1, "nose_wing_l").y(), 1.0f);
  EXPECT_LT(Moves("procerus", 1, "glabella").y(), -1.0f);
  const Eigen::Vector3f puff = Moves("cheek_puff_l", 1, "cheek_l");
  EXPECT_GT(puff.x(), 1.0f);
  EXPECT_GT(puff.z(), 1.5f);
  EXPECT_EQ(Moves("cheek_puff_l", 1, "cheek_r").norm(), 0.0f);
  EXPECT_LT(Moves("orbicularis_oculi_palpebral_l", 1, "upper_lid_l").y(), -2.0f);    // closes
  EXPECT_GT(Moves("orbicularis_oculi_palpebral_l", -0.5, "upper_lid_l").y(), 1.0f);  // opens (levator)
  EXPECT_GT(Moves("buccinator_l", 1, "mouth_marker_l").x(), 2.0f);
  // Every DOF moves something.
  for (int k = 0; k < Model().DofCount(); ++k) EXPECT_GT(Model().AffectedVertices(k).size(), 50u) << Model().DofName(k);
}

TEST(AnatomicalRig, TheJawOpensTo28Degrees) {
  const FaceModel& m = Model();
  std::vector<double> dofs = m.RestDofs();
  dofs[m.JawDof()] = 28.0 * kPi / 180;
  const int lip = F().landmarks.Get("lower_lip").vertex;
  std::vector<Eigen::Vector3f> out;
  m.DeformVertices(dofs, {lip}, &out);
  EXPECT_GT((out[0] - m.rest().positions_mm[lip]).norm(), 40.0f);  // ICT's jawOpen drops the lower lip 41 mm
  dofs[m.JawDof()] = 1.0;                                          // clamped to the range
  std::vector<Eigen::Vector3f> clamped;
  m.DeformVertices(dofs, {lip}, &clamped);
  EXPECT_LT((clamped[0] - out[0]).norm(), 1e-4f);
}

TEST(AnatomicalRig, SqueezeMinorAndMasksInTheModels) {
  Muscle s;
  s.type = MuscleType::kSphincter;
  s.semi_axes_mm = Eigen::Vector3f(10, 10, 10);
  s.squeeze = 0.0;
  s.squeeze_minor = -0.5;  // opens along the minor axis only
  const Eigen::Vector3f on_minor = SphincterDisplacement(s, Eigen::Vector3f(0, 5, 0));
  const float f = std::pow(1.0f - 0.25f, 2.0f);
  EXPECT_NEAR(on_minor.y(), 0.5f * 5 * f, 1e-5f);
  EXPECT_NEAR(SphincterDisplacement(s, Eigen::Vector3f(5, 0, 0)).norm(), 0.0f, 1e-6f);
  s.squeeze_minor = std::numeric_limits<double>::quiet_NaN();  // NaN: the same as squeeze
  s.squeeze = 0.2;
  EXPECT_NEAR(SphincterDisplacement(s, Eigen::Vector3f(0, 5, 0)).y(), -0.2f * 5 * f, 1e-5f);
  Muscle t;
  t.type = MuscleType::kTranslate;
  t.bone_mm = Eigen::Vector3f(0, 0, 0);
  t.insertion_mm = Eigen::Vector3f(0, 0, 4);
  t.strength_mm = 7;
  EXPECT_NEAR((TranslateDisplacement(t) - Eigen::Vector3f(0, 0, 7)).norm(), 0.0f, 1e-6f);
}

TEST(AnatomicalRig, JsonRoundTripAndBadFields) {
  const MuscleRig rig = MakeDefaultRig(F().mesh, F().landmarks);
  const MuscleRig back = MuscleRigFromJsonText(MuscleRigToJsonText(rig), "round trip");
  ASSERT_EQ(back.muscles.size(), rig.muscles.size());
  for (size_t k = 0; k < rig.muscles.size(); ++k) {
    EXPECT_EQ(back.muscles[k].type, rig.muscles[k].type) << rig.muscles[k].name;
    EXPECT_EQ(back.muscles[k].mask, rig.muscles[k].mask) << rig.muscles[k].name;
    EXPECT_NEAR(back.muscles[k].SqueezeMinor(), rig.muscles[k].SqueezeMinor(), 1e-4) << rig.muscles[k].name;
  }
  const std::string glide =
      R"({"name":"t","muscles":[{"name":"g","type":"translate","range":[0,1],"bone_mm":[0,0,0],)"
      R"("insertion_mm":[1,0,0],"strength_mm":5 MASK}],"jaw":{"hinge_mm":[0,0,0],"axis":[1,0,0],"range_deg":[0,20],)"
      R"("mouth_centre_mm":[0,-40,90],"slit_blend_mm":0.4,"blend_growth":0.5,"neck_point_mm":[0,-100,0],)"
      R"("neck_normal":[0,-1,0],"neck_blend_mm":10}})";
  auto with = [&](const std::string& mask) {
    std::string s = glide;
    s.replace(s.find("MASK"), 4, mask);
    return s;
  };
  EXPECT_NO_THROW(MuscleRigFromJsonText(with(R"(,"mask":"jaw")"), "glide.json"));
  try {
    MuscleRigFromJsonText(with(""), "glide.json");
    FAIL() << "a translate muscle without a mask must be rejected";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("muscle 'g'"), std::string::npos) << e.what();
  }
  EXPECT_THROW(MuscleRigFromJsonText(with(R"(,"mask":"nose")"), "glide.json"), Error);
  MuscleRig bad = rig;
  for (auto& m : bad.muscles)
    if (m.type == MuscleType::kSphincter) m.squeeze_minor = 1.5;
  EXPECT_THROW(bad.Validate("bad"), Error);
}

}  // namespace
}  // namespace facecap::face

namespace facecap::face {
namespace {

// corner_blend_mm widens the jaw's mouth divide at the slit's ends only, round-trips through the
// rig JSON, follows the mouth's width through WarpRig, and is range-checked.
TEST(AnatomicalRig, CornerBlendWidensTheDivideAtTheCornersOnly) {
  MuscleRig rig = MakeDefaultRig(F().mesh, F().landmarks);
  Jaw& jaw = rig.jaw;
  ASSERT_GT(jaw.mouth_half_width_mm, 5.0);
  const Eigen::Vector3f c = jaw.mouth_centre_mm;
  const float hw = static_cast<float>(jaw.mouth_half_width_mm);
  // 1 mm below the slit: at the corner and in the middle of the mouth.
  const Eigen::Vector3f corner = c + hw * jaw.axis + Eigen::Vector3f(0, -1, 0);
  const Eigen::Vector3f middle = c + Eigen::Vector3f(0, -1, 0);
  const float sharp_corner = JawMouthWeight(jaw, corner), sharp_middle = JawMouthWeight(jaw, middle);
  jaw.corner_blend_mm = 8.0;
  EXPECT_GT(JawMouthWeight(jaw, corner), 0.5f);
  EXPECT_LT(JawMouthWeight(jaw, corner), sharp_corner - 0.1f);  // blended towards 1/2
  EXPECT_FLOAT_EQ(JawMouthWeight(jaw, middle), sharp_middle);   // the slit's middle parts as before
  const MuscleRig back = MuscleRigFromJsonText(MuscleRigToJsonText(rig), "corner.json");
  EXPECT_NEAR(back.jaw.corner_blend_mm, 8.0, 1e-9);
  const MuscleRig doubled = WarpRig(rig, [](const Eigen::Vector3f& p) { return Eigen::Vector3f(2.0f * p); });
  EXPECT_NEAR(doubled.jaw.corner_blend_mm, 16.0, 1e-3);
  rig.jaw.corner_blend_mm = -1.0;
  EXPECT_THROW(rig.Validate("corner.json"), Error);
}

}  // namespace
}  // namespace facecap::face

namespace facecap::face {
namespace {

// A sheet along -Y (origin at y = 60, insertion at y = 0), normal +Z, 10 mm either side of x = 0.
Muscle TestSheet() {
  Muscle m;
  m.name = "sheet";
  m.bone_mm = Eigen::Vector3f(0, 60, 0);
  m.insertion_mm = Eigen::Vector3f(0, 0, 0);
  m.falloff_start_mm = 60;
  m.falloff_end_mm = 90;
  m.strength_mm = 5;
  m.sheet_half_width_mm = 10;
  m.sheet_normal = Eigen::Vector3f::UnitZ();
  m.sheet_depth_mm = 8;
  m.bulge = 0.5;
  return m;
}

// Waters' sheet muscle (session 6): parallel pull toward the origin line over a band, the belly's bulge.
TEST(SheetMuscle, ParallelPullOverABand) {
  const Muscle m = TestSheet();
  ASSERT_TRUE(m.IsSheet());
  // At the insertion, on the band's centre line: the full strength, straight up (parallel fibres),
  // and no bulge (the belly ends there).
  const Eigen::Vector3f at_insertion = LinearMuscleDisplacement(m, Eigen::Vector3f(0, 0, 0));
  EXPECT_NEAR((at_insertion - Eigen::Vector3f(0, 5, 0)).norm(), 0.0f, 1e-4f);
  // Off the centre line the same direction (not toward a point: parallel fibres), scaled by the
  // cosine across the band; exactly zero at and beyond its edge.
  const Eigen::Vector3f off = LinearMuscleDisplacement(m, Eigen::Vector3f(5, 0, 0));
  EXPECT_NEAR(off.x(), 0.0f, 1e-6f);
  EXPECT_NEAR(off.y(), 5 * std::cos(0.5 * kPi / 2), 1e-4f);
  EXPECT_NEAR(LinearMuscleDisplacement(m, Eigen::Vector3f(9.999f, 0, 0)).norm(), 0.0f, 1e-3f);
  EXPECT_EQ(LinearMuscleDisplacement(m, Eigen::Vector3f(10.5f, 0, 0)).norm(), 0.0f);
  // Mid-belly: half the pull (the smooth rise) and the bulge out along the normal.
  const Eigen::Vector3f mid = LinearMuscleDisplacement(m, Eigen::Vector3f(0, 30, 0));
  EXPECT_NEAR(mid.y(), 2.5f, 1e-4f);
  EXPECT_NEAR(mid.z(), 0.5f * 5, 1e-4f);
  // The rise starts with zero slope at the origin line (no crease there): quadratic in s.
  const float near1 = LinearMuscleDisplacement(m, Eigen::Vector3f(0, 59, 0)).y();
  const float near2 = LinearMuscleDisplacement(m, Eigen::Vector3f(0, 58, 0)).y();
  EXPECT_NEAR(near2 / near1, 4.0f, 0.01f);
  // Nothing behind the origin, beyond the fall-off, or beyond 1.5 x the depth off the sheet's plane.
  EXPECT_EQ(LinearMuscleDisplacement(m, Eigen::Vector3f(0, 61, 0)).norm(), 0.0f);
  EXPECT_EQ(LinearMuscleDisplacement(m, Eigen::Vector3f(0, -31, 0)).norm(), 0.0f);
  EXPECT_GT(LinearMuscleDisplacement(m, Eigen::Vector3f(0, -20, 0)).y(), 0.0f);  // fading below the insertion
  EXPECT_EQ(LinearMuscleDisplacement(m, Eigen::Vector3f(0, 30, 12.5f)).norm(), 0.0f);
  EXPECT_NEAR(LinearMuscleDisplacement(m, Eigen::Vector3f(0, 30, 7.9f)).y(), 2.5f, 1e-4f);  // within the depth
  // Continuous at the band's edge and the fall-off's end.
  for (const Eigen::Vector3f& p : {Eigen::Vector3f(9.95f, 10, 0), Eigen::Vector3f(0, -29.9f, 0)})
    EXPECT_LT(LinearMuscleDisplacement(m, p).norm(), 0.05f);
}

// Session 9: a sheet whose origin is a mobile aponeurosis (the frontalis on the galea): the belly
// shortens toward a point inside it, so the origin line and the skin above it move toward the insertion.
TEST(SheetMuscle, AMobileOriginDrawsTheSkinAboveTowardTheInsertion) {
  Muscle m = TestSheet();
  m.origin_slide = 0.4;
  m.bulge = 0;
  // The insertion still moves the full strength toward the origin; the origin line moves 0.4 of it
  // the other way (down, toward the insertion); a fixed origin (0) does not move at all.
  EXPECT_NEAR((LinearMuscleDisplacement(m, Eigen::Vector3f(0, 0, 0)) - Eigen::Vector3f(0, 5, 0)).norm(), 0.0f, 1e-4f);
  EXPECT_NEAR((LinearMuscleDisplacement(m, Eigen::Vector3f(0, 60, 0)) - Eigen::Vector3f(0, -2, 0)).norm(), 0.0f, 1e-4f);
  EXPECT_EQ(LinearMuscleDisplacement(TestSheet(), Eigen::Vector3f(0, 60, 0)).norm(), 0.0f);
  // Continuous across the origin line, with zero slope there (no crease): the same value just inside
  // the belly and just above it.
  const float inside = LinearMuscleDisplacement(m, Eigen::Vector3f(0, 59.9f, 0)).y();
  const float above = LinearMuscleDisplacement(m, Eigen::Vector3f(0, 60.1f, 0)).y();
  EXPECT_NEAR(inside, -2.0f, 1e-3f);
  EXPECT_NEAR(above, -2.0f, 1e-3f);
  // The belly's point that stays: (1 + sigma) rise = sigma, i.e. 0.5 (1 - cos(pi s / L)) = 0.4 / 1.4.
  const double s0 = 60.0 / kPi * std::acos(1.0 - 2.0 * 0.4 / 1.4);
  EXPECT_NEAR(LinearMuscleDisplacement(m, Eigen::Vector3f(0, static_cast<float>(60.0 - s0), 0)).y(), 0.0f, 1e-3f);
  // Above the origin the aponeurosis follows, fading: half way at half a belly length, exactly 0 one
  // belly length above (and beyond), never across the band's edge.
  EXPECT_NEAR(LinearMuscleDisplacement(m, Eigen::Vector3f(0, 90, 0)).y(), -1.0f, 1e-3f);
  EXPECT_LT(LinearMuscleDisplacement(m, Eigen::Vector3f(0, 119.9f, 0)).norm(), 1e-3f);
  EXPECT_EQ(LinearMuscleDisplacement(m, Eigen::Vector3f(0, 121, 0)).norm(), 0.0f);
  EXPECT_EQ(LinearMuscleDisplacement(m, Eigen::Vector3f(10.5f, 90, 0)).norm(), 0.0f);
  // Below the insertion nothing changes (Waters' fall-off).
  EXPECT_NEAR(LinearMuscleDisplacement(m, Eigen::Vector3f(0, -20, 0)).y(),
              LinearMuscleDisplacement(TestSheet(), Eigen::Vector3f(0, -20, 0)).y(), 1e-5f);
  // The file: written, read back, absent in older rigs (0), out of range rejected by name.
  MuscleRig rig = MakeDefaultRig(F().mesh, F().landmarks);
  const int k = rig.FindMuscle("frontalis_medial_l");
  ASSERT_GE(k, 0);
  EXPECT_NEAR(rig.muscles[k].origin_slide, 0.4, 1e-9);
  EXPECT_EQ(rig.muscles[rig.FindMuscle("upper_lip_elevator_l")].origin_slide, 0.0);
  const std::string text = MuscleRigToJsonText(rig);
  EXPECT_NEAR(MuscleRigFromJsonText(text, "round trip").muscles[k].origin_slide, 0.4, 1e-4);
  // Dimensionless: carried onto another face unchanged.
  EXPECT_EQ(WarpRig(rig, [](const Eigen::Vector3f& p) { return Eigen::Vector3f(1.3f * p); }).muscles[k].origin_slide,
            rig.muscles[k].origin_slide);
  std::string older = text;
  for (size_t at; (at = older.find("\"origin_slide\"")) != std::string::npos;) {
    const size_t comma = older.rfind(',', at);
    older.erase(comma, older.find_first_of("\n}", at) - comma);
  }
  EXPECT_EQ(MuscleRigFromJsonText(older, "older.json").muscles[k].origin_slide, 0.0);
  for (double bad : {-0.1, 1.5, std::nan("")}) {
    MuscleRig wrong = rig;
    wrong.muscles[k].origin_slide = bad;
    try {
      wrong.Validate("bad.json");
      ADD_FAILURE() << "origin_slide " << bad << " must be rejected";
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find("origin_slide"), std::string::npos) << e.what();
    }
  }
}

TEST(SheetMuscle, JsonWarpAndBadFields) {
  MuscleRig rig = MakeDefaultRig(F().mesh, F().landmarks);
  const int k = rig.FindMuscle("frontalis_medial_l");
  ASSERT_GE(k, 0);
  ASSERT_TRUE(rig.muscles[k].IsSheet());
  const MuscleRig back = MuscleRigFromJsonText(MuscleRigToJsonText(rig), "round trip");
  const Muscle &a = rig.muscles[k], &b = back.muscles[k];
  EXPECT_NEAR(b.sheet_half_width_mm, a.sheet_half_width_mm, 1e-4);
  EXPECT_NEAR((b.sheet_normal - a.sheet_normal).norm(), 0.0f, 1e-3f);
  EXPECT_NEAR(b.sheet_depth_mm, a.sheet_depth_mm, 1e-4);
  EXPECT_NEAR(b.bulge, a.bulge, 1e-4);
  // An older rig's linear muscle (no sheet fields) stays a point-attachment muscle.
  EXPECT_FALSE(back.muscles[rig.FindMuscle("frontalis_inner_l")].IsSheet());
  // A uniform scale about the origin: the band, depth and strength scale with it, the normal stays.
  const MuscleRig scaled = WarpRig(rig, [](const Eigen::Vector3f& p) { return Eigen::Vector3f(1.5f * p); });
  const Muscle& s = scaled.muscles[k];
  EXPECT_NEAR(s.sheet_half_width_mm, 1.5 * a.sheet_half_width_mm, 1e-3);
  EXPECT_NEAR(s.sheet_depth_mm, 1.5 * a.sheet_depth_mm, 1e-3);
  EXPECT_NEAR((s.sheet_normal - a.sheet_normal).norm(), 0.0f, 1e-4f);
  EXPECT_NO_THROW(scaled.Validate("scaled"));
  // Moving the insertion (as the actor fit and the synthetic actors do) keeps the sheet valid: the
  // model uses the normal's part orthogonal to the new fibres.
  MuscleRig moved = rig;
  moved.muscles[k].insertion_mm += Eigen::Vector3f(3, 0, 2);
  EXPECT_NO_THROW(moved.Validate("moved"));
  const Eigen::Vector3f brow = F().landmarks.Position("brow_inner_l");
  EXPECT_GT(LinearMuscleDisplacement(moved.muscles[k], brow).y(), 1.0f);
  // Bad fields.
  MuscleRig bad = rig;
  bad.muscles[k].sheet_normal = (bad.muscles[k].insertion_mm - bad.muscles[k].bone_mm).normalized();
  EXPECT_THROW(bad.Validate("bad"), Error);
  bad = rig;
  bad.muscles[k].bulge = 3;
  EXPECT_THROW(bad.Validate("bad"), Error);
  bad = rig;
  bad.muscles[k].sheet_half_width_mm = -1;
  try {
    bad.Validate("bad.json");
    FAIL() << "a negative band must be rejected";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("frontalis_medial_l"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("sheet_half_width_mm"), std::string::npos) << e.what();
  }
  std::string text = MuscleRigToJsonText(rig);
  const size_t at = text.find("\"sheet_normal\"");
  ASSERT_NE(at, std::string::npos);
  std::string parallel = text;  // a normal along the fibres cannot be made orthogonal to them
  const Eigen::Vector3f fibre = (a.insertion_mm - a.bone_mm).normalized();
  const size_t end = parallel.find(']', at);
  parallel.replace(at, end + 1 - at,
                   "\"sheet_normal\": [" + std::to_string(fibre.x()) + ", " + std::to_string(fibre.y()) + ", " +
                       std::to_string(fibre.z()) + "]");
  EXPECT_THROW(MuscleRigFromJsonText(parallel, "parallel.json"), Error);
}

// The six of session 6 on the default face: each lifts its part (docs/face.md).
TEST(SheetMuscle, TheDefaultRigsNewMusclesMoveTheirParts) {
  // Medial frontalis: the inner brow up, and the forehead above it (over the galea, session 9) down
  // and out, drawn toward the brow by the shortening belly.
  EXPECT_GT(Moves("frontalis_medial_l", 1, "brow_inner_l").y(), 4.0f);
  const Eigen::Vector3f forehead = Moves("frontalis_medial_l", 1, "forehead");
  EXPECT_GT(forehead.z(), 0.3f);
  EXPECT_LT(forehead.y(), -0.5f);
  EXPECT_LT(Moves("frontalis_medial_l", 1, "brow_outer_l").norm(), 0.5f);  // the lateral brow stays
  EXPECT_LT(Moves("frontalis_medial_l", 1, "brow_inner_r").norm(), 0.5f);  // the other side's inner brow too
  // Upper-lip elevator: the lip's middle up; the lower lip stays.
  EXPECT_GT(Moves("upper_lip_elevator_l", 1, "upper_lip").y(), 1.0f);
  EXPECT_LT(Moves("upper_lip_elevator_l", 1, "lower_lip").norm(), 0.2f);
  // Zygomatic minor: the upper lip's lateral part up (the nasolabial region with it), the corner less.
  EXPECT_GT(Moves("zygomatic_minor_l", 1, "nasolabial_l").y(), 1.0f);
  EXPECT_EQ(Moves("zygomatic_minor_l", 1, "nasolabial_r").norm(), 0.0f);
}

}  // namespace
}  // namespace facecap::face
