#pragma once
/// Isotropic hypoelastic deviatoric stress (docs/physics.md 4.3): the strength
/// model of the steel projectile and of isotropic plates. The pressure comes
/// from an EOS (eos.hpp); this model carries only the deviator S.
///
/// The teaching implementation of a strength model (the contract:
/// strength.hpp, StrengthModel): one struct that is both the parameter struct
/// the case reader fills and the model the material update calls. A new
/// model copies it, gives itself a name and its keys (docs/architecture.md,
/// "Adding a model"), and lists itself in StrengthSpec and StrengthVariant
/// (solver/material.hpp).
#include <array>
#include <cmath>
#include <cstdint>
#include <string>
#include <string_view>

#include "lamina/core/tensor.hpp"
#include "lamina/materials/objective_rate.hpp"
#include "lamina/materials/strength.hpp"

namespace lamina {

/// The isotropic strength model and its parameters (case keys of a
/// `model = "isotropic"` material): the shear modulus alone.
struct IsotropicElastic {
  // The case value of `model` (the reader and writer take it from here).
  static constexpr std::string_view name = "isotropic";
  // The stress is the deviator in laminate axes; the material's EOS adds -p I.
  static constexpr bool material_axes = false;
  // Its case keys, beside `model` (the schema, setup/case_schema.cpp, takes
  // them from here; setup/material_reader.cpp reads and
  // setup/case_writer.cpp writes each).
  static constexpr std::array<std::string_view, 1> keys = {"shear_modulus"};

  // The one parameter, case key shear_modulus. No default: each material
  // gives its own (0: a fluid, as in the Hugoniot check).
  double shear_modulus = 0.0;  ///< G, Pa

  /// Empty when usable (G finite and not negative), else what is wrong.
  std::string validate() const {
    // The case reader's range for shear_modulus is the same (non_negative).
    return std::isfinite(shear_modulus) && shear_modulus >= 0.0
               ? ""
               : "shear_modulus must be a pressure of at least 0";
  }
  bool operator==(const IsotropicElastic&) const = default;

  /// S at the end of a step of length dt with velocity gradient l:
  /// S_{n+1} = R S_n R^T + dt 2G (D - tr(D)/3 I), the Jaumann rate with the
  /// Hughes-Winget rotation R.
  Sym3 update(const Sym3& s, const Mat3& l, double dt) const {
    // R from the spin W over the step: the objective rotation of S.
    const Mat3 r = incremental_rotation(spin(l), dt);
    Sym3 rotated = rotate(r, s);
    // Hooke's law on the deviatoric rate of deformation.
    const Sym3 d = deviator(symmetric_part(l));
    rotated += (2.0 * shear_modulus * dt) * d;
    return rotated;
  }

  // The contract's step: the deviator advances; no axes, no history, and no
  // damage state (an isotropic material has no failure criterion).
  Sym3 step(const StrengthState& state, const Mat3& l, double dt, std::uint8_t /*flags*/) const {
    return update(state.stress, l, dt);
  }
  // The stiffness never goes: the density always follows the flow.
  bool keeps_density(std::uint8_t /*flags*/) const { return false; }
  // c^2 = c_EOS^2 + (4 G / 3) / rho: the longitudinal wave of docs/physics.md 4.3.
  double shear_wave_modulus() const { return 4.0 / 3.0 * shear_modulus; }
};

static_assert(StrengthModel<IsotropicElastic>);

}  // namespace lamina
