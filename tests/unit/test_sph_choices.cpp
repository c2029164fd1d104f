// The choices physics.md leaves open, as decided in docs/numerics.md: each
// default is pinned here together with the behaviour that motivated it.
#include <gtest/gtest.h>

#include <cmath>

#include "lamina/core/case.hpp"
#include "lamina/materials/library.hpp"
#include "lamina/materials/material.hpp"
#include "lamina/neighbours/neighbour_list.hpp"
#include "lamina/sph/kernel.hpp"
#include "lamina/sph/operators.hpp"

namespace lamina {
namespace {

TEST(SphChoicesTest, DefaultsAreTheDocumentedOnes) {
  const Case c;
  EXPECT_EQ(c.model.kernel, KernelKind::cubic_spline);
  EXPECT_DOUBLE_EQ(c.model.smoothing_ratio, 1.2);
  EXPECT_EQ(c.sph.density, DensityForm::velocity_gradient);
  EXPECT_EQ(c.sph.energy, EnergyForm::pair);
  EXPECT_EQ(c.sph.integrator, Integrator::leapfrog);
  EXPECT_DOUBLE_EQ(c.sph.viscosity_alpha, 1.0);
  EXPECT_DOUBLE_EQ(c.sph.viscosity_beta, 2.0);
  EXPECT_TRUE(c.sph.artificial_stress);
  EXPECT_DOUBLE_EQ(c.sph.artificial_stress_epsilon, 0.3);
  EXPECT_DOUBLE_EQ(c.sph.artificial_stress_exponent, 4.0);
  EXPECT_TRUE(c.sph.gradient_correction);
  EXPECT_DOUBLE_EQ(c.run.cfl, 0.3);
  EXPECT_DOUBLE_EQ(c.contact.stiffness, 1.0);
  EXPECT_DOUBLE_EQ(c.contact.distance_ratio, 1.0);
  EXPECT_DOUBLE_EQ(c.contact.damping, 0.0);
}

TEST(SphChoicesTest, KernelsAreNormalisedWithSupportTwoH) {
  for (double h : {0.5, 1.0, 2.0}) {
    // Integrate 4 pi r^2 W(r) dr over the support by the midpoint rule.
    double cubic = 0.0, wendland = 0.0;
    const int n = 20000;
    const double dr = 2.0 * h / n;
    for (int k = 0; k < n; ++k) {
      const double r = (k + 0.5) * dr;
      cubic += 4.0 * M_PI * r * r * CubicSplineKernel::value(r, h) * dr;
      wendland += 4.0 * M_PI * r * r * WendlandC2Kernel::value(r, h) * dr;
    }
    EXPECT_NEAR(cubic, 1.0, 1e-6);
    EXPECT_NEAR(wendland, 1.0, 1e-6);
    EXPECT_EQ(CubicSplineKernel::value(2.0 * h, h), 0.0);
    EXPECT_EQ(WendlandC2Kernel::value(2.0 * h, h), 0.0);
    // The derivative is the derivative of the value.
    for (double q : {0.3, 0.9, 1.2, 1.7}) {
      const double r = q * h, e = 1e-6 * h;
      EXPECT_NEAR(CubicSplineKernel::derivative(r, h),
                  (CubicSplineKernel::value(r + e, h) - CubicSplineKernel::value(r - e, h)) / (2 * e),
                  1e-6 * std::abs(CubicSplineKernel::derivative(r, h)) + 1e-9);
      EXPECT_NEAR(WendlandC2Kernel::derivative(r, h),
                  (WendlandC2Kernel::value(r + e, h) - WendlandC2Kernel::value(r - e, h)) / (2 * e),
                  1e-6 * std::abs(WendlandC2Kernel::derivative(r, h)) + 1e-9);
    }
  }
}

// A 5 x 5 x 5 block in uniform expansion v = rate x: div v = 3 rate everywhere.
struct ExpandingBlock {
  ParticleStore store;
  NeighbourLists lists;
  static constexpr double rate = 1.0e4, dp = 1.0e-4;
  ExpandingBlock() {
    for (int k = 0; k < 5; ++k)
      for (int j = 0; j < 5; ++j)
        for (int i = 0; i < 5; ++i) {
          const Vec3 x{i * dp, j * dp, k * dp};
          store.add(x, rate * x, 1600.0 * dp * dp * dp, 1600.0, 1.2 * dp, dp, 0, 0);
        }
    build_neighbour_lists(store, {.support = 2.0, .contact_ratio = 1.0, .skin = 0.0, .contact_skin = 0.0}, lists);
  }
};

TEST(SphChoicesTest, DensityFromTheCorrectedGradientIsExactAtACorner) {
  ExpandingBlock b;
  SphSettings s;  // default: density from -rho tr(L)
  compute_velocity_gradient<CubicSplineKernel>(b.store, b.lists.body, s);
  const double exact = -1600.0 * 3.0 * ExpandingBlock::rate;
  for (std::size_t i = 0; i < b.store.owned(); ++i) {
    EXPECT_NEAR(b.store.density_rate[i], exact, 1e-9 * std::abs(exact));  // corner (i = 0) included
    const Mat3& l = b.store.velocity_gradient[i];
    EXPECT_NEAR(l(0, 0), ExpandingBlock::rate, 1e-9 * ExpandingBlock::rate);
    EXPECT_NEAR(l(0, 1), 0.0, 1e-9 * ExpandingBlock::rate);
  }
  // The continuity sum, the alternative, is off by a large factor at the
  // corner, where the support is one eighth full: the reason for the default.
  s.density = DensityForm::continuity;
  compute_velocity_gradient<CubicSplineKernel>(b.store, b.lists.body, s);
  EXPECT_GT(std::abs(b.store.density_rate[0] - exact), 0.3 * std::abs(exact));
}

TEST(SphChoicesTest, ArtificialStressActsOnTensionOnly) {
  ParticleStore s;
  s.add({0, 0, 0}, {}, 1.0, 2000.0, 1.0, 1.0, 0, 0);
  s.add({1, 0, 0}, {}, 1.0, 2000.0, 1.0, 1.0, 0, 0);
  s.stress[0] = {100e6, -50e6, 0.0, 0.0, 0.0, 0.0};
  s.stress[1] = {-100e6, -50e6, -20e6, 0.0, 0.0, 0.0};
  SphSettings settings;
  compute_artificial_stress(s, settings);
  // Monaghan 2000: R_a = -eps sigma_a / rho^2 for tensile principal stresses.
  EXPECT_NEAR(s.artificial_stress[0].xx, -0.3 * 100e6 / (2000.0 * 2000.0), 1e-9);
  EXPECT_NEAR(s.artificial_stress[0].yy, 0.0, 1e-9);
  EXPECT_EQ(s.artificial_stress[1].xx, 0.0);
  // A rotated tensile state gives the rotated R (frame independence).
  const Mat3 q = rotation({0.0, 0.0, 1.0}, 0.3);
  s.stress[1] = rotate(q, s.stress[0]);
  compute_artificial_stress(s, settings);
  const Sym3 expected = rotate(q, s.artificial_stress[0]);
  for (int c = 0; c < 6; ++c)
    EXPECT_NEAR(s.artificial_stress[1].voigt(c), expected.voigt(c), 1e-9);
  settings.artificial_stress = false;
  compute_artificial_stress(s, settings);
  EXPECT_EQ(s.artificial_stress[0].xx, 0.0);
}

TEST(SphChoicesTest, IsolatedPairForcesAreEqualAndOpposite) {
  ParticleStore s;
  const Material steel = make_material(*library_material("steel"));
  s.add({0, 0, 0}, {10.0, 0.0, 0.0}, 2.0e-9, 7810.0, 1.2e-4, 1e-4, 0, 0);
  s.add({0.9e-4, 0.3e-4, -0.2e-4}, {-5.0, 1.0, 0.0}, 3.0e-9, 7900.0, 1.3e-4, 1e-4, 0, 0);
  s.stress[0] = {-1e9, 2e8, 3e8, 1e7, -2e7, 5e7};
  s.stress[1] = {4e8, -1e8, 2e8, -3e7, 1e7, 2e7};
  s.sound_speed[0] = s.sound_speed[1] = steel.wave_speed;
  NeighbourLists lists;
  build_neighbour_lists(s, {.support = 2.0, .contact_ratio = 1.0, .skin = 0.0, .contact_skin = 0.0}, lists);
  ASSERT_EQ(lists.body.pairs(), 2u);
  SphSettings settings;
  compute_artificial_stress(s, settings);
  compute_forces<CubicSplineKernel>(s, lists.body, settings);
  const Vec3 total = s.mass[0] * s.acceleration[0] + s.mass[1] * s.acceleration[1];
  EXPECT_LT(norm(total), 1e-12 * norm(s.mass[0] * s.acceleration[0]));
  // Pair form of the energy: the internal energy gained equals the work done
  // on the pair's relative motion, m_i de_i + m_j de_j = -sum m a . v.
  const double power = dot(s.mass[0] * s.acceleration[0], s.velocity[0]) +
                       dot(s.mass[1] * s.acceleration[1], s.velocity[1]);
  const double heating = s.mass[0] * s.energy_rate[0] + s.mass[1] * s.energy_rate[1];
  EXPECT_NEAR(heating, -power, 1e-10 * std::abs(power));
}

}  // namespace
}  // namespace lamina
