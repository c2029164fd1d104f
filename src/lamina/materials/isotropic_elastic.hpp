#pragma once
/// Isotropic hypoelastic deviatoric stress (docs/physics.md 4.3): the strength
/// model of the steel projectile and of isotropic plates. The pressure comes
/// from an EOS (eos.hpp); this model carries only the deviator S.
#include "lamina/core/tensor.hpp"
#include "lamina/materials/objective_rate.hpp"

namespace lamina {

struct IsotropicElastic {
  double shear_modulus = 0.0;  ///< G, Pa

  /// S at the end of a step of length dt with velocity gradient l:
  /// S_{n+1} = R S_n R^T + dt 2G (D - tr(D)/3 I), the Jaumann rate with the
  /// Hughes-Winget rotation R.
  Sym3 update(const Sym3& s, const Mat3& l, double dt) const {
    const Mat3 r = incremental_rotation(spin(l), dt);
    Sym3 rotated = rotate(r, s);
    const Sym3 d = deviator(symmetric_part(l));
    rotated += (2.0 * shear_modulus * dt) * d;
    return rotated;
  }
};

}  // namespace lamina
