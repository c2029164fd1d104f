#include "lamina/materials/material.hpp"

#include <cmath>

namespace lamina {

Material make_material(const MaterialSpec& spec) {
  Material m;
  m.spec = spec;
  m.eos = make_eos(spec.eos, spec.density);
  m.strength = IsotropicElastic{.shear_modulus = spec.shear_modulus};
  m.plane_wave_modulus = reference_bulk_modulus(m.eos) + 4.0 / 3.0 * spec.shear_modulus;
  m.wave_speed = std::sqrt(m.plane_wave_modulus / spec.density);
  return m;
}

}  // namespace lamina
