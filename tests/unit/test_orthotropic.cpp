#include <cmath>
#include <numbers>

#include <gtest/gtest.h>

#include "lamina/core/tensor.hpp"
#include "lamina/materials/orthotropic.hpp"

namespace lamina {
namespace {

constexpr double gpa = 1e9;
constexpr double ply_density = 1600.0;  // Yashiro et al., Table 1

/// |actual - expected| within `fraction` of |expected|.
void expect_relative(double actual, double expected, double fraction) {
  EXPECT_NEAR(actual, expected, fraction * std::abs(expected));
}

Stiffness table_one() { return stiffness_matrix(t700s_2521r_constants()); }

TEST(OrthotropicTest, TableOneGivesThePublishedStiffness) {
  const Stiffness c = table_one();
  // docs/physics.md 4.1, to 0.1 %.
  expect_relative(c[0][0], 141.0 * gpa, 1e-3);
  expect_relative(c[1][1], 11.63 * gpa, 1e-3);
  expect_relative(c[2][2], 11.63 * gpa, 1e-3);
  expect_relative(c[0][1], 4.03 * gpa, 1e-3);
  expect_relative(c[0][2], 4.03 * gpa, 1e-3);
  expect_relative(c[1][2], 4.49 * gpa, 1e-3);
  // Engineering-shear Voigt: C44 = G23, C55 = G13, C66 = G12.
  EXPECT_DOUBLE_EQ(c[3][3], 3.8 * gpa);
  EXPECT_DOUBLE_EQ(c[4][4], 5.25 * gpa);
  EXPECT_DOUBLE_EQ(c[5][5], 5.25 * gpa);
  for (int i = 0; i < 3; ++i)
    for (int j = 3; j < 6; ++j) EXPECT_EQ(c[i][j], 0.0);
}

TEST(OrthotropicTest, StiffnessIsSymmetricAndInvertsTheCompliance) {
  const EngineeringConstants e = t700s_2521r_constants();
  const Stiffness c = stiffness_matrix(e);
  const Stiffness product = multiply(compliance_matrix(e), c);
  for (int i = 0; i < 6; ++i)
    for (int j = 0; j < 6; ++j) {
      EXPECT_EQ(c[i][j], c[j][i]);
      EXPECT_NEAR(product[i][j], i == j ? 1.0 : 0.0, 1e-12);
    }
}

TEST(OrthotropicTest, IsotropicSetGivesLameStiffness) {
  const double e = 200e9, nu = 0.3;
  const EngineeringConstants iso = EngineeringConstants::isotropic(e, nu);
  EXPECT_DOUBLE_EQ(iso.g12, e / 2.6);
  EXPECT_EQ(iso.validate(), "");
  const double lambda = e * nu / ((1 + nu) * (1 - 2 * nu)), mu = e / (2 * (1 + nu));
  const Stiffness c = stiffness_matrix(iso);
  expect_relative(c[0][0], lambda + 2 * mu, 1e-12);
  expect_relative(c[1][2], lambda, 1e-12);
  EXPECT_DOUBLE_EQ(c[3][3], mu);
  const EngineeringConstants epoxy = epoxy_constants();  // section 3.1
  EXPECT_EQ(epoxy.e1, 2.65e9);
  EXPECT_EQ(epoxy.nu23, 0.36);
  EXPECT_EQ(epoxy.validate(), "");
}

TEST(OrthotropicTest, PureAxialStrainRateGivesTheFirstColumn) {
  const Stiffness c = table_one();
  const Sym3 rate = stress_rate(c, Sym3{1.0, 0, 0, 0, 0, 0});
  EXPECT_EQ(rate.xx, c[0][0]);
  EXPECT_EQ(rate.yy, c[1][0]);
  EXPECT_EQ(rate.zz, c[2][0]);
  EXPECT_EQ(rate.yz, 0.0);
  EXPECT_EQ(rate.xz, 0.0);
  EXPECT_EQ(rate.xy, 0.0);
}

TEST(OrthotropicTest, TensorShearRateIsHalfTheEngineeringRate) {
  const Stiffness c = table_one();
  // D_12 = 1 is gamma_12 = 2, so sigma_12 = 2 G12 (likewise 23 and 31).
  EXPECT_DOUBLE_EQ(stress_rate(c, Sym3{0, 0, 0, 0, 0, 1.0}).xy, 2 * 5.25 * gpa);
  EXPECT_DOUBLE_EQ(stress_rate(c, Sym3{0, 0, 0, 1.0, 0, 0}).yz, 2 * 3.8 * gpa);
  EXPECT_DOUBLE_EQ(stress_rate(c, Sym3{0, 0, 0, 0, 1.0, 0}).xz, 2 * 5.25 * gpa);
}

TEST(OrthotropicTest, PlyAxesAreTheRotationAboutZ) {
  const Mat3 q90 = ply_axes(90.0);
  const Vec3 fibre = q90 * Vec3{1, 0, 0};  // axis 1 of a 90-degree ply is y
  EXPECT_NEAR(fibre.x, 0.0, 1e-15);
  EXPECT_NEAR(fibre.y, 1.0, 1e-15);
  EXPECT_NEAR(fibre.z, 0.0, 1e-15);
  const Vec3 transverse = q90 * Vec3{0, 1, 0};  // axis 2 is -x
  EXPECT_NEAR(transverse.x, -1.0, 1e-15);
  const Mat3 q30 = ply_axes(30.0);
  EXPECT_NEAR(q30(0, 0), std::sqrt(3.0) / 2.0, 1e-15);
  EXPECT_NEAR(q30(1, 0), 0.5, 1e-15);
  const Mat3 qtq = transpose(q30) * q30;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) EXPECT_NEAR(qtq(i, j), i == j ? 1.0 : 0.0, 1e-15);
  EXPECT_NEAR(determinant(q30), 1.0, 1e-15);
}

TEST(OrthotropicTest, NinetyDegreeRotationSwapsFibreAndTransverse) {
  const Stiffness c = table_one();
  const Stiffness g = rotate_stiffness(c, ply_axes(90.0));
  const double tol = 1e-9 * c[0][0];
  EXPECT_NEAR(g[0][0], c[1][1], tol);
  EXPECT_NEAR(g[1][1], c[0][0], tol);
  EXPECT_NEAR(g[2][2], c[2][2], tol);
  EXPECT_NEAR(g[0][2], c[1][2], tol);  // x-z is now the 2-3 pair
  EXPECT_NEAR(g[1][2], c[0][2], tol);
  EXPECT_NEAR(g[0][1], c[0][1], tol);
  EXPECT_NEAR(g[3][3], c[4][4], tol);  // yz is now 13
  EXPECT_NEAR(g[4][4], c[3][3], tol);  // xz is now 23
  EXPECT_NEAR(g[5][5], c[5][5], tol);
}

TEST(OrthotropicTest, RotatedStiffnessMatchesTheMaterialFrameUpdate) {
  // sigma_dot in laminate axes from the rotated C equals Q (C' : Q^T D Q) Q^T
  // (docs/physics.md 4.1, objectivity).
  const Stiffness c = table_one();
  const Mat3 q = rotation(Vec3{0.3, -0.5, 0.81} * (1.0 / norm(Vec3{0.3, -0.5, 0.81})), 0.7);
  const Sym3 d{1.0, -0.4, 0.3, 0.25, -0.6, 0.8};
  const Sym3 direct = stress_rate(rotate_stiffness(c, q), d);
  const Sym3 via_material = rotate(q, stress_rate(c, rotate_back(q, d)));
  for (int k = 0; k < 6; ++k) EXPECT_NEAR(direct.voigt(k), via_material.voigt(k), 1e-6 * gpa);
}

TEST(OrthotropicTest, WaveSpeedsAlongAndAcrossTheFibre) {
  const Stiffness c = table_one();
  // docs/physics.md 8: sqrt(C11 / rho) = 9.39 km/s, sqrt(C22 / rho) = 2.70 km/s.
  expect_relative(longitudinal_wave_speed(c, ply_density, {1, 0, 0}), 9390.0, 1e-3);
  expect_relative(longitudinal_wave_speed(c, ply_density, {0, 1, 0}), 2700.0, 2e-3);
  expect_relative(longitudinal_wave_speed(c, ply_density, {0, 0, 3}), 2700.0, 2e-3);
  EXPECT_DOUBLE_EQ(longitudinal_wave_speed(c, ply_density, {2, 0, 0}),
                   std::sqrt(c[0][0] / ply_density));
  const Stiffness c90 = rotate_stiffness(c, ply_axes(90.0));
  expect_relative(longitudinal_wave_speed(c90, ply_density, {0, 1, 0}), 9390.0, 1e-3);
}

TEST(OrthotropicTest, ThirtyDegreePlySpeedAlongX) {
  const Stiffness c = table_one();
  const double t = 30.0 * std::numbers::pi / 180.0, co = std::cos(t), s = std::sin(t);
  const Stiffness g = rotate_stiffness(c, ply_axes(30.0));
  // Plane-stress-style transformation formulas (the in-plane terms of a ply
  // rotated about z), independent of the Bond matrix.
  const double c11 = co * co * co * co * c[0][0] + 2 * co * co * s * s * (c[0][1] + 2 * c[5][5]) +
                     s * s * s * s * c[1][1];
  const double c66 = co * co * s * s * (c[0][0] + c[1][1] - 2 * c[0][1] - 2 * c[5][5]) +
                     (co * co * co * co + s * s * s * s) * c[5][5];
  const double c16 =
      co * s *
      (co * co * (c[0][0] - c[0][1] - 2 * c[5][5]) - s * s * (c[1][1] - c[0][1] - 2 * c[5][5]));
  EXPECT_NEAR(g[0][0], c11, 1e-9 * c11);
  EXPECT_NEAR(g[5][5], c66, 1e-9 * c11);
  EXPECT_NEAR(std::abs(g[0][5]), std::abs(c16), 1e-9 * c11);
  // Along x the Christoffel tensor couples x and y motion through C16:
  // lambda = (C11 + C66)/2 + sqrt(((C11 - C66)/2)^2 + C16^2).
  const double lambda = 0.5 * (c11 + c66) + std::hypot(0.5 * (c11 - c66), c16);
  const double speed = longitudinal_wave_speed(g, ply_density, {1, 0, 0});
  EXPECT_NEAR(speed, std::sqrt(lambda / ply_density), 1e-6);
  EXPECT_NEAR(speed, 8186.7, 0.1);  // measured; the bar-like sqrt(C11'/rho) would be 7310
  // Along its own fibre the rotated ply is as fast as the 0-degree one.
  EXPECT_NEAR(longitudinal_wave_speed(g, ply_density, {co, s, 0}), std::sqrt(c[0][0] / ply_density),
              1e-6);
}

TEST(OrthotropicTest, NonlinearShearFollowsEquationSeven) {
  // Eq. 7 evaluated independently at 0.5, 1, 2 and 5 percent (MPa).
  EXPECT_NEAR(nonlinear_shear_stress(0.005), 25.12836958505749e6, 1.0);
  EXPECT_NEAR(nonlinear_shear_stress(0.01), 44.12326608987787e6, 1.0);
  EXPECT_NEAR(nonlinear_shear_stress(0.02), 66.71244237623763e6, 1.0);
  EXPECT_NEAR(nonlinear_shear_stress(0.05), 89.09425608323122e6, 1.0);
  EXPECT_NEAR(nonlinear_shear_stress(0.0), 0.0, 1e-3);
  EXPECT_EQ(nonlinear_shear_stress(-0.01), -nonlinear_shear_stress(0.01));
  EXPECT_EQ(nonlinear_shear_tangent(-0.01), nonlinear_shear_tangent(0.01));
}

TEST(OrthotropicTest, NonlinearShearTangentMatchesFiniteDifferences) {
  for (double gamma : {0.0005, 0.003, 0.01, 0.02, 0.04, -0.015}) {
    const double h = 1e-7;
    const double fd =
        (nonlinear_shear_stress(gamma + h) - nonlinear_shear_stress(gamma - h)) / (2 * h);
    EXPECT_NEAR(nonlinear_shear_tangent(gamma), fd, 1e-6 * nonlinear_shear_tangent(0.0)) << gamma;
  }
  // Initial tangent 54.96 MPa/% = 5.496 GPa, close to G12 = 5.25 GPa (Appendix).
  EXPECT_NEAR(nonlinear_shear_tangent(0.0), 5.496e9, 1e3);
  expect_relative(nonlinear_shear_tangent(0.0), 5.25e9, 0.05);
  EXPECT_LT(nonlinear_shear_tangent(0.02), nonlinear_shear_tangent(0.01));
}

TEST(OrthotropicTest, ValidateRefusesBadSets) {
  EXPECT_EQ(t700s_2521r_constants().validate(), "");
  EXPECT_NE(EngineeringConstants::isotropic(1e9, 0.5).validate(), "");
  EXPECT_EQ(EngineeringConstants::isotropic(1e9, 0.49).validate(), "");
  EXPECT_EQ(EngineeringConstants::isotropic(1e9, -0.9).validate(), "");
  EXPECT_NE(EngineeringConstants::isotropic(1e9, -1.0).validate(), "");
  EngineeringConstants e = t700s_2521r_constants();
  e.g23 = 0.0;
  EXPECT_NE(e.validate(), "");
  e = t700s_2521r_constants();
  e.e1 = -1.0;
  EXPECT_NE(e.validate(), "");
  e = t700s_2521r_constants();
  e.nu12 = 3.8;  // nu12^2 = 14.4 > E1/E2 = 14.1
  EXPECT_NE(e.validate(), "");
  // Both fibre factors of Table 4 with the Poisson ratios kept: not positive
  // definite (why damage/ degrades nu12 and nu13 with E1).
  e = t700s_2521r_constants();
  e.e1 *= 0.07 * 0.14;
  EXPECT_NE(e.validate(), "");
}

}  // namespace
}  // namespace lamina
