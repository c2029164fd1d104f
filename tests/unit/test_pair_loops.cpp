// The optimised path (cell-list neighbours, sph/pair_loops) gives the answer
// of the reference path (all-pairs neighbours, sph/operators) to round-off:
// the loops on a lattice with two spacings (the general path) and with one
// (the constant-h path), and whole solver steps of a laminate impact with
// damage (docs/performance.md).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <set>
#include <stdexcept>
#include <tuple>
#include <type_traits>
#include <utility>

#include <omp.h>

#include "lamina/geometry/builders.hpp"
#include "lamina/neighbours/neighbour_list.hpp"
#include "lamina/setup/case_reader.hpp"
#include "lamina/setup/model.hpp"
#include "lamina/sph/kernel.hpp"
#include "lamina/sph/operators.hpp"
#include "lamina/sph/pair_loops.hpp"

namespace lamina {
namespace {

// A jittered quarter-plate lattice with its mirror ghosts and smooth velocity
// and stress fields, so that pairs approach and recede, some particles are in
// tension (artificial stress on) and pairs reach ghosts.
ParticleStore lattice(bool two_spacings, bool opened = false, bool cracked = false) {
  ParticleStore s;
  const double dp = 0.1e-3;
  int k = 0;
  for (const Vec3& x0 : plate_lattice({2.4e-3, 2.4e-3, 0.8e-3}, dp, Symmetry::quarter)) {
    const double jitter = 0.05 * dp * std::sin(1.0 + 7.0 * k++);
    const Vec3 x = x0 + Vec3{jitter, -0.5 * jitter, 0.3 * jitter};
    const double h = two_spacings && x.x > 0.6e-3 ? 1.3 * dp : 1.2 * dp;
    const double sp = two_spacings && x.x > 0.6e-3 ? 1.1 * dp : dp;
    const std::size_t i = s.add(x, {}, 1600.0 * dp * dp * dp, 1600.0, h, sp, 0, 1);
    s.velocity[i] = {40.0 * std::sin(x.x * 3e3), -25.0 * std::cos(x.y * 4e3),
                     60.0 * std::sin(x.z * 5e3)};
    s.stress[i] = {
        1e8 * std::sin(x.x * 2e3), -5e7 * std::cos(x.z * 3e3), 3e7, 1e7, -3e6 * x.y * 1e3, 4e6};
    s.density[i] = 1600.0 * (1.0 + 1e-3 * std::sin(x.z * 6e3));
    s.sound_speed[i] = 4800.0 + 100.0 * std::cos(x.x * 2e3);
    // Half the particles anisotropic (a ply's wave_axis, turned), half not.
    if (k % 2 == 0) s.wave_axis[i] = 4000.0 * Vec3{std::cos(0.3 * k), std::sin(0.3 * k), 0.1};
    if (opened) {
      // A laminate: plies above and below an interlayer in the fourth
      // layer, its columns at x < 1.2 mm delaminated (laminate_tag).
      const long layer = std::lround(-x0.z / dp - 0.5);
      const std::uint32_t level = layer < 3 ? 0 : layer == 3 ? 1 : 2;
      std::uint32_t tag = level;
      if (x0.x < 1.2e-3) {
        if (level == 0 && layer == 2) tag |= laminate_open_below;
        if (level == 1) tag |= laminate_open_below | laminate_open_above;
        if (level == 2 && layer <= 5) tag |= laminate_open_above;
      }
      s.laminate_tag[i] = tag;
    }
  }
  if (cracked) {
    // Open matrix cracks (CrackSides, as the solver enters them): one
    // normal to y in the upper plies, between rows 4 and 5 at x < 1.6 mm
    // (the plane y = 0.5 mm), and one normal to x in the lower plies on the
    // mirror plane x = 0 (cracked column 0): pairs across both and across
    // their mirror images.
    s.crack_sides.assign(s.owned(), CrackSides{});
    s.crack_origin.assign(s.owned(), Vec3{});
    k = 0;
    for (const Vec3& x0 : plate_lattice({2.4e-3, 2.4e-3, 0.8e-3}, dp, Symmetry::quarter)) {
      const std::size_t i = static_cast<std::size_t>(k++);
      s.crack_origin[i] = x0;
      const long layer = std::lround(-x0.z / dp - 0.5);
      auto enter = [&](std::size_t a, long row, long cracked_row) {
        const long d = row - cracked_row;
        if (d == 0) s.crack_sides[i].now[2 * a + 1] = 0;
        if (d == 1) s.crack_sides[i].now[2 * a + 1] = 1;
        if (d == -1) s.crack_sides[i].now[2 * a] = 0;
        if (d == -2) s.crack_sides[i].now[2 * a] = 1;
      };
      if (layer < 3 && x0.x < 1.6e-3) enter(1, std::lround(x0.y / dp - 0.5), 5);
      if (layer > 3) enter(0, std::lround(x0.x / dp - 0.5), 0);
    }
  }
  make_mirror_ghosts(s, symmetry_planes(Symmetry::quarter), 0.4e-3);
  if (cracked) {
    s.copy_points_to_ghosts(s.crack_origin, symmetry_planes(Symmetry::quarter));
    s.copy_to_ghosts(s.crack_sides, symmetry_planes(Symmetry::quarter));
  }
  return s;
}

// The loops' rates of `got`'s first owned particles against those of
// `want`'s particles `want_index[k]` (the same particle), each to 1e-12 of
// its largest magnitude over the particles compared.
void expect_rates_near(const ParticleStore& got, const ParticleStore& want,
                       const std::vector<std::size_t>& want_index) {
  double sl = 0.0, srho = 0.0, sacc = 0.0, sde = 0.0;
  for (const std::size_t i : want_index) {
    for (int a = 0; a < 3; ++a) {
      sacc = std::max(sacc, std::abs(want.acceleration[i][a]));
      for (int b = 0; b < 3; ++b) sl = std::max(sl, std::abs(want.velocity_gradient[i](a, b)));
    }
    srho = std::max(srho, std::abs(want.density_rate[i]));
    sde = std::max(sde, std::abs(want.energy_rate[i]));
  }
  ASSERT_GT(sl, 0.0);
  ASSERT_GT(sacc, 0.0);
  for (std::size_t k = 0; k < want_index.size(); ++k) {
    const std::size_t i = want_index[k];
    for (int a = 0; a < 3; ++a) {
      for (int b = 0; b < 3; ++b)
        ASSERT_NEAR(got.velocity_gradient[k](a, b), want.velocity_gradient[i](a, b), 1e-12 * sl)
            << k;
      ASSERT_NEAR(got.acceleration[k][a], want.acceleration[i][a], 1e-12 * sacc) << k;
    }
    ASSERT_NEAR(got.density_rate[k], want.density_rate[i], 1e-12 * srho) << k;
    ASSERT_NEAR(got.energy_rate[k], want.energy_rate[i], 1e-12 * sde) << k;
  }
}

// The symmetric loops cut the rows into up to sixteen ranges per thread, each
// reaching into the next: 1 thread (one range), 2 (at least two even and two
// odd ranges), and 7 (fewer ranges than threads: smaller ones would reach
// past the next).
// Each form the settings choose (density, energy, the artificial stress's
// exponent) takes a path of its own through the loops (with AVX-512, the
// velocity-gradient density form its own SIMD form of the gradient sums).
struct Forms {
  DensityForm density = DensityForm::continuity;  // also exercise the continuity sum
  EnergyForm energy = EnergyForm::pair;
  double exponent = 4.0;
  bool opened = false;     ///< some pairs cut by an opened interface
  bool cracked = false;    ///< and by open matrix cracks (with opened)
  bool balsara = false;    ///< sph.viscosity_switch = balsara (factors of every particle set)
  bool corrected = false;  ///< sph.momentum = corrected (with the strain_rate energy form)
  /// sph.artificial_stress = false, with R left non-zero in every particle
  /// (the loops must not rely on it being zero then).
  bool stress_off = false;
  /// sph.artificial_stress_mean = none (Monaghan's term, no per-particle mean).
  bool monaghan = false;
};

void expect_loops_agree(bool two_spacings, int threads, Forms forms = {}) {
  SCOPED_TRACE(testing::Message() << threads << " threads, density form "
                                  << static_cast<int>(forms.density) << ", energy form "
                                  << static_cast<int>(forms.energy) << ", exponent "
                                  << forms.exponent);
  ParticleStore ref = lattice(two_spacings, forms.opened, forms.cracked);
  ASSERT_GT(ref.ghosts(), 0u);
  ASSERT_EQ(uniform_resolution(ref), !two_spacings);
  SphSettings settings;
  settings.density = forms.density;
  settings.energy = forms.energy;
  settings.artificial_stress_exponent = forms.exponent;
  if (forms.balsara) {
    // The loops read the factors as given: any in [0, 1] per particle, ghosts
    // included, and different enough from pair to pair to catch a mix-up.
    settings.viscosity_switch = ViscositySwitch::balsara;
    ref.viscosity_switch.resize(ref.size());
    for (std::size_t k = 0; k < ref.size(); ++k)
      ref.viscosity_switch[k] = 0.05 + 0.9 * std::fmod(0.618034 * double(k), 1.0);
  }
  if (forms.corrected) {
    settings.momentum = MomentumForm::corrected;
    settings.energy = EnergyForm::strain_rate;
    ref.gradient_correction.resize(ref.size());
  }
  if (forms.stress_off) settings.artificial_stress = false;
  if (forms.monaghan) settings.artificial_stress_mean = ArtificialStressMean::none;
  compute_artificial_stress(ref, settings);
  if (forms.stress_off) {
    // Off, the term is zero whatever R holds.
    for (std::size_t k = 0; k < ref.size(); ++k) {
      const double v = 1e3 * (1.0 + std::fmod(0.618034 * double(k), 1.0));
      ref.artificial_stress[k] = Sym3{v, -v, 0.5 * v, 0.25 * v, -0.5 * v, v};
    }
  } else {
    const auto in_tension = [](const Sym3& r) {
      return r.xx != 0 || r.yy != 0 || r.zz != 0 || r.yz != 0 || r.xz != 0 || r.xy != 0;
    };
    const auto tensile =
        std::count_if(ref.artificial_stress.begin(), ref.artificial_stress.end(), in_tension);
    ASSERT_GT(tensile, 0) << "no particle in tension: the artificial stress's pairs go untested";
    ASSERT_LT(static_cast<std::size_t>(tensile), ref.size()) << "every particle in tension";
  }
  ParticleStore opt = ref;
  const NeighbourCriteria c{
      .support = 2.0, .contact_ratio = 1.0, .skin = 0.02e-3, .contact_skin = 0.05e-3};
  NeighbourCriteria half = c;
  half.half_body = true;
  NeighbourLists brute, brute_half, cells;
  build_neighbour_lists_brute_force(ref, c, brute);
  build_neighbour_lists_brute_force(ref, half, brute_half);
  build_neighbour_lists(opt, half, cells);
  ASSERT_EQ(brute_half.body.index, cells.body.index);
  ASSERT_TRUE(cells.body.half);

  compute_velocity_gradient<CubicSplineKernel>(ref, brute.body, settings, forms.opened);
  // The corrected momentum's M_j^-1 of the ghosts, from their sources (the
  // solver's evaluate_forces does the same).
  const auto planes = symmetry_planes(Symmetry::quarter);
  if (forms.corrected) ref.copy_to_ghosts(ref.gradient_correction, planes);
  compute_forces<CubicSplineKernel>(ref, brute.body, settings, forms.opened);
  PairScratch scratch;
  scratch.cut_open_pairs = forms.opened;
  const int saved_threads = omp_get_max_threads();
  omp_set_num_threads(threads);
  velocity_gradient_loop<CubicSplineKernel>(opt, cells.body, settings, !two_spacings, scratch);
  if (forms.corrected) opt.copy_to_ghosts(opt.gradient_correction, planes);
  force_loop<CubicSplineKernel>(opt, cells.body, settings, !two_spacings, scratch);
  // The force loop on the gradient loop's record of the pairs (a step's,
  // PairSource::gradient) is the same arithmetic on the same pairs: the
  // same bits as testing every listed entry.
  {
    ASSERT_EQ(scratch.support.list, &cells.body);
    ParticleStore again = opt;
    const auto cut_pairs = scratch.cut_pairs;
    force_loop<CubicSplineKernel>(again, cells.body, settings, !two_spacings, scratch,
                                  PairSource::gradient);
    EXPECT_EQ(scratch.cut_pairs, cut_pairs);
    for (std::size_t i = 0; i < opt.owned(); ++i) {
      ASSERT_EQ(again.acceleration[i].x, opt.acceleration[i].x) << i;
      ASSERT_EQ(again.acceleration[i].y, opt.acceleration[i].y) << i;
      ASSERT_EQ(again.acceleration[i].z, opt.acceleration[i].z) << i;
      ASSERT_EQ(again.energy_rate[i], opt.energy_rate[i]) << i;
    }
  }
  omp_set_num_threads(saved_threads);
  // The schedule: ranges that cover the owned rows in order, none of whose
  // pairs reach past the next range (or two even, or two odd, ranges would
  // race), its reach as the list has it.
  const SymmetricSchedule& sched = scratch.schedule;
  const std::size_t ranges = sched.ranges(), owned = ref.owned();
  ASSERT_GE(ranges, 1u);
  ASSERT_LE(ranges, 16u * static_cast<std::size_t>(threads));
  ASSERT_EQ(sched.begin.size(), ranges + 1);
  ASSERT_EQ(sched.begin.front(), 0u);
  ASSERT_EQ(sched.begin.back(), owned);
  for (std::size_t t = 0; t < ranges; ++t) {
    const std::size_t b = sched.begin[t], e = sched.begin[t + 1];
    ASSERT_LE(b, e);
    std::size_t last = e;  // one past the largest owned j of the range's pairs
    for (std::size_t i = b; i < e; ++i)
      for (std::uint32_t p = cells.body.offset[i]; p < cells.body.offset[i + 1]; ++p)
        if (cells.body.index[p] < owned)
          last = std::max(last, std::size_t{cells.body.index[p]} + 1);
    EXPECT_EQ(sched.reach[t], last - e) << "range " << t;
    if (t + 2 <= ranges) {
      EXPECT_LE(last, sched.begin[t + 2]) << "range " << t << " reaches past the next";
    }
  }
  // The force loop's cut pairs, range after range, are the reference's.
  std::vector<std::uint32_t> recorded, expected;
  for (const auto& r : scratch.cut_pairs) recorded.insert(recorded.end(), r.begin(), r.end());
  if (forms.opened) {
    collect_cut_pairs<CubicSplineKernel>(ref, brute.body, expected);
    EXPECT_GT(expected.size(), 100u);
  }
  EXPECT_EQ(recorded, expected);
  if (threads == 1) {
    EXPECT_EQ(ranges, 1u);
  }
  if (threads == 2) {
    EXPECT_GE(ranges, 4u) << "the even and the odd ranges should each have one for each thread";
  }
  if (threads == 7) {
    // Ranges this lattice's rows allow: fewer than the threads, more than two.
    EXPECT_LT(ranges, 7u);
    EXPECT_GT(ranges, 2u);
  }

  std::vector<std::size_t> same(ref.owned());
  for (std::size_t i = 0; i < same.size(); ++i) same[i] = i;
  expect_rates_near(opt, ref, same);
}

TEST(PairLoopsTest, OptimisedLoopsEqualTheReferenceWithOneSpacing) {
  for (int threads : {1, 2, 7}) expect_loops_agree(false, threads);
}
TEST(PairLoopsTest, OptimisedLoopsEqualTheReferenceWithTwoSpacings) {
  for (int threads : {1, 2, 7}) expect_loops_agree(true, threads);
}

TEST(PairLoopsTest, OptimisedLoopsEqualTheReferenceAcrossAnOpenedInterface) {
  for (bool two_spacings : {false, true})
    for (int threads : {1, 2}) expect_loops_agree(two_spacings, threads, {.opened = true});
}
TEST(PairLoopsTest, OptimisedLoopsEqualTheReferenceWithTheBalsaraSwitch) {
  for (bool two_spacings : {false, true})
    for (int threads : {1, 2})
      expect_loops_agree(two_spacings, threads,
                         {.density = DensityForm::velocity_gradient, .balsara = true});
}

TEST(PairLoopsTest, OptimisedLoopsEqualTheReferenceWithTheCorrectedMomentum) {
  for (bool two_spacings : {false, true})
    for (bool opened : {false, true})
      for (int threads : {1, 2, 7})
        expect_loops_agree(
            two_spacings, threads,
            {.density = DensityForm::velocity_gradient, .opened = opened, .corrected = true});
}

// Pairs cut by open matrix cracks as well as by opened interfaces, in each
// energy form and with the corrected momentum.
TEST(PairLoopsTest, OptimisedLoopsEqualTheReferenceWithOpenMatrixCracks) {
  for (bool two_spacings : {false, true})
    for (int threads : {1, 2}) {
      for (EnergyForm energy : {EnergyForm::pair, EnergyForm::own_stress})
        expect_loops_agree(two_spacings, threads,
                           {.density = DensityForm::velocity_gradient,
                            .energy = energy,
                            .opened = true,
                            .cracked = true});
      expect_loops_agree(two_spacings, threads,
                         {.density = DensityForm::velocity_gradient,
                          .opened = true,
                          .cracked = true,
                          .corrected = true});
    }
}

// The corrected pass forms each particle's bracket part from R and the mean
// (zeros without the mean-free term): Monaghan's term as well.
TEST(PairLoopsTest, OptimisedLoopsEqualTheReferenceWithTheCorrectedMomentumAndMonaghansTerm) {
  for (bool two_spacings : {false, true})
    for (int threads : {1, 2})
      expect_loops_agree(
          two_spacings, threads,
          {.density = DensityForm::velocity_gradient, .corrected = true, .monaghan = true});
}

// The artificial stress switched off: no pair carries it, though every
// particle's R is left non-zero (the optimised pass takes the term off by a
// product with 0, not by a branch).
TEST(PairLoopsTest, OptimisedLoopsEqualTheReferenceWithTheArtificialStressOff) {
  for (bool two_spacings : {false, true})
    for (EnergyForm energy : {EnergyForm::pair, EnergyForm::own_stress})
      for (int threads : {1, 2}) {
        Forms forms;
        forms.energy = energy;
        forms.stress_off = true;
        expect_loops_agree(two_spacings, threads, forms);
      }
}

TEST(PairLoopsTest, OptimisedLoopsEqualTheReferenceInEachForm) {
  for (bool two_spacings : {false, true}) {
    for (DensityForm density : {DensityForm::velocity_gradient, DensityForm::continuity}) {
      for (EnergyForm energy :
           {EnergyForm::pair, EnergyForm::strain_rate, EnergyForm::own_stress}) {
        for (double exponent : {4.0, 3.0}) {
          for (int threads : {1, 2})
            expect_loops_agree(two_spacings, threads, {density, energy, exponent});
        }
      }
    }
  }
}

// Each loop insists on the list it was written for.
// A chain of n particles, each row listing the next `reach` particles: the
// schedule of two threads on it, as pairs per range.
std::vector<std::size_t> chain_range_pairs(std::size_t n, std::size_t reach) {
  NeighbourList l;
  l.half = true;
  l.generation = 1;
  l.offset.push_back(0);
  for (std::size_t i = 0; i < n; ++i) {
    for (std::size_t j = i + 1; j <= std::min(i + reach, n - 1); ++j)
      l.index.push_back(static_cast<std::uint32_t>(j));
    l.offset.push_back(static_cast<std::uint32_t>(l.index.size()));
  }
  SymmetricSchedule sched;
  sched.prepare(l, n, 2);
  std::vector<std::size_t> pairs;
  for (std::size_t t = 0; t < sched.ranges(); ++t) {
    pairs.push_back(l.offset[sched.begin[t + 1]] - l.offset[sched.begin[t]]);
    if (t + 1 < sched.ranges()) {
      EXPECT_LE(sched.reach[t], sched.begin[t + 2] - sched.begin[t + 1]) << t;
    }
  }
  return pairs;
}

// The odd ranges are taken last; where the rows' reach allows, each has half
// an even range's pairs, with as many ranges as equal ones would make. Where
// it does not, they are equal. (The last two ranges are left out: the
// chain's last rows are shorter.)
TEST(PairLoopsTest, OddRangesTakeHalfTheEvenOnesPairsWhereTheReachAllows) {
  // 32 ranges of weights 1 and 1/2: about 667 and 333 rows, and a reach of 10.
  const std::size_t n = 16000;
  const std::vector<std::size_t> short_odd = chain_range_pairs(n, 10);
  ASSERT_EQ(short_odd.size(), 32u);
  for (std::size_t t = 0; t + 2 < short_odd.size(); t += 2)
    EXPECT_NEAR(double(short_odd[t]), 2.0 * double(short_odd[t + 1]), 2.0 * 2 * 10) << t;
  // A reach of 400 does not fit in 333 rows, but fits in the 500 of equal ranges.
  const std::vector<std::size_t> equal = chain_range_pairs(n, 400);
  ASSERT_EQ(equal.size(), 32u);
  for (std::size_t t = 0; t + 2 < equal.size(); ++t)
    EXPECT_NEAR(double(equal[t]), double(equal[0]), 2 * 400) << t;
}

TEST(PairLoopsTest, LoopsRefuseTheWrongKindOfList) {
  ParticleStore s = lattice(false);
  const NeighbourCriteria full{
      .support = 2.0, .contact_ratio = 1.0, .skin = 0.0, .contact_skin = 0.0};
  NeighbourCriteria half = full;
  half.half_body = true;
  NeighbourLists f, h;
  build_neighbour_lists(s, full, f);
  build_neighbour_lists(s, half, h);
  SphSettings settings;
  PairScratch scratch;
  EXPECT_THROW(velocity_gradient_loop<CubicSplineKernel>(s, f.body, settings, true, scratch),
               std::logic_error);
  EXPECT_THROW(force_loop<CubicSplineKernel>(s, f.body, settings, true, scratch), std::logic_error);
  EXPECT_THROW(compute_velocity_gradient<CubicSplineKernel>(s, h.body, settings), std::logic_error);
  EXPECT_THROW(compute_forces<CubicSplineKernel>(s, h.body, settings), std::logic_error);
}

// The loops' sums are taken in one fixed order for a given thread count
// (docs/performance.md): the same thread count gives the same bits, run
// after run; another thread count cuts the rows into other ranges and gives
// the same answer to round-off, not the same bits.
TEST(PairLoopsTest, ResultsAreBitIdenticalForAFixedThreadCount) {
  const ParticleStore start = lattice(false);
  SphSettings settings;
  const NeighbourCriteria c{.support = 2.0,
                            .contact_ratio = 1.0,
                            .skin = 0.02e-3,
                            .contact_skin = 0.05e-3,
                            .half_body = true};
  auto evaluate = [&](int threads) {
    ParticleStore s = start;
    compute_artificial_stress(s, settings);
    NeighbourLists lists;
    build_neighbour_lists(s, c, lists);
    PairScratch scratch;
    const int saved = omp_get_max_threads();
    omp_set_num_threads(threads);
    velocity_gradient_loop<CubicSplineKernel>(s, lists.body, settings, true, scratch);
    force_loop<CubicSplineKernel>(s, lists.body, settings, true, scratch);
    omp_set_num_threads(saved);
    return s;
  };
  const ParticleStore a = evaluate(2), b = evaluate(2), other = evaluate(3);
  double amax = 0.0, largest_difference = 0.0;
  for (std::size_t i = 0; i < a.owned(); ++i) {
    for (int k = 0; k < 3; ++k) {
      ASSERT_EQ(a.acceleration[i][k], b.acceleration[i][k]) << i;  // bit for bit
      amax = std::max(amax, std::abs(a.acceleration[i][k]));
      largest_difference =
          std::max(largest_difference, std::abs(a.acceleration[i][k] - other.acceleration[i][k]));
      for (int l = 0; l < 3; ++l)
        ASSERT_EQ(a.velocity_gradient[i](k, l), b.velocity_gradient[i](k, l)) << i;
    }
    ASSERT_EQ(a.energy_rate[i], b.energy_rate[i]) << i;
    ASSERT_EQ(a.density_rate[i], b.density_rate[i]) << i;
  }
  EXPECT_LE(largest_difference, 1e-12 * amax);
}

// Whole steps of a small quarter-model laminate impact at 600 m/s, with
// mirror ghosts, contact, orthotropic plies and damage: the optimised solver
// and the reference solver (all-pairs lists, reference operators) agree.
TEST(PairLoopsTest, OptimisedStepsEqualTheReferenceOnALaminateImpact) {
  const Case c = parse_case(R"(
[run]
end_time = "1 us"
output_interval = "0.1 us"
[model]
spacing = "0.2 mm"
[projectile]
diameter = "1.5 mm"
velocity = "600 m/s"
material = "steel"
[target]
size = ["3.2 mm", "3.2 mm", "1.6 mm"]
[laminate]
layup = "[0_4/90_4]s"
ply_thickness = "0.1 mm"
)",
                            "pair-loops-test.toml");
  // Two threads, so that the symmetric loops' ranges carry sums into the next
  // ranges (the tests run with OMP_WAIT_POLICY=passive: tests/CMakeLists.txt).
  const int saved_threads = omp_get_max_threads();
  omp_set_num_threads(2);
  Model m = build_model(c);
  SolverSetup reference_setup = m.setup;
  reference_setup.reference_path = true;
  Solver opt(m.setup, m.store), ref(reference_setup, m.store);
  for (int k = 0; k < 40; ++k) {
    // The stable steps of the two differ in the last bits: take the smaller.
    const double dt = std::min(ref.stable_time_step(), opt.stable_time_step());
    ASSERT_EQ(ref.step(dt), dt);
    ASSERT_EQ(opt.step(dt), dt);
  }
  omp_set_num_threads(saved_threads);
  ASSERT_EQ(opt.neighbours().body.half, true);
  ASSERT_EQ(ref.neighbours().body.half, false);
  const ParticleStore &a = opt.particles(), &b = ref.particles();
  ASSERT_EQ(a.owned(), b.owned());
  double vmax = 0.0, smax = 0.0;
  for (std::size_t i = 0; i < b.owned(); ++i) {
    vmax = std::max(vmax, norm(b.velocity[i]));
    for (int k = 0; k < 6; ++k) smax = std::max(smax, std::abs(b.stress[i].voigt(k)));
  }
  std::size_t damaged = 0;
  for (std::size_t i = 0; i < b.owned(); ++i) {
    for (int k = 0; k < 3; ++k) {
      ASSERT_NEAR(a.position[i][k], b.position[i][k], 1e-12 * 1.6e-3) << i;
      ASSERT_NEAR(a.velocity[i][k], b.velocity[i][k], 1e-9 * vmax) << i;
    }
    for (int k = 0; k < 6; ++k)
      ASSERT_NEAR(a.stress[i].voigt(k), b.stress[i].voigt(k), 1e-9 * smax) << i;
    ASSERT_EQ(a.damage[i], b.damage[i]) << i;
    damaged += b.damage[i] != 0;
  }
  EXPECT_GT(damaged, 0u);  // the comparison covers the damage update too
  std::printf("%zu particles, %zu damaged, after 40 steps\n", b.owned(), damaged);
}

// A distributed run's split rows (RemoteRows, docs/parallel.md "overlap"):
// the lattice's particles at x >= 0.7 mm are another rank's, here remote
// ghosts whose values are NaN until the loops' halo hook gives them (as
// Domain::finish_refresh would). The loops must sum every row's head before
// the hook, read no remote ghost before it (a NaN would spread), and give
// the owned particles what the whole lattice gives them, with the same cut
// pairs.
template <class T>
void poison(T& v) {
  constexpr double nan = std::numeric_limits<double>::quiet_NaN();
  if constexpr (std::is_same_v<T, double>) {
    v = nan;
  } else if constexpr (std::is_same_v<T, Vec3>) {
    v = {nan, nan, nan};
  } else if constexpr (std::is_same_v<T, Sym3>) {
    for (int k = 0; k < 6; ++k) v.voigt(k) = nan;
  }
}

void expect_tails_wait_for_the_halo(bool two_spacings, int threads, bool opened,
                                    ArtificialStressMean mean) {
  SCOPED_TRACE(testing::Message() << threads << " threads, two spacings " << two_spacings
                                  << ", opened " << opened << ", mean " << static_cast<int>(mean));
  SphSettings settings;
  settings.density = DensityForm::continuity;
  settings.artificial_stress_mean = mean;
  // With the mean-free artificial stress the gradient loop sums the means
  // and the force loop of the step takes them (PairSource::gradient), so
  // its heads too run before the halo has come; Monaghan's term has none,
  // and the force loop tests every listed entry (PairSource::list).
  const bool mean_free = artificial_stress_mean_free(settings);
  const PairSource first = mean_free ? PairSource::gradient : PairSource::list;
  ParticleStore whole = lattice(two_spacings, opened);
  compute_artificial_stress(whole, settings);
  whole.refresh_ghosts(symmetry_planes(Symmetry::quarter));
  // This rank's part: the particles at x < 1.2 mm, their mirror ghosts,
  // then every other particle of the lattice as a remote ghost.
  constexpr double cut = 0.7e-3;
  ParticleStore part;
  std::vector<std::size_t> of_part;  // part's owned particle -> whole's
  for (std::size_t i = 0; i < whole.owned(); ++i) {
    if (whole.position[i].x >= cut) continue;
    const std::size_t j =
        part.add(whole.position[i], whole.velocity[i], whole.mass[i], whole.density[i],
                 whole.smoothing[i], whole.spacing[i], whole.material[i], whole.body[i]);
    for_each_particle_field([&](const auto& f) {
      auto& to = part.*f.member;
      const auto& from = whole.*f.member;
      if (i < from.size() && j < to.size()) to[j] = from[i];
    });
    of_part.push_back(i);
  }
  make_mirror_ghosts(part, symmetry_planes(Symmetry::quarter), 0.4e-3);
  std::set<std::size_t> mirrored;  // whole's ghosts that part's mirror ghosts are
  std::map<std::tuple<double, double, double>, std::size_t> at;
  for (std::size_t g = whole.owned(); g < whole.size(); ++g)
    at[{whole.position[g].x, whole.position[g].y, whole.position[g].z}] = g;
  for (std::size_t g = part.owned(); g < part.size(); ++g) {
    const auto found = at.find({part.position[g].x, part.position[g].y, part.position[g].z});
    ASSERT_NE(found, at.end()) << "a mirror ghost of part that the whole lattice has not";
    mirrored.insert(found->second);
    of_part.push_back(found->second);
  }
  std::vector<std::size_t> remote;  // whole's particles that are part's remote ghosts
  for (std::size_t i = 0; i < whole.size(); ++i)
    if ((i < whole.owned() && whole.position[i].x >= cut) ||
        (i >= whole.owned() && !mirrored.count(i)))
      remote.push_back(i);
  const std::size_t first_remote = part.size();
  part.add_remote_ghosts(remote.size());
  of_part.insert(of_part.end(), remote.begin(), remote.end());
  ASSERT_EQ(part.remote_ghosts_begin(), first_remote);
  ASSERT_EQ(part.size(), whole.size());
  // What the halo brings: the remote ghosts' refreshed fields from whole.
  auto poison_remote = [&] {
    for_each_particle_field([&](const auto& f) {
      if (!f.refreshed()) return;
      auto& to = part.*f.member;
      for (std::size_t g = first_remote; g < part.size(); ++g) poison(to[g]);
    });
  };
  auto bring = [&] {
    for_each_particle_field([&](const auto& f) {
      if (!f.refreshed()) return;
      auto& to = part.*f.member;
      const auto& from = whole.*f.member;
      for (std::size_t k = 0; k < remote.size(); ++k) to[first_remote + k] = from[remote[k]];
    });
  };
  poison_remote();

  const NeighbourCriteria half{.support = 2.0,
                               .contact_ratio = 1.0,
                               .skin = 0.02e-3,
                               .contact_skin = 0.05e-3,
                               .half_body = true};
  NeighbourLists whole_lists, part_lists;
  build_neighbour_lists(whole, half, whole_lists);
  bring();  // (the lists are built at a rebuild, where the halo is complete)
  build_neighbour_lists(part, half, part_lists);
  poison_remote();
  const int saved_threads = omp_get_max_threads();
  omp_set_num_threads(threads);
  PairScratch whole_scratch, scratch;
  whole_scratch.cut_open_pairs = scratch.cut_open_pairs = opened;
  velocity_gradient_loop<CubicSplineKernel>(whole, whole_lists.body, settings, !two_spacings,
                                            whole_scratch);
  force_loop<CubicSplineKernel>(whole, whole_lists.body, settings, !two_spacings, whole_scratch,
                                first);
  // The means' exchange: the remote ghosts' from the whole lattice's.
  scratch.remote_values = [&](std::vector<double>& values) {
    ASSERT_EQ(values.size(), part.size());
    for (std::size_t k = 0; k < remote.size(); ++k)
      values[first_remote + k] = whole_scratch.stress_mean[remote[k]];
  };

  const std::size_t n = part.owned();
  const NeighbourList& list = part_lists.body;
  // A row without a remote neighbour is complete before the halo comes.
  auto headless = [&](std::size_t i) {
    return std::all_of(list.index.begin() + list.offset[i], list.index.begin() + list.offset[i + 1],
                       [&](std::uint32_t j) { return j < first_remote; });
  };
  std::size_t arrivals = 0, progress = 0, tails = 0;
  for (std::size_t i = 0; i < n; ++i) tails += !headless(i);
  ASSERT_GT(tails, 0u);
  ASSERT_LT(tails, n);
  std::vector<Mat3> gradient_then;
  std::vector<Vec3> acceleration_then;
  scratch.halo.progress = [&] { ++progress; };
  scratch.halo.arrive = [&] {
    ++arrivals;
    gradient_then.assign(part.velocity_gradient.begin(),
                         part.velocity_gradient.begin() + static_cast<long>(n));
    acceleration_then.assign(part.acceleration.begin(),
                             part.acceleration.begin() + static_cast<long>(n));
    bring();
  };
  velocity_gradient_loop<CubicSplineKernel>(part, list, settings, !two_spacings, scratch);
  EXPECT_EQ(arrivals, 1u);
  // The main thread lets the messages progress before each range it takes
  // (with several threads it may take none).
  if (threads == 1) {
    EXPECT_GT(progress, 0u);
  }
  ASSERT_EQ(scratch.remote_rows.rows.size(), tails);
  for (std::size_t i = 0; i < n; ++i) {
    if (!headless(i)) continue;
    for (int a = 0; a < 3; ++a) {
      for (int b = 0; b < 3; ++b) {
        ASSERT_EQ(gradient_then[i](a, b), part.velocity_gradient[i](a, b)) << i;
      }
    }
  }
  poison_remote();  // (the force loop's refresh, on its way again)
  force_loop<CubicSplineKernel>(part, list, settings, !two_spacings, scratch, first);
  EXPECT_EQ(arrivals, 2u);
  for (std::size_t i = 0; i < n; ++i) {
    if (!headless(i)) continue;
    for (int a = 0; a < 3; ++a) {
      ASSERT_EQ(acceleration_then[i][a], part.acceleration[i][a]) << i;
    }
  }
  // On the gradient loop's record of the pairs, head and tail apart: the same bits.
  {
    ParticleStore again = part;
    poison_remote();
    const auto cut_pairs = scratch.cut_pairs;
    force_loop<CubicSplineKernel>(part, list, settings, !two_spacings, scratch,
                                  PairSource::gradient);
    EXPECT_EQ(arrivals, 3u);
    EXPECT_EQ(scratch.cut_pairs, cut_pairs);
    for (std::size_t i = 0; i < n; ++i) {
      for (int a = 0; a < 3; ++a) ASSERT_EQ(again.acceleration[i][a], part.acceleration[i][a]);
      ASSERT_EQ(again.energy_rate[i], part.energy_rate[i]) << i;
    }
  }
  omp_set_num_threads(saved_threads);

  expect_rates_near(
      part, whole,
      std::vector<std::size_t>(of_part.begin(), of_part.begin() + static_cast<long>(n)));
  // The cut pairs: those of the whole lattice that touch part's owned
  // particles, as unordered pairs of the whole's particles.
  std::set<std::pair<std::size_t, std::size_t>> mine, theirs;
  for (const auto& r : scratch.cut_pairs)
    for (std::size_t k = 0; k < r.size(); k += 2) {
      const std::size_t a = of_part[r[k]], b = of_part[r[k + 1]];
      mine.insert({std::min(a, b), std::max(a, b)});
    }
  std::set<std::size_t> owned_here(of_part.begin(), of_part.begin() + static_cast<long>(n));
  for (const auto& r : whole_scratch.cut_pairs)
    for (std::size_t k = 0; k < r.size(); k += 2)
      if (owned_here.count(r[k]) || owned_here.count(r[k + 1]))
        theirs.insert(
            {std::min<std::size_t>(r[k], r[k + 1]), std::max<std::size_t>(r[k], r[k + 1])});
  EXPECT_EQ(mine, theirs);
  if (opened) {
    EXPECT_GT(mine.size(), 100u);
  }
}

// A rank that owns no particle in a distributed run with the mean-free
// artificial stress: its force loop sums nothing, but takes part in the
// exchange of the means, and its halo refresh must have come first (the
// domain refuses an exchange while one is on its way).
TEST(PairLoopsTest, ARankThatOwnsNothingTakesItsHaloBeforeTheMeansExchange) {
  ParticleStore s;
  s.add_remote_ghosts(3);
  ASSERT_EQ(s.owned(), 0u);
  NeighbourList body;
  body.offset = {0};
  body.half = true;
  SphSettings settings;
  settings.artificial_stress_mean = ArtificialStressMean::particle;
  ASSERT_TRUE(artificial_stress_mean_free(settings));
  PairScratch scratch;
  int arrived = 0, exchanged = 0;
  scratch.halo.arrive = [&] { ++arrived; };
  scratch.remote_values = [&](std::vector<double>& values) {
    EXPECT_EQ(arrived, 1) << "the means' exchange before the halo had come";
    EXPECT_EQ(values.size(), s.size());
    ++exchanged;
  };
  force_loop<CubicSplineKernel>(s, body, settings, true, scratch);
  EXPECT_EQ(exchanged, 1);
}

// The same rank in a step: the gradient loop sums the means (here none) and
// takes part in their exchange, after its halo; the force loop that follows
// at the same positions takes them and exchanges nothing more, as the ranks
// that own particles do (one exchange a step on every rank, or they wait).
TEST(PairLoopsTest, ARankThatOwnsNothingExchangesTheGradientLoopsMeansOnceAStep) {
  ParticleStore s;
  s.add_remote_ghosts(3);
  NeighbourList body;
  body.offset = {0};
  body.half = true;
  SphSettings settings;
  settings.artificial_stress_mean = ArtificialStressMean::particle;
  PairScratch scratch;
  int arrived = 0, exchanged = 0;
  scratch.halo.arrive = [&] { ++arrived; };
  scratch.remote_values = [&](std::vector<double>& values) {
    EXPECT_GT(arrived, exchanged) << "the means' exchange before the halo had come";
    EXPECT_EQ(values.size(), s.size());
    ++exchanged;
  };
  velocity_gradient_loop<CubicSplineKernel>(s, body, settings, true, scratch);
  EXPECT_EQ(exchanged, 1);
  EXPECT_TRUE(scratch.stress_mean_ready);
  force_loop<CubicSplineKernel>(s, body, settings, true, scratch, PairSource::gradient);
  EXPECT_EQ(exchanged, 1) << "the force loop summed and exchanged the means again";
  // Not at the gradient's positions (PairSource::list): it sums its own.
  force_loop<CubicSplineKernel>(s, body, settings, true, scratch, PairSource::list);
  EXPECT_EQ(exchanged, 2);
}

TEST(PairLoopsTest, RowTailsOfRemoteGhostsWaitForTheHaloAndAgreeWithTheWhole) {
  for (const ArtificialStressMean mean :
       {ArtificialStressMean::none, ArtificialStressMean::particle}) {
    for (int threads : {1, 2, 7}) expect_tails_wait_for_the_halo(false, threads, false, mean);
    expect_tails_wait_for_the_halo(true, 2, false, mean);
    expect_tails_wait_for_the_halo(false, 2, true, mean);
  }
}

}  // namespace
}  // namespace lamina
