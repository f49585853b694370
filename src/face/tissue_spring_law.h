// The tissue's spring law (internal to tissue_model.cc / tissue_settle.cc): force magnitude
// (tension positive), its slope and its potential for a stretch s = length - rest (mm).
// Biphasic in tension (Lee et al. 1995): k up to eps * rest, k * stiff beyond (collagen fibres
// straighten). In compression a sheet spring saturates, m = k s y / (y - s) = k s / (1 - s u)
// (s < 0), with y = 1 / u the spring's compression yield length: slope k at s = 0 (continuous),
// |m| < k y, so skin yields rather than pushing back ever harder, and the negative transverse
// stiffness m / l that buckles a compressed sheet stays bounded. u = 0: linear in compression too.
#pragma once

#include <algorithm>
#include <cmath>

namespace facecap::face::internal {

template <typename T>
struct SpringResponse {
  T magnitude;  // m(s)
  T slope;      // dm/ds
};

// m(s) / length without branches and with one division (the force pass's inner loop):
// m = k (t + (stiff - 1) o + c / (1 - c u)), t = max(s, 0), c = min(s, 0), o = max(s - eps rest, 0).
template <typename T>
inline T SpringMagnitudePerLength(T s, T length, T rest, T k, T eps, T stiff, T inv_yield) {
  const T tension = std::max(s, T(0)), compression = std::min(s, T(0));
  const T over = std::max(s - eps * rest, T(0));
  const T yield = T(1) - compression * inv_yield;  // >= 1
  return k * ((tension + (stiff - T(1)) * over) * yield + compression) / (length * yield);
}
template <typename T>
inline T SpringMagnitude(T s, T rest, T k, T eps, T stiff, T inv_yield) {
  return SpringMagnitudePerLength(s, T(1), rest, k, eps, stiff, inv_yield);
}

template <typename T>
inline SpringResponse<T> SpringLaw(T s, T rest, T k, T eps, T stiff, T inv_yield) {
  const T magnitude = SpringMagnitude(s, rest, k, eps, stiff, inv_yield);
  if (s > eps * rest) return {magnitude, k * stiff};
  if (s >= T(0)) return {magnitude, k};
  const T q = T(1) / (T(1) - s * inv_yield);
  return {magnitude, k * q * q};
}

// Integral of SpringLaw's magnitude from 0 to s.
inline double SpringPotential(double s, double rest, double k, double eps, double stiff, double inv_yield) {
  const double limit = eps * rest;
  if (s > limit) {
    const double over = s - limit;
    return 0.5 * k * limit * limit + k * limit * over + 0.5 * k * stiff * over * over;
  }
  if (s >= 0 || inv_yield <= 0) return 0.5 * k * s * s;
  const double y = 1.0 / inv_yield;
  return k * y * (-s - y * std::log1p(-s / y));
}

}  // namespace facecap::face::internal
