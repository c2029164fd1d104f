#include "lamina/solver/material.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

#include "lamina/core/error.hpp"

namespace lamina {

Material make_material(const MaterialSpec& spec, const DamageOptions& options) {
  Material m;
  m.spec = spec;
  if (!spec.orthotropic()) {
    IsotropicSolid solid{spec.eos, spec.isotropic()};
    m.plane_wave_modulus =
        reference_bulk_modulus(solid.eos, spec.density) + 4.0 / 3.0 * solid.strength.shear_modulus;
    m.through_thickness_modulus = m.plane_wave_modulus;
    m.model = solid;
  } else {
    OrthotropicSolid solid;
    solid.intact = spec.elastic().constants();
    if (auto problem = solid.intact.validate(); !problem.empty())
      throw InputError(fmt::format("materials.{}: the elastic constants are not usable: {}",
                                   spec.name, problem));
    solid.role = spec.damage;
    solid.ply_strengths = spec.ply_strengths;
    solid.delamination = {.interlayer = spec.interlayer_strengths,
                          .ply = spec.ply_strengths,
                          .strengths = options.delamination,
                          .compressive_check = options.delamination_compression};
    // Table 4 as the case gives it; the three choices of [laminate] beside it.
    solid.degradation = spec.degradation;
    solid.degradation.matrix_degrades_e3_g13 = options.matrix_degrades_e3_g13;
    solid.degradation.failed_ply_compression_only = options.failed_ply_compression_only;
    solid.degradation.failed_fiber_density_floor = options.failed_fiber_density_floor;
    solid.stiffness = degraded_stiffness_table(solid.intact, solid.degradation);
    for (std::size_t f = 0; f < solid.stiffness.size(); ++f) {
      bool zero = true;
      for (const auto& row : solid.stiffness[f])
        for (const double v : row) zero = zero && v == 0.0;
      solid.stiffless[f] = zero;
      solid.compression_only[f] = solid.role == DamageRole::ply &&
                                  solid.degradation.failed_ply_compression_only &&
                                  fully_failed_ply(static_cast<std::uint8_t>(f));
      constexpr std::size_t fibre_modes = DamageMode::fiber_tension | DamageMode::fiber_compression;
      solid.density_floor[f] = solid.compression_only[f] ||
                               (solid.role == DamageRole::ply &&
                                solid.degradation.failed_fiber_density_floor && (f & fibre_modes));
    }
    const Stiffness& c = solid.stiffness[0];
    m.plane_wave_modulus = std::max({c[0][0], c[1][1], c[2][2]});
    m.through_thickness_modulus = c[2][2];
    for (int k = 1; k < 3; ++k)
      if (c[k][k] > c[m.fastest_axis][m.fastest_axis]) m.fastest_axis = k;
    double next = 0.0;
    for (int k = 0; k < 3; ++k)
      if (k != m.fastest_axis) next = std::max(next, c[k][k]);
    m.axis_excess_speed = std::sqrt((m.plane_wave_modulus - next) / spec.density);
    m.model = solid;
  }
  m.wave_speed = std::sqrt(m.plane_wave_modulus / spec.density);
  return m;
}

}  // namespace lamina
