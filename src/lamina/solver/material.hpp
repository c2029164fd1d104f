#pragma once
/// A material as the solver uses it: the model built from a case's
/// MaterialSpec (an isotropic solid with an EOS, or an orthotropic elastic
/// one with its damage data), with the derived wave speed and contact modulus.
/// The solver visits the variant once per material group, never per pair.
#include <array>
#include <string>
#include <variant>

#include "lamina/core/case.hpp"
#include "lamina/damage/chang_chang.hpp"
#include "lamina/materials/eos.hpp"
#include "lamina/materials/isotropic_elastic.hpp"
#include "lamina/materials/orthotropic.hpp"

namespace lamina {

/// Hypoelastic deviator (Jaumann rate) and EOS pressure (docs/physics.md 4.3).
struct IsotropicSolid {
  EosModel eos;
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

/// The engineering constants of a transversely isotropic spec (E3 = E2, G13 = G12, nu13 = nu12).
EngineeringConstants engineering_constants(const OrthotropicSpec& spec);

}  // namespace lamina
