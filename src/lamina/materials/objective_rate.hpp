#pragma once
/// Incrementally objective stress updates.
///
/// The Jaumann rate (physics.md 4.3) S_dot = 2G D' + W S - S W is integrated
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

/// The rotation over one step of length dt under spin w (Hughes & Winget 1980).
constexpr Mat3 incremental_rotation(const Mat3& w, double dt) {
  Mat3 a = Mat3::identity(), b = Mat3::identity();
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) {
      a.m[i][j] -= 0.5 * dt * w.m[i][j];
      b.m[i][j] += 0.5 * dt * w.m[i][j];
    }
  return inverse(a, determinant(a)) * b;
}

}  // namespace lamina
