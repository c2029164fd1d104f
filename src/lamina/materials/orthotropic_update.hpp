#pragma once
/// One step of the orthotropic rate-form update for one particle
/// (docs/physics.md 4.1): the material axes Q turn with the spin (dQ/dt = W Q, by
/// the exactly orthogonal Hughes-Winget rotation), the rate of deformation is
/// taken into the axes at mid-step, D' = Q^T D Q, and the material-frame
/// stress advances with the (possibly degraded) stiffness, s' += dt C : D'.
/// OrthotropicStrength calls it per particle; the tests call it on a rigid spin.
#include <array>
#include <cstdint>

#include "lamina/core/tensor.hpp"
#include "lamina/materials/objective_rate.hpp"
#include "lamina/materials/orthotropic.hpp"
#include "lamina/materials/strength.hpp"

namespace lamina {

struct OrthotropicStep {
  Mat3 axes;         ///< Q at the end of the step
  Sym3 strain_rate;  ///< D' in the material axes at mid-step, 1/s
  Sym3 stress;       ///< s' at the end of the step, Pa (before any damage)
};

inline OrthotropicStep orthotropic_step(const Stiffness& c, const Mat3& axes,
                                        const Sym3& material_stress, const Mat3& l, double dt) {
  const Mat3 w = spin(l);
  const Mat3 q_mid = incremental_rotation(w, 0.5 * dt) * axes;
  const Sym3 d = rotate_back(q_mid, symmetric_part(l));
  return {incremental_rotation(w, dt) * axes, d, material_stress + dt * stress_rate(c, d)};
}

/// The orthotropic strength model as the solver runs it (docs/physics.md
/// 4.1): linear elastic in the material axes, with the stiffness of each
/// damage state looked up per particle. Built once per material from
/// OrthotropicElastic's constants and Table 4 (solver/material.cpp, through
/// damage/chang_chang.hpp's degraded_stiffness_table), so that this layer
/// knows nothing of the damage.
struct OrthotropicStrength {
  static constexpr bool material_axes = true;
  /// The stiffness for every combination of damage flags (Table 4).
  std::array<Stiffness, 32> stiffness{};
  /// Per flag combination: the stiffness is zero (a delaminated interlayer,
  /// Table 4: E x 0). Such a particle holds no stress and keeps its density.
  std::array<bool, 32> stiffless{};

  StrengthStep step(const StrengthState& state, const Mat3& l, double dt,
                    std::uint8_t flags) const {
    const OrthotropicStep r = orthotropic_step(stiffness[flags], state.axes, state.stress, l, dt);
    return {r.axes, r.stress};
  }
  bool keeps_density(std::uint8_t flags) const { return stiffless[flags]; }
  double shear_wave_modulus() const { return 0.0; }
};

static_assert(StrengthModel<OrthotropicStrength>);

}  // namespace lamina
