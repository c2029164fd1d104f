// Delamination that opens (docs/laminate.md): a delaminated interlayer
// carries neither tension nor shear between the plies on either side of it,
// and still carries compression, as contact. Two checks with known answers:
// flatwise tension and compression of a laterally infinite block, and the
// bending stiffness of a free beam, measured by its first bending frequency.
#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <iostream>
#include <string>

#include "column.hpp"
#include "lamina/damage/chang_chang.hpp"
#include "lamina/solver/material.hpp"
#include "lamina/solver/solver.hpp"

namespace lamina::testing {
namespace {

constexpr double dp = 1e-4;

// A block of `above` ply layers, one interlayer layer and `below` ply
// layers (with below < 0: the `above` ply layers alone), nx x ny particles a
// layer, top face at z = 0: levels 0, 1 and 2 of laminate_tag. With `delaminated`, every interlayer
// particle has delaminated (Table 4: no stiffness, no stress) before the first step.
struct Block {
  ParticleStore store;
  std::vector<Material> materials;
};

Block laminated_block(const Material& ply, const Material& interlayer, int nx, int ny, int above,
                      int below, bool delaminated,
                      const std::function<Vec3(const Vec3&, int level)>& velocity) {
  Block b;
  b.materials = {ply, interlayer};
  const int layers = below < 0 ? above : above + 1 + below;
  for (int k = 0; k < layers; ++k) {
    const int level = k < above ? 0 : k == above ? 1 : 2;
    const Material& mat = level == 1 ? interlayer : ply;
    const double rho = mat.spec.density;
    for (int j = 0; j < ny; ++j)
      for (int i = 0; i < nx; ++i) {
        const Vec3 x{(i + 0.5) * dp, (j + 0.5) * dp, -(k + 0.5) * dp};
        const std::size_t n = b.store.add(x, velocity(x, level), rho * dp * dp * dp, rho, 1.2 * dp,
                                          dp, level == 1 ? 1 : 0, 1);
        b.store.laminate_tag[n] = static_cast<std::uint32_t>(level);
        b.store.ply[n] = level == 2 ? 1 : 0;
        b.store.interface[n] = level == 1 ? 0 : -1;
        if (level == 1 && delaminated) b.store.damage[n] = DamageMode::delamination;
      }
  }
  return b;
}

SolverSetup opening_setup(std::vector<Material> materials, std::vector<MirrorPlane> planes) {
  SolverSetup setup = default_setup(std::move(materials), std::move(planes));
  setup.damage.enabled = false;  // no new damage: the interlayer is as the test makes it
  setup.damage.delamination_opens = true;
  return setup;
}

// z-momentum of the particles of one level.
double momentum_z(const ParticleStore& s, std::uint32_t level) {
  double p = 0.0;
  for (std::size_t i = 0; i < s.owned(); ++i)
    if ((s.laminate_tag[i] & laminate_level_mask) == level) p += s.mass[i] * s.velocity[i].z;
  return p;
}

double total_energy(const Solver& solver) { return solver.diagnostics().total(); }

// Flatwise tension and compression of a laterally infinite block (mirror
// planes on its four sides): the upper and lower plies move apart (or
// together) at 5 m/s each. The z-momentum of the upper plies changes only by
// what the interface transmits. Intact, a tension wave stops them: at the
// time it takes to cross half the upper block, about half their momentum is
// gone. Delaminated, nothing crosses: their momentum stays to round-off and
// the gap opens at the imposed speed. In compression the delaminated
// interface still stops them, through the contact. (Run for one crossing of
// the upper block at sqrt(C33 / rho): an ideal bond would have stopped it
// all by then; the soft epoxy layer delays the wave.)
struct Flatwise {
  double momentum_left;              ///< upper plies' z-momentum after the run / at the start
  double gap_mm;                     ///< mean distance of the facing ply layers, mm
  double energy_error;               ///< |E - E0| / E0
  double interlayer_density_change;  ///< largest |rho - rho0| / rho0 of the interlayer particles
};

Flatwise flatwise(bool delaminated, double direction) {
  const Material ply = library("t700s_2521r");
  const Material epoxy = library("epoxy");
  const int n = 4, above = 6, below = 6;
  const double v = 5.0 * direction;  // > 0: apart
  Block b =
      laminated_block(ply, epoxy, n, n, above, below, delaminated, [&](const Vec3&, int level) {
        return Vec3{0.0, 0.0, level == 0 ? v : level == 2 ? -v : 0.0};
      });
  Solver solver(opening_setup(b.materials, column_planes(n, n, dp)), std::move(b.store));
  const double p0 = momentum_z(solver.particles(), 0), e0 = total_energy(solver);
  // Through the thickness a 0-degree ply carries waves at sqrt(C33 / rho).
  const Stiffness& c = std::get<OrthotropicStrength>(ply.strength).stiffness[0];
  const double speed = std::sqrt(c[2][2] / ply.spec.density);
  const double end = above * dp / speed;  // one crossing of the upper block
  while (solver.time() < end) solver.step(end - solver.time());
  const ParticleStore& s = solver.particles();
  double z_up = 0.0, z_down = 0.0;
  int up = 0, down = 0;
  for (std::size_t i = 0; i < s.owned(); ++i) {
    const double z0 = s.initial_position[i].z;
    if (std::abs(z0 + (above - 0.5) * dp) < 0.1 * dp) z_up += s.position[i].z, ++up;
    if (std::abs(z0 + (above + 1.5) * dp) < 0.1 * dp) z_down += s.position[i].z, ++down;
  }
  double drho = 0.0;
  for (std::size_t i = 0; i < s.owned(); ++i)
    if ((s.laminate_tag[i] & laminate_level_mask) == 1)
      drho = std::max(drho, std::abs(s.density[i] / epoxy.spec.density - 1.0));
  const Flatwise r{momentum_z(s, 0) / p0, 1e3 * (z_up / up - z_down / down),
                   std::abs(total_energy(solver) - e0) / e0, drho};
  std::cout << (delaminated ? "delaminated" : "intact")
            << (direction > 0 ? " tension" : " compression") << ": momentum kept "
            << r.momentum_left << ", gap " << r.gap_mm << " mm, energy error " << r.energy_error
            << "\n";
  return r;
}

TEST(DelaminationOpensTest, FlatwiseTensionSeparatesWithZeroTraction) {
  const Flatwise intact = flatwise(false, 1.0);
  const Flatwise open = flatwise(true, 1.0);
  // Intact: the interface pulls the upper plies back.
  EXPECT_LT(intact.momentum_left, 0.5) << intact.momentum_left;
  // Delaminated: no traction at all.
  EXPECT_NEAR(open.momentum_left, 1.0, 1e-12);
  // The facing layers were 2 dp apart; the gap opened at 2 x 5 m/s.
  const Material ply = library("t700s_2521r");  // held: c refers into it
  const Stiffness& c = std::get<OrthotropicStrength>(ply.strength).stiffness[0];
  const double t = 6 * dp / std::sqrt(c[2][2] / 1600.0);
  EXPECT_NEAR(open.gap_mm, 1e3 * (2 * dp + 10.0 * t), 1e-3 * 1e3 * 10.0 * t);
  EXPECT_LT(intact.gap_mm, open.gap_mm);
  EXPECT_LT(intact.energy_error, 1e-3);
  EXPECT_LT(open.energy_error, 1e-3);
  // A delaminated interlayer particle has no stiffness (Table 4: E x 0) and
  // keeps its density (solver.cpp): loose debris between the plies. The
  // intact one is stretched by the tension.
  EXPECT_EQ(open.interlayer_density_change, 0.0);
  EXPECT_GT(intact.interlayer_density_change, 1e-5);
}

TEST(DelaminationOpensTest, CompressionIsStillCarriedAsContact) {
  const Flatwise intact = flatwise(false, -1.0);
  const Flatwise open = flatwise(true, -1.0);
  EXPECT_LT(intact.momentum_left, 0.5) << intact.momentum_left;
  // The contact stops the upper plies as the interface did.
  EXPECT_LT(open.momentum_left, 0.5) << open.momentum_left;
  EXPECT_GT(open.gap_mm, 1.0 * dp * 1e3);  // the plies do not run into each other
  EXPECT_LT(open.energy_error, 1e-3);
}

// A free beam along x, two blocks of four layers and an interlayer between
// them, set moving in its first free-free bending mode; a quarter period is
// the first zero of the modal velocity. Bending stiffness goes as the cube of
// the thickness: delaminated, the beam's frequency must be that of one half
// on its own (each half bends about its own axis), intact about 9/4 of it
// (a 9-layer beam against a 4-layer one; frequency ~ thickness).
double quarter_period(const Material& ply, const Material& interlayer, int above, int below,
                      bool delaminated) {
  const int nx = 80, ny = 2;
  const double length = nx * dp;
  // Free-free first mode: beta L = 4.7300, sigma = 0.9825 (Blevins, Table 8-1).
  const double beta = 4.7300, sigma = 0.9825;
  auto mode = [&](double x) {
    const double xi = beta * x / length;
    return std::cosh(xi) + std::cos(xi) - sigma * (std::sinh(xi) + std::sin(xi));
  };
  Block b =
      laminated_block(ply, interlayer, nx, ny, above, below, delaminated, [&](const Vec3& x, int) {
        return Vec3{0.0, 0.0, 1.0 * mode(x.x)};
      });
  Solver solver(opening_setup(b.materials, {}), std::move(b.store));
  auto modal = [&]() {
    const ParticleStore& s = solver.particles();
    double q = 0.0;
    for (std::size_t i = 0; i < s.owned(); ++i)
      q += s.mass[i] * s.velocity[i].z * mode(s.initial_position[i].x);
    return q;
  };
  double previous = modal(), t_previous = 0.0;
  while (solver.time() < 200e-6) {
    solver.step();
    const double q = modal();
    if (q <= 0.0) return t_previous + (solver.time() - t_previous) * previous / (previous - q);
    previous = q;
    t_previous = solver.time();
  }
  ADD_FAILURE() << "no zero crossing in 200 us";
  return 0.0;
}

// An isotropic "ply" (E 10 GPa, nu 0.3) so that shear deformation, which an
// E1/G13 of 26 would make large at this slenderness, stays small; the
// interlayer the paper's epoxy.
MaterialSpec isotropic_ply() {
  MaterialSpec m = *library_material("t700s_2521r");
  m.name = "isotropic_ply";
  const double e = 10e9, nu = 0.3;
  auto& elastic = std::get<OrthotropicElastic>(m.strength);
  elastic.e1 = elastic.e2 = e;
  elastic.nu12 = elastic.nu23 = nu;
  elastic.g12 = elastic.g23 = e / (2.0 * (1.0 + nu));
  return m;
}

TEST(DelaminationOpensTest, DelaminatedBeamBendsAsItsTwoHalves) {
  const Material ply = make_material(isotropic_ply());
  const Material epoxy = library("epoxy");
  const double whole = quarter_period(ply, epoxy, 4, 4, false);
  const double halves = quarter_period(ply, epoxy, 4, 4, true);
  // One half on its own: four ply layers, no interlayer.
  const double half = quarter_period(ply, epoxy, 4, -1, false);
  RecordProperty("quarter_period_intact_us", std::to_string(whole * 1e6));
  RecordProperty("quarter_period_delaminated_us", std::to_string(halves * 1e6));
  RecordProperty("quarter_period_half_us", std::to_string(half * 1e6));
  std::cout << "quarter periods: intact " << whole * 1e6 << " us, delaminated " << halves * 1e6
            << " us, one half alone " << half * 1e6 << " us\n";
  EXPECT_NEAR(halves / half, 1.0, 0.1);
  EXPECT_GT(halves / whole, 1.8);  // beam theory 9/4
}

}  // namespace
}  // namespace lamina::testing
