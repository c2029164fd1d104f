// A run on N ranks against the same run on one process (docs/parallel.md):
// the ctest label `mpi` runs this under mpirun -np 1, 2, 3 and 4. The root
// also runs the one-process solver on the whole model and compares the
// particles gathered to it with that reference. (Each rank once ran its own
// reference: on CI's 2 cores the 4-rank test then stepped five whole models.)
// Every decision that ends a loop or a test early is taken on all ranks
// alike, so that a failure on the root cannot leave the others waiting in a
// collective.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "lamina/parallel/communicator.hpp"
#include "lamina/parallel/decomposition.hpp"
#include "lamina/setup/case_reader.hpp"
#include "lamina/setup/model.hpp"
#include "lamina/solver/solver.hpp"

namespace lamina {
namespace {

std::filesystem::path case_file(const std::string& name) {
  return std::filesystem::path(LAMINA_SOURCE_DIR) / "cases" / name;
}

/// Both solvers from one case: the distributed one on every rank, the
/// one-process one on the root only.
struct Pair {
  std::optional<Solver> alone;
  Solver spread;
};

Pair both(const Case& c) {
  Model b = build_model(c);
  Pair p{std::nullopt, Solver(b.setup, std::move(b.store), Communicator::world())};
  if (Communicator::world().root()) {
    Model a = build_model(c);
    p.alone.emplace(a.setup, std::move(a.store));
  }
  return p;
}

/// The root's value on every rank (the others pass nothing).
double from_root(const std::optional<double>& value) {
  return Communicator::world().min(value ? *value : std::numeric_limits<double>::infinity());
}

/// The largest |a - b| / scale over the owned particles of two stores in id
/// order, for one Vec3 field.
double worst(const std::vector<Vec3>& a, const std::vector<Vec3>& b, std::size_t n, double scale) {
  double w = 0.0;
  for (std::size_t i = 0; i < n; ++i) w = std::max(w, norm(a[i] - b[i]) / scale);
  return w;
}

/// One step of both solvers with the smaller of their stable steps (which
/// agree to round-off, as the sound speeds do), so that the states compared
/// are of one time.
void step_both(Pair& p) {
  const double spread = p.spread.stable_time_step();
  const double alone =
      from_root(p.alone ? std::optional(p.alone->stable_time_step()) : std::nullopt);
  const double dt = std::min(alone, spread);
  ASSERT_NEAR(spread, alone, 1e-12 * dt);
  const bool alone_short = Communicator::world().any(p.alone && p.alone->step(dt) != dt);
  ASSERT_FALSE(alone_short) << "the one-process solver took the whole step";
  ASSERT_EQ(p.spread.step(dt), dt);
}

/// Both solvers stepped to time `t`.
void run_until(Pair& p, double t) {
  while (p.spread.time() < t && !::testing::Test::HasFatalFailure()) step_both(p);
}

/// Both solvers of the coarse paper case with `set`, stepped to `after`
/// seconds after first contact.
Pair coarse_case_after_contact(const std::string& set, double after) {
  const Case c = read_case(case_file("paper-coarse-600.toml"), {set});
  Pair p = both(c);
  run_until(p, c.projectile.gap / c.projectile.approach_speed() + after);
  return p;
}

TEST(DistributedSolver, IsoPlateMatchesOneProcessOver200Steps) {
  const Communicator world = Communicator::world();
  const Case c = read_case(case_file("iso-plate-600.toml"), {"model.spacing=0.32 mm"});
  Pair p = both(c);
  for (int k = 0; k < 200; ++k) {
    const double dt = from_root(p.alone ? std::optional(p.alone->step()) : std::nullopt);
    const double dt_spread = p.spread.step();
    ASSERT_EQ(dt, dt_spread) << "step " << k << ": the ranks agree on one time step";
  }
  const ParticleStore g = p.spread.gathered_particles(true);
  const Diagnostics ds = p.spread.diagnostics();
  if (world.distributed()) {
    // Every rank holds particles, and some of them came through the halo.
    EXPECT_GT(p.spread.particles().owned(), 0u);
    EXPECT_GT(p.spread.domain()->halo_received(), 0u);
  }
  if (!p.alone) return;
  const ParticleStore& a = p.alone->particles();
  ASSERT_EQ(g.owned(), a.owned());
  for (std::size_t i = 0; i < a.owned(); ++i) ASSERT_EQ(g.id[i], a.id[i]);
  // Scales: the plate's size for positions, the impact speed for velocities.
  const double dx = worst(a.position, g.position, a.owned(), 9e-3);
  const double dv = worst(a.velocity, g.velocity, a.owned(), 600.0);
  std::printf("iso-plate: worst position %.3g, velocity %.3g\n", dx, dv);
  EXPECT_LT(dx, 1e-10);
  EXPECT_LT(dv, 1e-10);
  const Diagnostics da = p.alone->diagnostics();
  EXPECT_NEAR(ds.total(), da.total(), 1e-10 * da.total());
  EXPECT_NEAR(norm(ds.momentum - da.momentum), 0.0, 1e-10 * norm(da.momentum));
}

TEST(DistributedSolver, ParticlesMigratingBetweenRanksKeepTheOneProcessRun) {
  // A plate narrower than the model is tall: the boxes are cut across z, so
  // the ball and the plate's struck top cross from box to box.
  const Communicator world = Communicator::world();
  const Case c =
      read_case(case_file("iso-plate-600.toml"),
                {"target.size=[\"2 mm\", \"2 mm\", \"1.6 mm\"]", "projectile.gap=0.3 mm"});
  Pair p = both(c);
  for (int k = 0; k < 250 && !HasFatalFailure(); ++k) step_both(p);
  const ParticleStore g = p.spread.gathered_particles(true);
  if (world.distributed()) {
    const std::uint64_t moved =
        world.sum(static_cast<std::uint64_t>(p.spread.domain()->migrated()));
    EXPECT_GT(moved, 0u) << "particles changed ranks";
  }
  if (!p.alone) return;
  const ParticleStore& a = p.alone->particles();
  ASSERT_EQ(g.owned(), a.owned());
  const double dx = worst(a.position, g.position, a.owned(), 2e-3);
  const double dv = worst(a.velocity, g.velocity, a.owned(), 600.0);
  std::printf("migration: worst position %.3g, velocity %.3g\n", dx, dv);
  EXPECT_LT(dx, 1e-10);
  EXPECT_LT(dv, 1e-10);
}

TEST(DistributedSolver, CoarseLaminateMatchesOneProcessToOneMicrosecondAfterContact) {
  // The paper's coarse case: plies, interlayers, damage, delamination that
  // opens and its interface contact, the ball's contact, two mirror planes.
  const Case c = read_case(case_file("paper-coarse-600.toml"));
  Pair p = both(c);
  const double contact = c.projectile.gap / c.projectile.approach_speed();
  run_until(p, contact + 1.0e-6);
  const ParticleStore g = p.spread.gathered_particles(true);
  const Diagnostics ds = p.spread.diagnostics();
  if (!p.alone) return;
  const ParticleStore& a = p.alone->particles();
  ASSERT_EQ(g.owned(), a.owned());
  std::array<std::size_t, 5> ca{}, cg{};
  for (std::size_t i = 0; i < a.owned(); ++i)
    for (int m = 0; m < 5; ++m) {
      ca[static_cast<std::size_t>(m)] += (a.damage[i] >> m) & 1u;
      cg[static_cast<std::size_t>(m)] += (g.damage[i] >> m) & 1u;
    }
  for (std::size_t m = 0; m < 5; ++m) {
    EXPECT_GT(ca[m] + (m == 4 ? 1 : 0), 0u) << "mode " << m << " is reached by 1 us";
    EXPECT_LE(std::abs(static_cast<double>(cg[m]) - static_cast<double>(ca[m])),
              0.005 * static_cast<double>(ca[m]) + 0.5)
        << "damaged particles of mode " << m;
  }
  const Diagnostics da = p.alone->diagnostics();
  std::printf(
      "damage one process %zu %zu %zu %zu %zu, ranks %zu %zu %zu %zu %zu; ball %.12g %.12g\n",
      ca[0], ca[1], ca[2], ca[3], ca[4], cg[0], cg[1], cg[2], cg[3], cg[4],
      da.projectile_velocity.z, ds.projectile_velocity.z);
  EXPECT_NEAR(ds.projectile_velocity.z, da.projectile_velocity.z,
              1e-6 * std::abs(da.projectile_velocity.z));
  EXPECT_NEAR(ds.total(), da.total(), 1e-6 * da.total());
}

TEST(DistributedSolver, FailureJudgedOnTheKernelAverageMatchesOneProcess) {
  // laminate.failure_stress = "kernel_average": the trial stress and volume
  // of the remote ghosts come from their owners before the average.
  Pair p = coarse_case_after_contact("laminate.failure_stress=\"kernel_average\"", 0.6e-6);
  const ParticleStore g = p.spread.gathered_particles(true);
  if (!p.alone) return;
  const ParticleStore& a = p.alone->particles();
  ASSERT_EQ(g.owned(), a.owned());
  std::size_t damaged = 0, differ = 0;
  for (std::size_t i = 0; i < a.owned(); ++i) {
    damaged += a.damage[i] != 0;
    differ += a.damage[i] != g.damage[i];
  }
  EXPECT_GT(damaged, 0u);
  EXPECT_LE(static_cast<double>(differ), 0.005 * static_cast<double>(damaged))
      << differ << " of " << damaged << " damaged particles differ";
  EXPECT_LT(worst(a.velocity, g.velocity, a.owned(), 600.0), 1e-6);
  // The stress judged in the last step, particle by particle: the average
  // over the remote neighbours too (a stale remote trial stress shows here).
  const std::vector<Sym3>& ja = p.alone->judged_stress();
  ASSERT_EQ(g.judged_stress.size(), a.owned());
  // (The largest component, of the stress and of the difference.)
  auto size = [](const Sym3& t) {
    return std::max({std::abs(t.xx), std::abs(t.yy), std::abs(t.zz), std::abs(t.yz), std::abs(t.xz),
                     std::abs(t.xy)});
  };
  double scale = 0.0, most = 0.0;
  for (std::size_t i = 0; i < a.owned(); ++i) {
    scale = std::max(scale, size(ja[i]));
    most = std::max(most, size(ja[i] - g.judged_stress[i]));
  }
  std::printf("kernel average: worst judged stress %.3g of %.3g Pa\n", most, scale);
  EXPECT_LT(most, 1e-8 * scale);
}

TEST(DistributedSolver, MeanFreeArtificialStressMatchesOneProcess) {
  // sph.artificial_stress_mean = "particle": the force loop's mean <f^n>_j
  // of a remote neighbour comes from its owner midway through the loop.
  Pair p = coarse_case_after_contact("sph.artificial_stress_mean=\"particle\"", 0.4e-6);
  const ParticleStore g = p.spread.gathered_particles(true);
  if (!p.alone) return;
  const ParticleStore& a = p.alone->particles();
  ASSERT_EQ(g.owned(), a.owned());
  const double dv = worst(a.velocity, g.velocity, a.owned(), 600.0);
  std::printf("mean-free: worst velocity %.3g\n", dv);
  // (Round-off: 1e-18 here; a stale remote mean, without the exchange, 5e-10.)
  EXPECT_LT(dv, 1e-13);
}

TEST(Domain, RebalanceEvensTheCountsAndKeepsEveryParticleOnce) {
  const Communicator world = Communicator::world();
  // 8,000 particles on a lattice, every rank with all of them at first, and
  // boxes cut from the particles of one corner only: badly balanced.
  ParticleStore s;
  std::vector<Vec3> points, corner;
  for (int i = 0; i < 20; ++i)
    for (int j = 0; j < 20; ++j)
      for (int k = 0; k < 20; ++k) {
        const Vec3 x{0.1 * i, 0.1 * j, 0.1 * k};
        s.add(x, {}, 1.0, 1.0, 0.1, 0.1, 0, 0);
        points.push_back(x);
        if (i < 5 && j < 5 && k < 5) corner.push_back(x);
      }
  Domain d(world, Decomposition::recursive_bisection(corner, world.size()));
  d.keep_own(s, points);
  const double before = d.imbalance(s);
  if (world.distributed()) {
    EXPECT_GT(before, rebalance_threshold);
  }
  d.rebalance(s);
  d.migrate(s);
  // Even to a lattice plane of 400 (the cuts fall between planes).
  EXPECT_LE(d.imbalance(s), rebalance_threshold);
  EXPECT_EQ(d.rebalances(), 1u);
  const ParticleStore all = d.gather(s);
  ASSERT_EQ(all.owned(), 8000u);
  for (std::size_t i = 0; i < all.owned(); ++i) {
    ASSERT_EQ(all.id[i], i) << "every particle once, in id order";
    EXPECT_EQ(norm(all.position[i] - points[i]), 0.0) << "with its own fields";
  }
}

TEST(Decomposition, BisectionBalancesCountsAndCoversSpace) {
  std::vector<Vec3> points;
  for (int i = 0; i < 20; ++i)
    for (int j = 0; j < 10; ++j)
      for (int k = 0; k < 4; ++k) points.push_back({0.1 * i, 0.1 * j, 0.1 * k});
  for (int parts = 1; parts <= 5; ++parts) {
    const Decomposition d = Decomposition::recursive_bisection(points, parts);
    std::vector<int> count(static_cast<std::size_t>(parts), 0);
    for (const Vec3& x : points) {
      const int p = d.part_of(x);
      ++count[static_cast<std::size_t>(p)];
      EXPECT_EQ(d.box(p).distance(x), 0.0);
    }
    const auto [lo, hi] = std::minmax_element(count.begin(), count.end());
    // Balanced to one lattice plane of the 10 x 4 = 40 points across the cut.
    EXPECT_LE(*hi - *lo, 40) << parts << " parts";
    // A point far outside still has an owner.
    EXPECT_GE(d.part_of({-5.0, 7.0, 100.0}), 0);
  }
}

}  // namespace
}  // namespace lamina
