#pragma once
/// Incrementally objective stress updates.
///
/// The Jaumann rate (docs/physics.md 4.3) S_dot = 2G D' + W S - S W is integrated
/// with the Hughes-Winget rotation R = (I - dt/2 W)^-1 (I + dt/2 W)
/// (Hughes & Winget 1980, Eq. 26): R is exactly orthogonal, so a rigid spin
/// rotates the stress without changing its invariants, at any step size.
#include "lamina/core/tensor.hpp"

namespace lamina {

/// The spin W = (L - L^T)/2 of a velocity gradient.
constexpr Mat3 spin(const Mat3& l) {
  Mat3 w;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) w.m[i][j] = 0.5 * (l.m[i][j] - l.m[j][i]);
  return w;
}

/// The rotation over one step of length dt under spin w (Hughes & Winget 1980):
/// R = (I - A)^-1 (I + A) with A = dt/2 w. For a skew A with axial vector a
/// (A x = a x x) this Cayley transform is R = I + 2 (A + A^2) / (1 + |a|^2),
/// A^2 = a a^T - |a|^2 I (Cayley-Rodrigues), which needs no inverse.
constexpr Mat3 incremental_rotation(const Mat3& w, double dt) {
  const double h = 0.5 * dt;
  // The axial vector of A = h w, from w's skew part (w is a spin: skew).
  const double ax = 0.5 * h * (w.m[2][1] - w.m[1][2]);
  const double ay = 0.5 * h * (w.m[0][2] - w.m[2][0]);
  const double az = 0.5 * h * (w.m[1][0] - w.m[0][1]);
  const double a2 = ax * ax + ay * ay + az * az;
  const double c = 2.0 / (1.0 + a2);
  Mat3 r;
  r.m = {{{1.0 + c * (ax * ax - a2), c * (ax * ay - az), c * (ax * az + ay)},
          {c * (ay * ax + az), 1.0 + c * (ay * ay - a2), c * (ay * az - ax)},
          {c * (az * ax - ay), c * (az * ay + ax), 1.0 + c * (az * az - a2)}}};
  return r;
}

}  // namespace lamina
