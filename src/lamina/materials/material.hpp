#pragma once
/// A material as the solver uses it: the EOS and strength model built from a
/// case's MaterialSpec, with the derived wave speed and contact modulus.
#include <string>

#include "lamina/core/case.hpp"
#include "lamina/materials/eos.hpp"
#include "lamina/materials/isotropic_elastic.hpp"

namespace lamina {

struct Material {
  MaterialSpec spec;
  EosModel eos;
  IsotropicElastic strength;
  /// Plane-wave (P-wave) modulus at rest, K + 4G/3, Pa: the contact stiffness scale.
  double plane_wave_modulus = 0.0;
  /// Longitudinal wave speed at rest sqrt((K + 4G/3)/rho0), m/s (physics.md 8).
  double wave_speed = 0.0;
};

Material make_material(const MaterialSpec& spec);

}  // namespace lamina
