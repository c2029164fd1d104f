#pragma once
/// Equations of state: pressure from density and specific internal energy.
///
/// The contract (checked by the concept below): `pressure(rho, e)` in Pa and
/// `sound_speed_squared(rho, e)`, the isentropic bulk sound speed squared,
/// c^2 = dp/drho|_e + p / rho^2 dp/de|_rho, in m2/s2. LinearEosModel is the
/// teaching implementation; MieGruneisenModel follows it.
#include <algorithm>
#include <concepts>
#include <variant>

#include "lamina/core/case.hpp"

namespace lamina {

template <class T>
concept EquationOfState = requires(const T& eos, double rho, double e) {
  { eos.pressure(rho, e) } -> std::convertible_to<double>;
  { eos.sound_speed_squared(rho, e) } -> std::convertible_to<double>;
  { eos.reference_density } -> std::convertible_to<double>;
};

/// p = K (rho / rho0 - 1): small-strain bulk response, no thermal term.
struct LinearEosModel {
  double reference_density = 0.0;  ///< rho0, kg/m3
  double bulk_modulus = 0.0;       ///< K, Pa

  double pressure(double rho, double /*e*/) const {
    return bulk_modulus * (rho / reference_density - 1.0);
  }
  double sound_speed_squared(double /*rho*/, double /*e*/) const {
    return bulk_modulus / reference_density;
  }
};

/// Mie-Gruneisen with a linear Us-up Hugoniot reference (docs/physics.md 4.3):
/// eta = 1 - rho0/rho, p_H = rho0 c0^2 eta / (1 - s eta)^2 in compression,
/// rho0 c0^2 eta in tension, p = p_H (1 - Gamma0 eta / 2) + Gamma0 rho0 e.
struct MieGruneisenModel {
  double reference_density = 0.0;  ///< rho0, kg/m3
  double sound_speed = 0.0;        ///< c0, m/s
  double gruneisen = 0.0;          ///< Gamma0
  double hugoniot_slope = 0.0;     ///< s

  double hugoniot_pressure(double eta) const {
    const double k = reference_density * sound_speed * sound_speed;
    if (eta <= 0.0) return k * eta;
    const double d = 1.0 - hugoniot_slope * eta;
    return k * eta / (d * d);
  }
  double pressure(double rho, double e) const {
    const double eta = 1.0 - reference_density / rho;
    return hugoniot_pressure(eta) * (1.0 - 0.5 * gruneisen * eta) +
           gruneisen * reference_density * e;
  }
  double sound_speed_squared(double rho, double e) const {
    const double k = reference_density * sound_speed * sound_speed;
    const double eta = 1.0 - reference_density / rho;
    double dph = k;  // dp_H / deta
    if (eta > 0.0) {
      const double d = 1.0 - hugoniot_slope * eta;
      dph = k * (1.0 + hugoniot_slope * eta) / (d * d * d);
    }
    const double dp_deta =
        dph * (1.0 - 0.5 * gruneisen * eta) - 0.5 * gruneisen * hugoniot_pressure(eta);
    const double deta_drho = reference_density / (rho * rho);
    const double p = pressure(rho, e);
    const double c2 = dp_deta * deta_drho + p * gruneisen * reference_density / (rho * rho);
    // Deep in tension the expression can fall towards zero; the time step
    // must still see a wave speed, so keep a floor of a tenth of c0.
    return std::max(c2, 0.01 * sound_speed * sound_speed);
  }
};

static_assert(EquationOfState<LinearEosModel>);
static_assert(EquationOfState<MieGruneisenModel>);

using EosModel = std::variant<LinearEosModel, MieGruneisenModel>;

/// The model for a case's EOS description and reference density.
EosModel make_eos(const EosSpec& spec, double reference_density);
/// Bulk modulus at the reference state (rho0 c0^2 for Mie-Gruneisen).
double reference_bulk_modulus(const EosModel& eos);

}  // namespace lamina
