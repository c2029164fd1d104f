// laminate.failure_stress = "kernel_average" (docs/numerics.md, "The stress
// failure is judged on"): the criteria judged on the Shepard average of the
// trial stress over same-material neighbours. Blocks of held particles keep
// the stress they are given (L = 0, so the trial stress is the initial one),
// which makes every average a known number; then a short coarse impact with
// the option on.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <functional>

#include "column.hpp"
#include "lamina/damage/chang_chang.hpp"
#include "lamina/setup/case_reader.hpp"
#include "lamina/setup/model.hpp"

namespace lamina::testing {
namespace {

constexpr double dp = 1e-4;
constexpr int side = 8;  // 8 dp: an interior particle lies 3.5 dp (> 2h = 2.4 dp) from every face

// An 8 x 8 x 8 block of held particles, top face at z = 0, lateral faces at
// x, y = 0 and 8 dp; particle (i, j, k) has index i + 8 j + 64 k. `stress`
// gives each particle's material-frame stress (axes = the global ones) and
// `material` its material index.
std::size_t at(int i, int j, int k) {
  return static_cast<std::size_t>(i + side * j + side * side * k);
}

ParticleStore held_block(const std::vector<Material>& materials,
                         const std::function<std::int32_t(int, int, int)>& material,
                         const std::function<Sym3(int, int, int)>& stress) {
  ParticleStore s;
  for (int k = 0; k < side; ++k)
    for (int j = 0; j < side; ++j)
      for (int i = 0; i < side; ++i) {
        const std::int32_t m = material(i, j, k);
        const double rho = materials[static_cast<std::size_t>(m)].spec.density;
        const std::size_t p = s.add({(i + 0.5) * dp, (j + 0.5) * dp, -(k + 0.5) * dp}, {},
                                    rho * dp * dp * dp, rho, 1.2 * dp, dp, m, 1);
        s.held[p] = 1;
        s.material_stress[p] = stress(i, j, k);
      }
  return s;
}

SolverSetup held_setup(std::vector<Material> materials, std::vector<MirrorPlane> planes,
                       FailureStress judged, bool reference = false) {
  SolverSetup setup = default_setup(std::move(materials), std::move(planes));
  setup.damage.failure_stress = judged;
  setup.reference_path = reference;
  return setup;
}

double max_abs(const Sym3& a) {
  return std::max({std::abs(a.xx), std::abs(a.yy), std::abs(a.zz), std::abs(a.yz), std::abs(a.xz),
                   std::abs(a.xy)});
}

// A uniform field is kept to round-off (Shepard consistency) at every
// particle: inside, at the free faces and edges, and beside the two mirror
// planes (x = 0, y = 0), for a stress that the mirrors map onto itself:
// without the division by the kernel sum, the faces would read low.
TEST(FailureStressTest, UniformFieldIsKeptEverywhere) {
  const Material ply = library("t700s_2521r");
  const Sym3 sigma{30e6, -20e6, 10e6, 0.0, 0.0, 0.0};
  ParticleStore s = held_block(
      {ply}, [](int, int, int) { return 0; }, [&](int, int, int) { return sigma; });
  Solver solver(held_setup({ply}, {{0, 0.0}, {1, 0.0}}, FailureStress::kernel_average),
                std::move(s));
  ASSERT_GT(solver.particles().ghosts(), 0u);
  solver.step();
  const auto& judged = solver.judged_stress();
  ASSERT_EQ(judged.size(), solver.particles().owned());
  double worst = 0.0;
  for (std::size_t i = 0; i < solver.particles().owned(); ++i)
    worst = std::max(worst, max_abs(judged[i] - sigma));
  std::printf("uniform field: worst |sbar - sigma| %.3e Pa of %.0f MPa\n", worst, 30.0);
  EXPECT_LT(worst, 1e-8 * 30e6);
}

// Beside a mirror plane the ghosts hold the owner's stress reflected: a
// uniform s12 meets -s12 across x = 0, so its average there falls, while
// inside it stays. (A ghost given the stress unreflected would keep s12
// everywhere.) The reference path (full lists, rows on their own) gives the
// same averages as the symmetric half-list pass.
TEST(FailureStressTest, MirrorGhostsCarryTheReflectedTrialStress) {
  const Material ply = library("t700s_2521r");
  const Sym3 sigma{0.0, 0.0, 0.0, 0.0, 0.0, 50e6};
  auto make = [&](bool reference) {
    ParticleStore s = held_block(
        {ply}, [](int, int, int) { return 0; }, [&](int, int, int) { return sigma; });
    return Solver(held_setup({ply}, {{0, 0.0}}, FailureStress::kernel_average, reference),
                  std::move(s));
  };
  Solver fast = make(false), reference = make(true);
  fast.step();
  reference.step();
  const auto& judged = fast.judged_stress();
  const double beside = judged[at(0, 4, 4)].xy, inside = judged[at(4, 4, 4)].xy;
  std::printf("s12 = 50 MPa: average beside the plane %.2f MPa, inside %.2f MPa\n", beside / 1e6,
              inside / 1e6);
  EXPECT_LT(beside, 0.8 * sigma.xy);
  EXPECT_NEAR(inside, sigma.xy, 1e-8 * sigma.xy);
  double worst = 0.0;
  for (std::size_t i = 0; i < fast.particles().owned(); ++i)
    worst = std::max(worst, max_abs(judged[i] - reference.judged_stress()[i]));
  EXPECT_LT(worst, 1e-8 * sigma.xy);
}

// One particle's stress spike above the strength fails it when it is judged
// on its own stress, and not when it is judged on the average; a uniform
// load above the strength fails every particle either way. For a ply (s22
// against FTt = 84 MPa, matrix cracking) and for an interlayer (s33 against
// FEt = 90 MPa, delamination).
struct SpikeCase {
  const char* material;
  double Sym3::*component;
  std::uint8_t mode;
};

std::size_t failed(FailureStress judged, const SpikeCase& c, double background, double spike) {
  const Material mat = library(c.material);
  ParticleStore s = held_block(
      {mat}, [](int, int, int) { return 0; },
      [&](int i, int j, int k) {
        Sym3 t;
        t.*c.component = (i == 4 && j == 4 && k == 4) ? spike : background;
        return t;
      });
  Solver solver(held_setup({mat}, {}, judged), std::move(s));
  solver.step();
  std::size_t count = 0;
  for (std::size_t i = 0; i < solver.particles().owned(); ++i) {
    const bool hit = solver.particles().damage[i] & c.mode;
    count += hit;
    if (hit && spike != background) {
      EXPECT_EQ(i, at(4, 4, 4));
    }
  }
  return count;
}

TEST(FailureStressTest, ASpikeFailsOnlyWhenJudgedOnItsOwn) {
  const std::size_t all = side * side * side;
  for (const SpikeCase& c : {SpikeCase{"t700s_2521r", &Sym3::yy, DamageMode::matrix_cracking},
                             SpikeCase{"epoxy", &Sym3::zz, DamageMode::delamination}}) {
    SCOPED_TRACE(c.material);
    EXPECT_EQ(failed(FailureStress::particle, c, 40e6, 120e6), 1u);
    EXPECT_EQ(failed(FailureStress::kernel_average, c, 40e6, 120e6), 0u);
    EXPECT_EQ(failed(FailureStress::particle, c, 100e6, 100e6), all);
    EXPECT_EQ(failed(FailureStress::kernel_average, c, 100e6, 100e6), all);
  }
}

// Neighbours of another material index are left out: the block's x >= 4
// half (material 1, the same ply) carries s22 = 90 MPa, just above FTt, the
// other half 40 MPa. Averaged across the boundary, material 1's particles
// there would fall below the strength and material 0's rise above 40 MPa.
TEST(FailureStressTest, OtherMaterialsAreLeftOut) {
  const Material ply = library("t700s_2521r");
  ParticleStore s = held_block(
      {ply, ply}, [](int i, int, int) { return i >= 4 ? 1 : 0; },
      [](int i, int, int) { return Sym3{0.0, i >= 4 ? 90e6 : 40e6, 0.0, 0.0, 0.0, 0.0}; });
  Solver solver(held_setup({ply, ply}, {}, FailureStress::kernel_average), std::move(s));
  solver.step();
  const ParticleStore& p = solver.particles();
  for (std::size_t i = 0; i < p.owned(); ++i) {
    const bool second = p.material[i] == 1;
    EXPECT_EQ(bool(p.damage[i] & DamageMode::matrix_cracking), second) << i;
    EXPECT_NEAR(solver.judged_stress()[i].yy, second ? 90e6 : 40e6, 1e-8 * 90e6) << i;
  }
}

// The coarse reference impact to 1.2 us with either setting: the option
// changes which particles fail, not the conservation (energy balance within
// 1 %, as the particle setting's; z-momentum of the quarter to round-off).
TEST(FailureStressTest, CoarseImpactConservesWithTheAverage) {
  for (const FailureStress judged : {FailureStress::particle, FailureStress::kernel_average}) {
    Case c = read_case(std::string(LAMINA_SOURCE_DIR) + "/cases/paper-coarse-600.toml",
                       {"laminate.failure_stress=\"" + to_string(judged) + "\""});
    c.run.end_time = 1.2e-6;
    Model m = build_model(c);
    EXPECT_EQ(m.setup.damage.failure_stress, judged);
    Solver solver(m.setup, m.store);
    const Diagnostics d0 = solver.diagnostics();
    while (solver.time() < c.run.end_time) solver.step();
    const Diagnostics d = solver.diagnostics();
    std::size_t damaged = 0;
    for (std::size_t i = 0; i < solver.particles().owned(); ++i)
      damaged += solver.particles().damage[i] != 0;
    const double energy = std::abs(d.total() - d0.total()) / d0.total();
    const double momentum = std::abs(d.momentum.z - d0.momentum.z) / std::abs(d0.momentum.z);
    std::printf(
        "coarse 600 m/s to 1.2 us, %s: %zu damaged particles (quarter), energy error %.3f %%, "
        "z-momentum drift %.2e\n",
        to_string(judged).c_str(), damaged, 100.0 * energy, momentum);
    EXPECT_GT(damaged, 0u);
    EXPECT_LT(energy, 0.01);
    EXPECT_LT(momentum, 1e-12);
  }
}

}  // namespace
}  // namespace lamina::testing
