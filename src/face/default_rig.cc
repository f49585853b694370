#include "facecap/face/default_rig.h"

#include <cmath>

#include "facecap/core/error.h"
#include "facecap/core/pick.h"

namespace facecap::face {
namespace {

constexpr double kDeg = 3.14159265358979323846 / 180.0;

class Placer {
 public:
  Placer(const Mesh& mesh) : mesh_(mesh) {}
  // The skin point seen from the front at (x, y); throws when the ray misses the face.
  Eigen::Vector3f Skin(float x, float y) const {
    const auto hit = PickVertex(mesh_.positions_mm, mesh_.triangles, Eigen::Vector3f(x, y, 1000.0f),
                                Eigen::Vector3f(0, 0, -1));
    if (!hit) throw Error("default rig: no skin at (" + std::to_string(x) + ", " + std::to_string(y) + ") mm");
    return hit->point_mm;
  }
  // A point `depth_mm` under the skin at (x, y).
  Eigen::Vector3f Bone(float x, float y, float depth_mm) const {
    return Skin(x, y) - Eigen::Vector3f(0, 0, depth_mm);
  }

 private:
  const Mesh& mesh_;
};

Muscle Linear(const std::string& name, const Eigen::Vector3f& bone, const Eigen::Vector3f& insertion,
              double zone_deg, double start_frac, double end_frac, double strength_mm) {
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

}  // namespace

MuscleRig MakeDefaultRig(const Mesh& face, const FaceLandmarks& lm) {
  const Placer at(face);
  MuscleRig rig;
  rig.name = "default-17";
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
      {"frontalis_inner", at.Bone(brow_inner_l.x() + 2, 108, 8), at.Skin(brow_inner_l.x(), brow_inner_l.y() + 1),
       35, 0.6, 1.2, 7.0},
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
    rig.muscles.push_back(Linear(std::string(s.name) + "_l", s.bone, s.insertion, s.zone_deg, s.start, s.end, s.strength_mm));
    auto mirror = [](Eigen::Vector3f p) { return Eigen::Vector3f(-p.x(), p.y(), p.z()); };
    rig.muscles.push_back(
        Linear(std::string(s.name) + "_r", mirror(s.bone), mirror(s.insertion), s.zone_deg, s.start, s.end, s.strength_mm));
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
