// Debris (docs/numerics.md, "Debris"): a ply particle that has reached every
// ply mode (fully_failed_ply) carries compression only, and its density does not fall
// below rho0 when its neighbourhood dilates. Checked on a laterally infinite
// block of such particles (mirror planes on its four sides) whose halves are
// pulled apart or pushed together: apart, nothing holds them, so each half
// flies on ballistically with its momentum to round-off; together, the
// compression is carried; with laminate.failed_ply_compression_only = false
// Table 4's residual moduli hold the halves together instead. A particle
// whose fibres alone have broken still carries Table 4's stresses but keeps
// its density (laminate.failed_fiber_density_floor).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <iostream>

#include "column.hpp"
#include "lamina/damage/chang_chang.hpp"
#include "lamina/solver/material.hpp"
#include "lamina/solver/solver.hpp"

namespace lamina::testing {
namespace {

constexpr double dp = 1e-4;
constexpr std::uint8_t fully_failed = DamageMode::fiber_tension | DamageMode::fiber_compression |
                                      DamageMode::matrix_cracking | DamageMode::matrix_crushing;

struct Pull {
  double momentum_left;    ///< upper half's z-momentum after the run / at the start
  double lowest_density;   ///< smallest rho / rho0 over the particles
  double largest_tension;  ///< Pa, largest normal stress over the particles and steps
  double energy_error;     ///< |E - E0| / E0
};

// An n x n x 2*half block of t700s_2521r particles, every one fully failed
// (damage evaluation off, so the flags stay as set); the upper half moves at
// +5 m/s along z, the lower at -5 m/s (direction +1, apart) or the reverse
// (direction -1). Run for the time a through-thickness wave of the intact
// ply needs to cross one half: an intact bond would have stopped the halves.
Pull pull(bool compression_only, double direction, std::uint8_t flags = fully_failed,
          bool fibre_floor = true) {
  const Material ply = make_material(
      *library_material("t700s_2521r"),
      {.failed_ply_compression_only = compression_only, .failed_fiber_density_floor = fibre_floor});
  const int n = 4, half = 6;
  const double v = 5.0 * direction;
  ParticleStore store;
  add_column(store, n, n, 2 * half, dp, 0.0, ply, 0, 1, [&](const Vec3& x) {
    return Vec3{0.0, 0.0, x.z > -half * dp ? v : -v};
  });
  for (std::size_t i = 0; i < store.owned(); ++i) store.damage[i] = flags;
  SolverSetup setup = default_setup({ply}, column_planes(n, n, dp));
  setup.damage.enabled = false;
  Solver solver(setup, std::move(store));
  auto upper_momentum = [&](const ParticleStore& s) {
    double p = 0.0;
    for (std::size_t i = 0; i < s.owned(); ++i)
      if (s.initial_position[i].z > -half * dp) p += s.mass[i] * s.velocity[i].z;
    return p;
  };
  const double p0 = upper_momentum(solver.particles());
  const double e0 = solver.diagnostics().total();
  const Stiffness& c = std::get<OrthotropicStrength>(ply.strength).stiffness[0];
  const double end = half * dp / std::sqrt(c[2][2] / ply.spec.density);
  Pull r{0.0, 1.0, 0.0, 0.0};
  while (solver.time() < end) {
    solver.step(end - solver.time());
    const ParticleStore& s = solver.particles();
    for (std::size_t i = 0; i < s.owned(); ++i) {
      r.lowest_density = std::min(r.lowest_density, s.density[i] / ply.spec.density);
      const Sym3& m = s.material_stress[i];
      r.largest_tension = std::max({r.largest_tension, m.xx, m.yy, m.zz});
    }
  }
  r.momentum_left = upper_momentum(solver.particles()) / p0;
  r.energy_error = std::abs(solver.diagnostics().total() - e0) / e0;
  std::cout << "flags " << int(flags) << (fibre_floor ? "" : ", no fibre density floor") << ", "
            << (compression_only ? "compression only" : "Table 4 residual moduli")
            << (direction > 0 ? ", apart" : ", together") << ": momentum kept " << r.momentum_left
            << ", lowest density " << r.lowest_density << " rho0, largest tension "
            << r.largest_tension << " Pa, energy error " << r.energy_error << "\n";
  return r;
}

TEST(DebrisTest, FullyFailedHalvesPulledApartFlyOnBallistically) {
  const Pull r = pull(true, 1.0);
  EXPECT_NEAR(r.momentum_left, 1.0, 1e-12);  // no traction at all
  EXPECT_EQ(r.largest_tension, 0.0);
  EXPECT_GE(r.lowest_density, 1.0);  // the gap is void, the material keeps rho0
  EXPECT_LT(r.energy_error, 1e-9);
}

TEST(DebrisTest, ResidualModuliOfTable4WouldHoldThemTogether) {
  // The contrast: Table 4 leaves E3 whole for the ply modes, so without the
  // compression-only rule (and the fibres' density floor) the failed block
  // is bonded through the thickness and dilates with it.
  const Pull r = pull(false, 1.0, fully_failed, false);
  EXPECT_LT(r.momentum_left, 0.7);
  EXPECT_GT(r.largest_tension, 1e6);
  EXPECT_LT(r.lowest_density, 1.0);
}

TEST(DebrisTest, FullyFailedMaterialStillCarriesCompression) {
  const Pull on = pull(true, -1.0), off = pull(false, -1.0);
  EXPECT_LT(on.momentum_left, 0.7);  // the halves were stopped, as they are by intact material
  // In compression the rule changes nothing but the shears, which this load has none of.
  EXPECT_NEAR(on.momentum_left, off.momentum_left, 1e-3);
  EXPECT_EQ(on.largest_tension, 0.0);
  EXPECT_LT(on.energy_error, 1e-3);
}

TEST(DebrisTest, BrokenFibresKeepTheirDensityWhileTable4StillCarriesTheLoad) {
  // Fibre tension reached, nothing else: not fully failed, so Table 4's
  // moduli (E3 whole) still bond the halves through the thickness, but the
  // receding neighbourhood no longer lowers the density (the crack is void).
  const Pull floor = pull(true, 1.0, DamageMode::fiber_tension, true);
  const Pull none = pull(true, 1.0, DamageMode::fiber_tension, false);
  EXPECT_GE(floor.lowest_density, 1.0);
  EXPECT_LT(none.lowest_density, 1.0);
  EXPECT_GT(floor.largest_tension, 1e6);  // the tension is carried as Table 4 says
  EXPECT_LT(floor.momentum_left, 0.7);
  EXPECT_LT(floor.energy_error, 1e-3);
}

}  // namespace
}  // namespace lamina::testing
