#include "lamina/core/tensor.hpp"

#include <algorithm>
#include <numbers>

namespace lamina {

// Cyclic Jacobi method (Golub & Van Loan, Matrix Computations, Alg. 8.5.3):
// robust for the small, well-scaled stress tensors the artificial stress needs.
Eigen3 eigen(const Sym3& s) {
  Mat3 a = to_mat(s);
  Mat3 v = Mat3::identity();
  for (int sweep = 0; sweep < 32; ++sweep) {
    const double off = a.m[0][1] * a.m[0][1] + a.m[0][2] * a.m[0][2] + a.m[1][2] * a.m[1][2];
    const double diag = a.m[0][0] * a.m[0][0] + a.m[1][1] * a.m[1][1] + a.m[2][2] * a.m[2][2];
    if (off <= 1e-30 * diag || off == 0.0) break;
    for (int p = 0; p < 2; ++p) {
      for (int q = p + 1; q < 3; ++q) {
        const double apq = a.m[p][q];
        if (apq == 0.0) continue;
        const double theta = (a.m[q][q] - a.m[p][p]) / (2.0 * apq);
        const double t = (theta >= 0.0 ? 1.0 : -1.0) / (std::abs(theta) + std::sqrt(theta * theta + 1.0));
        const double c = 1.0 / std::sqrt(t * t + 1.0);
        const double sn = t * c;
        for (int k = 0; k < 3; ++k) {  // a <- a J
          const double akp = a.m[k][p], akq = a.m[k][q];
          a.m[k][p] = c * akp - sn * akq;
          a.m[k][q] = sn * akp + c * akq;
        }
        for (int k = 0; k < 3; ++k) {  // a <- J^T a
          const double apk = a.m[p][k], aqk = a.m[q][k];
          a.m[p][k] = c * apk - sn * aqk;
          a.m[q][k] = sn * apk + c * aqk;
        }
        for (int k = 0; k < 3; ++k) {  // v <- v J
          const double vkp = v.m[k][p], vkq = v.m[k][q];
          v.m[k][p] = c * vkp - sn * vkq;
          v.m[k][q] = sn * vkp + c * vkq;
        }
      }
    }
  }
  return {{a.m[0][0], a.m[1][1], a.m[2][2]}, v};
}

namespace {

Sym3 outer_scaled(const Vec3& v, double l) {
  return {l * v.x * v.x, l * v.y * v.y, l * v.z * v.z, l * v.y * v.z, l * v.x * v.z, l * v.x * v.y};
}

// Unit eigenvector of s for the simple eigenvalue l: the rows of s - l I span
// the plane normal to it, so the longest cross product of two rows is along
// it. False where no pair of rows is clearly independent (a repeated l).
bool eigenvector(const Sym3& s, double l, Vec3& v) {
  const Vec3 r0{s.xx - l, s.xy, s.xz}, r1{s.xy, s.yy - l, s.yz}, r2{s.xz, s.yz, s.zz - l};
  const Vec3 c[3] = {cross(r0, r1), cross(r0, r2), cross(r1, r2)};
  int best = 0;
  double n2 = dot(c[0], c[0]);
  for (int k = 1; k < 3; ++k) {
    const double m2 = dot(c[k], c[k]);
    if (m2 > n2) { n2 = m2; best = k; }
  }
  const double a2 = dot(r0, r0) + dot(r1, r1) + dot(r2, r2);
  // |r_a x r_b|^2 ~ a2^2 sin^2: below 1e-16 the rows are parallel to round-off.
  if (!(n2 > 1e-16 * a2 * a2)) return false;
  v = (1.0 / std::sqrt(n2)) * c[best];
  return true;
}

Sym3 positive_part_by_jacobi(const Sym3& s) {
  const Eigen3 e = eigen(s);
  const Sym3 d{std::max(e.values.x, 0.0), std::max(e.values.y, 0.0), std::max(e.values.z, 0.0), 0, 0, 0};
  return rotate(e.vectors, d);
}

}  // namespace

Sym3 positive_part(const Sym3& s) {
  // Eigenvalues m + 2 sqrt(p) cos(phi + 2 pi k / 3) of s = m I + K, with
  // p = K:K / 6 and cos(3 phi) = det(K) / (2 p^1.5).
  const double m = trace(s) / 3.0;
  const Sym3 k{s.xx - m, s.yy - m, s.zz - m, s.yz, s.xz, s.xy};
  const double p = contract(k, k) / 6.0;
  if (p == 0.0) return m > 0.0 ? s : Sym3{};  // isotropic
  const double sp = std::sqrt(p);
  const double c3 = std::clamp(determinant(k) / (2.0 * p * sp), -1.0, 1.0);
  const double phi = std::acos(c3) / 3.0;  // in [0, pi/3]
  // cos(phi + 2 pi / 3) = -cos(phi) / 2 - sin(phi) sqrt(3) / 2: GCC makes
  // the sine and cosine of one angle a single sincos call, in place of two
  // cosines (this runs for every particle in tension, each step).
  const double sin_phi = std::sin(phi), cos_phi = std::cos(phi);
  const double l1 = m + 2.0 * sp * cos_phi;                                          // largest
  const double l3 = m - sp * (cos_phi + std::numbers::sqrt3 * sin_phi);               // smallest
  const double l2 = 3.0 * m - l1 - l3;
  if (l1 <= 0.0) return Sym3{};
  if (l3 >= 0.0) return s;
  Vec3 v;
  if (l2 <= 0.0) {
    if (!eigenvector(s, l1, v)) return positive_part_by_jacobi(s);
    return outer_scaled(v, l1);
  }
  if (!eigenvector(s, l3, v)) return positive_part_by_jacobi(s);
  return s - outer_scaled(v, l3);
}

}  // namespace lamina
