// [laminate] and orthotropic materials in case files: defaults, overrides,
// errors that name the key, and the resolved case reading back the same.
#include <gtest/gtest.h>

#include <fstream>
#include <sstream>

#include "lamina/core/error.hpp"
#include "lamina/setup/case_reader.hpp"
#include "lamina/setup/case_writer.hpp"
#include "lamina/setup/model.hpp"
#include "lamina/solver/material.hpp"
#include "lamina/solver/solver.hpp"

namespace lamina {
namespace {

std::string reference_text() {
  std::ifstream in(std::string(LAMINA_SOURCE_DIR) + "/cases/paper-coarse-600.toml");
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

std::string error_of(const std::string& text, const std::vector<std::string>& sets = {}) {
  try {
    parse_case(text, "case.toml", sets);
  } catch (const InputError& e) {
    return e.what();
  }
  return "(no error)";
}

TEST(CaseLaminateTest, ReferenceCaseResolvesThePaperMaterials) {
  const Case c = parse_case(reference_text(), "case.toml");
  ASSERT_TRUE(c.laminate.present());
  EXPECT_EQ(c.laminate.layup, "[0_4/90_4]s");
  EXPECT_DOUBLE_EQ(c.laminate.ply_thickness, 0.1e-3);
  EXPECT_EQ(c.laminate.interlayers, InterlayerPlacement::between_angles);
  EXPECT_EQ(c.laminate.delamination_strengths, DelaminationStrengths::interlayer);
  EXPECT_TRUE(c.laminate.damage);
  EXPECT_FALSE(c.laminate.nonlinear_shear);
  const MaterialSpec& ply = c.materials.at("t700s_2521r");
  EXPECT_TRUE(ply.orthotropic());
  EXPECT_EQ(ply.damage, DamageRole::ply);
  EXPECT_DOUBLE_EQ(ply.elastic().e1, 139e9);                     // Table 1
  EXPECT_DOUBLE_EQ(ply.ply_strengths.transverse_tension, 84e6);  // Table 3a
  EXPECT_DOUBLE_EQ(ply.degradation.matrix_cracking, 0.2);        // Table 4
  const MaterialSpec& epoxy = c.materials.at("epoxy");
  EXPECT_EQ(epoxy.damage, DamageRole::interlayer);
  EXPECT_DOUBLE_EQ(epoxy.interlayer_strengths.shear, 50e6);  // Table 3b
  EXPECT_DOUBLE_EQ(epoxy.density, 1600.0);  // docs/laminate.md: the ply's, keeps the areal mass
}

TEST(CaseLaminateTest, ResolvedCaseReadsBackTheSame) {
  std::string text = reference_text() +
                     "\n[materials.soft_ply]\nbase = \"t700s_2521r\"\ne1 = \"120 GPa\"\n"
                     "matrix_cracking_degradation = 0.3\n";
  text.replace(text.find("ply_material = \"t700s_2521r\""), 28, "ply_material = \"soft_ply\"");
  const Case c = parse_case(text, "case.toml", {"laminate.nonlinear_shear=true"});
  EXPECT_DOUBLE_EQ(c.materials.at("soft_ply").elastic().e1, 120e9);
  EXPECT_DOUBLE_EQ(c.materials.at("soft_ply").elastic().e2, 9.85e9);  // from the base
  const Case again = parse_case(write_case_toml(c, "test"), "resolved.toml");
  EXPECT_EQ(again.laminate, c.laminate);
  EXPECT_EQ(again.materials, c.materials);
}

TEST(CaseLaminateTest, ErrorsNameTheKey) {
  const std::string text = reference_text();
  EXPECT_NE(error_of(text, {"laminate.interlayers=everywhere"}).find("laminate.interlayers"),
            std::string::npos);
  EXPECT_NE(error_of(text, {"target.material=steel"}).find("target.material"), std::string::npos);
  EXPECT_NE(error_of(text, {"laminate.ply_thickness=-1"}).find("laminate.ply_thickness"),
            std::string::npos);
  EXPECT_NE(error_of(text, {"laminate.layp=x"}).find("did you mean \"laminate.layup\""),
            std::string::npos);
  // An orthotropic key on an isotropic material, and an isotropic one on a ply.
  EXPECT_NE(
      error_of(text + "\n[materials.x]\nbase = \"steel\"\ne1 = \"1 GPa\"\n").find("materials.x.e1"),
      std::string::npos);
  EXPECT_NE(error_of(text + "\n[materials.y]\nbase = \"t700s_2521r\"\nshear_modulus = \"1 GPa\"\n")
                .find("materials.y.shear_modulus"),
            std::string::npos);
  // A damage role without its strengths.
  EXPECT_NE(error_of(text + "\n[materials.z]\nmodel = \"orthotropic\"\ndensity = 1500\n"
                            "youngs_modulus = \"3 GPa\"\npoisson_ratio = 0.3\ndamage = \"ply\"\n")
                .find("materials.z.damage"),
            std::string::npos);
}

// A [laminate] key: `set` changes the case (the resolved case reads back
// the same), and `bad` is refused with a message that names the key.
Case expect_key_reads_back(const std::string& key, const std::string& set, const std::string& bad) {
  const std::string text = reference_text();
  const Case c = parse_case(text, "case.toml", {key + "=" + set});
  const Case again = parse_case(write_case_toml(c, "test"), "resolved.toml");
  EXPECT_EQ(again.laminate, c.laminate) << key;
  EXPECT_EQ(again.sph, c.sph) << key;
  const std::string error = error_of(text, {key + "=" + bad});
  EXPECT_NE(error.find(key), std::string::npos) << error;
  return c;
}

TEST(CaseLaminateTest, TableFourAsPrintedUnlessTheExtensionIsAskedFor) {
  EXPECT_FALSE(parse_case(reference_text(), "case.toml").laminate.matrix_degrades_e3_g13);
  const Case wide = expect_key_reads_back("laminate.matrix_degrades_e3_g13", "true", "3");
  EXPECT_TRUE(wide.laminate.matrix_degrades_e3_g13);
  // The material the solver builds takes the choice.
  const MaterialSpec& ply = wide.materials.at("t700s_2521r");
  const Material strict = make_material(ply);
  const Material extended = make_material(ply, {.matrix_degrades_e3_g13 = true});
  EXPECT_FALSE(strict.degradation.factors.matrix_degrades_e3_g13);
  EXPECT_TRUE(extended.degradation.factors.matrix_degrades_e3_g13);
  const auto& solid = std::get<OrthotropicStrength>(strict.strength);
  const auto& follow = std::get<OrthotropicStrength>(extended.strength);
  EXPECT_LT(follow.stiffness[matrix_cracking][2][2], solid.stiffness[matrix_cracking][2][2]);
}

TEST(CaseLaminateTest, ViscositySpeedIsDirectionalUnlessAskedOtherwise) {
  EXPECT_EQ(parse_case(reference_text(), "case.toml").sph.viscosity_speed,
            ViscositySpeed::directional);
  const Case largest = expect_key_reads_back("sph.viscosity_speed", "\"largest\"", "\"fast\"");
  EXPECT_EQ(largest.sph.viscosity_speed, ViscositySpeed::largest);
}

TEST(CaseLaminateTest, BrokenFibresKeepTheirDensityUnlessAskedOtherwise) {
  EXPECT_TRUE(parse_case(reference_text(), "case.toml").laminate.failed_fiber_density_floor);
  const Case off = expect_key_reads_back("laminate.failed_fiber_density_floor", "false", "0");
  EXPECT_FALSE(off.laminate.failed_fiber_density_floor);
  // The material takes the choice: with it, every ply combination with a
  // fibre mode keeps its density; without it, only the fully failed ones.
  // With matrix cracks that open (docs/laminate.md), a matrix-cracked one too.
  const MaterialSpec& ply = off.materials.at("t700s_2521r");
  const auto on = make_material(ply).degradation;
  const auto without = make_material(ply, {.failed_fiber_density_floor = false}).degradation;
  const auto opened = make_material(ply, {.open_crack_density_floor = true}).degradation;
  for (int f = 0; f < 32; ++f) {
    const bool fibre = (f & (DamageMode::fiber_tension | DamageMode::fiber_compression)) != 0;
    const bool cracked = (f & DamageMode::matrix_cracking) != 0;
    EXPECT_EQ(on.density_floor[f], fibre) << f;
    EXPECT_EQ(without.density_floor[f], fully_failed_ply(static_cast<std::uint8_t>(f))) << f;
    EXPECT_EQ(opened.density_floor[f], fibre || cracked) << f;
  }
  const auto epoxy =
      make_material(off.materials.at("epoxy"), {.open_crack_density_floor = true}).degradation;
  for (int f = 0; f < 32; ++f) EXPECT_FALSE(epoxy.density_floor[f]) << f;
}

TEST(CaseLaminateTest, FullyFailedPliesCarryCompressionOnlyUnlessAskedOtherwise) {
  EXPECT_TRUE(parse_case(reference_text(), "case.toml").laminate.failed_ply_compression_only);
  const Case table4 = expect_key_reads_back("laminate.failed_ply_compression_only", "false", "1");
  EXPECT_FALSE(table4.laminate.failed_ply_compression_only);
  // The material the solver builds takes the choice: only fully failed
  // flag combinations of a ply are compression only, and only when asked.
  const MaterialSpec& ply = table4.materials.at("t700s_2521r");
  const auto on = make_material(ply).degradation;
  const auto off = make_material(ply, {.failed_ply_compression_only = false}).degradation;
  for (int f = 0; f < 32; ++f) {
    EXPECT_EQ(on.compression_only[f], fully_failed_ply(static_cast<std::uint8_t>(f))) << f;
    EXPECT_FALSE(off.compression_only[f]) << f;
  }
  const auto epoxy = make_material(table4.materials.at("epoxy")).degradation;
  for (int f = 0; f < 32; ++f) EXPECT_FALSE(epoxy.compression_only[f]) << f;  // not a ply
}

TEST(CaseLaminateTest, DelaminationOpensByDefaultAndCanBeTurnedOff) {
  EXPECT_TRUE(parse_case(reference_text(), "case.toml").laminate.delamination_opens);
  const Case closed = expect_key_reads_back("laminate.delamination_opens", "false", "\"yes\"");
  EXPECT_FALSE(closed.laminate.delamination_opens);
}

TEST(CaseLaminateTest, MatrixCracksStayClosedByDefaultAndCanBeOpened) {
  EXPECT_FALSE(parse_case(reference_text(), "case.toml").laminate.matrix_cracks_open);
  const Case open = expect_key_reads_back("laminate.matrix_cracks_open", "true", "1");
  EXPECT_TRUE(open.laminate.matrix_cracks_open);
}

TEST(CaseLaminateTest, MatrixCracksOpenOnlyInZeroAndNinetyDegreePlies) {
  const Case c = read_case(
      std::string(LAMINA_SOURCE_DIR) + "/cases/quasi-iso-cylinder.toml",
      {"target.size=[\"2 mm\", \"2 mm\", \"3.2 mm\"]", "laminate.matrix_cracks_open=true"});
  const Model model = build_model(c);
  try {
    Solver solver(model.setup, model.store);
    FAIL() << "a 45-degree ply was accepted";
  } catch (const InputError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("laminate.matrix_cracks_open"), std::string::npos) << what;
    EXPECT_NE(what.find("45 degrees"), std::string::npos) << what;
  }
}

TEST(CaseLaminateTest, FailureIsJudgedOnTheParticlesOwnStressUnlessAskedOtherwise) {
  EXPECT_EQ(parse_case(reference_text(), "case.toml").laminate.failure_stress,
            FailureStress::particle);
  const Case averaged =
      expect_key_reads_back("laminate.failure_stress", "\"kernel_average\"", "\"smoothed\"");
  EXPECT_EQ(averaged.laminate.failure_stress, FailureStress::kernel_average);
  // The refusal names the allowed values; a non-string is refused too.
  const std::string error = error_of(reference_text(), {"laminate.failure_stress=\"smoothed\""});
  EXPECT_NE(error.find("\"particle\""), std::string::npos) << error;
  EXPECT_NE(error.find("\"kernel_average\""), std::string::npos) << error;
  EXPECT_NE(
      error_of(reference_text(), {"laminate.failure_stress=1"}).find("laminate.failure_stress"),
      std::string::npos);
  // The solver takes the choice.
  EXPECT_EQ(build_model(averaged).setup.damage.failure_stress, FailureStress::kernel_average);
}

}  // namespace
}  // namespace lamina
