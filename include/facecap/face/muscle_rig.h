// The muscle rig: data that lives beside a face mesh, in the mesh's coordinates (mm), as plain
// points and directions, so it carries onto another mesh by warping its points (WarpRig).
// File format (JSON) in docs/face.md; the default face's rig is assets/rigs/default_rig.json.
#pragma once

#include <Eigen/Core>
#include <functional>
#include <limits>
#include <string>
#include <vector>

namespace facecap::face {

// kLinear: Waters (1987) linear muscle; kSphincter: an ellipsoid (string bag); kTranslate: a rigid
// glide of its (masked) region by strength_mm along bone_mm -> insertion_mm (the jaw's sideways and
// forward glide, driven by the pterygoids: the mask is kJaw).
// kJawArc (issue 12, session 8): its (masked) region carried back along the jaw's arc, toward closed, by
// arc_angle_rad per unit, fading with the distance from the mouth's slit (the lips sealed over an
// open jaw: the orbicularis oris and the mentalis lift the lower lip against the jaw's opening).
enum class MuscleType { kLinear, kSphincter, kTranslate, kJawArc };

// Where a muscle may act, from the jaw's mouth divide (face::Jaw): everywhere, only above the lips'
// slit (the upper lip's part of the orbicularis oris), only below it, or weighted by the jaw's
// weight (what the jaw carries, neck fade included).
enum class MuscleMask { kNone, kUpperLip, kLowerLip, kJaw };
const char* MuscleMaskName(MuscleMask mask);  // "none", "upper_lip", "lower_lip", "jaw"

// One muscle, one degree of freedom (its contraction, dimensionless, clamped to [min, max]).
struct Muscle {
  std::string name;
  MuscleType type = MuscleType::kLinear;
  double min_contraction = 0.0;
  double max_contraction = 1.0;
  MuscleMask mask = MuscleMask::kNone;

  // Linear muscle (Waters 1987): attached to the bone at `bone_mm`, inserted into the skin at
  // `insertion_mm`. A vertex within `zone_half_angle_rad` of the bone->insertion vector and closer
  // than `falloff_end_mm` to the bone is pulled toward the bone by
  // contraction * strength_mm * cos(angle/zone * pi/2) * radial(distance), where radial rises from
  // 0 at the bone to 1 at falloff_start_mm and falls back to 0 at falloff_end_mm (cosine ramps).
  Eigen::Vector3f bone_mm = Eigen::Vector3f::Zero();
  Eigen::Vector3f insertion_mm = Eigen::Vector3f::Zero();
  double zone_half_angle_rad = 0.5;
  double falloff_start_mm = 20.0;
  double falloff_end_mm = 40.0;
  double strength_mm = 10.0;
  // A sheet (Waters 1987's sheet muscle; issue 12, the medial frontalis): with sheet_half_width_mm
  // > 0 the fibres run parallel to bone -> insertion over a band of that half-width (across, along
  // the direction normal to both the fibres and `sheet_normal`), instead of converging on the bone.
  // A point at distance s along the fibres from the origin line, t across and h out along
  // sheet_normal moves toward the origin, parallel to the fibres, by
  //   contraction * strength_mm * cos(t / half_width * pi/2) * radial(s) * depth(h),
  // radial as above (with s for the distance), depth 1 within sheet_depth_mm of the sheet's plane
  // and fading to 0 at 1.5 sheet_depth_mm; and out along sheet_normal by bulge times that with
  // sin(pi s / length) for radial over the belly (0 < s < length): a shortening muscle thickens.
  // zone_half_angle_rad is unused by a sheet. 0 = Waters' point-attachment linear muscle.
  double sheet_half_width_mm = 0.0;
  // Unit, out of the skin; its part orthogonal to the fibres is used (it must not be parallel to them).
  Eigen::Vector3f sheet_normal = Eigen::Vector3f::UnitZ();
  double sheet_depth_mm = 20.0;
  double bulge = 0.0;  // the belly's outward motion per unit of pull (0..2)
  // A sheet whose origin is not bone but a mobile aponeurosis (the frontalis on the galea, issue 12
  // session 9): the origin line moves toward the insertion by origin_slide x the insertion's motion
  // (0..1; 0 = a fixed origin), the skin above it with it, fading over one belly length.
  double origin_slide = 0.0;
  bool IsSheet() const { return type == MuscleType::kLinear && sheet_half_width_mm > 0; }

  // Sphincter (ellipsoid) muscle: a string bag. `semi_axes_mm` along (major_axis, minor_axis,
  // major x minor). A vertex at normalised ellipsoid radius rho < 1 moves the fraction
  // contraction * squeeze * (1 - rho^2)^2 of the way toward the ellipsoid's third axis (within the
  // major/minor plane), and out along the third axis by contraction * pucker_mm * (1 - rho^2)^2.
  Eigen::Vector3f centre_mm = Eigen::Vector3f::Zero();
  Eigen::Vector3f semi_axes_mm = Eigen::Vector3f::Ones();
  Eigen::Vector3f major_axis = Eigen::Vector3f::UnitX();  // unit
  Eigen::Vector3f minor_axis = Eigen::Vector3f::UnitY();  // unit, orthogonal to major_axis
  double squeeze = 0.3;                                   // 0..0.95: never pulls a vertex across the centre
  // Squeeze along the minor axis when it differs (NaN: the same as squeeze); -0.95..0.95, negative
  // opens (the lips' funnel, the eyelids' widening).
  double squeeze_minor = std::numeric_limits<double>::quiet_NaN();
  double SqueezeMinor() const { return squeeze_minor == squeeze_minor ? squeeze_minor : squeeze; }
  double pucker_mm = 0.0;

  // Jaw arc (kJawArc): a point at distance d from the jaw's slit segment turns about the jaw's hinge
  // axis by -arc_angle_rad * (1 - d / falloff_end_mm)^2 (0 beyond falloff_end_mm): back up the jaw's
  // arc, so with the jaw open by about that angle the lips meet again, shifted only by the condyle's
  // glide (the bone's, not undone). Needs a mask (lower_lip: the lower lip and the chin's soft tissue).
  double arc_angle_rad = 0.0;
};

// The jaw: one DOF (angle, rad; positive opens the mouth): a rotation about an axis through the
// hinge, coupled with a slide of the hinge (the condyle gliding forward along the articular
// eminence as the mouth opens): at parameter phi a point moves to hinge + phi slide + R(phi)(p - hinge).
// Each vertex follows with a smooth weight w in [0, 1] (phi = w angle) computed from its rest
// position: 1 below the plane through the hinge axis and the mouth centre (blend half-width
// slit_blend_mm on the mouth slit, growing by blend_growth per mm of distance from the slit
// segment, so the lips part cleanly all along the slit and the cheeks blend smoothly), times the
// neck fade: with neck_fade_mm > 0, a smoothstep of the surface (geodesic) distance from the
// vertices beyond the neck plane, 0 there and 1 at neck_fade_mm up the neck and under the chin (so
// the under-chin gathers the chin's motion over that length instead of folding); with
// neck_fade_mm = 0, a smoothstep across the neck plane itself (half-width neck_blend_mm).
// corner_blend_mm (issue 12) widens the divide at the mouth's corners, where the slit ends: the
// commissure follows the jaw part of the way (ICT's jawOpen moves the corners 36 % as far as the
// lower lip), and the stretch of a mouth opened 30 deg spreads over the corner's skin instead of
// a few triangles (0 = the sharp divide of older rigs).
struct Jaw {
  std::string name = "jaw";
  Eigen::Vector3f hinge_mm = Eigen::Vector3f::Zero();
  Eigen::Vector3f axis = Eigen::Vector3f::UnitX();  // unit; +angle rotates the chin down
  double min_angle_rad = -0.05;
  double max_angle_rad = 0.35;
  Eigen::Vector3f mouth_centre_mm = Eigen::Vector3f::Zero();
  double mouth_half_width_mm = 0.0;  // the slit runs this far either side of mouth_centre_mm along the axis
  double slit_blend_mm = 0.4;
  double blend_growth = 0.25;
  double corner_blend_mm = 0.0;  // extra half-width of the divide at and beyond the slit's ends
  // The commissures (issue 12, session 8): within corner_radius_mm of either mouth corner (the
  // modiolus, where the upper and lower lips' fibres cross) the divide is blended toward
  // corner_weight, 1 - smoothstep(0, corner_radius_mm, distance) of the way, so the corner follows
  // the jaw part of the way instead of wholly (below the slit's level) or not at all.
  // corner_radius_mm = 0 (the default, older rigs) = no commissure blend.
  Eigen::Vector3f corner_l_mm = Eigen::Vector3f::Zero(), corner_r_mm = Eigen::Vector3f::Zero();
  double corner_weight = 0.5;
  double corner_radius_mm = 0.0;
  Eigen::Vector3f neck_point_mm = Eigen::Vector3f::Zero();
  Eigen::Vector3f neck_normal = -Eigen::Vector3f::UnitY();  // unit, pointing away from the jaw
  double neck_blend_mm = 12.0;
  double neck_fade_mm = 0.0;                                   // > 0: geodesic neck fade over this length
  Eigen::Vector3f slide_mm_per_rad = Eigen::Vector3f::Zero();  // hinge translation per rad (0: a pure hinge)
};

// A region no muscle or jaw moves (an eyeball): vertices within radius_mm of the centre.
struct StaticSphere {
  std::string name;
  Eigen::Vector3f centre_mm = Eigen::Vector3f::Zero();
  double radius_mm = 0.0;
};

struct MuscleRig {
  std::string name;
  std::vector<Muscle> muscles;  // DOFs 0..n-1, in file order
  Jaw jaw;                      // DOF n
  std::vector<StaticSphere> static_spheres;

  int DofCount() const { return static_cast<int>(muscles.size()) + 1; }
  int FindMuscle(const std::string& name) const;  // -1 when absent; "jaw" gives DofCount()-1
  // Throws facecap::Error prefixed by `source`, naming the muscle and field that is wrong.
  void Validate(const std::string& source) const;
};

// Loads and validates a rig file. Errors name the file, the muscle and the field:
// "rig.json: muscle 'zygomatic_major_l': field 'insertion_mm' must be [x, y, z] (mm)".
MuscleRig LoadMuscleRig(const std::string& path);
MuscleRig MuscleRigFromJsonText(const std::string& text, const std::string& source);
std::string MuscleRigToJsonText(const MuscleRig& rig);
// Writes the rig (validated first); throws facecap::Error when it cannot be written.
void SaveMuscleRig(const MuscleRig& rig, const std::string& path);

// Carries a rig onto another mesh: every point (bones, insertions, centres, axis end points,
// hinge, mouth and neck points) is mapped by `warp` (e.g. an RBF from this mesh to the other);
// lengths and directions are re-derived from the warped points, angles and ratios are kept.
MuscleRig WarpRig(const MuscleRig& rig, const std::function<Eigen::Vector3f(const Eigen::Vector3f&)>& warp);

}  // namespace facecap::face
