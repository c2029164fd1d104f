// docs/physics.md 8: a uniaxial-strain pulse in steel travels at
// sqrt((K + 4G/3)/rho) = 6.50 km/s with K = rho c0^2 (Table 2).
#include <gtest/gtest.h>

#include <cmath>

#include "column.hpp"
#include "lamina/sph/kernel.hpp"

namespace lamina::testing {
namespace {

// Speed of the front of a small compressive pulse between two stations of a
// 10 mm steel column resolved with spacing dp.
double measured_wave_speed(double dp) {
  const Material steel = library("steel");
  const double length = 10.0e-3, pulse = 1.0e-3, v0 = 1.0;
  const int n = 4, nz = static_cast<int>(std::lround(length / dp));
  ParticleStore s;
  add_column(s, n, n, nz, dp, 0.0, steel, 0, 0, [&](const Vec3& x) {
    return Vec3{0.0, 0.0, x.z > -pulse ? -v0 : 0.0};
  });
  Solver solver(default_setup({steel}, column_planes(n, n, dp)), s);
  const double z1 = -3.0e-3, z2 = -8.0e-3;
  // The pulse splits into two halves; the front is where |v| reaches half of v0/2.
  const double threshold = 0.25 * v0;
  auto station_velocity = [&](double z) {
    const auto& p = solver.particles();
    double sum = 0.0;
    int count = 0;
    for (std::size_t i = 0; i < p.owned(); ++i)
      if (std::abs(p.position[i].z - z) < 0.5 * dp) {
        sum += -p.velocity[i].z;
        ++count;
      }
    return sum / count;
  };
  Arrival a1(threshold), a2(threshold);
  while (!a2.seen() && solver.time() < 3.0e-6) {
    solver.step();
    a1.sample(solver.time(), station_velocity(z1));
    a2.sample(solver.time(), station_velocity(z2));
  }
  EXPECT_TRUE(a1.seen());
  EXPECT_GT(a2.time(), a1.time());
  return (z1 - z2) / (a2.time() - a1.time());
}

// The long-wave speed of the discrete operators on a cubic lattice is
// c sqrt(M0), where M0 = sum_j V_j (x_j - x_i)_z (grad_i W_ij)_z is the
// uncorrected kernel-gradient moment that the momentum equation uses
// (docs/numerics.md): 0.9817 for the cubic spline at h = 1.2 dp. Refining dp
// at a fixed h/dp removes the front smearing and leaves that floor.
TEST(WaveSpeedTest, SteelUniaxialStrainPulseConverges) {
  const Material steel = library("steel");
  const double exact = steel.wave_speed;
  ASSERT_NEAR(exact, 6500.0, 10.0);  // docs/physics.md 8
  const double dps[] = {0.2e-3, 0.1e-3, 0.05e-3};
  double error[3];
  for (int k = 0; k < 3; ++k) {
    const double c = measured_wave_speed(dps[k]);
    error[k] = std::abs(c - exact) / exact;
    std::printf("wave speed at dp %.3f mm: %.1f m/s (error %.2f %%)\n", dps[k] * 1e3, c,
                100 * error[k]);
  }
  EXPECT_LT(error[2], 0.02);  // within 2 % at dp = 0.05 mm
  EXPECT_GT(error[0], error[1]);
  EXPECT_GT(error[1], error[2]);
  // M0 from the kernel on the lattice (h = 1.2 dp, dp = 1).
  double m0 = 0.0;
  for (int i = -3; i <= 3; ++i)
    for (int j = -3; j <= 3; ++j)
      for (int k = -3; k <= 3; ++k) {
        const double r = std::sqrt(double(i * i + j * j + k * k));
        if (r == 0.0) continue;
        m0 += k * (k / r) * CubicSplineKernel::derivative(r, 1.2);
      }
  m0 = -m0;  // x_j - x_i = -x_ij
  EXPECT_NEAR(m0, 0.9817, 1e-4);
  const double floor = 1.0 - std::sqrt(m0);
  EXPECT_NEAR(error[2], floor, 0.001);
}

}  // namespace
}  // namespace lamina::testing
