#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <numeric>
#include <string>
#include <utility>
#include <vector>

#include <gtest/gtest.h>

#include "lamina/core/error.hpp"
#include "lamina/geometry/builders.hpp"
#include "lamina/geometry/laminate.hpp"

namespace lamina {
namespace {

constexpr std::string_view key = "case.toml: laminate.layup";
constexpr double mm = 1e-3;

/// The message of the InputError that `f` throws, or "" when it throws none.
template <class F>
std::string input_error(F&& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

std::vector<double> angles(std::string_view notation) { return parse_layup(notation, key).angles; }

std::vector<double> repeated(double angle, int count) {
  return std::vector<double>(static_cast<std::size_t>(count), angle);
}

std::vector<double> concat(std::initializer_list<std::vector<double>> parts) {
  std::vector<double> out;
  for (const auto& p : parts) out.insert(out.end(), p.begin(), p.end());
  return out;
}

std::string parse_error(std::string_view notation) {
  return input_error([&] { parse_layup(notation, key); });
}

/// The reference lay-up of docs/physics.md 1: [0_4/90_4]s, 16 plies of 0.1 mm.
const Layup& paper_layup() {
  static const Layup layup = parse_layup("[0_4/90_4]s", key);
  return layup;
}

LaminatePlan plan(const Layup& layup, double ply_mm, double spacing_mm,
                  InterlayerPlacement placement = InterlayerPlacement::between_angles) {
  return plan_laminate(layup, ply_mm * mm, spacing_mm * mm, placement, "case.toml: laminate");
}

std::string plan_error(std::string_view notation, double ply_mm, double spacing_mm,
                       InterlayerPlacement placement = InterlayerPlacement::between_angles) {
  const Layup layup = parse_layup(notation, key);
  return input_error([&] { plan(layup, ply_mm, spacing_mm, placement); });
}

/// Non-interlayer layers per run of plies between interlayers.
std::vector<int> block_layer_counts(const LaminatePlan& p) {
  std::vector<int> out{0};
  for (const auto& layer : p.layers) {
    if (layer.interlayer)
      out.push_back(0);
    else
      ++out.back();
  }
  return out;
}

int interlayer_count(const LaminatePlan& p) {
  return static_cast<int>(std::count_if(p.layers.begin(), p.layers.end(),
                                        [](const LaminateLayer& l) { return l.interlayer; }));
}

// ---- the notation -----------------------------------------------------------

TEST(LaminateBuilderTest, ParsesTheReferenceLayupWithSubscriptCounts) {
  const auto expected = concat({repeated(0, 4), repeated(90, 8), repeated(0, 4)});
  EXPECT_EQ(angles("[0_4/90_4]s"), expected);
  EXPECT_EQ(angles("[0\u2084/90\u2084]s"), expected);  // Unicode subscript four
  EXPECT_EQ(angles("[0_{4}/90_{4}]_s"), expected);
  EXPECT_EQ(angles("[0\u2084/90\u2084]\u209b"), expected);  // subscript s
  EXPECT_EQ(angles(" [ 0_4 / 90_4 ] s "), expected);
  EXPECT_EQ(parse_layup(" [ 0_4 / 90_4 ] s ", key).notation, "[ 0_4 / 90_4 ] s");
}

TEST(LaminateBuilderTest, RepeatsTheGroupBeforeMirroring) {
  const std::vector<double> expected{0, 90, 0, 90, 90, 0, 90, 0};
  EXPECT_EQ(angles("[0/90]2s"), expected);
  EXPECT_EQ(angles("[0/90]_2s"), expected);
  EXPECT_EQ(angles("[0/90]_{2s}"), expected);
  EXPECT_EQ(angles("[0/90]\u2082\u209b"), expected);
  EXPECT_EQ(angles("[0/90]3"), (std::vector<double>{0, 90, 0, 90, 0, 90}));
  EXPECT_EQ(angles("[0]16"), repeated(0, 16));
  EXPECT_EQ(angles("[0]_16"), repeated(0, 16));
}

TEST(LaminateBuilderTest, ParsesQuasiIsotropicAndAngleShortcuts) {
  EXPECT_EQ(angles("[45/0/-45/90]s"), (std::vector<double>{45, 0, -45, 90, 90, -45, 0, 45}));
  const std::vector<double> pm{45, -45, -45, 45};
  EXPECT_EQ(angles("[+45/-45]s"), pm);
  EXPECT_EQ(angles("[\u00b145]s"), pm);  // plus-minus sign
  EXPECT_EQ(angles("[+-45]s"), pm);
  EXPECT_EQ(angles("[+/-45]s"), pm);
  EXPECT_EQ(angles("[\u221345]"), (std::vector<double>{-45, 45}));  // minus-plus sign
  EXPECT_EQ(angles("[-+30]"), (std::vector<double>{-30, 30}));
  EXPECT_EQ(angles("[\u221245]"), (std::vector<double>{-45}));            // Unicode minus
  EXPECT_EQ(angles("[45\u00b0/0\u00b0]"), (std::vector<double>{45, 0}));  // degree signs
}

TEST(LaminateBuilderTest, ParsesListsWithoutSuffixOrBrackets) {
  EXPECT_EQ(angles("[0_2/90]"), (std::vector<double>{0, 0, 90}));
  EXPECT_EQ(angles("[0/90]T"), (std::vector<double>{0, 90}));
  EXPECT_EQ(angles("0/90/90/0"), (std::vector<double>{0, 90, 90, 0}));
  EXPECT_EQ(angles("0_2 / 90"), (std::vector<double>{0, 0, 90}));
  EXPECT_EQ(angles("45"), (std::vector<double>{45}));
}

TEST(LaminateBuilderTest, ParsesNestedGroups) {
  EXPECT_EQ(angles("[0/(\u00b145)_2/90]s"),
            (std::vector<double>{0, 45, -45, 45, -45, 90, 90, -45, 45, -45, 45, 0}));
  EXPECT_EQ(angles("[(0/90)2/45]"), (std::vector<double>{0, 90, 0, 90, 45}));
  EXPECT_EQ(angles("[0/[45/-45]s]"), (std::vector<double>{0, 45, -45, -45, 45}));
}

TEST(LaminateBuilderTest, NormalisesAnglesIntoTheHalfOpenRange) {
  EXPECT_EQ(angles("[-90/135/180/270/-135/-270/90]"),
            (std::vector<double>{90, -45, 0, 90, 45, 90, 90}));
  EXPECT_EQ(angles("[22.5/-67.5/112.5]"), (std::vector<double>{22.5, -67.5, -67.5}));
  // Reduction by 180 must not leave binary noise behind.
  EXPECT_EQ(angles("[190.1/-0]"), (std::vector<double>{10.1, 0.0}));
  EXPECT_FALSE(std::signbit(angles("[-0]")[0]));
  EXPECT_FALSE(std::signbit(angles("[180]")[0]));
}

TEST(LaminateBuilderTest, FormatsTheExpandedList) {
  EXPECT_EQ(to_string(paper_layup()), "0/0/0/0/90/90/90/90/90/90/90/90/0/0/0/0");
  EXPECT_EQ(to_string(parse_layup("[22.5/-45/0.125]", key)), "22.5/-45/0.125");
  EXPECT_EQ(format_angle(-0.0), "0");
  EXPECT_EQ(format_angle(90.0), "90");
}

TEST(LaminateBuilderTest, EqualityComparesNotationAndAngles) {
  EXPECT_EQ(parse_layup("[0/90]s", key), parse_layup(" [0/90]s", key));
  EXPECT_NE(parse_layup("[0/90]s", key), parse_layup("[0/90_2/0]", key));
  EXPECT_EQ(parse_layup("[0/90]s", key).angles, parse_layup("[0/90_2/0]", key).angles);
}

// ---- refusals of the notation ------------------------------------------------

TEST(LaminateBuilderTest, RefusesAnUnknownSuffixShowingTheExpectedForm) {
  const std::string e = parse_error("[0_4/90_4]x");
  EXPECT_EQ(e,
            "case.toml: laminate.layup: \"[0_4/90_4]x\": unknown suffix \"x\"; expected a "
            "lay-up such as \"[0_4/90_4]s\", \"[0/90]2s\" or \"[0]16\"");
  EXPECT_NE(parse_error("[0/90]s2").find("unknown suffix \"s2\""), std::string::npos);
  EXPECT_NE(parse_error("[0/90]_").find("\"_\" after a group"), std::string::npos);
}

TEST(LaminateBuilderTest, RefusesACountWrittenWithoutUnderscore) {
  const std::string e = parse_error("[04/90_4]s");
  EXPECT_NE(e.find(key), std::string::npos) << e;
  EXPECT_NE(e.find("\"04\" is ambiguous"), std::string::npos) << e;
  EXPECT_NE(e.find("\"0_4\""), std::string::npos) << e;
}

TEST(LaminateBuilderTest, RefusesTheBarNotation) {
  for (const char* notation : {"[0/90_bar]s", "[0/\\bar{90}]s", "[0/90\u0304]s"}) {
    const std::string e = parse_error(notation);
    EXPECT_NE(e.find(key), std::string::npos) << e;
    EXPECT_NE(e.find(notation), std::string::npos) << e;
    EXPECT_NE(e.find("bar notation"), std::string::npos) << e;
  }
}

TEST(LaminateBuilderTest, RefusesMalformedNotationNamingTheOffendingText) {
  const std::vector<std::pair<std::string, std::string>> cases{
      {"", "empty"},
      {"[]", "expected a ply angle at \"]\""},
      {"[0/90", "expected \"/\" or \"]\" at the end"},
      {"[0/", "expected a ply angle at the end"},
      {"[0//90]s", "expected a ply angle at \"/90]s\""},
      {"[0/abc]", "expected a ply angle at \"abc]\""},
      {"[0_0]", "a count of 0 plies"},
      {"[0_]", "\"_\" after \"0\" needs a ply count"},
      {"[\u00b145_2]s", "\"\u00b145_2\" is ambiguous"},
      {"0/90s", "unexpected \"s\""},
      {"0/90]", "\"]\" without its \"[\""},
      {"[1.2.3]", "\"1.2.3\" is not a number"},
      {"[0/(45/-45]", "expected \"/\" or \")\""},
      {"[0]100000", "more than the 10000 plies allowed"},
      {"[0/90]5000s", "more than the 10000 plies allowed"},
  };
  for (const auto& [notation, what] : cases) {
    const std::string e = parse_error(notation);
    EXPECT_EQ(e.rfind(std::string(key) + ": \"" + notation + "\": ", 0), 0u) << e;
    EXPECT_NE(e.find(what), std::string::npos) << notation << " -> " << e;
    EXPECT_NE(e.find("expected a lay-up such as"), std::string::npos) << e;
  }
}

// ---- the layer plan -----------------------------------------------------------

TEST(LaminateBuilderTest, PlansThePaperModelAtSpacing0089) {
  const LaminatePlan p = plan(paper_layup(), 0.1, 0.089);
  ASSERT_EQ(p.layers.size(), 18u);  // 4 + 1 + 8 + 1 + 4 (section 3.1)
  EXPECT_DOUBLE_EQ(p.nominal_thickness, 1.6 * mm);
  EXPECT_DOUBLE_EQ(p.built_thickness, 18 * 0.089 * mm);
  EXPECT_EQ(p.plies, 16);

  // Layers 0-3 lie one in each 0-degree ply, layer 4 is the 0/90 interlayer,
  // 5-12 one in each 90-degree ply, 13 the 90/0 interlayer, 14-17 the bottom 0s.
  for (int k = 0; k < 18; ++k) {
    const auto& layer = p.layers[static_cast<std::size_t>(k)];
    EXPECT_NEAR(layer.z, -(k + 0.5) * 0.089 * mm, 1e-15) << k;
    const bool interlayer = k == 4 || k == 13;
    EXPECT_EQ(layer.interlayer, interlayer) << k;
    const int ply = k < 4 ? k : k == 4 ? 3 : k < 13 ? k - 1 : k == 13 ? 11 : k - 2;
    EXPECT_EQ(layer.ply, ply) << k;
    EXPECT_EQ(layer.angle, (ply >= 4 && ply < 12) ? 90.0 : 0.0) << k;
    EXPECT_EQ(layer.interface, k == 4 ? 0 : k == 13 ? 1 : -1) << k;
  }
  ASSERT_EQ(p.interfaces.size(), 2u);
  EXPECT_EQ(p.interfaces[0].name, "0/90");
  EXPECT_EQ(p.interfaces[0].index, 0);
  EXPECT_EQ(p.interfaces[0].ply_above, 3);
  EXPECT_EQ(p.interfaces[0].ply_below, 4);
  EXPECT_EQ(p.interfaces[0].angle_above, 0.0);
  EXPECT_EQ(p.interfaces[0].angle_below, 90.0);
  EXPECT_NEAR(p.interfaces[0].z_nominal, -0.4 * mm, 1e-15);
  EXPECT_NEAR(p.interfaces[0].z_layer, -0.4005 * mm, 1e-15);
  EXPECT_EQ(p.interfaces[1].name, "90/0");
  EXPECT_EQ(p.interfaces[1].ply_above, 11);
  EXPECT_NEAR(p.interfaces[1].z_nominal, -1.2 * mm, 1e-15);
  EXPECT_NEAR(p.interfaces[1].z_layer, -1.2015 * mm, 1e-15);

  EXPECT_EQ(block_layer_counts(p), (std::vector<int>{4, 8, 4}));
  EXPECT_EQ(ply_layer_counts(p), std::vector<int>(16, 1));
  EXPECT_TRUE(p.warnings.empty()) << p.warnings.front();  // every block within 0.125 %
}

TEST(LaminateBuilderTest, PaperPlanMatchesThePlateLatticeOfTheQuarterModel) {
  // docs/physics.md 1: the 9 x 9 mm quarter at 0.089 mm is a 101 x 101 x 18 lattice.
  const LaminatePlan p = plan(paper_layup(), 0.1, 0.089);
  const auto points =
      plate_lattice({18.0 * mm, 18.0 * mm, 1.6 * mm}, 0.089 * mm, Symmetry::quarter);
  EXPECT_EQ(points.size(), 101u * 101u * 18u);
  EXPECT_EQ(points.size(), 183618u);
  std::vector<double> zs;  // the lattice's layers from the top down
  for (const auto& point : points) zs.push_back(point.z);
  std::sort(zs.begin(), zs.end(), std::greater<>());
  zs.erase(std::unique(zs.begin(), zs.end()), zs.end());
  ASSERT_EQ(zs.size(), p.layers.size());
  for (std::size_t k = 0; k < zs.size(); ++k) EXPECT_EQ(zs[k], p.layers[k].z) << k;
}

TEST(LaminateBuilderTest, PlansThePaperModelAtSpacing016) {
  const LaminatePlan p = plan(paper_layup(), 0.1, 0.16);
  ASSERT_EQ(p.layers.size(), 10u);  // 2 + 1 + 4 + 1 + 2 (model-size study)
  EXPECT_EQ(block_layer_counts(p), (std::vector<int>{2, 4, 2}));
  ASSERT_EQ(p.interfaces.size(), 2u);
  // The interface planes fall exactly on layer centres here.
  EXPECT_NEAR(p.interfaces[0].z_layer, -0.40 * mm, 1e-15);
  EXPECT_NEAR(p.interfaces[1].z_layer, -1.20 * mm, 1e-15);
  EXPECT_EQ(p.layers[2].interface, 0);
  EXPECT_EQ(p.layers[7].interface, 1);
  EXPECT_EQ(p.layers[2].ply, 3);  // on the boundary: the ply above
  EXPECT_EQ(p.layers[7].ply, 11);
  const std::vector<int> plies{0, 2, 3, 5, 7, 8, 10, 11, 13, 15};
  for (std::size_t k = 0; k < plies.size(); ++k) EXPECT_EQ(p.layers[k].ply, plies[k]) << k;
  const std::vector<int> counts = ply_layer_counts(p);
  ASSERT_EQ(counts.size(), 16u);
  EXPECT_EQ(std::accumulate(counts.begin(), counts.end(), 0), 8);
  EXPECT_EQ(counts[1], 0);  // plies thinner than the spacing may hold no layer
  EXPECT_TRUE(p.warnings.empty());
}

TEST(LaminateBuilderTest, PlacesInterlayersByPlacementRule) {
  const Layup layup = parse_layup("[0/90]2s", key);  // 0/90/0/90/90/0/90/0
  const LaminatePlan between = plan(layup, 0.1, 0.02);
  const LaminatePlan every = plan(layup, 0.1, 0.02, InterlayerPlacement::every_interface);
  ASSERT_EQ(between.layers.size(), 40u);
  ASSERT_EQ(every.layers.size(), 40u);
  EXPECT_EQ(interlayer_count(between), 6);  // the 90/90 interface at the middle has none
  EXPECT_EQ(interlayer_count(every), 7);
  std::vector<std::string> names_between, names_every;
  for (const auto& i : between.interfaces) names_between.push_back(i.name);
  for (const auto& i : every.interfaces) names_every.push_back(i.name);
  EXPECT_EQ(names_between,
            (std::vector<std::string>{"0/90", "90/0", "0/90", "90/0", "0/90", "90/0"}));
  EXPECT_EQ(names_every,
            (std::vector<std::string>{"0/90", "90/0", "0/90", "90/90", "90/0", "0/90", "90/0"}));
  EXPECT_EQ(between.interfaces[3].ply_above, 4);
  EXPECT_EQ(every.interfaces[3].ply_above, 3);
  EXPECT_NEAR(every.interfaces[3].z_nominal, -0.4 * mm, 1e-15);
  // Interface indices on layers count the interlayered interfaces only.
  for (const LaminatePlan* each : {&between, &every})
    for (const auto& i : each->interfaces)
      EXPECT_EQ(each->layers[static_cast<std::size_t>(std::lround(-i.z_layer / (0.02 * mm) - 0.5))]
                    .interface,
                i.index);
}

TEST(LaminateBuilderTest, UnidirectionalLayupHasNoInterlayers) {
  const Layup layup = parse_layup("[0]16", key);
  const LaminatePlan p = plan(layup, 0.1, 0.089);
  EXPECT_EQ(p.layers.size(), 18u);
  EXPECT_TRUE(p.interfaces.empty());
  EXPECT_EQ(interlayer_count(p), 0);
  const auto counts = ply_layer_counts(p);
  EXPECT_EQ(std::accumulate(counts.begin(), counts.end(), 0), 18);
  // Every interface would need a layer: 15 interlayers leave 3 layers for 16 plies.
  const std::string e = plan_error("[0]16", 0.1, 0.089, InterlayerPlacement::every_interface);
  EXPECT_NE(e.find("keeps no particle layer"), std::string::npos) << e;
}

TEST(LaminateBuilderTest, ACentreOnAPlyBoundaryBelongsToThePlyAbove) {
  // 0.2 mm spacing over 0.1 mm plies: the centres at 0.1 and 0.3 mm lie on boundaries.
  const LaminatePlan p = plan(parse_layup("[30]4", key), 0.1, 0.2);
  ASSERT_EQ(p.layers.size(), 2u);
  EXPECT_EQ(p.layers[0].ply, 0);
  EXPECT_EQ(p.layers[1].ply, 2);
  EXPECT_EQ(p.layers[1].angle, 30.0);
  EXPECT_EQ(ply_layer_counts(p), (std::vector<int>{1, 0, 1, 0}));
}

TEST(LaminateBuilderTest, TiesBetweenTwoLayersGoToTheUpperOne) {
  // At 0.12 mm the 90/0 plane at 1.2 mm lies midway between centres 1.14 and 1.26 mm.
  const LaminatePlan p = plan(paper_layup(), 0.1, 0.12);
  ASSERT_EQ(p.layers.size(), 13u);
  ASSERT_EQ(p.interfaces.size(), 2u);
  EXPECT_NEAR(p.interfaces[0].z_layer, -0.42 * mm, 1e-15);
  EXPECT_NEAR(p.interfaces[1].z_layer, -1.14 * mm, 1e-15);
  EXPECT_EQ(block_layer_counts(p), (std::vector<int>{3, 5, 3}));
}

// ---- refusals and warnings of the plan ---------------------------------------

TEST(LaminateBuilderTest, RefusesASpacingThatLeavesABlockWithoutLayers) {
  // [0/90]s, 0.1 mm plies, 0.25 mm spacing: 2 layers, at 0.125 and 0.375 mm; the
  // 0/90 plane at 0.1 mm takes the top one, so ply 1 keeps none.
  const std::string e = plan_error("[0/90]s", 0.1, 0.25);
  EXPECT_EQ(e,
            "case.toml: laminate: a spacing of 0.25 mm is too coarse for plies of 0.1 mm: the "
            "0-degree ply 1 (0.1 mm) keeps no particle layer besides its interlayer; make the "
            "spacing finer (at most 0.0333 mm, a third of the thinnest block of 0.1 mm, always "
            "works) or the plies thicker");
}

TEST(LaminateBuilderTest, RefusesTwoInterfacesClaimingOneLayer) {
  // One layer (centre 0.15 mm) for two interfaces at 0.1 and 0.2 mm.
  const std::string e = plan_error("[0/90/0]", 0.1, 0.3);
  EXPECT_EQ(e.rfind("case.toml: laminate: ", 0), 0u) << e;
  EXPECT_NE(e.find("the interfaces 0/90 (plies 1/2) and 90/0 (plies 2/3) would both take the "
                   "particle layer at z = -0.15 mm"),
            std::string::npos)
      << e;
  EXPECT_NE(e.find("at most 0.0333 mm"), std::string::npos) << e;
}

TEST(LaminateBuilderTest, RefusesNonPositiveThicknessOrSpacing) {
  const Layup& layup = paper_layup();
  const auto error = [&](double t, double s) {
    return input_error([&] {
      plan_laminate(layup, t, s, InterlayerPlacement::between_angles, "case.toml: laminate");
    });
  };
  for (double bad : {0.0, -1e-4, std::numeric_limits<double>::quiet_NaN(),
                     std::numeric_limits<double>::infinity()}) {
    const std::string t = error(bad, 8.9e-5);
    EXPECT_EQ(t.rfind("case.toml: laminate: the ply thickness must be a positive length", 0), 0u)
        << t;
    const std::string s = error(1e-4, bad);
    EXPECT_EQ(s.rfind("case.toml: laminate: the particle spacing must be a positive length", 0), 0u)
        << s;
  }
  const std::string tiny = error(1e-4, 1e-12);
  EXPECT_NE(tiny.find("a spacing of 1e-09 mm"), std::string::npos) << tiny;
  EXPECT_NE(tiny.find("check the units"), std::string::npos) << tiny;
  const std::string empty = input_error(
      [&] { plan_laminate(Layup{}, 1e-4, 8.9e-5, InterlayerPlacement::between_angles, "here"); });
  EXPECT_EQ(empty.rfind("here: the lay-up has no plies", 0), 0u) << empty;
}

TEST(LaminateBuilderTest, WarnsWithNumbersWhenBlocksAreBuiltOffNominal) {
  // At 0.12 mm: 13 layers; blocks of 3 + 0.5, 5 + 1 and 3 + 0.5 layers.
  const LaminatePlan p = plan(paper_layup(), 0.1, 0.12);
  ASSERT_EQ(p.warnings.size(), 4u);
  EXPECT_EQ(p.warnings[0].rfind("the 0-degree block of plies 1-4 (0.4 mm) is built 0.42 mm "
                                "thick (+5.0 %)",
                                0),
            0u)
      << p.warnings[0];
  EXPECT_EQ(p.warnings[1].rfind("the 90-degree block of plies 5-12 (0.8 mm) is built 0.72 mm "
                                "thick (-10.0 %)",
                                0),
            0u)
      << p.warnings[1];
  EXPECT_EQ(p.warnings[2].rfind("the 0-degree block of plies 13-16 (0.4 mm) is built 0.42 mm "
                                "thick (+5.0 %)",
                                0),
            0u)
      << p.warnings[2];
  EXPECT_NE(p.warnings[3].find("the plate is built 1.56 mm thick"), std::string::npos)
      << p.warnings[3];
  EXPECT_NE(p.warnings[3].find("(-2.5 %)"), std::string::npos) << p.warnings[3];
}

TEST(LaminateBuilderTest, NoWarningsWhereNothingIsAdjusted) {
  EXPECT_TRUE(plan(paper_layup(), 0.1, 0.089).warnings.empty());
  EXPECT_TRUE(plan(paper_layup(), 0.1, 0.16).warnings.empty());
  // Interface planes on layer centres: 0.4 mm and 1.2 mm are 8.5 and 25.5 spacings deep.
  EXPECT_TRUE(plan(paper_layup(), 0.1, 0.4 / 8.5).warnings.empty());
  EXPECT_TRUE(plan(parse_layup("[0]16", key), 0.1, 0.1).warnings.empty());
}

// ---- symmetry -----------------------------------------------------------------

TEST(LaminateBuilderTest, QuarterSymmetryOnlyForZeroAndNinetyDegreePlies) {
  EXPECT_TRUE(maps_onto_itself_under_mirrors(paper_layup()));
  EXPECT_TRUE(maps_onto_itself_under_mirrors(parse_layup("[0/-90/180/270]", key)));
  EXPECT_FALSE(maps_onto_itself_under_mirrors(parse_layup("[45/0/-45/90]s", key)));
  EXPECT_FALSE(maps_onto_itself_under_mirrors(parse_layup("[0/30]", key)));
  // Unnormalised angles are judged modulo 180 too.
  EXPECT_TRUE(maps_onto_itself_under_mirrors(Layup{.notation = "", .angles = {-90.0, 360.0}}));
}

}  // namespace
}  // namespace lamina
