// The smoothness prior of the muscle IK (issue 12). With the default rig (37 muscles + jaw) and
// 12 markers the IK is underdetermined: many muscle mixes put the marker vertices on their targets,
// and they differ between the markers, where nothing observes them. Among them the IK prefers the
// mix whose displacement of the whole surface is smoothest, the principle of the thin-plate spline
// (Duchon 1977; Bookstein 1989) applied inside the rig's span: it spreads what the markers show
// over neighbouring muscles (inner and outer frontalis together) instead of one narrow field.
//   E(c) = sum_v A_v |(Laplace u)_v|^2,  u = sum_k c_k D_k  =>  E = c^T G c,
// with D_k the DOF's unit displacement field (the jaw's linearised at rest: w (slide + axis x
// (p - hinge)) per rad), the umbrella Laplacian scaled by the vertex's mean edge length h,
// (Laplace u)_v ~ 4 (mean of the neighbours' u - u_v) / h^2, and A_v = sqrt(3)/2 h^2; boundary
// vertices (the mask's rim, the lips' and lids' edges) are left out (a one-sided umbrella is a
// gradient, not a curvature). G is dimensionless (mm per mm^2, squared, times mm^2).
#pragma once

#include <Eigen/Core>

#include "facecap/face/face_model.h"

namespace facecap::perform {

// G (DOFs x DOFs, symmetric positive semi-definite). A mesh without triangles gives zeros.
Eigen::MatrixXd SurfaceSmoothnessGram(const face::FaceModel& face);

}  // namespace facecap::perform
