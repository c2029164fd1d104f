// Matrix cracks that open (docs/laminate.md): a matrix-cracked ply particle's
// crack, the plane between it and its lattice neighbour across the fibres,
// carries neither tension nor shear, and still carries compression, as
// contact. Checks with known answers on a laterally infinite block of a
// 0-degree ply (fibres along x) pulled apart or pushed together across the
// fibres (along y, the crack normal) with a plane of cracked particles.
#include <gtest/gtest.h>

#include <cmath>
#include <iostream>

#include "column.hpp"
#include "lamina/damage/chang_chang.hpp"
#include "lamina/solver/material.hpp"
#include "lamina/solver/solver.hpp"

namespace lamina::testing {
namespace {

constexpr double dp = 1e-4;
constexpr int nx = 4, ny = 12, nz = 4;
constexpr int crack_row = ny / 2;  // the crack: between rows crack_row - 1 and crack_row

// y-momentum of the rows at and above crack_row (the crack's + side).
double momentum_y_above(const ParticleStore& s) {
  double p = 0.0;
  for (std::size_t i = 0; i < s.owned(); ++i)
    if (s.initial_position[i].y > crack_row * dp) p += s.mass[i] * s.velocity[i].y;
  return p;
}

struct Pull {
  double momentum_left;   ///< + side's y-momentum after the run / at the start
  double gap_mm;          ///< mean distance of the rows either side of the crack, mm
  double energy_error;    ///< |E - E0| / E0
  double momentum_drift;  ///< |sum of m v_y| / (the + side's m v_y at the start)
};

// The block's two halves (rows below and from crack_row) move apart (or
// together) along y at 5 m/s each, for one crossing of the upper half at
// sqrt(C22 / rho); mirror planes on its x and z faces make it laterally
// infinite. `cracked`: the particles of row crack_row are matrix-cracked
// (Table 4 applies; no new damage is judged). `cfl_share`: of the default
// Courant number.
Pull pull(bool cracked, bool opens, double direction, double cfl_share = 1.0) {
  const Material ply = library("t700s_2521r");
  const double v = 5.0 * direction;  // > 0: apart
  ParticleStore s;
  add_column(s, nx, ny, nz, dp, 0.0, ply, 0, 1, [&](const Vec3& x) {
    return Vec3{0.0, x.y > crack_row * dp ? v : -v, 0.0};
  });
  for (std::size_t i = 0; i < s.owned(); ++i) {
    s.ply[i] = 0;
    const long row = std::lround(s.position[i].y / dp - 0.5);
    if (cracked && row == crack_row) s.damage[i] = DamageMode::matrix_cracking;
  }
  SolverSetup setup = default_setup({ply}, {{0, 0.0}, {0, nx * dp}, {2, 0.0}, {2, -nz * dp}});
  setup.damage.enabled = false;  // the crack is as the test makes it
  setup.damage.matrix_cracks_open = opens;
  setup.run.cfl *= cfl_share;
  Solver solver(std::move(setup), std::move(s));
  const double p0 = momentum_y_above(solver.particles());
  const double e0 = solver.diagnostics().total();
  const Stiffness& c = std::get<OrthotropicStrength>(ply.strength).stiffness[0];
  const double speed = std::sqrt(c[1][1] / ply.spec.density);
  const double end = (ny - crack_row) * dp / speed;
  while (solver.time() < end) solver.step(end - solver.time());
  const ParticleStore& r = solver.particles();
  double y_up = 0.0, y_down = 0.0, total = 0.0;
  int up = 0, down = 0;
  for (std::size_t i = 0; i < r.owned(); ++i) {
    const double y0 = r.initial_position[i].y;
    if (std::abs(y0 - (crack_row + 0.5) * dp) < 0.1 * dp) y_up += r.position[i].y, ++up;
    if (std::abs(y0 - (crack_row - 0.5) * dp) < 0.1 * dp) y_down += r.position[i].y, ++down;
    total += r.mass[i] * r.velocity[i].y;
  }
  const Pull out{momentum_y_above(r) / p0, 1e3 * (y_up / up - y_down / down),
                 std::abs(solver.diagnostics().total() - e0) / e0, std::abs(total / p0)};
  std::cout << (cracked ? "cracked" : "intact") << (opens ? ", opens" : "")
            << (direction > 0 ? ", tension" : ", compression") << ": momentum kept "
            << out.momentum_left << ", gap " << out.gap_mm << " mm, energy error "
            << out.energy_error << ", momentum drift " << out.momentum_drift << "\n";
  return out;
}

TEST(MatrixCracksOpenTest, TensionAcrossACrackSeparatesWithZeroTraction) {
  const Pull intact = pull(false, true, 1.0);
  const Pull closed = pull(true, false, 1.0);
  const Pull open = pull(true, true, 1.0);
  // Intact, a tension wave crosses the upper half and stops it.
  EXPECT_LT(intact.momentum_left, 0.5) << intact.momentum_left;
  // Cracked as Table 4 alone has it (E2 x 0.2, the option off), the
  // neighbours' pairs still carry the tension across the cracked row.
  EXPECT_LT(closed.momentum_left, 0.6) << closed.momentum_left;
  // Cracked and open: no traction at all, and the gap opens at 2 x 5 m/s.
  EXPECT_NEAR(open.momentum_left, 1.0, 1e-12);
  const Material ply = library("t700s_2521r");
  const Stiffness& c = std::get<OrthotropicStrength>(ply.strength).stiffness[0];
  const double t = (ny - crack_row) * dp / std::sqrt(c[1][1] / ply.spec.density);
  EXPECT_NEAR(open.gap_mm, 1e3 * (dp + 10.0 * t), 1e-3 * 1e3 * 10.0 * t);
  for (const Pull& p : {intact, closed, open}) {
    EXPECT_LT(p.energy_error, 1e-3);
    EXPECT_LT(p.momentum_drift, 1e-12);
  }
}

TEST(MatrixCracksOpenTest, CompressionAcrossACrackIsStillCarriedAsContact) {
  const Pull intact = pull(false, true, -1.0);
  const Pull open = pull(true, true, -1.0);
  EXPECT_LT(intact.momentum_left, 0.5) << intact.momentum_left;
  // The contact stops the halves as the intact material does.
  EXPECT_LT(open.momentum_left, 0.5) << open.momentum_left;
  EXPECT_GT(open.gap_mm, 0.5 * dp * 1e3);  // the rows do not run into each other
  EXPECT_LT(open.momentum_drift, 1e-12);
  // The contact springs' books: the time integration's error, second order
  // in the step (a quarter of it at half the step), within 1e-3 of the
  // block's kinetic energy at half the default step.
  const Pull finer = pull(true, true, -1.0, 0.5);
  EXPECT_LT(finer.energy_error, open.energy_error / 3.0)
      << open.energy_error << " then " << finer.energy_error;
  EXPECT_LT(finer.energy_error, 1e-3);
}

}  // namespace
}  // namespace lamina::testing
