#include "facecap/face/default_rig.h"

#include <cmath>

#include "facecap/core/error.h"
#include "facecap/core/pick.h"
#include "facecap/face/muscle_models.h"

namespace facecap::face {
namespace {

constexpr double kDeg = 3.14159265358979323846 / 180.0;

class Placer {
 public:
  Placer(const Mesh& mesh) : mesh_(mesh) {}
  // The skin point seen from the front at (x, y); throws when the ray misses the face.
  Eigen::Vector3f Skin(float x, float y) const {
    const auto hit =
        PickVertex(mesh_.positions_mm, mesh_.triangles, Eigen::Vector3f(x, y, 1000.0f), Eigen::Vector3f(0, 0, -1));
    if (!hit) throw Error("default rig: no skin at (" + std::to_string(x) + ", " + std::to_string(y) + ") mm");
    return hit->point_mm;
  }
  // A point `depth_mm` under the skin at (x, y).
  Eigen::Vector3f Bone(float x, float y, float depth_mm) const { return Skin(x, y) - Eigen::Vector3f(0, 0, depth_mm); }

 private:
  const Mesh& mesh_;
};

Muscle Linear(const std::string& name, const Eigen::Vector3f& bone, const Eigen::Vector3f& insertion, double zone_deg,
              double start_frac, double end_frac, double strength_mm) {
  Muscle m;
  m.name = name;
  m.type = MuscleType::kLinear;
  m.bone_mm = bone;
  m.insertion_mm = insertion;
  const double length = (insertion - bone).norm();
  m.zone_half_angle_rad = zone_deg * kDeg;
  m.falloff_start_mm = start_frac * length;
  m.falloff_end_mm = end_frac * length;
  m.strength_mm = strength_mm;
  return m;
}

// The muscles the paper's 17 merge or leave out (issue 12), each argued in docs/face.md. Added to
// `rig` (placed from the landmarks like the 17). Left side first, then mirrored.
void AddAnatomicalMuscles(const Placer& at, const FaceLandmarks& lm, MuscleRig* rig) {
  const Eigen::Vector3f mouth_l = lm.Position("mouth_l"), eye_l = lm.Position("eyeball_centre_l");
  const Eigen::Vector3f upper_lid = lm.Position("upper_lid_l"), lower_lid = lm.Position("lower_lid_l");
  const float mx = mouth_l.x(), my = mouth_l.y();
  auto mirror = [](Eigen::Vector3f p) { return Eigen::Vector3f(-p.x(), p.y(), p.z()); };
  struct Spec {
    const char* name;
    Eigen::Vector3f bone, insertion;
    double zone_deg, start, end, strength_mm;
  };
  const Spec paired[] = {
      // Depressor labii inferioris: from the mandible's oblique line into the lower lip beside the
      // midline; draws it down and out (AU16, mouthLowerDown) without moving the corners much.
      {"depressor_labii_inferioris", at.Bone(17, -78, 6), at.Skin(9, my - 5), 24, 0.6, 1.2, 8.0},
      // Levator labii superioris alaeque nasi: from the frontal process of the maxilla beside the
      // nasal bridge into the ala and the upper lip beside it; wrinkles the nose, raises the lip's
      // inner part (AU9, noseSneer).
      {"levator_labii_superioris_alaeque_nasi", at.Bone(10, 24, 5), at.Skin(15, -17), 18, 0.6, 1.25, 7.0},
      // Buccinator: from the molars' alveolar processes and the pterygomandibular raphe forward
      // into the modiolus; draws the corner straight back and, through the orbicularis ring, the
      // whole mouth to its side (mouthLeft/Right, dimpler AU14).
      {"buccinator", at.Bone(mx + 26, my, 22), at.Skin(mx + 1, my), 32, 0.8, 2.3, 9.0},
  };
  for (const Spec& s : paired) {
    rig->muscles.push_back(
        Linear(std::string(s.name) + "_l", s.bone, s.insertion, s.zone_deg, s.start, s.end, s.strength_mm));
    rig->muscles.push_back(Linear(std::string(s.name) + "_r", mirror(s.bone), mirror(s.insertion), s.zone_deg, s.start,
                                  s.end, s.strength_mm));
  }
  // Mentalis (AU17, mouthShrugLower): from the incisive fossa of the mandible, below the lower
  // incisors, down into the chin's skin; raises and wrinkles the chin boss, pushing the lower lip up.
  rig->muscles.push_back(Linear("mentalis", at.Bone(0, my - 16, 12), at.Skin(0, my - 36), 30, 0.7, 1.5, 7.0));
  // Procerus (AU4 with the corrugators, browDown): from the nasal bone up into the skin between
  // the brows; pulls the glabella and the brows' inner ends down.
  rig->muscles.push_back(Linear("procerus", at.Bone(0, 24, 5), at.Skin(0, 46), 30, 0.6, 1.5, 6.0));

  auto sphincter = [](const char* name, const Eigen::Vector3f& centre, const Eigen::Vector3f& semi,
                      const Eigen::Vector3f& major, const Eigen::Vector3f& minor, double squeeze, double squeeze_minor,
                      double pucker_mm) {
    Muscle m;
    m.name = name;
    m.type = MuscleType::kSphincter;
    m.centre_mm = centre;
    m.semi_axes_mm = semi;
    m.major_axis = major.normalized();
    m.minor_axis = minor.normalized();
    m.squeeze = squeeze;
    m.squeeze_minor = squeeze_minor;
    m.pucker_mm = pucker_mm;
    return m;
  };
  const Eigen::Vector3f x = Eigen::Vector3f::UnitX(), y = Eigen::Vector3f::UnitY();
  const float lip_z = at.Skin(0, my + 3).z();
  // Orbicularis oris in parts (the 17's one sphincter purses and puckers at once):
  //  - funnel (AU22): the lips flare forward and part into an O: a small horizontal squeeze, the
  //    vertical one negative (opening), a forward pucker;
  //  - press, left and right (AU24): the lips pressed together and back on one side;
  //  - roll, upper and lower (AU28, pars marginalis): one lip turned in over the teeth, the other untouched.
  rig->muscles.push_back(sphincter("orbicularis_oris_funnel", Eigen::Vector3f(0, my, lip_z - 10),
                                   Eigen::Vector3f(mx + 6, 20, 22), x, y, 0.12, -0.3, 6.0));
  for (float sign : {1.0f, -1.0f}) {
    Muscle m = sphincter(sign > 0 ? "orbicularis_oris_press_l" : "orbicularis_oris_press_r",
                         Eigen::Vector3f(sign * 0.5f * mx, my, lip_z - 8), Eigen::Vector3f(0.9f * mx, 13, 16), x, y,
                         0.0, 0.45, -3.0);
    rig->muscles.push_back(m);
  }
  {
    Muscle upper = sphincter("orbicularis_oris_roll_upper", Eigen::Vector3f(0, my, lip_z - 6),
                             Eigen::Vector3f(mx + 4, 14, 16), x, y, 0.05, 0.5, -5.0);
    upper.mask = MuscleMask::kUpperLip;
    rig->muscles.push_back(upper);
    Muscle lower = upper;
    lower.name = "orbicularis_oris_roll_lower";
    lower.mask = MuscleMask::kLowerLip;
    rig->muscles.push_back(lower);
  }
  // Cheek puff (buccal air held by the orbicularis oris against the buccinator): not a muscle's
  // pull but a bulge of the cheek out along its normal; a sphincter with no squeeze and a pucker.
  for (float sign : {1.0f, -1.0f}) {
    const Eigen::Vector3f skin = at.Skin(sign * (mx + 14), my + 18);
    const Eigen::Vector3f normal = Eigen::Vector3f(sign * 0.6f, 0, 0.8f);
    rig->muscles.push_back(sphincter(sign > 0 ? "cheek_puff_l" : "cheek_puff_r", skin - 6.0f * normal,
                                     Eigen::Vector3f(30, 24, 22), y, normal.cross(y), 0.0, 0.0, 7.0));
  }
  // Eyelids: the palpebral orbicularis oculi closes the lid aperture (positive: blink, squint),
  // its antagonist the levator palpebrae superioris opens it (negative: wide). One DOF per eye,
  // a sphincter on the lids' opening that moves them vertically toward (or away from) the slit.
  for (float sign : {1.0f, -1.0f}) {
    const float cy = lower_lid.y() + 0.35f * (upper_lid.y() - lower_lid.y());
    Muscle m = sphincter(sign > 0 ? "orbicularis_oculi_palpebral_l" : "orbicularis_oculi_palpebral_r",
                         Eigen::Vector3f(sign * eye_l.x(), cy, upper_lid.z() - 6), Eigen::Vector3f(20, 24, 20), x, y,
                         0.05, 0.95, 0.0);
    m.min_contraction = -0.5;
    rig->muscles.push_back(m);
  }
  // The jaw's other degrees of freedom: sideways (one lateral pterygoid: the chin glides to the
  // other side) and forward (both: protrusion), glides of what the jaw carries (mask jaw).
  const Eigen::Vector3f hinge = rig->jaw.hinge_mm;
  auto glide = [&](const char* name, const Eigen::Vector3f& direction, double mm) {
    Muscle m;
    m.name = name;
    m.type = MuscleType::kTranslate;
    m.mask = MuscleMask::kJaw;
    m.bone_mm = hinge;
    m.insertion_mm = hinge + 10.0f * direction.normalized();
    m.strength_mm = mm;
    rig->muscles.push_back(m);
  };
  glide("jaw_sideways_l", x, 10.0);
  glide("jaw_sideways_r", -x, 10.0);
  glide("jaw_forward", Eigen::Vector3f(0, 0, 1), 8.0);
}

// Waters' (1987) sheet muscle: parallel fibres from the origin line at `bone` to the insertion,
// over a band of `half_width_mm`, its normal the face's forward direction made orthogonal to the
// fibres (see Muscle::sheet_half_width_mm).
Muscle Sheet(const std::string& name, const Eigen::Vector3f& bone, const Eigen::Vector3f& insertion,
             double half_width_mm, double end_frac, double strength_mm, double bulge, double origin_slide = 0.0) {
  Muscle m = Linear(name, bone, insertion, 20, 1.0, end_frac, strength_mm);
  const Eigen::Vector3f fibre = (insertion - bone).normalized(), forward = Eigen::Vector3f::UnitZ();
  m.sheet_half_width_mm = half_width_mm;
  m.sheet_normal = (forward - forward.dot(fibre) * fibre).normalized();
  m.sheet_depth_mm = 20.0;
  m.bulge = bulge;
  m.origin_slide = origin_slide;
  return m;
}

// Session 6 (issue 12): the shapes the 37 cannot make (their reach on ICT's browInnerUp 0.30,
// mouthShrugUpper 0.63, mouthUpperUp 0.68), each argued in docs/face.md.
void AddSheetsAndZygomaticMinor(const Placer& at, const FaceLandmarks& lm, bool frontalis_on_galea, MuscleRig* rig) {
  const Eigen::Vector3f mouth_l = lm.Position("mouth_l"), brow_inner_l = lm.Position("brow_inner_l");
  const float my = mouth_l.y();
  auto mirror = [](Eigen::Vector3f p) { return Eigen::Vector3f(-p.x(), p.y(), p.z()); };
  auto both = [&](const Muscle& left) {
    rig->muscles.push_back(left);
    Muscle right = left;
    right.name = left.name.substr(0, left.name.size() - 2) + "_r";
    right.bone_mm = mirror(left.bone_mm);
    right.insertion_mm = mirror(left.insertion_mm);
    right.sheet_normal = mirror(left.sheet_normal);
    rig->muscles.push_back(right);
  };
  // Frontalis, pars medialis, as a sheet: vertical fibres from the galea into the skin of the brow's
  // medial half and the glabella, over the band from the midline to the mid-pupil line; lifts the
  // inner brow and the skin above it as one broad dome, fading over the upper lid and the nose's
  // bridge (1.5 x its length), and the shortening belly thickens outward. Session 9: the medial
  // fibres are the frontalis' shortest (the galea reaches down between the two bellies), so the
  // belly ends 39 mm above the brow (was 56 mm); and its origin is the galea, which glides over the
  // pericranium, not bone: a shortening belly draws it, and the scalp above, toward the brow (0.4 of
  // the brow's lift; the forehead's upper skin moves down and forward while the brow rises).
  const float x = brow_inner_l.x() - 1.5f;
  const float belly_mm = frontalis_on_galea ? 39 : 56;
  both(Sheet("frontalis_medial_l", at.Bone(x, brow_inner_l.y() + belly_mm, 6), at.Skin(x, brow_inner_l.y() + 1), 26,
             1.5, 8.0, 0.4, frontalis_on_galea ? 0.4 : 0.0));
  // Zygomaticus minor: from the zygomatic bone's malar surface, medial to the major, into the upper
  // lip between the levator labii superioris and the corner; lifts the lip's lateral part (AU11,
  // the nasolabial furrow deepened; with the levators mouthUpperUp).
  both(Linear("zygomatic_minor_l", at.Bone(38, 4, 6), at.Skin(18, my + 5), 20, 0.6, 1.15, 6.0));
  // The upper lip's elevators where they insert (the medial fibres of the levator labii superioris
  // and the labial slip of the alaeque nasi): a sheet of vertical fibres from the maxilla beside
  // the nose's base into the upper lip beside the philtrum, stopping at the red lip's edge; lifts
  // the lip's middle (with the other side: mouthShrugUpper, the upper lip raised as a whole).
  both(Sheet("upper_lip_elevator_l", at.Bone(8, -10, 6), at.Skin(8, my + 5), 12, 1.1, 6.0, 0.0));
}

MuscleRig MakeDefault43(const Mesh& face, const FaceLandmarks& lm, bool frontalis_on_galea) {
  MuscleRig rig = MakePaperRig(face, lm);
  rig.name = "default-43";
  AddAnatomicalMuscles(Placer(face), lm, &rig);
  AddSheetsAndZygomaticMinor(Placer(face), lm, frontalis_on_galea, &rig);
  // A real mouth opens to about 30 deg (ICT's jawOpen drops the lower lip 41 mm; the 17's 20 deg
  // stopped 5 mm short of it). 28 deg with the neck fade over 95 mm of surface: the under-chin
  // folded from 24 deg with the 17's 65 mm (114 triangles, 1042 at 30), and 4 lip-corner
  // triangles turn over at 30 deg even so.
  rig.jaw.max_angle_rad = 28.0 * kDeg;
  rig.jaw.neck_fade_mm = 95.0;
  rig.Validate("default rig");
  return rig;
}
}  // namespace

MuscleRig MakeDefaultRig(const Mesh& face, const FaceLandmarks& lm) { return MakeDefault43(face, lm, true); }

MuscleRig MakeDefaultRig(const Mesh& face, const FaceLandmarks& lm, const DefaultRigOptions& options) {
  MuscleRig rig = MakeDefault43(face, lm, options.frontalis_on_galea);
  if (options.commissure_weight >= 0) {
    // Session 8: the commissures follow the jaw part of the way. The modiolus, where the orbicularis
    // oris of both lips and the corner's elevators and depressors meet, is tied to both lips alike
    // (0.5: half the jaw's motion; ICT's jawOpen moves its corners 0.44 as far as the lower lip); the
    // knot is about half the mouth's half-width across.
    rig.jaw.corner_l_mm = lm.Position("mouth_l");
    rig.jaw.corner_r_mm = lm.Position("mouth_r");
    rig.jaw.corner_weight = options.commissure_weight;
    rig.jaw.corner_radius_mm = 0.5 * rig.jaw.mouth_half_width_mm;
  }
  if (options.lip_seal) {
    // Session 8: the lips sealed over an open jaw (ICT's mouthClose: the lower lip 35 mm back up while
    // the chin stays down). The orbicularis oris and the mentalis lift the lower lip and the soft
    // tissue above the chin boss against the jaw: a jaw arc over the lower lip (mask), the jaw's full
    // range, fading as (1 - d / reach)^2 (no crease at its end) from the slit to 1.4 x the slit's distance from the
    // chin point.
    Muscle seal;
    seal.name = "orbicularis_oris_seal";
    seal.type = MuscleType::kJawArc;
    seal.mask = MuscleMask::kLowerLip;
    seal.arc_angle_rad = rig.jaw.max_angle_rad;
    seal.falloff_end_mm = 1.4 * JawSlitDistance(rig.jaw, lm.Position("chin"));
    rig.muscles.push_back(seal);
    rig.name = "default-44-seal";
  }
  rig.Validate("default rig");
  return rig;
}

MuscleRig MakePaperRig(const Mesh& face, const FaceLandmarks& lm) {
  const Placer at(face);
  MuscleRig rig;
  rig.name = "paper-17";
  const Eigen::Vector3f mouth_l = lm.Position("mouth_l"), brow_inner_l = lm.Position("brow_inner_l");
  const Eigen::Vector3f brow_outer_l = lm.Position("brow_outer_l");
  const Eigen::Vector3f eye_l = lm.Position("eyeball_centre_l"), pupil_l = lm.Position("pupil_l");
  const float mx = mouth_l.x(), my = mouth_l.y();
  // Linear muscles, left side first (+X), then mirrored (bone, insertion).
  struct Spec {
    const char* name;
    Eigen::Vector3f bone, insertion;
    double zone_deg, start, end, strength_mm;
  };
  const Spec specs[] = {
      // Frontalis, inner and outer: from the scalp (galea) down into the brow; raises the brow.
      {"frontalis_inner", at.Bone(brow_inner_l.x() + 2, 108, 8), at.Skin(brow_inner_l.x(), brow_inner_l.y() + 1), 35,
       0.6, 1.2, 7.0},
      {"frontalis_outer", at.Bone(brow_outer_l.x() - 6, 106, 8), at.Skin(brow_outer_l.x() - 2, brow_outer_l.y() + 1),
       30, 0.6, 1.2, 7.0},
      // Corrugator supercilii: from the nasal end of the brow ridge into the middle of the brow;
      // draws the brows together and down (frown).
      {"corrugator", at.Bone(9, 40, 6), at.Skin(27, 48), 35, 0.7, 1.5, 6.0},
      // Levator labii superioris: from below the orbit into the upper lip; raises it (sneer).
      {"levator_labii_superioris", at.Bone(20, 8, 5), at.Skin(12, my + 6), 22, 0.6, 1.15, 6.0},
      // Zygomatic major: from the cheekbone into the mouth corner; pulls it up and back (smile).
      {"zygomatic_major", at.Bone(57, 10, 6), at.Skin(mx + 1, my + 0.5f), 20, 0.55, 1.15, 12.0},
      // Risorius: from the lateral cheek into the mouth corner; pulls it sideways (fear).
      {"risorius", at.Bone(57, my - 3, 6), at.Skin(mx + 1, my - 0.5f), 18, 0.6, 1.15, 8.0},
      // Depressor anguli oris: from the mandible's lower border into the mouth corner; pulls it down.
      {"depressor_anguli_oris", at.Bone(36, -84, 5), at.Skin(mx, my - 3), 22, 0.6, 1.15, 7.0},
  };
  for (const Spec& s : specs) {
    rig.muscles.push_back(
        Linear(std::string(s.name) + "_l", s.bone, s.insertion, s.zone_deg, s.start, s.end, s.strength_mm));
    auto mirror = [](Eigen::Vector3f p) { return Eigen::Vector3f(-p.x(), p.y(), p.z()); };
    rig.muscles.push_back(Linear(std::string(s.name) + "_r", mirror(s.bone), mirror(s.insertion), s.zone_deg, s.start,
                                 s.end, s.strength_mm));
  }
  // Orbicularis oris: an ellipsoid around the lips; purses and puckers them.
  {
    Muscle m;
    m.name = "orbicularis_oris";
    m.type = MuscleType::kSphincter;
    const Eigen::Vector3f centre_skin = at.Skin(0, my + 3);
    m.centre_mm = Eigen::Vector3f(0, my, centre_skin.z() - 10.0f);
    m.semi_axes_mm = Eigen::Vector3f(mx + 8.0f, 20.0f, 22.0f);
    m.squeeze = 0.3;
    m.pucker_mm = 5.0;
    rig.muscles.push_back(m);
  }
  // Orbicularis oculi, left and right: ellipsoids around the eyes; narrow the lids (squint).
  for (float sign : {1.0f, -1.0f}) {
    Muscle m;
    m.name = sign > 0 ? "orbicularis_oculi_l" : "orbicularis_oculi_r";
    m.type = MuscleType::kSphincter;
    m.centre_mm = Eigen::Vector3f(sign * eye_l.x(), eye_l.y(), pupil_l.z() - 4.0f);
    m.semi_axes_mm = Eigen::Vector3f(24.0f, 19.0f, 18.0f);
    m.squeeze = 0.35;
    m.pucker_mm = 0.0;
    rig.muscles.push_back(m);
  }
  // The jaw: hinges in front of the ears; the lower face below the plane through the hinge axis
  // and the mouth slit follows, fading out along the surface over 65 mm from the neck's lower end
  // (the under-chin takes up the chin's motion without folding); the condyle slides forward and
  // a little down the articular eminence, 20 mm/rad (7 mm at the full 20 deg).
  Jaw& jaw = rig.jaw;
  const Eigen::Vector3f hinge_l = lm.Position("jaw_hinge_l"), hinge_r = lm.Position("jaw_hinge_r");
  jaw.hinge_mm = 0.5f * (hinge_l + hinge_r);
  jaw.axis = (hinge_l - hinge_r).normalized();
  jaw.min_angle_rad = -2.0 * kDeg;
  jaw.max_angle_rad = 20.0 * kDeg;
  jaw.mouth_centre_mm = 0.5f * (lm.Position("upper_lip_inner") + lm.Position("lower_lip_inner"));
  jaw.slit_blend_mm = 0.4;
  jaw.mouth_half_width_mm = std::abs(mx);
  jaw.blend_growth = 0.5;
  const Eigen::Vector3f throat = lm.Position("throat");
  jaw.neck_point_mm = Eigen::Vector3f(0, throat.y() - 9.5f, throat.z());
  jaw.neck_normal = -Eigen::Vector3f::UnitY();
  jaw.neck_blend_mm = 10.0;  // (the plane fade's, unused with the geodesic one)
  jaw.neck_fade_mm = 65.0;
  jaw.slide_mm_per_rad = 20.0f * Eigen::Vector3f(0, -0.35f, 0.94f).normalized();
  // The eyeballs never move (the lids slide over them).
  for (const char* side : {"l", "r"}) {
    StaticSphere s;
    s.name = std::string("eyeball_") + side;
    s.centre_mm = lm.Position(std::string("eyeball_centre_") + side);
    s.radius_mm = (lm.Position(std::string("pupil_") + side) - s.centre_mm).norm() + 0.3;
    rig.static_spheres.push_back(s);
  }
  rig.Validate("default rig");
  return rig;
}

}  // namespace facecap::face
