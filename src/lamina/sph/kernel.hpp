#pragma once
/// SPH smoothing kernels in 3-D, support radius 2h (docs/physics.md 2).
///
/// Each kernel is a small value type with `value(r, h)` and `derivative(r, h)`
/// (dW/dr); the pair loops take the kernel as a template parameter so that the
/// inner loop is monomorphic.
#include <cmath>
#include <numbers>

namespace lamina {

/// Cubic B-spline (Monaghan & Lattanzio 1985), 3-D normalisation 1/(pi h^3).
///
/// Besides value(r, h) and derivative(r, h), each kernel gives its shape in
/// q = r / h for the optimised pair loops (sph/pair_loops), which hoist the
/// powers of h out of the loop: W = norm / h^3 shape(q), dW/dr = norm / h^4
/// shape_slope(q).
struct CubicSplineKernel {
  static constexpr double support = 2.0;  ///< in units of h
  static constexpr double norm = 1.0 / std::numbers::pi;
  static double shape(double q) {
    const double t = 2.0 - q;
    return q < 1.0 ? 1.0 - 1.5 * q * q + 0.75 * q * q * q : (q < 2.0 ? 0.25 * t * t * t : 0.0);
  }
  static double shape_slope(double q) {
    const double t = 2.0 - q;
    return q < 1.0 ? -3.0 * q + 2.25 * q * q : (q < 2.0 ? -0.75 * t * t : 0.0);
  }
  static double value(double r, double h) {
    const double q = r / h;
    const double sigma = 1.0 / (std::numbers::pi * h * h * h);
    if (q < 1.0) return sigma * (1.0 - 1.5 * q * q + 0.75 * q * q * q);
    if (q < 2.0) {
      const double t = 2.0 - q;
      return sigma * 0.25 * t * t * t;
    }
    return 0.0;
  }
  static double derivative(double r, double h) {
    const double q = r / h;
    const double sigma = 1.0 / (std::numbers::pi * h * h * h * h);
    if (q < 1.0) return sigma * (-3.0 * q + 2.25 * q * q);
    if (q < 2.0) {
      const double t = 2.0 - q;
      return -sigma * 0.75 * t * t;
    }
    return 0.0;
  }
};

/// Wendland C2 (Wendland 1995; Dehnen & Aly 2012, Table 1), support 2h,
/// 3-D normalisation 21/(16 pi h^3).
struct WendlandC2Kernel {
  static constexpr double support = 2.0;
  static constexpr double norm = 21.0 / (16.0 * std::numbers::pi);
  static double shape(double q) {
    const double t = q < 2.0 ? 1.0 - 0.5 * q : 0.0;
    const double t2 = t * t;
    return t2 * t2 * (2.0 * q + 1.0);
  }
  static double shape_slope(double q) {
    const double t = q < 2.0 ? 1.0 - 0.5 * q : 0.0;
    return -5.0 * q * t * t * t;
  }
  static double value(double r, double h) {
    const double q = r / h;
    if (q >= 2.0) return 0.0;
    const double t = 1.0 - 0.5 * q;
    const double t2 = t * t;
    return 21.0 / (16.0 * std::numbers::pi * h * h * h) * t2 * t2 * (2.0 * q + 1.0);
  }
  static double derivative(double r, double h) {
    const double q = r / h;
    if (q >= 2.0) return 0.0;
    const double t = 1.0 - 0.5 * q;
    // d/dq [t^4 (2q + 1)] = -5 q t^3
    return 21.0 / (16.0 * std::numbers::pi * h * h * h * h) * (-5.0 * q * t * t * t);
  }
};

}  // namespace lamina
