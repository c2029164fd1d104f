#pragma once
/// A material: what a case says of it (MaterialSpec: a strength model, an
/// equation of state and a failure criterion, each by its one parameter
/// struct, which lives with its model in materials/ or damage/) and the
/// material as the solver uses it (Material: the models built from the
/// spec, with the derived wave speed and contact modulus). The solver visits
/// the variants once per material group, never per pair.
#include <array>
#include <string>
#include <string_view>
#include <variant>

#include "lamina/core/case.hpp"
#include "lamina/damage/chang_chang.hpp"
#include "lamina/materials/eos.hpp"
#include "lamina/materials/isotropic_elastic.hpp"
#include "lamina/materials/orthotropic.hpp"

namespace lamina {

/// The strength models a case can choose (case key `model`), by their parameters.
using StrengthSpec = std::variant<IsotropicElastic, OrthotropicElastic>;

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

  /// The strength model's case name ("isotropic", "orthotropic").
  std::string_view model_name() const {
    return std::visit([](const auto& m) { return std::string_view(m.name); }, strength);
  }
  bool orthotropic() const { return std::holds_alternative<OrthotropicElastic>(strength); }
  /// The orthotropic parameters; requires orthotropic().
  const OrthotropicElastic& elastic() const { return std::get<OrthotropicElastic>(strength); }
  /// The isotropic parameters; requires !orthotropic().
  const IsotropicElastic& isotropic() const { return std::get<IsotropicElastic>(strength); }

  bool operator==(const MaterialSpec&) const = default;
};

/// Hypoelastic deviator (Jaumann rate) and EOS pressure (docs/physics.md 4.3).
struct IsotropicSolid {
  EosSpec eos;
  IsotropicElastic strength;
};

/// Linear elastic in the material axes, rate form (docs/physics.md 4.1), with the
/// damage criteria of its role (docs/physics.md 5).
struct OrthotropicSolid {
  EngineeringConstants intact;
  /// The stiffness for every combination of damage flags (Table 4), built once.
  std::array<Stiffness, 32> stiffness;
  /// Per flag combination: the stiffness is zero (a delaminated interlayer,
  /// Table 4: E x 0). Such a particle holds no stress and keeps its density
  /// (solver.cpp, update_orthotropic).
  std::array<bool, 32> stiffless{};
  /// Per flag combination: a fully failed ply particle that carries
  /// compression only (Degradation::failed_ply_compression_only,
  /// keep_compression_only()); false for every combination of other roles.
  std::array<bool, 32> compression_only{};
  /// Per flag combination: the density does not fall below min(rho_old,
  /// rho0) (solver.cpp, update_orthotropic): every compression-only
  /// combination, and with Degradation::failed_fiber_density_floor every
  /// ply combination with a fibre mode; false for other roles.
  std::array<bool, 32> density_floor{};
  DamageRole role = DamageRole::none;
  PlyStrengths ply_strengths;
  DelaminationSettings delamination;
  Degradation degradation;
};

struct Material {
  MaterialSpec spec;
  std::variant<IsotropicSolid, OrthotropicSolid> model;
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
};

/// The solver's material for a spec; throws InputError naming the material
/// when its constants are unusable (e.g. a compliance that is not positive definite).
Material make_material(const MaterialSpec& spec, const DamageOptions& options = {});

}  // namespace lamina
