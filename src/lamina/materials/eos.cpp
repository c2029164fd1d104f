#include "lamina/materials/eos.hpp"

namespace lamina {

EosModel make_eos(const EosSpec& spec, double rho0) {
  if (const auto* lin = std::get_if<LinearEos>(&spec))
    return LinearEosModel{.reference_density = rho0, .bulk_modulus = lin->bulk_modulus};
  const auto& mg = std::get<MieGruneisenEos>(spec);
  return MieGruneisenModel{.reference_density = rho0,
                           .sound_speed = mg.sound_speed,
                           .gruneisen = mg.gruneisen,
                           .hugoniot_slope = mg.hugoniot_slope};
}

double reference_bulk_modulus(const EosModel& eos) {
  return std::visit(
      [](const auto& m) {
        return m.sound_speed_squared(m.reference_density, 0.0) * m.reference_density;
      },
      eos);
}

}  // namespace lamina
