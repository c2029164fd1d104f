#pragma once
/// A material: what a case says of it (MaterialSpec: a strength model, an
/// equation of state and a failure criterion, each by its one parameter
/// struct, which lives with its model in materials/ or damage/) and the
/// material as the solver uses it (Material: the models built from the
/// spec, with the derived wave speed and contact modulus). The solver visits
/// the variants once per material group, never per pair.
#include <array>
#include <cstddef>
#include <string>
#include <string_view>
#include <type_traits>
#include <variant>
#include <vector>

#include "lamina/core/case.hpp"
#include "lamina/damage/chang_chang.hpp"
#include "lamina/damage/failure.hpp"
#include "lamina/materials/eos.hpp"
#include "lamina/materials/isotropic_elastic.hpp"
#include "lamina/materials/johnson_cook.hpp"
#include "lamina/materials/nonlinear_shear.hpp"
#include "lamina/materials/orthotropic.hpp"
#include "lamina/materials/orthotropic_update.hpp"
#include "lamina/materials/strength.hpp"

namespace lamina {

/// The strength models a case can choose (case key `model`), by their
/// parameter structs: each has a `name` (the case value), its case `keys`,
/// `material_axes` and `validate()`. A deviatoric one (no material axes) is
/// its own model and must also be in StrengthVariant below; the orthotropic
/// one builds OrthotropicStrength (make_material). Johnson-Cook plasticity
/// (docs/materials.md) is a deviatoric one with a plastic state.
using StrengthSpec = std::variant<IsotropicElastic, OrthotropicElastic, JohnsonCook>;

/// The case names of the strength models, in StrengthSpec's order.
std::vector<std::string> strength_model_names();
/// The parameters of StrengthSpec alternative `index` at their defaults.
StrengthSpec default_strength(std::size_t index);

/// A material as a case describes it (docs/physics.md 4): its strength model
/// (isotropic: a hypoelastic deviator with an EOS pressure, docs/physics.md
/// 4.3; orthotropic: linear elastic in material axes, docs/physics.md 4.1),
/// its EOS (isotropic only: an orthotropic model gives the whole stress) and
/// its failure criterion (the damage role with the strengths and the Table 4
/// factors it uses, docs/physics.md 5). The case reader fills these structs
/// directly; their defaults are their own.
struct MaterialSpec {
  std::string name;
  std::string description;  ///< where the values come from
  double density = 0.0;     ///< rho0, kg/m3
  StrengthSpec strength = IsotropicElastic{};
  /// The isotropic model's EOS; LinearEos{} (unused) for an orthotropic one.
  EosSpec eos = LinearEos{};
  /// The failure criterion (orthotropic only): none, the ply's Eqs. 3-5 or the interlayer's Eq. 6.
  DamageRole damage = DamageRole::none;
  /// Not given until the case or a base gives them (Table 3a: PlyStrengths{}).
  PlyStrengths ply_strengths = PlyStrengths::not_given();
  /// Not given until the case or a base gives them (Table 3b: InterlayerStrengths{}).
  InterlayerStrengths interlayer_strengths = InterlayerStrengths::not_given();
  /// Table 4's factors (the defaults); the choices in it come from [laminate].
  Degradation degradation;
  /// D1 ... D5 of the Johnson-Cook failure model (damage = "johnson_cook" of
  /// a Johnson-Cook material; Johnson & Cook 1985, Eq. 2); zero: not given.
  JohnsonCookFailure johnson_cook_failure;

  /// The strength model's case name ("isotropic", "orthotropic").
  std::string_view model_name() const {
    return std::visit([](const auto& m) { return std::string_view(m.name); }, strength);
  }
  bool orthotropic() const { return std::holds_alternative<OrthotropicElastic>(strength); }
  /// The strength model carries a deviator and the EOS the pressure (not material axes).
  bool has_eos() const {
    return std::visit([](const auto& m) { return !std::decay_t<decltype(m)>::material_axes; },
                      strength);
  }
  /// The orthotropic parameters; requires orthotropic().
  const OrthotropicElastic& elastic() const { return std::get<OrthotropicElastic>(strength); }
  /// The isotropic parameters; requires a model = "isotropic" material.
  const IsotropicElastic& isotropic() const { return std::get<IsotropicElastic>(strength); }
  /// The strength model keeps a plastic state (Johnson-Cook).
  bool plastic() const {
    return std::visit([](const auto& m) { return plastic_model<std::decay_t<decltype(m)>>; },
                      strength);
  }

  bool operator==(const MaterialSpec&) const = default;
};

/// The strength models the solver runs, each satisfying StrengthModel
/// (materials/strength.hpp): the isotropic deviator (with an EOS), the
/// orthotropic ply and interlayer, and the ply with Eq. 7's nonlinear shear
/// (which the solver swaps in for the plies with laminate.nonlinear_shear).
/// The alias refuses, at compile time, a type that misses the contract.
template <StrengthModel... M>
using StrengthVariantOf = std::variant<M...>;
using StrengthVariant =
    StrengthVariantOf<IsotropicElastic, OrthotropicStrength, NonlinearShearStrength, JohnsonCook>;

/// A material as the solver runs it (docs/physics.md 4-5): its strength
/// model, EOS and failure criterion, each a variant that the solver visits
/// once per material group (solver/material_update.hpp), and the degradation
/// of Table 4 that its reached modes apply.
struct Material {
  MaterialSpec spec;
  StrengthVariant strength = IsotropicElastic{};
  EosModel eos = NoEos{};  ///< NoEos for a model with material axes
  /// By the damage role: none, the ply's Eqs. 3-5, the interlayer's Eq. 6,
  /// Johnson-Cook failure.
  FailureModel failure = NoFailure{};
  DegradationModel degradation;
  /// Largest plane-wave modulus at rest, Pa (K + 4G/3, or max C_ii): the contact stiffness scale.
  double plane_wave_modulus = 0.0;
  /// Plane-wave modulus along material axis 3 (the laminate's thickness), Pa:
  /// C33, or K + 4G/3 for an isotropic solid; the interface contact's scale.
  double through_thickness_modulus = 0.0;
  /// Largest longitudinal wave speed at rest, m/s (docs/physics.md 3: sqrt(C11/rho) for the plies).
  double wave_speed = 0.0;
  /// The material axis (0, 1, 2) with the largest C_ii, and
  /// sqrt((C_max - C_next) / rho), m/s, with C_next the larger of the other
  /// two: zero for isotropic materials, sqrt((C11 - C22) / rho) = 8.99 km/s
  /// for Table 1. Scaled onto that axis it is the particle's wave_axis
  /// (particles/store.hpp), from which the viscosity takes the wave speed
  /// along each pair (docs/numerics.md).
  int fastest_axis = 0;
  double axis_excess_speed = 0.0;
};

/// The case-wide damage choices a material takes from [laminate] (docs/physics.md 5).
struct DamageOptions {
  DelaminationStrengths delamination = DelaminationStrengths::interlayer;
  bool delamination_compression = false;  ///< add (s33/FEc)^2 in compression
  bool matrix_degrades_e3_g13 = false;    ///< Degradation::matrix_degrades_e3_g13
  /// Degradation::failed_ply_compression_only (its one default is there).
  bool failed_ply_compression_only = Degradation{}.failed_ply_compression_only;
  /// Degradation::failed_fiber_density_floor (its one default is there).
  bool failed_fiber_density_floor = Degradation{}.failed_fiber_density_floor;
  /// Degradation::open_crack_density_floor (laminate.matrix_cracks_open).
  bool open_crack_density_floor = Degradation{}.open_crack_density_floor;
};

/// The solver's material for a spec: each parameter struct becomes its model
/// (the strength's stiffness per damage state, the failure criterion of its
/// role, Table 4's degradation). Throws InputError naming the material when
/// a parameter struct's validate() refuses it (e.g. a compliance that is not
/// positive definite).
Material make_material(const MaterialSpec& spec, const DamageOptions& options = {});

}  // namespace lamina
