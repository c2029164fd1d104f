#include "lamina/materials/eos.hpp"

#include <cmath>
#include <utility>

namespace lamina {

std::string LinearEos::validate() const {
  if (!std::isfinite(bulk_modulus) || bulk_modulus <= 0.0)
    return "bulk_modulus must be a positive pressure";
  return "";
}

std::string MieGruneisenEos::validate() const {
  if (!std::isfinite(sound_speed) || sound_speed <= 0.0)
    return "sound_speed must be a positive speed";
  if (!std::isfinite(gruneisen) || gruneisen < 0.0) return "gruneisen must not be negative";
  if (!std::isfinite(hugoniot_slope) || hugoniot_slope < 0.0)
    return "hugoniot_slope must not be negative";
  return "";
}

std::vector<std::string> eos_model_names() {
  return [&]<std::size_t... I>(std::index_sequence<I...>) {
    return std::vector<std::string>{std::string(std::variant_alternative_t<I, EosSpec>::name)...};
  }
  (std::make_index_sequence<std::variant_size_v<EosSpec>>{});
}

double reference_bulk_modulus(const EosSpec& eos, double rho0) {
  return std::visit([rho0](const auto& m) { return m.sound_speed_squared(rho0, rho0, 0.0) * rho0; },
                    eos);
}

}  // namespace lamina
