// The tissue's spring law (internal to tissue_model.cc / tissue_settle.cc): force magnitude
// (tension positive), its slope and its potential for a stretch s = length - rest (mm).
// Biphasic in tension (Lee et al. 1995): k up to eps * rest, k * stiff beyond (collagen fibres
// straighten). In compression a sheet spring saturates, m = k s y / (y - s) (s < 0), with y the
// spring's compression yield length: slope k at s = 0 (continuous), |m| < k y, so skin yields
// rather than pushing back ever harder, and the negative transverse stiffness m / l that buckles a
// compressed sheet stays bounded. y = 0: linear in compression too.
#pragma once

#include <cmath>

namespace facecap::face::internal {

template <typename T>
struct SpringResponse {
  T magnitude;  // m(s)
  T slope;      // dm/ds
};

template <typename T>
inline SpringResponse<T> SpringLaw(T s, T rest, T k, T eps, T stiff, T yield) {
  const T limit = eps * rest;
  if (s > limit) return {k * (limit + stiff * (s - limit)), k * stiff};
  if (s >= T(0) || yield <= T(0)) return {k * s, k};
  const T inv = T(1) / (yield - s);
  return {k * s * yield * inv, k * yield * yield * inv * inv};
}

// Integral of SpringLaw's magnitude from 0 to s.
inline double SpringPotential(double s, double rest, double k, double eps, double stiff, double yield) {
  const double limit = eps * rest;
  if (s > limit) {
    const double over = s - limit;
    return 0.5 * k * limit * limit + k * limit * over + 0.5 * k * stiff * over * over;
  }
  if (s >= 0 || yield <= 0) return 0.5 * k * s * s;
  return k * yield * (-s - yield * std::log1p(-s / yield));
}

}  // namespace facecap::face::internal
