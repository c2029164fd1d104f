#include "lamina/materials/orthotropic.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace lamina {
namespace {

/// The tensor index pair (i, j) of each Voigt index 0..5 (11, 22, 33, 23, 31, 12).
constexpr int voigt_pair[6][2] = {{0, 0}, {1, 1}, {2, 2}, {1, 2}, {0, 2}, {0, 1}};

/// The Voigt index of the tensor pair (i, j).
constexpr int voigt_index(int i, int j) {
  if (i == j) return i;
  return 6 - i - j;  // (1,2) -> 3, (0,2) -> 4, (0,1) -> 5
}

/// The 3x3 normal block S_ij, i, j in {1, 2, 3}, of docs/physics.md 4.1.
Mat3 normal_compliance(const EngineeringConstants& c) {
  Mat3 s;
  s.m = {{{1.0 / c.e1, -c.nu12 / c.e1, -c.nu13 / c.e1},
          {-c.nu12 / c.e1, 1.0 / c.e2, -c.nu23 / c.e2},
          {-c.nu13 / c.e1, -c.nu23 / c.e2, 1.0 / c.e3}}};
  return s;
}

}  // namespace

std::string EngineeringConstants::validate() const {
  const double moduli[6] = {e1, e2, e3, g12, g13, g23};
  const char* names[6] = {"e1", "e2", "e3", "g12", "g13", "g23"};
  for (int k = 0; k < 6; ++k) {
    if (!std::isfinite(moduli[k]) || moduli[k] <= 0.0) {
      return std::string(names[k]) + " must be a positive modulus";
    }
  }
  for (double nu : {nu12, nu13, nu23}) {
    if (!std::isfinite(nu)) return "Poisson ratios must be finite";
  }
  // Sylvester's criterion on the normal block scaled to unit diagonal
  // (D^-1/2 S D^-1/2 with D = diag S), so the test is free of the units'
  // magnitude: 1 - a^2 > 0 and 1 - a^2 - b^2 - c^2 + 2abc > 0.
  const Mat3 s = normal_compliance(*this);
  const double a = s.m[0][1] / std::sqrt(s.m[0][0] * s.m[1][1]);
  const double b = s.m[0][2] / std::sqrt(s.m[0][0] * s.m[2][2]);
  const double d = s.m[1][2] / std::sqrt(s.m[1][1] * s.m[2][2]);
  if (1.0 - a * a <= 0.0 || 1.0 - a * a - b * b - d * d + 2.0 * a * b * d <= 0.0) {
    return "the compliance is not positive definite (Poisson ratios too large for the moduli: "
           "need nu12^2 < e1/e2, nu13^2 < e1/e3, nu23^2 < e2/e3 and a positive determinant)";
  }
  return "";
}

Stiffness compliance_matrix(const EngineeringConstants& c) {
  Stiffness s{};
  const Mat3 n = normal_compliance(c);
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) s[i][j] = n.m[i][j];
  s[3][3] = 1.0 / c.g23;  // S44 (docs/physics.md 4.1)
  s[4][4] = 1.0 / c.g13;  // S55
  s[5][5] = 1.0 / c.g12;  // S66
  return s;
}

Stiffness stiffness_matrix(const EngineeringConstants& c) {
  // The shear terms are uncoupled, so only the normal block needs inverting.
  const Mat3 n = normal_compliance(c);
  const Mat3 inv = inverse(n, determinant(n));
  Stiffness k{};
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) k[i][j] = 0.5 * (inv.m[i][j] + inv.m[j][i]);
  k[3][3] = c.g23;  // C44
  k[4][4] = c.g13;  // C55
  k[5][5] = c.g12;  // C66
  return k;
}

Sym3 stress_rate(const Stiffness& c, const Sym3& d) {
  // Engineering strain rates in Voigt order (Yashiro et al., Eq. 1).
  const double e[6] = {d.xx, d.yy, d.zz, 2.0 * d.yz, 2.0 * d.xz, 2.0 * d.xy};
  Sym3 r;
  for (int i = 0; i < 6; ++i) {
    double sum = 0.0;
    for (int j = 0; j < 6; ++j) sum += c[i][j] * e[j];
    r.voigt(i) = sum;
  }
  return r;
}

Stiffness multiply(const Stiffness& a, const Stiffness& b) {
  Stiffness r{};
  for (int i = 0; i < 6; ++i)
    for (int j = 0; j < 6; ++j) {
      double sum = 0.0;
      for (int k = 0; k < 6; ++k) sum += a[i][k] * b[k][j];
      r[i][j] = sum;
    }
  return r;
}

Stiffness rotate_stiffness(const Stiffness& material, const Mat3& q) {
  // Bond matrix of sigma = q sigma' q^T in Voigt form: sigma_I = M_IJ sigma'_J with
  // M_IJ = q_ip q_jp for a normal J = (p, p) and q_ip q_jq + q_iq q_jp for a
  // shear J = (p, q). With engineering strains eps' = M^T eps, so C = M C' M^T.
  Stiffness m{};
  for (int big_i = 0; big_i < 6; ++big_i) {
    const int i = voigt_pair[big_i][0], j = voigt_pair[big_i][1];
    for (int big_j = 0; big_j < 6; ++big_j) {
      const int p = voigt_pair[big_j][0], r = voigt_pair[big_j][1];
      m[big_i][big_j] =
          p == r ? q.m[i][p] * q.m[j][p] : q.m[i][p] * q.m[j][r] + q.m[i][r] * q.m[j][p];
    }
  }
  Stiffness mt{};
  for (int a = 0; a < 6; ++a)
    for (int b = 0; b < 6; ++b) mt[a][b] = m[b][a];
  return multiply(multiply(m, material), mt);
}

double longitudinal_wave_speed(const Stiffness& global, double rho, Vec3 direction) {
  const double length = norm(direction);
  const Vec3 n = (1.0 / length) * direction;
  // Christoffel tensor Gamma_ik = C_ijkl n_j n_l; with engineering-shear Voigt
  // stiffness C_ijkl is exactly C_{V(ij) V(kl)}.
  double gamma[3][3] = {};
  for (int i = 0; i < 3; ++i)
    for (int k = 0; k < 3; ++k) {
      double sum = 0.0;
      for (int j = 0; j < 3; ++j)
        for (int l = 0; l < 3; ++l)
          sum += global[voigt_index(i, j)][voigt_index(k, l)] * n[j] * n[l];
      gamma[i][k] = sum;
    }
  const Sym3 g{gamma[0][0],
               gamma[1][1],
               gamma[2][2],
               0.5 * (gamma[1][2] + gamma[2][1]),
               0.5 * (gamma[0][2] + gamma[2][0]),
               0.5 * (gamma[0][1] + gamma[1][0])};
  const Vec3 values = eigen(g).values;
  const double largest = std::max({values.x, values.y, values.z});
  return std::sqrt(largest / rho);
}

Mat3 ply_axes(double angle_deg) {
  const double t = angle_deg * std::numbers::pi / 180.0;
  const double c = std::cos(t), s = std::sin(t);
  Mat3 q;
  // Columns: axis 1 = (c, s, 0), axis 2 = (-s, c, 0), axis 3 = z (docs/physics.md 1).
  q.m = {{{c, -s, 0.0}, {s, c, 0.0}, {0.0, 0.0, 1.0}}};
  return q;
}

double nonlinear_shear_stress(double gamma) {
  const double g = 100.0 * std::abs(gamma);  // percent
  // Yashiro et al., Eq. 7 (MPa).
  const double tau = 71.41 + 3.66 * g - 91.52 * std::exp(-g) + 20.11 * std::exp(-2.0 * g);
  return std::copysign(tau * 1e6, gamma);
}

double nonlinear_shear_tangent(double gamma) {
  const double g = 100.0 * std::abs(gamma);
  // d/dg of Eq. 7 in MPa per percent; x 1e6 Pa/MPa x 100 percent per unit strain.
  const double slope = 3.66 + 91.52 * std::exp(-g) - 40.22 * std::exp(-2.0 * g);
  return slope * 1e8;
}

}  // namespace lamina
