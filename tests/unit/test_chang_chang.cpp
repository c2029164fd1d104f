#include <cmath>
#include <cstdint>
#include <functional>
#include <string>

#include <gtest/gtest.h>

#include "lamina/core/tensor.hpp"
#include "lamina/damage/chang_chang.hpp"
#include "lamina/materials/orthotropic.hpp"
#include "lamina/setup/library.hpp"

namespace lamina {
namespace {

constexpr double mpa = 1e6;

using Criterion = std::function<double(const Sym3&)>;
using Evaluate = std::function<DamageUpdate(Sym3&, std::uint8_t&, float*)>;

/// The scale t at which criterion(t * direction) = 1, by bisection (each
/// criterion grows monotonically along a ray from zero stress, Eq. 5 too).
double critical_scale(const Criterion& criterion, const Sym3& direction) {
  double low = 0.0, high = 1.0;
  while (criterion(high * direction) < 1.0) high *= 2.0;
  for (int i = 0; i < 200; ++i) {
    const double mid = 0.5 * (low + high);
    (criterion(mid * direction) < 1.0 ? low : high) = mid;
  }
  return high;
}

Evaluate ply_evaluator(const PlyStrengths& strengths = {}) {
  return [strengths](Sym3& s, std::uint8_t& flags, float* share) {
    return evaluate_ply(s, flags, strengths, t700s_2521r_constants(), Degradation{}, share);
  };
}

Evaluate interlayer_evaluator(const DelaminationSettings& settings = {}) {
  return [settings](Sym3& s, std::uint8_t& flags, float* share) {
    return evaluate_interlayer(s, flags, settings, epoxy_constants(), Degradation{}, share);
  };
}

Criterion fiber_value(const PlyStrengths& p = {}) {
  return [p](const Sym3& s) { return ply_criteria(s, p).fiber.value; };
}
Criterion matrix_value(const PlyStrengths& p = {}) {
  return [p](const Sym3& s) { return ply_criteria(s, p).matrix.value; };
}
Criterion delamination_value(const DelaminationSettings& settings = {}) {
  return [settings](const Sym3& s) { return delamination_criterion(s, settings).value; };
}

/// The critical scale of `direction` for `criterion`; at 0.99 of it `evaluate`
/// reaches nothing, at 1.01 exactly `expected` (and the flags hold it). Also
/// checks the shear share written for the mode at 1.01 x critical (the same
/// as at the critical point for every criterion but Eq. 5).
double expect_threshold(const Criterion& criterion, const Evaluate& evaluate, const Sym3& direction,
                        std::uint8_t expected, double expected_share) {
  const double t = critical_scale(criterion, direction);
  EXPECT_NEAR(criterion(t * direction), 1.0, 1e-12);
  {
    Sym3 s = 0.99 * t * direction;
    std::uint8_t flags = 0;
    float share[damage_mode_count] = {-1, -1, -1, -1, -1};
    const DamageUpdate u = evaluate(s, flags, share);
    EXPECT_EQ(u.newly_reached, 0);
    EXPECT_EQ(flags, 0);
    for (float v : share) EXPECT_EQ(v, -1.0f);
  }
  Sym3 s = 1.01 * t * direction;
  std::uint8_t flags = 0;
  float share[damage_mode_count] = {-1, -1, -1, -1, -1};
  const DamageUpdate u = evaluate(s, flags, share);
  EXPECT_EQ(u.newly_reached, expected);
  EXPECT_EQ(flags, expected);
  for (int k = 0; k < damage_mode_count; ++k) {
    if (expected & damage_mode_flag(k)) {
      EXPECT_NEAR(share[k], expected_share, 1e-6) << damage_mode_name(k);
    } else {
      EXPECT_EQ(share[k], -1.0f) << damage_mode_name(k);
    }
  }
  return t;
}

TEST(ChangChangTest, DefaultsAreTableThree) {
  const PlyStrengths p;
  EXPECT_EQ(p.fiber_tension, 2100e6);
  EXPECT_EQ(p.fiber_compression, 1500e6);
  EXPECT_EQ(p.transverse_tension, 84e6);
  EXPECT_EQ(p.transverse_compression, 248e6);
  EXPECT_EQ(p.fiber_shear, 450e6);
  EXPECT_EQ(p.longitudinal_shear, 400e6);
  EXPECT_EQ(p.transverse_shear, 400e6);
  const InterlayerStrengths e;
  EXPECT_EQ(e.tension, 90e6);
  EXPECT_EQ(e.compression, 150e6);
  EXPECT_EQ(e.shear, 50e6);
  EXPECT_EQ(p.validate(), "");
  EXPECT_EQ(e.validate(), "");
  EXPECT_EQ(Degradation{}.validate(), "");
  EXPECT_NE((PlyStrengths{.transverse_shear = 0.0}).validate(), "");
  EXPECT_NE((InterlayerStrengths{.shear = -1.0}).validate(), "");
  EXPECT_NE((Degradation{.matrix_cracking = 1.5}).validate(), "");
  EXPECT_NE((Degradation{.delamination_e = -0.1}).validate(), "");
}

TEST(ChangChangTest, ModeFlagsAndNames) {
  EXPECT_EQ(damage_mode_name(0), "fiber_tension");
  EXPECT_EQ(damage_mode_name(1), "fiber_compression");
  EXPECT_EQ(damage_mode_name(2), "matrix_cracking");
  EXPECT_EQ(damage_mode_name(3), "matrix_crushing");
  EXPECT_EQ(damage_mode_name(4), "delamination");
  EXPECT_EQ(damage_mode_name(5), "");
  EXPECT_EQ(damage_mode_name(-1), "");
  EXPECT_EQ(damage_mode_flag(0), fiber_tension);
  EXPECT_EQ(damage_mode_flag(1), fiber_compression);
  EXPECT_EQ(damage_mode_flag(2), matrix_cracking);
  EXPECT_EQ(damage_mode_flag(3), matrix_crushing);
  EXPECT_EQ(damage_mode_flag(4), delamination);
}

TEST(ChangChangTest, FiberTensionAtFLt) {
  const double t =
      expect_threshold(fiber_value(), ply_evaluator(), Sym3{1, 0, 0, 0, 0, 0}, fiber_tension, 0.0);
  EXPECT_NEAR(t, 2100 * mpa, 1e-3);
}

TEST(ChangChangTest, FiberCompressionAtFLc) {
  const double t = expect_threshold(fiber_value(), ply_evaluator(), Sym3{-1, 0, 0, 0, 0, 0},
                                    fiber_compression, 0.0);
  EXPECT_NEAR(t, 1500 * mpa, 1e-3);
}

TEST(ChangChangTest, FiberShearOnlyAtFLTf) {
  // s13 enters only Eq. 3; s11 = 0 counts as the tension side.
  const double t =
      expect_threshold(fiber_value(), ply_evaluator(), Sym3{0, 0, 0, 0, 1, 0}, fiber_tension, 1.0);
  EXPECT_NEAR(t, 450 * mpa, 1e-3);
  // s12 enters Eq. 3 (FLTf 450) and Eq. 4 (FLTs 400): the matrix goes first.
  const double t12 = expect_threshold(matrix_value(), ply_evaluator(), Sym3{0, 0, 0, 0, 0, 1},
                                      matrix_cracking, 1.0);
  EXPECT_NEAR(t12, 400 * mpa, 1e-3);
  Sym3 s{0, 0, 0, 0, 0, 1.01 * 450 * mpa};
  std::uint8_t flags = 0;
  float share[damage_mode_count] = {};
  EXPECT_EQ(evaluate_ply(s, flags, {}, t700s_2521r_constants(), {}, share).newly_reached,
            fiber_tension | matrix_cracking);
}

TEST(ChangChangTest, FiberCombinedStress) {
  const Sym3 d{-1.0, 0.0, 0.0, 0.0, 0.1, 0.1};  // s22 = 0, s12 small: matrix far away
  const double t = expect_threshold(
      fiber_value(), ply_evaluator(), d, fiber_compression,
      (0.02 / (450.0 * 450.0)) / (1.0 / (1500.0 * 1500.0) + 0.02 / (450.0 * 450.0)));
  const double expected = 1.0 / std::sqrt(1.0 / (1500.0 * 1500.0) + 0.02 / (450.0 * 450.0));
  EXPECT_NEAR(t / mpa, expected, 1e-9);
}

TEST(ChangChangTest, MatrixCrackingAtFTt) {
  const double t = expect_threshold(matrix_value(), ply_evaluator(), Sym3{0, 1, 0, 0, 0, 0},
                                    matrix_cracking, 0.0);
  EXPECT_NEAR(t, 84 * mpa, 1e-3);
  // s23 alone: Eq. 4 at FTTs, shear only.
  const double t23 = expect_threshold(matrix_value(), ply_evaluator(), Sym3{0, 0, 0, 1, 0, 0},
                                      matrix_cracking, 1.0);
  EXPECT_NEAR(t23, 400 * mpa, 1e-3);
  // Mixed: (s22/84)^2 + (s12/400)^2 = 1 with s12 = 2 s22.
  const double share = (4.0 / (400.0 * 400.0)) / (1.0 / (84.0 * 84.0) + 4.0 / (400.0 * 400.0));
  expect_threshold(matrix_value(), ply_evaluator(), Sym3{0, 1, 0, 0, 0, 2}, matrix_cracking, share);
}

TEST(ChangChangTest, MatrixCrushingSolvesTheQuadratic) {
  // Eq. 5 with s12 = 0 and x = -s22 > 0: a x^2 + b x - 1 = 0,
  // a = 1/(4 FLTs^2), b = 1/FTc - FTc/(4 FLTs^2).
  const double fc = 248.0, fs = 400.0;
  const double a = 1.0 / (4 * fs * fs), b = 1.0 / fc - fc / (4 * fs * fs);
  const double root = (-b + std::sqrt(b * b + 4 * a)) / (2 * a);
  EXPECT_NEAR(root, 248.0, 1e-9);  // Chang-Chang: exactly FTc without shear
  const double t = expect_threshold(matrix_value(), ply_evaluator(), Sym3{0, -1, 0, 0, 0, 0},
                                    matrix_crushing, 0.0);
  EXPECT_NEAR(t / mpa, root, 1e-9);
  // Eq. 5 is not homogeneous: with s12 = -s22 / 2 the critical scale solves
  // (a + 1/(4 fs^2)) x^2 + b x - 1 = 0, found here by bisection and by formula.
  const double a2 = a + 0.25 / (fs * fs);
  const double root2 = (-b + std::sqrt(b * b + 4 * a2)) / (2 * a2);
  // Not homogeneous either: the share recorded at 1.01 x critical is
  // shear / value there, not the share at the critical point.
  const double x = 1.01 * root2;
  const double share = 0.25 * x * x / (fs * fs) / (a2 * x * x + b * x);
  const double t2 = expect_threshold(matrix_value(), ply_evaluator(), Sym3{0, -1, 0, 0, 0, 0.5},
                                     matrix_crushing, share);
  EXPECT_NEAR(t2 / mpa, root2, 1e-9);
}

TEST(ChangChangTest, MatrixShearOnlyIsCracking) {
  const PlyCriteria c = ply_criteria(Sym3{0, 0, 0, 0, 0, 200 * mpa}, {});
  EXPECT_TRUE(c.matrix_tension_side);
  EXPECT_DOUBLE_EQ(c.matrix.value, 0.25);
  EXPECT_DOUBLE_EQ(c.matrix.shear, 0.25);
  EXPECT_TRUE(c.fiber_tension_side);
}

TEST(ChangChangTest, EquationFiveAsWritten) {
  const PlyStrengths p;
  const double s22 = -100 * mpa, s12 = 50 * mpa;
  const PlyCriteria c = ply_criteria(Sym3{0, s22, 0, 0, 0, s12}, p);
  const double fc = p.transverse_compression, fs = p.longitudinal_shear;
  // The printed form, second term not simplified (Yashiro et al., Eq. 5).
  const double printed = 0.25 * (-s22 / fs) * (-s22 / fs) + 0.25 * fc * fc * s22 / (fs * fs * fc) -
                         s22 / fc + (s12 / fs) * (s12 / fs);
  EXPECT_NEAR(c.matrix.value, printed, 1e-14);
  EXPECT_DOUBLE_EQ(c.matrix.shear, (s12 / fs) * (s12 / fs));
  EXPECT_FALSE(c.matrix_tension_side);
}

TEST(ChangChangTest, DelaminationInterlayerStrengths) {
  const Evaluate eval = interlayer_evaluator();
  EXPECT_NEAR(
      expect_threshold(delamination_value(), eval, Sym3{0, 0, 1, 0, 0, 0}, delamination, 0.0),
      90 * mpa, 1e-3);
  EXPECT_NEAR(
      expect_threshold(delamination_value(), eval, Sym3{0, 0, 0, 1, 0, 0}, delamination, 1.0),
      50 * mpa, 1e-3);
  EXPECT_NEAR(
      expect_threshold(delamination_value(), eval, Sym3{0, 0, 0, 0, 1, 0}, delamination, 1.0),
      50 * mpa, 1e-3);
  // s33 < 0: the normal term is dropped, the critical shear stays FEs.
  EXPECT_NEAR(
      expect_threshold(delamination_value(), eval, Sym3{0, 0, -5, 1, 0, 0}, delamination, 1.0),
      50 * mpa, 1e-3);
  // In-plane stresses play no part.
  EXPECT_EQ(
      delamination_criterion(Sym3{500 * mpa, 300 * mpa, 0, 0, 0, 200 * mpa}, DelaminationSettings{})
          .value,
      0.0);
}

TEST(ChangChangTest, DelaminationOptionalCompressiveCheck) {
  const DelaminationSettings settings{.compressive_check = true};
  const double t = expect_threshold(delamination_value(settings), interlayer_evaluator(settings),
                                    Sym3{0, 0, -1, 0, 0, 0}, delamination, 0.0);
  EXPECT_NEAR(t, 150 * mpa, 1e-3);  // FEc
  const CriterionValue off =
      delamination_criterion(Sym3{0, 0, -200 * mpa, 0, 0, 0}, DelaminationSettings{});
  EXPECT_EQ(off.value, 0.0);
}

TEST(ChangChangTest, DelaminationPlyStrengthsAsPrinted) {
  // Distinct FTTs and FLTs show which shear strength goes with which term.
  const PlyStrengths ply{
      .transverse_tension = 80e6, .longitudinal_shear = 420e6, .transverse_shear = 300e6};
  const DelaminationSettings settings{.ply = ply, .strengths = DelaminationStrengths::ply};
  const Criterion value = delamination_value(settings);
  const Evaluate eval = interlayer_evaluator(settings);
  EXPECT_NEAR(expect_threshold(value, eval, Sym3{0, 0, 1, 0, 0, 0}, delamination, 0.0), 80e6,
              1e-3);  // FTt
  EXPECT_NEAR(expect_threshold(value, eval, Sym3{0, 0, 0, 1, 0, 0}, delamination, 1.0), 300e6,
              1e-3);  // FTTs for s23
  EXPECT_NEAR(expect_threshold(value, eval, Sym3{0, 0, 0, 0, 1, 0}, delamination, 1.0), 420e6,
              1e-3);  // FLTs for s31
  // The same through the explicit overload.
  const Sym3 s{0, 0, 40e6, 150e6, 210e6, 0};
  const CriterionValue c =
      delamination_criterion(s, InterlayerStrengths{}, ply, DelaminationStrengths::ply, false);
  EXPECT_DOUBLE_EQ(c.value, 0.25 + 0.25 + 0.25);
  EXPECT_DOUBLE_EQ(c.shear, 0.5);
}

TEST(ChangChangTest, EachModeDegradesOnce) {
  const EngineeringConstants intact = t700s_2521r_constants();
  const Degradation d;
  struct Case {
    Sym3 stress;
    std::uint8_t mode;
  };
  const Case cases[] = {{{2200 * mpa, 0, 0, 0, 0, 0}, fiber_tension},
                        {{-1600 * mpa, 0, 0, 0, 0, 0}, fiber_compression},
                        {{0, 90 * mpa, 0, 0, 0, 0}, matrix_cracking},
                        {{0, -260 * mpa, 0, 0, 0, 0}, matrix_crushing}};
  for (const Case& c : cases) {
    std::uint8_t flags = 0;
    float share[damage_mode_count] = {};
    Sym3 s = c.stress;
    EXPECT_EQ(evaluate_ply(s, flags, {}, intact, d, share).newly_reached, c.mode);
    const EngineeringConstants once = degraded(intact, flags, d);
    s = c.stress;  // the same stress again
    const DamageUpdate second = evaluate_ply(s, flags, {}, intact, d, share);
    EXPECT_EQ(second.newly_reached, 0);
    EXPECT_EQ(second.released_energy_density, 0.0);
    EXPECT_EQ(flags, c.mode);
    EXPECT_EQ(s.xx, c.stress.xx);  // not zeroed again
    EXPECT_EQ(s.yy, c.stress.yy);
    EXPECT_EQ(degraded(intact, flags, d), once);
  }
  const EngineeringConstants ft = degraded(intact, fiber_tension, d);
  EXPECT_DOUBLE_EQ(ft.e1, 0.07 * intact.e1);
  EXPECT_EQ(ft.e2, intact.e2);
  EXPECT_EQ(ft.g12, intact.g12);
  const EngineeringConstants fc = degraded(intact, fiber_compression, d);
  EXPECT_DOUBLE_EQ(fc.e1, 0.14 * intact.e1);
  const EngineeringConstants mc = degraded(intact, matrix_cracking, d);
  EXPECT_EQ(mc.e1, intact.e1);
  EXPECT_DOUBLE_EQ(mc.e2, 0.2 * intact.e2);
  EXPECT_DOUBLE_EQ(mc.g12, 0.2 * intact.g12);
  EXPECT_DOUBLE_EQ(mc.g23, 0.2 * intact.g23);
  EXPECT_EQ(mc.e3, intact.e3);    // Table 4 as printed: E3 is not listed
  EXPECT_EQ(mc.g13, intact.g13);  // nor is G13
  const EngineeringConstants mr = degraded(intact, matrix_crushing, d);
  EXPECT_DOUBLE_EQ(mr.e2, 0.4 * intact.e2);
  EXPECT_DOUBLE_EQ(mr.g23, 0.4 * intact.g23);
  // Two modes on the same modulus multiply.
  EXPECT_DOUBLE_EQ(degraded(intact, fiber_tension | fiber_compression, d).e1,
                   0.07 * 0.14 * intact.e1);
  EXPECT_DOUBLE_EQ(degraded(intact, matrix_cracking | matrix_crushing, d).g12,
                   0.2 * 0.4 * intact.g12);
  // The extension (laminate.matrix_degrades_e3_g13) makes E3 follow E2 and
  // G13 follow G12 in both matrix modes.
  const Degradation follow{.matrix_degrades_e3_g13 = true};
  const EngineeringConstants wide = degraded(intact, matrix_cracking, follow);
  EXPECT_DOUBLE_EQ(wide.e3, 0.2 * intact.e3);
  EXPECT_DOUBLE_EQ(wide.g13, 0.2 * intact.g13);
  EXPECT_DOUBLE_EQ(wide.e2, 0.2 * intact.e2);
  EXPECT_DOUBLE_EQ(degraded(intact, matrix_crushing, follow).e3, 0.4 * intact.e3);
}

TEST(ChangChangTest, FiberTensionThenCompressionBothCount) {
  const EngineeringConstants intact = t700s_2521r_constants();
  std::uint8_t flags = 0;
  float share[damage_mode_count] = {};
  Sym3 s{2200 * mpa, 0, 0, 0, 0, 0};
  EXPECT_EQ(evaluate_ply(s, flags, {}, intact, {}, share).newly_reached, fiber_tension);
  s = Sym3{-1600 * mpa, 0, 0, 0, 0, 0};
  EXPECT_EQ(evaluate_ply(s, flags, {}, intact, {}, share).newly_reached, fiber_compression);
  EXPECT_EQ(flags, fiber_tension | fiber_compression);
  // Everything a ply can reach reached: nothing more happens.
  flags = fiber_tension | fiber_compression | matrix_cracking | matrix_crushing;
  s = Sym3{3000 * mpa, 300 * mpa, 0, 0, 0, 0};
  EXPECT_EQ(evaluate_ply(s, flags, {}, intact, {}, share).newly_reached, 0);
  EXPECT_EQ(s.xx, 3000 * mpa);
}

TEST(ChangChangTest, ZeroingTouchesExactlyTableFour) {
  const Sym3 s{1, 2, 3, 4, 5, 6};
  const auto expect_components = [&](std::uint8_t mode, const Sym3& expected) {
    const Sym3 z = zero_stresses(s, mode);
    for (int k = 0; k < 6; ++k) EXPECT_EQ(z.voigt(k), expected.voigt(k)) << int(mode) << " " << k;
  };
  expect_components(0, s);
  expect_components(fiber_tension, Sym3{});
  expect_components(fiber_compression, Sym3{});
  expect_components(matrix_cracking, Sym3{1, 0, 3, 4, 5, 0});
  expect_components(matrix_crushing, Sym3{1, 0, 3, 4, 5, 6});
  expect_components(delamination, Sym3{1, 2, 0, 0, 0, 6});
  expect_components(matrix_cracking | delamination, Sym3{1, 0, 0, 0, 0, 0});

  // Through evaluate_ply: a matrix crack leaves s11, s33, s23, s31 as they were.
  const Sym3 loaded{300 * mpa, 90 * mpa, -20 * mpa, 10 * mpa, 15 * mpa, 30 * mpa};
  Sym3 t = loaded;
  std::uint8_t flags = 0;
  float share[damage_mode_count] = {};
  ASSERT_EQ(evaluate_ply(t, flags, {}, t700s_2521r_constants(), {}, share).newly_reached,
            matrix_cracking);
  EXPECT_EQ(t.xx, loaded.xx);
  EXPECT_EQ(t.yy, 0.0);
  EXPECT_EQ(t.zz, loaded.zz);
  EXPECT_EQ(t.yz, loaded.yz);
  EXPECT_EQ(t.xz, loaded.xz);
  EXPECT_EQ(t.xy, 0.0);
  // Through evaluate_interlayer: delamination leaves s11, s22, s12.
  const Sym3 inter{5 * mpa, 6 * mpa, 95 * mpa, 1 * mpa, 2 * mpa, 7 * mpa};
  Sym3 u = inter;
  flags = 0;
  ASSERT_EQ(evaluate_interlayer(u, flags, {}, epoxy_constants(), {}, share).newly_reached,
            delamination);
  EXPECT_EQ(u.xx, inter.xx);
  EXPECT_EQ(u.yy, inter.yy);
  EXPECT_EQ(u.xy, inter.xy);
  EXPECT_EQ(u.zz, 0.0);
  EXPECT_EQ(u.yz, 0.0);
  EXPECT_EQ(u.xz, 0.0);
}

TEST(ChangChangTest, ReleasedEnergyIsTheComplementaryEnergyRemoved) {
  const EngineeringConstants intact = t700s_2521r_constants();
  float share[damage_mode_count] = {};
  std::uint8_t flags = 0;
  const double s11 = 2200 * mpa;
  Sym3 s{s11, 0, 0, 0, 0, 0};
  DamageUpdate u = evaluate_ply(s, flags, {}, intact, {}, share);
  EXPECT_NEAR(u.released_energy_density, 0.5 * s11 * s11 / intact.e1, 1e-9);
  // A matrix crack after fibre failure: s22 and s12 removed, with the
  // compliance of the fibre-damaged state (S22 unchanged, S66 = 1/G12).
  s = Sym3{0, 90 * mpa, 0, 0, 0, 20 * mpa};
  u = evaluate_ply(s, flags, {}, intact, {}, share);
  ASSERT_EQ(u.newly_reached, matrix_cracking);
  const double expected =
      0.5 * (90 * mpa) * (90 * mpa) / intact.e2 + 0.5 * (20 * mpa) * (20 * mpa) / intact.g12;
  EXPECT_NEAR(u.released_energy_density, expected, 1e-9 * expected);
  // Delamination of the epoxy layer: s33 and s31 removed, s11 kept; with
  // s11 = 0 it is 1/2 s33^2/E + 1/2 s31^2/G.
  const EngineeringConstants epoxy = epoxy_constants();
  Sym3 e{0, 0, 95 * mpa, 0, 10 * mpa, 0};
  flags = 0;
  u = evaluate_interlayer(e, flags, {}, epoxy, {}, share);
  const double expected_delamination =
      0.5 * (95 * mpa) * (95 * mpa) / epoxy.e3 + 0.5 * (10 * mpa) * (10 * mpa) / epoxy.g13;
  EXPECT_NEAR(u.released_energy_density, expected_delamination, 1e-9 * expected_delamination);
  // The quadratic form equals 1/2 s : eps with eps = S s.
  const Sym3 g{100 * mpa, -30 * mpa, 20 * mpa, 5 * mpa, -7 * mpa, 11 * mpa};
  const Stiffness compliance = compliance_matrix(intact);
  double w = 0.0;
  for (int i = 0; i < 6; ++i)
    for (int j = 0; j < 6; ++j) w += 0.5 * g.voigt(i) * compliance[i][j] * g.voigt(j);
  EXPECT_NEAR(complementary_energy(g, intact, 0, {}), w, 1e-12 * w);
}

TEST(ChangChangTest, FullyFailedMeansEveryPlyModeReached) {
  for (int f = 0; f < 32; ++f) {
    const auto flags = static_cast<std::uint8_t>(f);
    const bool all = (flags & 15) == 15;  // fibre tension, compression, cracking, crushing
    EXPECT_EQ(fully_failed_ply(flags), all) << f;
  }
  // Such a particle has nothing left for the criteria to judge.
  Sym3 s{1e10, -1e10, 0, 0, 0, 1e10};
  std::uint8_t g = 15;
  float share[damage_mode_count] = {};
  EXPECT_EQ(evaluate_ply(s, g, {}, t700s_2521r_constants(), {}, share).newly_reached, 0);
  EXPECT_EQ(s.xx, 1e10);
  EXPECT_TRUE(Degradation{}.failed_ply_compression_only);  // the default
}

TEST(ChangChangTest, CompressionOnlyKeepsTheCompressiveNormalsAndNothingElse) {
  const EngineeringConstants intact = t700s_2521r_constants();
  const std::uint8_t flags = fiber_tension | matrix_cracking;
  const Degradation d{};
  Sym3 s{-50 * mpa, 30 * mpa, -20 * mpa, 5 * mpa, -7 * mpa, 11 * mpa};
  const Sym3 before = s;
  const double released = keep_compression_only(s, intact, flags, d);
  EXPECT_EQ(s.xx, -50 * mpa);
  EXPECT_EQ(s.yy, 0.0);
  EXPECT_EQ(s.zz, -20 * mpa);
  EXPECT_EQ(s.yz, 0.0);
  EXPECT_EQ(s.xz, 0.0);
  EXPECT_EQ(s.xy, 0.0);
  // The complementary energy removed, with the degraded compliance.
  EXPECT_NEAR(
      released,
      complementary_energy(before, intact, flags, d) - complementary_energy(s, intact, flags, d),
      1e-12 * released);
  EXPECT_GT(released, 0.0);
  // A stress that is compression only already is left exactly as it is.
  Sym3 c{-50 * mpa, -30 * mpa, -20 * mpa, 0, 0, 0};
  EXPECT_EQ(keep_compression_only(c, intact, flags, d), 0.0);
  EXPECT_EQ(c.yy, -30 * mpa);
}

TEST(ChangChangTest, ShearShare) {
  const PlyCriteria normal = ply_criteria(Sym3{1000 * mpa, 50 * mpa, 0, 0, 0, 0}, {});
  EXPECT_EQ(normal.fiber.shear, 0.0);
  EXPECT_EQ(normal.matrix.shear, 0.0);
  const PlyCriteria crushing = ply_criteria(Sym3{0, -100 * mpa, 0, 0, 0, 0}, {});
  EXPECT_EQ(crushing.matrix.shear, 0.0);
  EXPECT_GT(crushing.matrix.value, 0.0);
  const PlyCriteria shear = ply_criteria(Sym3{0, 0, 0, 100 * mpa, 200 * mpa, 300 * mpa}, {});
  EXPECT_DOUBLE_EQ(shear.fiber.shear, shear.fiber.value);
  EXPECT_DOUBLE_EQ(shear.matrix.shear, shear.matrix.value);
  const CriterionValue delam =
      delamination_criterion(Sym3{0, 0, 0, 30 * mpa, 20 * mpa, 0}, DelaminationSettings{});
  EXPECT_DOUBLE_EQ(delam.shear, delam.value);
}

TEST(ChangChangTest, DegradedStiffnessStaysPositiveDefinite) {
  const EngineeringConstants intact = t700s_2521r_constants();
  const Degradation d;
  for (int flags = 0; flags < 16; ++flags) {
    const auto f = static_cast<std::uint8_t>(flags);
    const EngineeringConstants e = degraded(intact, f, d);
    EXPECT_EQ(e.validate(), "") << flags;
    // The coupling compliances are held (the Poisson choice of degraded()).
    const Stiffness s0 = compliance_matrix(intact), s = compliance_matrix(e);
    EXPECT_NEAR(s[0][1], s0[0][1], 1e-12 * std::abs(s0[0][1]));
    EXPECT_NEAR(s[1][2], s0[1][2], 1e-12 * std::abs(s0[1][2]));
    const Stiffness direct = stiffness_matrix(e);
    const Stiffness table = degraded_stiffness(intact, f, d);
    for (int i = 0; i < 6; ++i)
      for (int j = 0; j < 6; ++j) {
        EXPECT_NEAR(table[i][j], direct[i][j], 1e-9 * intact.e1) << flags << " " << i << j;
      }
  }
  const std::array<Stiffness, 32> all = degraded_stiffness_table(intact, d);
  EXPECT_EQ(all[0], stiffness_matrix(intact));
  EXPECT_EQ(all[matrix_cracking], degraded_stiffness(intact, matrix_cracking, d));
}

TEST(ChangChangTest, DelaminationZeroesTheStiffness) {
  const EngineeringConstants epoxy = epoxy_constants();
  const Degradation d;
  const Stiffness zero{};
  EXPECT_EQ(degraded_stiffness(epoxy, delamination, d), zero);
  EXPECT_EQ(degraded(epoxy, delamination, d).e1, 0.0);
  EXPECT_NE(degraded(epoxy, delamination, d).validate(), "");
  // A non-zero factor scales an isotropic layer uniformly (nu kept).
  const Degradation half{.delamination_e = 0.5};
  const EngineeringConstants h = degraded(epoxy, delamination, half);
  EXPECT_EQ(h.nu12, epoxy.nu12);
  const Stiffness c = stiffness_matrix(epoxy), ch = degraded_stiffness(epoxy, delamination, half);
  for (int i = 0; i < 6; ++i)
    for (int j = 0; j < 6; ++j) EXPECT_NEAR(ch[i][j], 0.5 * c[i][j], 1e-9 * c[0][0]);
}

TEST(ChangChangTest, ZeroMatrixFactorIsTheLimit) {
  // A case may set a factor to 0: the stiffness is the limit of small factors.
  const EngineeringConstants intact = t700s_2521r_constants();
  const Stiffness at_zero =
      degraded_stiffness(intact, matrix_cracking, Degradation{.matrix_cracking = 0.0});
  const Stiffness near_zero =
      degraded_stiffness(intact, matrix_cracking, Degradation{.matrix_cracking = 1e-9});
  for (int i = 0; i < 6; ++i)
    for (int j = 0; j < 6; ++j) EXPECT_NEAR(at_zero[i][j], near_zero[i][j], 1e-6 * intact.e1);
  EXPECT_EQ(at_zero[1][1], 0.0);
  EXPECT_EQ(at_zero[0][1], 0.0);
  EXPECT_EQ(at_zero[5][5], 0.0);
  EXPECT_GT(at_zero[0][0], 0.9 * intact.e1);
}

// Tables 3a, 3b and 4 each live in one parameter struct (PlyStrengths,
// InterlayerStrengths, Degradation, damage/chang_chang.hpp), and the
// library's T700S/#2521R and epoxy take them from there: checked here against
// the numbers as the paper prints them (Yashiro et al., Tables 3a, 3b, 4).
TEST(PaperTables, TheOneCopyOfEachTableIsThePapers) {
  const PlyStrengths s3a;
  EXPECT_EQ(s3a.fiber_tension, 2100e6);          // FLt
  EXPECT_EQ(s3a.fiber_compression, 1500e6);      // FLc
  EXPECT_EQ(s3a.transverse_tension, 84e6);       // FTt
  EXPECT_EQ(s3a.transverse_compression, 248e6);  // FTc
  EXPECT_EQ(s3a.fiber_shear, 450e6);             // FLTf
  EXPECT_EQ(s3a.longitudinal_shear, 400e6);      // FLTs
  EXPECT_EQ(s3a.transverse_shear, 400e6);        // FTTs
  const InterlayerStrengths s3b;
  EXPECT_EQ(s3b.tension, 90e6);       // FEt
  EXPECT_EQ(s3b.compression, 150e6);  // FEc
  EXPECT_EQ(s3b.shear, 50e6);         // FEs
  const Degradation t4;
  EXPECT_EQ(t4.fiber_tension_e1, 0.07);      // fibre tension: E1 x 0.07
  EXPECT_EQ(t4.fiber_compression_e1, 0.14);  // fibre compression: E1 x 0.14
  EXPECT_EQ(t4.matrix_cracking, 0.2);        // matrix cracking: E2, G12, G23 x 0.2
  EXPECT_EQ(t4.matrix_crushing, 0.4);        // matrix crushing: E2, G12, G23 x 0.4
  EXPECT_EQ(t4.delamination_e, 0.0);         // delamination: E x 0
  // The library's materials carry exactly these.
  const auto ply = library_material("t700s_2521r");
  const auto epoxy = library_material("epoxy");
  ASSERT_TRUE(ply && epoxy);
  EXPECT_EQ(ply->ply_strengths, s3a);
  EXPECT_EQ(ply->degradation, t4);
  EXPECT_EQ(epoxy->interlayer_strengths, s3b);
  EXPECT_EQ(epoxy->degradation, t4);
}

}  // namespace
}  // namespace lamina
