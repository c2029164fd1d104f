// docs/physics.md 8: a rigidly rotating pre-stressed body keeps its stress
// invariants, and its stress turns with it. The velocity field of a rigid
// rotation is linear, so the corrected gradient must give L = W exactly, even
// at the surface, and the Hughes-Winget update must rotate S without change.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "column.hpp"
#include "lamina/materials/isotropic_elastic.hpp"
#include "lamina/neighbours/neighbour_list.hpp"
#include "lamina/sph/kernel.hpp"
#include "lamina/sph/operators.hpp"

namespace lamina::testing {
namespace {

TEST(RotationTest, PrestressedBodyKeepsInvariantsUnderRigidSpin) {
  const Material steel = library("steel");
  const double dp = 0.1e-3;
  const int n = 8;
  ParticleStore s;
  add_column(s, n, n, n, dp, 0.0, steel, 0, 0, [](const Vec3&) { return Vec3{}; });
  const Vec3 centre{0.5 * n * dp, 0.5 * n * dp, -0.5 * n * dp};
  const Vec3 axis = [] {
    const Vec3 a{1.0, 2.0, 3.0};
    return (1.0 / norm(a)) * a;
  }();
  const double omega = 2.0e5;                             // rad/s: a quarter turn in 7.9 us
  const Sym3 s0{120e6, -40e6, -80e6, 30e6, -25e6, 50e6};  // deviatoric, Pa
  std::vector<Sym3> dev(s.owned(), s0);

  const IsotropicElastic strength{.shear_modulus = steel.spec.isotropic().shear_modulus};
  SphSettings settings;
  const double quarter_turn = 0.5 * std::numbers::pi / omega;
  const int steps = 400;
  const double dt = quarter_turn / steps;
  drive_rigid_rotation(s, centre, axis, omega, steps, dt,
                       [&](const NeighbourLists& lists, double h) {
                         compute_velocity_gradient<CubicSplineKernel>(s, lists.body, settings);
                         for (std::size_t i = 0; i < s.owned(); ++i)
                           dev[i] = strength.update(dev[i], s.velocity_gradient[i], h);
                       });
  const Mat3 r = rotation(axis, omega * steps * dt);
  const Sym3 expected = rotate(r, s0);
  double worst_j2 = 0.0, worst_det = 0.0, worst_component = 0.0;
  for (std::size_t i = 0; i < s.owned(); ++i) {
    worst_j2 = std::max(worst_j2, std::abs(j2(dev[i]) / j2(s0) - 1.0));
    worst_det = std::max(worst_det, std::abs(determinant(dev[i]) / determinant(s0) - 1.0));
    for (int c = 0; c < 6; ++c)
      worst_component =
          std::max(worst_component, std::abs(dev[i].voigt(c) - expected.voigt(c)) / 1e6);
  }
  std::printf("rigid quarter turn: J2 error %.2e, det error %.2e, worst component error %.3e MPa\n",
              worst_j2, worst_det, worst_component);
  EXPECT_LT(worst_j2, 1e-9);
  EXPECT_LT(worst_det, 1e-9);
  // The stress turned with the body (Hughes-Winget is second order in the angle per step).
  EXPECT_LT(worst_component, 0.5);
}

}  // namespace
}  // namespace lamina::testing
