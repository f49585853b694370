// The epidermis' in-plane area term (internal to tissue_model.cc / tissue_settle.cc): each skin
// triangle's signed area ratio s = ((b - a) x (c - a)) . n0 / (2 A0), with n0 its unit rest normal
// and A0 its rest area (s = 1 at rest, s <= 0 once the triangle has folded over), is held above a
// floor s0 by E = k psi(s), k = k_area / |ds/dx|^2 at rest, psi = (s0 - s)^2 / 2 for s < s0 and 0
// above. s is bilinear in the positions, so the gradient and the Hessian are exact and cheap; the
// stiffness is bounded (no barrier), which the explicit integrator's step bound needs. It stands in for the missing
// in-plane resistance of sheet springs that yield in compression (tissue_spring_law.h): without it a compressed
// triangle flips at almost no cost (docs/face.md, "Physical mode").
#pragma once

namespace facecap::face::internal {

template <typename T>
struct AreaResponse {
  T slope;      // dpsi/ds (<= 0)
  T curvature;  // d2psi/ds2 (0 or 1)
};

template <typename T>
inline AreaResponse<T> AreaLaw(T s, T floor) {
  if (s >= floor) return {T(0), T(0)};
  return {s - floor, T(1)};
}

inline double AreaPotential(double s, double floor) { return s >= floor ? 0.0 : 0.5 * (floor - s) * (floor - s); }

}  // namespace facecap::face::internal
