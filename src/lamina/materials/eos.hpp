#pragma once
/// Equations of state: pressure from density and specific internal energy
/// (docs/physics.md 4.3), one of the three plug-in kinds of a material
/// (docs/architecture.md, "The plug-in contracts").
///
/// The contract (the concept below): a parameter struct that is its own
/// model, with `name` (the case value of `eos`), `pressure(rho0, rho, e)` in
/// Pa, `sound_speed_squared(rho0, rho, e)`, the isentropic bulk sound speed
/// squared c^2 = dp/drho|_e + p / rho^2 dp/de|_rho in m2/s2, and `validate()`.
/// rho0 is the material's density (MaterialSpec::density), passed in so that
/// it lives in one place. An EOS a case can choose also lists its case `keys`. LinearEos is the
/// teaching implementation; MieGruneisenEos follows it.
#include <algorithm>
#include <array>
#include <concepts>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

namespace lamina {

template <class T>
concept EquationOfState = requires(const T& eos, double rho0, double rho, double e) {
  { T::name } -> std::convertible_to<std::string_view>;
  { eos.pressure(rho0, rho, e) } -> std::convertible_to<double>;
  { eos.sound_speed_squared(rho0, rho, e) } -> std::convertible_to<double>;
  { eos.validate() } -> std::convertible_to<std::string>;
};

/// p = K (rho / rho0 - 1): small-strain bulk response, no thermal term.
/// The teaching implementation of an EOS: copy it for a new one.
struct LinearEos {
  // The case value `eos = "linear"` (setup/material_reader.cpp reads it).
  static constexpr std::string_view name = "linear";
  // Its case keys (setup/case_schema.cpp takes them from here).
  static constexpr std::array<std::string_view, 1> keys = {"bulk_modulus"};
  // The one parameter; no default, each material gives its own (case key bulk_modulus).
  double bulk_modulus = 0.0;  ///< K, Pa

  // Eq. of docs/physics.md 4.3: the pressure is linear in the density ratio
  // and ignores the internal energy.
  double pressure(double rho0, double rho, double /*e*/) const {
    return bulk_modulus * (rho / rho0 - 1.0);
  }
  // dp/drho = K / rho0 and dp/de = 0, so c^2 is constant.
  double sound_speed_squared(double rho0, double /*rho*/, double /*e*/) const {
    return bulk_modulus / rho0;
  }
  // Empty when usable, else what is wrong (the case reader's range is the same).
  std::string validate() const;

  bool operator==(const LinearEos&) const = default;
};

/// Mie-Gruneisen with a linear Us-up Hugoniot reference (docs/physics.md 4.3):
/// eta = 1 - rho0/rho, p_H = rho0 c0^2 eta / (1 - s eta)^2 in compression,
/// rho0 c0^2 eta in tension, p = p_H (1 - Gamma0 eta / 2) + Gamma0 rho0 e.
/// The steel ball's values are Table 2's (setup/library.cpp).
struct MieGruneisenEos {
  static constexpr std::string_view name = "mie_gruneisen";
  static constexpr std::array<std::string_view, 3> keys = {"sound_speed", "gruneisen",
                                                           "hugoniot_slope"};
  double sound_speed = 0.0;     ///< c0, m/s
  double gruneisen = 0.0;       ///< Gamma0
  double hugoniot_slope = 0.0;  ///< s (the paper's xi)

  double hugoniot_pressure(double rho0, double eta) const {
    const double k = rho0 * sound_speed * sound_speed;
    if (eta <= 0.0) return k * eta;
    const double d = 1.0 - hugoniot_slope * eta;
    return k * eta / (d * d);
  }
  double pressure(double rho0, double rho, double e) const {
    const double eta = 1.0 - rho0 / rho;
    return hugoniot_pressure(rho0, eta) * (1.0 - 0.5 * gruneisen * eta) + gruneisen * rho0 * e;
  }
  double sound_speed_squared(double rho0, double rho, double e) const {
    const double k = rho0 * sound_speed * sound_speed;
    const double eta = 1.0 - rho0 / rho;
    double dph = k;  // dp_H / deta
    if (eta > 0.0) {
      const double d = 1.0 - hugoniot_slope * eta;
      dph = k * (1.0 + hugoniot_slope * eta) / (d * d * d);
    }
    const double dp_deta =
        dph * (1.0 - 0.5 * gruneisen * eta) - 0.5 * gruneisen * hugoniot_pressure(rho0, eta);
    const double deta_drho = rho0 / (rho * rho);
    const double p = pressure(rho0, rho, e);
    const double c2 = dp_deta * deta_drho + p * gruneisen * rho0 / (rho * rho);
    // Deep in tension the expression can fall towards zero; the time step
    // must still see a wave speed, so keep a floor of a tenth of c0.
    return std::max(c2, 0.01 * sound_speed * sound_speed);
  }
  std::string validate() const;

  bool operator==(const MieGruneisenEos&) const = default;
};

/// The EOS of a strength model that gives the whole stress itself (the
/// orthotropic plies, docs/physics.md 4.1: p = -tr(sigma) / 3). The material
/// update never calls it; it exists so that every material has an EOS.
struct NoEos {
  static constexpr std::string_view name = "none";
  double pressure(double, double, double) const { return 0.0; }
  double sound_speed_squared(double, double, double) const { return 0.0; }
  std::string validate() const { return ""; }
  bool operator==(const NoEos&) const = default;
};

static_assert(EquationOfState<LinearEos>);
static_assert(EquationOfState<MieGruneisenEos>);
static_assert(EquationOfState<NoEos>);

/// The EOS a case can choose for an isotropic material (case key `eos`).
using EosSpec = std::variant<LinearEos, MieGruneisenEos>;
/// The EOS as the solver holds it: a case's choice, or none.
using EosModel = std::variant<NoEos, LinearEos, MieGruneisenEos>;

/// The case names of the EOS a case can choose, in EosSpec's order.
std::vector<std::string> eos_model_names();
/// Bulk modulus at the reference state (rho0 c0^2 for Mie-Gruneisen).
double reference_bulk_modulus(const EosSpec& eos, double reference_density);

}  // namespace lamina
