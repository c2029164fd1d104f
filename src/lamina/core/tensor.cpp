#include "lamina/core/tensor.hpp"

#include <algorithm>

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
        const double t =
            (theta >= 0.0 ? 1.0 : -1.0) / (std::abs(theta) + std::sqrt(theta * theta + 1.0));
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

Sym3 positive_part_by_jacobi(const Sym3& s) {
  const Eigen3 e = eigen(s);
  const Sym3 d{
      std::max(e.values.x, 0.0), std::max(e.values.y, 0.0), std::max(e.values.z, 0.0), 0, 0, 0};
  return rotate(e.vectors, d);
}

}  // namespace

Sym3 positive_part(const Sym3& s) {
  bool determined = false;
  const Sym3 p = positive_part_lanes(s, determined);
  return determined ? p : positive_part_by_jacobi(s);
}

}  // namespace lamina
