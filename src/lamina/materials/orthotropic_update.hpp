#pragma once
/// One step of the orthotropic rate-form update for one particle
/// (docs/physics.md 4.1): the material axes Q turn with the spin (dQ/dt = W Q, by
/// the exactly orthogonal Hughes-Winget rotation), the rate of deformation is
/// taken into the axes at mid-step, D' = Q^T D Q, and the material-frame
/// stress advances with the (possibly degraded) stiffness, s' += dt C : D'.
/// The solver calls it per particle; the tests call it on a rigid spin.
#include "lamina/core/tensor.hpp"
#include "lamina/materials/objective_rate.hpp"
#include "lamina/materials/orthotropic.hpp"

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

}  // namespace lamina
