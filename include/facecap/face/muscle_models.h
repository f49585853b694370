// Per-point models of the rig's actuators, evaluated on rest positions (mm, mesh frame).
#pragma once

#include <Eigen/Core>

#include "facecap/face/muscle_rig.h"

namespace facecap::face {

// Waters (1987) linear muscle: the displacement (mm) a unit contraction gives the rest point p,
// toward the bone: strength * A(angle) * R(distance) * (bone - p)/|bone - p|, with
// A = cos(angle / zone * pi/2) inside the angular zone and R a cosine ramp up from the bone to
// falloff_start and down to 0 at falloff_end. Exactly zero outside the zone; continuous at its edge.
Eigen::Vector3f LinearMuscleDisplacement(const Muscle& muscle, const Eigen::Vector3f& p);

// Sphincter (ellipsoid, "string bag") muscle: the displacement (mm) per unit contraction: toward
// the ellipsoid's third axis within the major/minor plane by squeeze * (1 - rho^2)^2 of the
// in-plane offset, plus pucker_mm * (1 - rho^2)^2 along the third axis. Zero for rho >= 1.
Eigen::Vector3f SphincterDisplacement(const Muscle& muscle, const Eigen::Vector3f& p);

// A glide (kTranslate): strength_mm along bone_mm -> insertion_mm, the same for every point (the
// mask, applied by FaceModel, confines it).
Eigen::Vector3f TranslateDisplacement(const Muscle& muscle);

// A jaw arc (kJawArc) at rest point p (before the mask): needs the jaw (its hinge, axis, slide, slit).
Eigen::Vector3f JawArcDisplacement(const Muscle& muscle, const Jaw& jaw, const Eigen::Vector3f& p);
// Distance (mm) from p to the jaw's slit segment (mouth centre +- mouth_half_width_mm along the axis).
double JawSlitDistance(const Jaw& jaw, const Eigen::Vector3f& p);

// Any of the above, by the muscle's type (before the mask); zero for a jaw arc (JawArcDisplacement).
Eigen::Vector3f MuscleDisplacement(const Muscle& muscle, const Eigen::Vector3f& p);

// How much a rest point follows the jaw, in [0, 1] (see Jaw), with the neck plane's fade
// (FaceModel uses the geodesic neck fade instead when jaw.neck_fade_mm > 0).
float JawWeight(const Jaw& jaw, const Eigen::Vector3f& p);
// The mouth divide alone: 1 on the jaw's side of the slit / hinge plane, 0 on the upper face's.
float JawMouthWeight(const Jaw& jaw, const Eigen::Vector3f& p);

// True when p lies in one of the rig's static spheres (the eyeballs): nothing moves it.
bool IsStatic(const MuscleRig& rig, const Eigen::Vector3f& p);

}  // namespace facecap::face
