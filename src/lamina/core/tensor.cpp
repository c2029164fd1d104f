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

// Unit eigenvector of s for an eigenvalue l that is well separated from the
// other two: the rows of s - l I then span the plane normal to it, and the
// longest cross product of two rows is along it. False only where every cross
// product vanishes (a NaN tensor, or one whose stresses underflow).
bool eigenvector(const Sym3& s, double l, Vec3& v) {
  const Vec3 r0{s.xx - l, s.xy, s.xz}, r1{s.xy, s.yy - l, s.yz}, r2{s.xz, s.yz, s.zz - l};
  const Vec3 c[3] = {cross(r0, r1), cross(r0, r2), cross(r1, r2)};
  int best = 0;
  double n2 = dot(c[0], c[0]);
  for (int k = 1; k < 3; ++k) {
    const double m2 = dot(c[k], c[k]);
    if (m2 > n2) { n2 = m2; best = k; }
  }
  if (!(n2 > 0x1p-1000)) return false;  // keeps 1 / sqrt(n2) finite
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
  // Definite tensors need no eigenvalues (leading principal minors,
  // Sylvester's criterion); they are many of the particles the artificial
  // stress asks about. The minors' rounding errors are below about
  // 3 eps |s|^2 and 24 eps |s|^3 (|s| the Frobenius norm); a minor is trusted
  // only beyond 1e-13 times that power of |s|, so that a tensor with small
  // eigenvalues of either sign (whose determinant rounding can flip) takes
  // the full path below.
  const double n2 = contract(s, s);
  const double d2 = s.xx * s.yy - s.xy * s.xy, d3 = determinant(s);
  if (d2 > 1e-13 * n2 && d3 * d3 > 1e-26 * (n2 * n2 * n2)) {
    if (s.xx < 0.0 && d3 < 0.0) return Sym3{};  // negative definite
    if (s.xx > 0.0 && d3 > 0.0) return s;       // positive definite
  }
  // Eigenvalues of s = m I + K: m + 2 sqrt(p) t with t a root of the
  // Chebyshev cubic 4 t^3 - 3 t = c3, where p = K:K / 6 and
  // c3 = det(K) / (2 p^1.5) (the trigonometric solution's t = cos(phi + 2 pi k / 3)).
  const double m = trace(s) / 3.0;
  const Sym3 k{s.xx - m, s.yy - m, s.zz - m, s.yz, s.xz, s.xy};
  const double p = contract(k, k) / 6.0;
  if (p == 0.0) return m > 0.0 ? s : Sym3{};  // isotropic
  const double sp = std::sqrt(p);
  const double c3 = std::clamp(determinant(k) / (2.0 * p * sp), -1.0, 1.0);
  // The eigenvalue farthest from the other two: the largest where c3 >= 0,
  // the smallest otherwise; at least sqrt(3) sp from both. Its t is the
  // root in [cos(pi / 6), 1] of 4 t^3 - 3 t = |c3| (with the sign of c3),
  // where the cubic's slope is at least 6: Newton's method from the least-
  // squares quadratic in |c3| (error below 5.4e-4) converges to round-off in
  // three steps (5e-7, 4e-13, 1e-16), without the acos, sin and cos of the
  // trigonometric solution.
  const double u = std::abs(c3);
  double t = 0.8665611728572028 + u * (0.15959016718090013 - 0.026568778219297002 * u);
  for (int it = 0; it < 3; ++it) t -= (t * (4.0 * t * t - 3.0) - u) / (12.0 * t * t - 3.0);
  const double l = m + std::copysign(2.0 * sp * t, c3);
  // Deflating it leaves the other two in the plane normal to its eigenvector
  // v: P = s - l v v^T holds them, with their mean mu = (tr s - l) / 2 and
  // half-difference r = |P - mu (I - v v^T)| / sqrt(2), both accurate to
  // round-off however close the two are (where the cubic's roots are not).
  // With the pair l+- = mu +- r and eigenvectors w+-,
  // P - l- (I - v v^T) = 2 r w+ w+^T, so P's positive part, where the pair
  // lies across zero, is l+ / (2 r) times that: the pair's own eigenvectors
  // (undetermined as the two meet) are never needed.
  Vec3 v;
  if (!eigenvector(s, l, v)) return positive_part_by_jacobi(s);
  const Sym3 vv = outer_scaled(v, 1.0);
  const Sym3 plane = Sym3{1.0, 1.0, 1.0, 0.0, 0.0, 0.0} - vv;  // I - v v^T
  const Sym3 pp = s - l * vv;
  const double mu = 0.5 * (trace(s) - l);
  const Sym3 d = pp - mu * plane;
  const double r = std::sqrt(0.5 * contract(d, d));
  const double hi = mu + r, lo = mu - r;
  const Sym3 own = l > 0.0 ? l * vv : Sym3{};
  if (lo >= 0.0) return own + pp;
  if (hi <= 0.0) return own;
  return own + (hi / (2.0 * r)) * (pp - lo * plane);
}

}  // namespace lamina
