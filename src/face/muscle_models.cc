#include "facecap/face/muscle_models.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>

namespace facecap::face {
namespace {
constexpr double kHalfPi = 1.57079632679489661923;
double Smoothstep(double e0, double e1, double x) {
  const double t = std::clamp((x - e0) / (e1 - e0), 0.0, 1.0);
  return t * t * (3.0 - 2.0 * t);
}

// Waters' radial ramps over a distance d: up from 0 at 0 to 1 at start, down to 0 at end.
double RadialFalloff(const Muscle& m, double d) {
  if (d <= 0 || d >= m.falloff_end_mm) return 0.0;
  return d <= m.falloff_start_mm
             ? std::cos((1.0 - d / m.falloff_start_mm) * kHalfPi)
             : std::cos((d - m.falloff_start_mm) / (m.falloff_end_mm - m.falloff_start_mm) * kHalfPi);
}

// Waters (1987) sheet muscle: parallel fibres over a band (see Muscle::sheet_half_width_mm).
Eigen::Vector3f SheetMuscleDisplacement(const Muscle& m, const Eigen::Vector3f& p) {
  const Eigen::Vector3d bone = m.bone_mm.cast<double>();
  const Eigen::Vector3d along_fibre = m.insertion_mm.cast<double>() - bone;
  const double length = along_fibre.norm();
  const Eigen::Vector3d fibre = along_fibre / length;
  const Eigen::Vector3d normal =
      (m.sheet_normal.cast<double>() - m.sheet_normal.cast<double>().dot(fibre) * fibre).normalized();
  const Eigen::Vector3d across = fibre.cross(normal);
  const Eigen::Vector3d q = p.cast<double>() - bone;
  const double s = q.dot(fibre), t = std::abs(q.dot(across)), h = std::abs(q.dot(normal));
  // A mobile origin (origin_slide > 0) also moves the skin above the origin line, over the galea.
  const double above = m.origin_slide > 0 ? length : 0.0;
  if (s <= -above || s >= m.falloff_end_mm || t >= m.sheet_half_width_mm || h >= 1.5 * m.sheet_depth_mm)
    return Eigen::Vector3f::Zero();
  const double lateral = std::cos(t / m.sheet_half_width_mm * kHalfPi);
  const double depth = 1.0 - Smoothstep(m.sheet_depth_mm, 1.5 * m.sheet_depth_mm, h);
  // Along the fibres: a smooth (zero-slope) rise from the origin line, 0.5 (1 - cos(pi s / start)),
  // so the origin leaves no crease (Waters' ramp starts with a slope: a wedge crease at the bone),
  // then Waters' fall-off beyond the insertion. With a mobile origin (sigma = origin_slide) the belly
  // shortens toward a point inside it: the insertion still moves 1, the origin line -sigma (toward the
  // insertion), (1 + sigma) rise - sigma between, and the aponeurosis above the origin follows it by
  // -sigma 0.5 (1 + cos(pi s / length)), fading to 0 one belly length above the origin.
  const double sigma = m.origin_slide;
  double along;
  if (s <= 0)
    along = -sigma * 0.5 * (1.0 + std::cos(s / length * 2.0 * kHalfPi));
  else if (s <= m.falloff_start_mm)
    along = (1.0 + sigma) * 0.5 * (1.0 - std::cos(s / m.falloff_start_mm * 2.0 * kHalfPi)) - sigma;
  else
    along = RadialFalloff(m, s);
  const double belly = s > 0 && s < length ? m.bulge * std::sin(s / length * 2.0 * kHalfPi) : 0.0;
  return (m.strength_mm * lateral * depth * (-along * fibre + belly * normal)).cast<float>();
}

}  // namespace

Eigen::Vector3f LinearMuscleDisplacement(const Muscle& m, const Eigen::Vector3f& p) {
  if (m.IsSheet()) return SheetMuscleDisplacement(m, p);
  const Eigen::Vector3d bone = m.bone_mm.cast<double>();
  const Eigen::Vector3d to_p = p.cast<double>() - bone;
  const double d = to_p.norm();
  if (d <= 1e-9 || d >= m.falloff_end_mm) return Eigen::Vector3f::Zero();
  const Eigen::Vector3d axis = (m.insertion_mm.cast<double>() - bone).normalized();
  const double angle = std::acos(std::clamp(to_p.dot(axis) / d, -1.0, 1.0));
  if (angle >= m.zone_half_angle_rad) return Eigen::Vector3f::Zero();
  // Waters 1987: angular fall-off cos(mu/omega * pi/2); radial fall-off by cosine ramps.
  const double a = std::cos(angle / m.zone_half_angle_rad * kHalfPi);
  return (-(m.strength_mm * a * RadialFalloff(m, d) / d) * to_p).cast<float>();
}

Eigen::Vector3f SphincterDisplacement(const Muscle& m, const Eigen::Vector3f& p) {
  const Eigen::Vector3f third = m.major_axis.cross(m.minor_axis);
  const Eigen::Vector3f q = p - m.centre_mm;
  const float u = q.dot(m.major_axis), v = q.dot(m.minor_axis), w = q.dot(third);
  const double rho2 =
      std::pow(u / m.semi_axes_mm.x(), 2) + std::pow(v / m.semi_axes_mm.y(), 2) + std::pow(w / m.semi_axes_mm.z(), 2);
  if (rho2 >= 1.0) return Eigen::Vector3f::Zero();
  const float f = static_cast<float>((1.0 - rho2) * (1.0 - rho2));
  const Eigen::Vector3f in_plane =
      static_cast<float>(m.squeeze) * u * m.major_axis + static_cast<float>(m.SqueezeMinor()) * v * m.minor_axis;
  return f * (-in_plane + static_cast<float>(m.pucker_mm) * third);
}

Eigen::Vector3f TranslateDisplacement(const Muscle& m) {
  const Eigen::Vector3f axis = m.insertion_mm - m.bone_mm;
  const float len = axis.norm();
  return len > 0 ? Eigen::Vector3f(static_cast<float>(m.strength_mm) / len * axis) : Eigen::Vector3f::Zero();
}

double JawSlitDistance(const Jaw& jaw, const Eigen::Vector3f& p) {
  const Eigen::Vector3f rel = p - jaw.mouth_centre_mm;
  const float half = static_cast<float>(jaw.mouth_half_width_mm);
  const float along = std::clamp(jaw.axis.dot(rel), -half, half);
  return (rel - along * jaw.axis).norm();
}

Eigen::Vector3f JawArcDisplacement(const Muscle& m, const Jaw& jaw, const Eigen::Vector3f& p) {
  const double t = 1.0 - JawSlitDistance(jaw, p) / m.falloff_end_mm;
  if (t <= 0) return Eigen::Vector3f::Zero();
  // The jaw's rotation (FaceModel::JawMove without the slide) at phi = -angle t^2, Rodrigues about the
  // hinge: the lip turns back up about the hinge; the condyle's glide, the bone's, is not undone.
  const double phi = -m.arc_angle_rad * t * t;
  const Eigen::Vector3f r = p - jaw.hinge_mm;
  const float c = static_cast<float>(std::cos(phi)), s = static_cast<float>(std::sin(phi));
  const Eigen::Vector3f moved = jaw.hinge_mm + c * r + s * jaw.axis.cross(r) + (1.0f - c) * jaw.axis.dot(r) * jaw.axis;
  return moved - p;
}

Eigen::Vector3f MuscleDisplacement(const Muscle& m, const Eigen::Vector3f& p) {
  switch (m.type) {
    case MuscleType::kJawArc: return Eigen::Vector3f::Zero();
    case MuscleType::kLinear: return LinearMuscleDisplacement(m, p);
    case MuscleType::kSphincter: return SphincterDisplacement(m, p);
    case MuscleType::kTranslate: return TranslateDisplacement(m);
  }
  return Eigen::Vector3f::Zero();
}

float JawMouthWeight(const Jaw& jaw, const Eigen::Vector3f& p) {
  // Plane through the hinge axis and the mouth centre; its normal points into the jaw (down).
  // With the axis such that +angle lowers the chin, axis x (mouth - hinge) points down into the jaw.
  const Eigen::Vector3f n = jaw.axis.cross(jaw.mouth_centre_mm - jaw.hinge_mm).normalized();
  const double d_hinge = n.dot(p - jaw.hinge_mm);
  // Distance from the slit segment (mouth centre +- half-width along the axis).
  const Eigen::Vector3f rel = p - jaw.mouth_centre_mm;
  const float along_slit = jaw.axis.dot(rel);
  const float along =
      std::clamp(along_slit, -static_cast<float>(jaw.mouth_half_width_mm), static_cast<float>(jaw.mouth_half_width_mm));
  const double from_slit = (rel - along * jaw.axis).norm();
  // Near the slit the divide is the level plane through it (normal = neck_normal, "down"), since
  // the slit curves back around the teeth; farther away it turns into the hinge plane.
  const double d_level = jaw.neck_normal.dot(rel);
  const double t = Smoothstep(8.0, 30.0, from_slit);
  const double d = (1.0 - t) * d_level + t * d_hinge;
  // At the corners (the outer 40 % of the slit's half-width and beyond) the divide widens by corner_blend_mm.
  const double corner = jaw.corner_blend_mm > 0
                            ? Smoothstep(0.6 * jaw.mouth_half_width_mm, jaw.mouth_half_width_mm, std::abs(along_slit))
                            : 0.0;
  const double half = jaw.slit_blend_mm + jaw.blend_growth * from_slit + jaw.corner_blend_mm * corner;
  double w = Smoothstep(-half, half, d);
  if (jaw.corner_radius_mm > 0) {  // the commissures follow the jaw part of the way (Jaw::corner_weight)
    const double to_corner = std::min((p - jaw.corner_l_mm).norm(), (p - jaw.corner_r_mm).norm());
    const double b = 1.0 - Smoothstep(0.0, jaw.corner_radius_mm, to_corner);
    w += b * (jaw.corner_weight - w);
  }
  return static_cast<float>(w);
}

float JawWeight(const Jaw& jaw, const Eigen::Vector3f& p) {
  const double below_neck =
      Smoothstep(-jaw.neck_blend_mm, jaw.neck_blend_mm, jaw.neck_normal.dot(p - jaw.neck_point_mm));
  return static_cast<float>(JawMouthWeight(jaw, p) * (1.0 - below_neck));
}

bool IsStatic(const MuscleRig& rig, const Eigen::Vector3f& p) {
  for (const StaticSphere& s : rig.static_spheres)
    if ((p - s.centre_mm).norm() < s.radius_mm) return true;
  return false;
}

}  // namespace facecap::face
