// The plug-in contracts (docs/architecture.md, "The plug-in contracts"): the
// per-group material update runs any strength model that satisfies
// StrengthModel, here one defined in this file alone, with a library EOS and
// no failure criterion. Nothing outside this file knows the model: the
// contract is all a model needs.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <utility>
#include <vector>

#include "lamina/materials/eos.hpp"
#include "lamina/materials/strength.hpp"
#include "lamina/particles/store.hpp"
#include "lamina/setup/library.hpp"
#include "lamina/solver/material.hpp"
#include "lamina/solver/material_update.hpp"

namespace lamina {
namespace {

// A toy strength model: a Newtonian viscous deviator, S = 2 mu dev(D), with
// no memory of its own. It carries a deviator, so the EOS adds the pressure.
struct ViscousDeviator {
  static constexpr bool material_axes = false;
  double viscosity = 0.0;  // mu, Pa s

  Sym3 step(const StrengthState& /*state*/, const Mat3& l, double /*dt*/,
            std::uint8_t /*flags*/) const {
    return (2.0 * viscosity) * deviator(symmetric_part(l));
  }
  bool keeps_density(std::uint8_t /*flags*/) const { return false; }
  double shear_wave_modulus() const { return 0.0; }
};

static_assert(StrengthModel<ViscousDeviator>);
static_assert(compatible_models<ViscousDeviator, LinearEos, NoFailure>);
static_assert(!compatible_models<ViscousDeviator, NoEos, NoFailure>);  // a deviator needs an EOS

TEST(MaterialUpdate, RunsAStrengthModelDefinedInTheTestAlone) {
  // The iso-plate material for the density, wave speed and EOS.
  const Material mat = make_material(*library_material("iso_plate"));
  const LinearEos eos = std::get<LinearEos>(mat.spec.eos);
  const double rho0 = mat.spec.density;
  ParticleStore store;
  const double dp = 1e-4, mass = rho0 * dp * dp * dp;
  for (int k = 0; k < 3; ++k) store.add({k * dp, 0.0, 0.0}, {}, mass, rho0, 1.2 * dp, dp, 0, 0);
  // Each particle its own velocity gradient: a shear, a compression, both.
  const double rate = 1e4;  // 1/s
  Mat3 shear{}, squeeze{};
  shear.m[0][1] = rate;
  squeeze.m[2][2] = -rate;
  store.velocity_gradient = {shear, squeeze, shear + squeeze};
  const std::vector<std::uint32_t> members = {0, 1, 2};
  store.strain_power.assign(store.size(), 0.0);
  std::vector<double> chunk_released;
  double released = 0.0;
  const double dt = 1e-9, mu = 50.0;
  const GroupUpdate g{.store = store,
                      .members = members,
                      .material = mat,
                      .dt = dt,
                      .chunk_released = &chunk_released,
                      .released = &released};
  update_group<MaterialPass::whole>(ViscousDeviator{.viscosity = mu}, eos, NoFailure{},
                                    DegradationModel{}, g);

  for (std::size_t i = 0; i < 3; ++i) {
    const Mat3& l = store.velocity_gradient[i];
    // The model's deviator, as the store keeps it.
    const Sym3 expected = (2.0 * mu) * deviator(symmetric_part(l));
    const Sym3& kept = store.material_stress[i];
    for (const auto& [got, want] :
         {std::pair{kept.xx, expected.xx}, std::pair{kept.yy, expected.yy},
          std::pair{kept.zz, expected.zz}, std::pair{kept.yz, expected.yz},
          std::pair{kept.xz, expected.xz}, std::pair{kept.xy, expected.xy}})
      EXPECT_EQ(got, want) << i;
    // The density by the trapezoidal rule, the linear EOS's pressure on it.
    const double half = 0.5 * dt * trace(l);
    const double rho = rho0 * (1.0 - half) / (1.0 + half);
    EXPECT_DOUBLE_EQ(store.density[i], rho) << i;
    const double p = eos.bulk_modulus * (rho / rho0 - 1.0);
    EXPECT_DOUBLE_EQ(store.pressure[i], p) << i;
    EXPECT_DOUBLE_EQ(store.stress[i].xx, expected.xx - p) << i;
    EXPECT_DOUBLE_EQ(store.stress[i].xy, expected.xy) << i;
    // No shear modulus: the sound speed is the EOS's alone.
    EXPECT_DOUBLE_EQ(store.sound_speed[i], std::sqrt(eos.bulk_modulus / rho0)) << i;
  }
  EXPECT_GT(store.pressure[1], 0.0);  // compressed
  EXPECT_EQ(store.pressure[0], 0.0);  // a pure shear keeps the volume
  EXPECT_NE(store.material_stress[0].xy, 0.0);
  EXPECT_EQ(released, 0.0);  // no criterion, nothing degraded
}

}  // namespace
}  // namespace lamina
