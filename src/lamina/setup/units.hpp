#pragma once
/// Physical quantities in case files: SI numbers or strings such as "0.089 mm",
/// "600 m/s", "2.65 GPa", converted once at load (docs/physics.md 1: SI inside).
#include <string>
#include <string_view>

#include <toml++/toml.h>

namespace lamina {

/// What a value measures; decides which units a string may carry.
enum class Dimension {
  dimensionless,
  length,           ///< m
  time,             ///< s
  mass,             ///< kg
  velocity,         ///< m/s
  acceleration,     ///< m/s2
  pressure,         ///< Pa; also stress and elastic moduli
  density,          ///< kg/m3
  energy,           ///< J
  specific_energy,  ///< J/kg
};

/// The dimension's name with its article, for messages: "a length", "an energy".
std::string describe(Dimension d);
/// The SI unit that plain numbers are taken in: "m/s"; "" when dimensionless.
std::string_view si_unit(Dimension d);
/// How a value of that dimension is written, for messages:
/// `a velocity such as "600 m/s" or a number in m/s`.
std::string expected_form(Dimension d);

/// Parses "<number> <unit>" (e.g. "5.33 km/s", "1 mm/us", "7810 kg/m3", "4 µs")
/// into SI. A dimensionless quantity is a plain number without a unit.
/// `key_for_errors` starts every message, e.g. "case.toml: projectile.velocity".
/// Throws InputError for an unparsable string, an unknown unit, a unit of the
/// wrong dimension or a value that is not finite.
double parse_quantity(std::string_view text, Dimension expected, std::string_view key_for_errors);

/// As above for a TOML value: a number is taken in SI, a string is parsed.
/// Any other TOML type is an InputError.
double parse_quantity(const toml::node& node, Dimension expected, std::string_view key_for_errors);

/// The value in a unit a person would choose (mm, us, GPa, km/s, ...), with six
/// significant digits, in a form that parse_quantity reads back: "18 mm".
std::string format_quantity(double si, Dimension d);

}  // namespace lamina
