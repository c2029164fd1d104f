// docs/physics.md 8: symmetric planar steel-on-steel impact at V with G = 0 gives
// particle velocity V/2, shock speed Us = c0 + s V/2 and pressure
// p = rho0 Us V/2 (Table 2 values: 5.73 km/s and 13.4 GPa at 600 m/s).
#include <gtest/gtest.h>

#include <cmath>

#include "column.hpp"

namespace lamina::testing {
namespace {

TEST(HugoniotTest, SymmetricSteelImpactAt600) {
  MaterialSpec spec = *library_material("steel");
  spec.strength = IsotropicElastic{.shear_modulus = 0.0};
  const Material steel = make_material(spec);
  const auto& mg = std::get<MieGruneisenEos>(spec.eos);
  const double v = 600.0, up = 0.5 * v;
  const double us = mg.sound_speed + mg.hugoniot_slope * up;
  const double p_exact = spec.density * us * up;
  ASSERT_NEAR(us, 5731.4, 0.1);
  ASSERT_NEAR(p_exact / 1e9, 13.43, 0.01);

  const double dp = 0.05e-3;
  const int n = 4, flyer_layers = 80, target_layers = 240;
  ParticleStore s;
  // Flyer (body 0) above z = 0 moving down at V; target (body 1) at rest below.
  add_column(s, n, n, flyer_layers, dp, flyer_layers * dp, steel, 0, 0, [&](const Vec3&) {
    return Vec3{0.0, 0.0, -v};
  });
  add_column(s, n, n, target_layers, dp, 0.0, steel, 0, 1, [](const Vec3&) { return Vec3{}; });
  Solver solver(default_setup({steel}, column_planes(n, n, dp)), s);

  // Shock arrival (pressure above half the Hugoniot value) at two stations.
  const double z1 = -2.0e-3, z2 = -6.0e-3;
  auto station_pressure = [&](double z) {
    const auto& p = solver.particles();
    double sum = 0.0;
    int count = 0;
    for (std::size_t i = 0; i < p.owned(); ++i)
      if (p.body[i] == 1 && std::abs(p.position[i].z - z) < 0.5 * dp) {
        sum += p.pressure[i];
        ++count;
      }
    return sum / count;
  };
  const double threshold = 0.5 * p_exact;
  Arrival a1(threshold), a2(threshold);
  double plateau = 0.0;
  int plateau_samples = 0;
  while (!a2.seen() && solver.time() < 3.0e-6) {
    solver.step();
    const double p1 = station_pressure(z1), t = solver.time();
    a1.sample(t, p1);
    a2.sample(t, station_pressure(z2));
    // Plateau behind the shock at the first station, once it has settled.
    if (a1.seen() && t > a1.time() + 0.2e-6) {
      plateau += p1;
      ++plateau_samples;
    }
  }
  ASSERT_TRUE(a1.seen());
  ASSERT_GT(a2.time(), a1.time());
  ASSERT_GT(plateau_samples, 10);
  const double shock_speed = (z1 - z2) / (a2.time() - a1.time());
  const double pressure = plateau / plateau_samples;
  std::printf("shock speed %.1f m/s (exact %.1f), pressure %.3f GPa (exact %.3f)\n", shock_speed,
              us, pressure / 1e9, p_exact / 1e9);
  EXPECT_NEAR(shock_speed / us, 1.0, 0.03);
  EXPECT_NEAR(pressure / p_exact, 1.0, 0.03);
  // The target's particle velocity behind the shock is V/2.
  double vz = 0.0;
  int count = 0;
  const auto& p = solver.particles();
  for (std::size_t i = 0; i < p.owned(); ++i)
    if (p.body[i] == 1 && std::abs(p.position[i].z - z1) < 0.5 * dp) {
      vz += -p.velocity[i].z;
      ++count;
    }
  EXPECT_NEAR(vz / count / up, 1.0, 0.03);
}

}  // namespace
}  // namespace lamina::testing
