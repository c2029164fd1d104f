// Micro-benchmarks of the neighbour search and the pair loops on a plate
// lattice like the iso-plate case (0.178 mm, h = 1.2 dp), with a smooth
// velocity and stress field so that every branch of the loops is taken.
// Each reports pairs/s over the listed pairs; the reference operators
// (sph/operators) run beside the optimised ones (sph/pair_loops).
//
// The *Shaken benchmarks time the same loops on the iso-plate case itself
// after 300 solver steps of the impact: its lattice jittered, most of its
// particles with principal stresses of both signs. Branches that a perfect
// lattice and a smooth field make predictable are not there, and that
// state, not the perfect one, is what a run spends its time in (the
// neighbour rebuild and the viscosity branch were found this way).
#include <benchmark/benchmark.h>

#include <cmath>

#include <filesystem>

#include "lamina/geometry/builders.hpp"
#include "lamina/neighbours/neighbour_list.hpp"
#include "lamina/setup/case_reader.hpp"
#include "lamina/setup/model.hpp"
#include "lamina/solver/solver.hpp"
#include "lamina/sph/kernel.hpp"
#include "lamina/sph/operators.hpp"
#include "lamina/sph/pair_loops.hpp"
#include "morton_order.hpp"

namespace {

using namespace lamina;

struct Fixture {
  ParticleStore store;
  NeighbourLists lists;       ///< full lists, for the reference operators
  NeighbourLists half_lists;  ///< half lists, for the symmetric optimised loops
  NeighbourCriteria criteria;
  SphSettings settings;
  PairScratch scratch;

  Fixture(double size, bool curve) {
    const double dp = 0.178e-3;
    std::vector<Vec3> lattice = plate_lattice({size, size, 1.6e-3}, dp, Symmetry::full);
    if (curve) lattice = bench::morton_sorted(std::move(lattice), dp);
    for (const Vec3& x : lattice) {
      const std::size_t i =
          store.add(x, {0.0, 0.0, 0.0}, 1600.0 * dp * dp * dp, 1600.0, 1.2 * dp, dp, 0, 1);
      store.velocity[i] = {30.0 * std::sin(x.x * 2e3), -20.0 * std::cos(x.y * 3e3),
                           50.0 * std::sin(x.z * 4e3)};
      store.stress[i] = {
          1e8 * std::sin(x.x * 1e3), -5e7, 2e7 * std::cos(x.y * 2e3), 1e7, -3e6, 4e6};
      store.sound_speed[i] = 4800.0;
      store.density[i] = 1600.0 * (1.0 + 1e-3 * std::sin(x.z * 5e3));
    }
    criteria = {.support = 2.0,
                .contact_ratio = 1.0,
                .skin = 0.1 * 2.0 * 1.2 * dp,
                .contact_skin = 0.5 * dp};
    build_neighbour_lists(store, criteria, lists);
    NeighbourCriteria half = criteria;
    half.half_body = true;
    build_neighbour_lists(store, half, half_lists);
    compute_artificial_stress(store, settings);
  }
  /// Pairs as a full list counts them, so that the rates of both kinds of loop compare.
  double pairs() const { return static_cast<double>(lists.body.full_entries); }
};

Fixture& fixture() {
  static Fixture f(9e-3, false);
  return f;
}

// The same plate with the particles sorted along the Morton curve.
Fixture& curve_fixture() {
  static Fixture f(9e-3, true);
  return f;
}

// Rebuild the lists of `store` for `criteria` each iteration; particles/s.
void time_rebuilds(benchmark::State& state, const ParticleStore& store,
                   const NeighbourCriteria& criteria) {
  NeighbourLists lists;
  for (auto _ : state) build_neighbour_lists(store, criteria, lists);
  state.counters["particles/s"] = benchmark::Counter(
      static_cast<double>(store.owned()) * state.iterations(), benchmark::Counter::kIsRate);
}

void BM_NeighbourBuild(benchmark::State& state) {
  Fixture& f = fixture();
  time_rebuilds(state, f.store, f.criteria);
}

void BM_NeighbourBuildHalf(benchmark::State& state) {
  Fixture& f = fixture();
  NeighbourCriteria half = f.criteria;
  half.half_body = true;
  time_rebuilds(state, f.store, half);
}

void BM_GradientReference(benchmark::State& state) {
  Fixture& f = fixture();
  for (auto _ : state)
    compute_velocity_gradient<CubicSplineKernel>(f.store, f.lists.body, f.settings);
  state.counters["pairs/s"] =
      benchmark::Counter(f.pairs() * state.iterations(), benchmark::Counter::kIsRate);
}

void BM_GradientOptimised(benchmark::State& state) {
  Fixture& f = fixture();
  for (auto _ : state)
    velocity_gradient_loop<CubicSplineKernel>(f.store, f.half_lists.body, f.settings, true,
                                              f.scratch);
  state.counters["pairs/s"] =
      benchmark::Counter(f.pairs() * state.iterations(), benchmark::Counter::kIsRate);
}

void BM_ForcesReference(benchmark::State& state) {
  Fixture& f = fixture();
  for (auto _ : state) compute_forces<CubicSplineKernel>(f.store, f.lists.body, f.settings);
  state.counters["pairs/s"] =
      benchmark::Counter(f.pairs() * state.iterations(), benchmark::Counter::kIsRate);
}

void BM_ForcesOptimised(benchmark::State& state) {
  Fixture& f = fixture();
  for (auto _ : state)
    force_loop<CubicSplineKernel>(f.store, f.half_lists.body, f.settings, true, f.scratch);
  state.counters["pairs/s"] =
      benchmark::Counter(f.pairs() * state.iterations(), benchmark::Counter::kIsRate);
}

void BM_GradientOptimisedCurve(benchmark::State& state) {
  Fixture& f = curve_fixture();
  for (auto _ : state)
    velocity_gradient_loop<CubicSplineKernel>(f.store, f.half_lists.body, f.settings, true,
                                              f.scratch);
  state.counters["pairs/s"] =
      benchmark::Counter(f.pairs() * state.iterations(), benchmark::Counter::kIsRate);
}

void BM_ForcesOptimisedCurve(benchmark::State& state) {
  Fixture& f = curve_fixture();
  for (auto _ : state)
    force_loop<CubicSplineKernel>(f.store, f.half_lists.body, f.settings, true, f.scratch);
  state.counters["pairs/s"] =
      benchmark::Counter(f.pairs() * state.iterations(), benchmark::Counter::kIsRate);
}

// The iso-plate benchmark case after 300 steps from contact.
struct ShakenFixture {
  ParticleStore store;
  NeighbourLists lists;  ///< the solver's: a half body list
  NeighbourCriteria criteria;
  SphSettings settings;
  PairScratch scratch;
  bool uniform = true;

  ShakenFixture() {
    const Case c =
        read_case(std::filesystem::path(LAMINA_SOURCE_DIR) / "cases" / "iso-plate-600.toml",
                  {"model.spacing=\"0.178 mm\"", "model.symmetry=\"full\""});
    Model model = build_model(c);
    settings = model.setup.sph;
    Solver solver(std::move(model.setup), std::move(model.store));
    for (int k = 0; k < 300; ++k) solver.step();
    store = solver.particles();
    lists = solver.neighbours();
    criteria = solver.neighbour_criteria();
    uniform = uniform_resolution(store);
  }
  double pairs() const { return static_cast<double>(lists.body.full_entries); }
};

ShakenFixture& shaken() {
  static ShakenFixture f;
  return f;
}

void BM_NeighbourBuildShaken(benchmark::State& state) {
  ShakenFixture& f = shaken();
  time_rebuilds(state, f.store, f.criteria);
}

void BM_GradientShaken(benchmark::State& state) {
  ShakenFixture& f = shaken();
  for (auto _ : state)
    velocity_gradient_loop<CubicSplineKernel>(f.store, f.lists.body, f.settings, f.uniform,
                                              f.scratch);
  state.counters["pairs/s"] =
      benchmark::Counter(f.pairs() * state.iterations(), benchmark::Counter::kIsRate);
}

void BM_ArtificialStressShaken(benchmark::State& state) {
  ShakenFixture& f = shaken();
  for (auto _ : state) compute_artificial_stress(f.store, f.settings);
  state.counters["particles/s"] = benchmark::Counter(
      static_cast<double>(f.store.owned()) * state.iterations(), benchmark::Counter::kIsRate);
}

void BM_ForcesShaken(benchmark::State& state) {
  ShakenFixture& f = shaken();
  compute_artificial_stress(f.store, f.settings);
  for (auto _ : state)
    force_loop<CubicSplineKernel>(f.store, f.lists.body, f.settings, f.uniform, f.scratch);
  state.counters["pairs/s"] =
      benchmark::Counter(f.pairs() * state.iterations(), benchmark::Counter::kIsRate);
}

}  // namespace

BENCHMARK(BM_NeighbourBuild)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_NeighbourBuildHalf)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_GradientReference)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_GradientOptimised)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_ForcesReference)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_ForcesOptimised)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_GradientOptimisedCurve)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_ForcesOptimisedCurve)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_NeighbourBuildShaken)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_GradientShaken)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_ArtificialStressShaken)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_ForcesShaken)->Unit(benchmark::kMillisecond);
BENCHMARK_MAIN();
