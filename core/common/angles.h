// Angles in degrees, wrapped: one definition for every module (core, drivers, daemon).
#pragma once

#include <cmath>

namespace saccade {

// [0, 360).
inline double wrap360(double deg) {
  double a = std::fmod(deg, 360.0);
  if (a < 0) a += 360.0;
  return a >= 360.0 ? 0.0 : a;  // a tiny negative angle rounds up to 360
}

// (-180, 180].
inline double wrap180(double deg) {
  const double a = wrap360(deg);
  return a > 180.0 ? a - 360.0 : a;
}

}  // namespace saccade
