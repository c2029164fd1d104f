#include "lamina/solver/material.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include "lamina/core/error.hpp"

namespace lamina {
namespace {

// A parameter struct's own validate(), as the InputError of make_material.
template <class Params>
void check(const MaterialSpec& spec, const Params& params, const char* what) {
  if (auto problem = params.validate(); !problem.empty())
    throw InputError(
        fmt::format("materials.{}: the {} are not usable: {}", spec.name, what, problem));
}

// A deviatoric strength model (its parameter struct is the model) with the
// material's EOS (docs/physics.md 4.3); no failure criterion, or for a
// plastic model the Johnson-Cook failure of damage = "johnson_cook"
// (docs/materials.md).
template <class Params>
void build_deviatoric(Material& m, const Params& strength) {
  static_assert(StrengthModel<Params> && !Params::material_axes,
                "a strength model's parameters are its model, or make_material builds it");
  const MaterialSpec& spec = m.spec;
  check(spec, strength, plastic_model<Params> ? "strength parameters" : "elastic constants");
  if (spec.damage == DamageRole::johnson_cook) {
    if (!plastic_model<Params>)
      throw InputError(fmt::format(
          "materials.{}: damage = \"johnson_cook\" needs model = \"johnson_cook\" (a plastic "
          "strain to sum)",
          spec.name));
    check(spec, spec.johnson_cook_failure, "failure constants");
    m.failure = spec.johnson_cook_failure;
  }
  std::visit([&](const auto& eos) { check(spec, eos, "EOS values"); }, spec.eos);
  m.strength = strength;  // (a compile error until StrengthVariant lists the model)
  m.eos = std::visit([](const auto& eos) -> EosModel { return eos; }, spec.eos);
  m.plane_wave_modulus =
      reference_bulk_modulus(spec.eos, spec.density) + strength.shear_wave_modulus();
  m.through_thickness_modulus = m.plane_wave_modulus;
}

// The orthotropic strength model: the stiffness of every damage state, the
// failure criterion of the role and Table 4's degradation (docs/physics.md 4.1, 5).
void build_orthotropic(Material& m, const OrthotropicElastic& elastic,
                       const DamageOptions& options) {
  const MaterialSpec& spec = m.spec;
  const EngineeringConstants intact = elastic.constants();
  check(spec, elastic, "elastic constants");
  // Table 4 as the case gives it; the three choices of [laminate] beside it.
  Degradation factors = spec.degradation;
  factors.matrix_degrades_e3_g13 = options.matrix_degrades_e3_g13;
  factors.failed_ply_compression_only = options.failed_ply_compression_only;
  factors.failed_fiber_density_floor = options.failed_fiber_density_floor;
  factors.open_crack_density_floor = options.open_crack_density_floor;
  // The strength model: the stiffness of every damage state, built once.
  OrthotropicStrength strength;
  strength.stiffness = degraded_stiffness_table(intact, factors);
  for (std::size_t f = 0; f < strength.stiffness.size(); ++f) {
    bool zero = true;
    for (const auto& row : strength.stiffness[f])
      for (const double v : row) zero = zero && v == 0.0;
    strength.stiffless[f] = zero;
  }
  m.strength = strength;
  m.eos = NoEos{};
  // The failure criterion of the role, with the strengths the case gave.
  switch (spec.damage) {
    case DamageRole::none:
      m.failure = NoFailure{};
      break;
    case DamageRole::ply:
      m.failure = PlyFailure{.strengths = spec.ply_strengths};
      break;
    case DamageRole::johnson_cook:
      throw InputError(fmt::format(
          "materials.{}: damage = \"johnson_cook\" needs model = \"johnson_cook\"", spec.name));
    case DamageRole::interlayer:
      m.failure =
          InterlayerFailure{.settings = {.interlayer = spec.interlayer_strengths,
                                         .ply = spec.ply_strengths,
                                         .strengths = options.delamination,
                                         .compressive_check = options.delamination_compression}};
      break;
  }
  m.degradation = make_degradation(intact, factors, spec.damage == DamageRole::ply);
  const Stiffness& c = strength.stiffness[0];
  m.plane_wave_modulus = std::max({c[0][0], c[1][1], c[2][2]});
  m.through_thickness_modulus = c[2][2];
  for (int k = 1; k < 3; ++k)
    if (c[k][k] > c[m.fastest_axis][m.fastest_axis]) m.fastest_axis = k;
  double next = 0.0;
  for (int k = 0; k < 3; ++k)
    if (k != m.fastest_axis) next = std::max(next, c[k][k]);
  m.axis_excess_speed = std::sqrt((m.plane_wave_modulus - next) / spec.density);
}

template <std::size_t... I>
std::vector<std::string> names(std::index_sequence<I...>) {
  return {std::string(std::variant_alternative_t<I, StrengthSpec>::name)...};
}

template <std::size_t... I>
StrengthSpec by_index(std::size_t index, std::index_sequence<I...>) {
  StrengthSpec s;
  ((index == I ? (s = std::variant_alternative_t<I, StrengthSpec>{}, 0) : 0), ...);
  return s;
}

}  // namespace

std::vector<std::string> strength_model_names() {
  return names(std::make_index_sequence<std::variant_size_v<StrengthSpec>>{});
}

StrengthSpec default_strength(std::size_t index) {
  return by_index(index, std::make_index_sequence<std::variant_size_v<StrengthSpec>>{});
}

Material make_material(const MaterialSpec& spec, const DamageOptions& options) {
  Material m;
  m.spec = spec;
  std::visit(
      [&](const auto& strength) {
        if constexpr (std::is_same_v<std::decay_t<decltype(strength)>, OrthotropicElastic>)
          build_orthotropic(m, strength, options);
        else
          build_deviatoric(m, strength);
      },
      spec.strength);
  m.wave_speed = std::sqrt(m.plane_wave_modulus / spec.density);
  return m;
}

}  // namespace lamina
