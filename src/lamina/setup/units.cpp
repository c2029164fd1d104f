#include "lamina/setup/units.hpp"

#include <array>
#include <charconv>
#include <cmath>
#include <optional>
#include <system_error>
#include <vector>

#include <fmt/format.h>

#include "lamina/core/error.hpp"
#include "lamina/core/text.hpp"

namespace lamina {
namespace {

/// Exponents of the SI base dimensions that case files need.
struct Dims {
  int length = 0;
  int mass = 0;
  int time = 0;
  bool operator==(const Dims&) const = default;
};

Dims dims_of(Dimension d) {
  switch (d) {
    case Dimension::dimensionless:
      return {};
    case Dimension::length:
      return {.length = 1};
    case Dimension::time:
      return {.time = 1};
    case Dimension::mass:
      return {.mass = 1};
    case Dimension::velocity:
      return {.length = 1, .time = -1};
    case Dimension::acceleration:
      return {.length = 1, .time = -2};
    case Dimension::pressure:
      return {.length = -1, .mass = 1, .time = -2};
    case Dimension::density:
      return {.length = -3, .mass = 1};
    case Dimension::energy:
      return {.length = 2, .mass = 1, .time = -2};
    case Dimension::specific_energy:
      return {.length = 2, .time = -2};
  }
  return {};
}

constexpr std::array all_dimensions{
    Dimension::dimensionless, Dimension::length,          Dimension::time,     Dimension::mass,
    Dimension::velocity,      Dimension::acceleration,    Dimension::pressure, Dimension::density,
    Dimension::energy,        Dimension::specific_energy,
};

std::optional<Dimension> dimension_of(Dims dims) {
  for (auto d : all_dimensions)
    if (dims_of(d) == dims) return d;
  return std::nullopt;
}

/// Every unit symbol is a power of ten times SI (the gram is 1e-3 kg), so a
/// conversion is a shift of the decimal exponent and "0.089 mm" becomes the
/// double nearest to 8.9e-5, not 0.089 * 1e-3 rounded twice.
struct Symbol {
  std::string_view text;
  Dims dims;
  int exponent10;
};

constexpr std::array base_symbols{
    Symbol{"m", {.length = 1}, 0},
    Symbol{"s", {.time = 1}, 0},
    Symbol{"g", {.mass = 1}, -3},
    Symbol{"Pa", {.length = -1, .mass = 1, .time = -2}, 0},
    Symbol{"N", {.length = 1, .mass = 1, .time = -2}, 0},
    Symbol{"J", {.length = 2, .mass = 1, .time = -2}, 0},
};

struct Prefix {
  std::string_view text;
  int exponent10;
};

// Both micro signs are accepted: U+00B5 (keyboard "µ") and U+03BC (Greek "μ").
constexpr std::array prefixes{
    Prefix{"\u00b5", -6}, Prefix{"\u03bc", -6}, Prefix{"n", -9}, Prefix{"u", -6}, Prefix{"m", -3},
    Prefix{"c", -2},      Prefix{"k", 3},       Prefix{"M", 6},  Prefix{"G", 9},
};

struct Unit {
  Dims dims;
  int exponent10 = 0;
};

std::optional<Unit> lookup_symbol(std::string_view s) {
  for (auto& b : base_symbols)
    if (b.text == s) return Unit{b.dims, b.exponent10};
  for (auto& p : prefixes) {
    if (!s.starts_with(p.text)) continue;
    auto rest = s.substr(p.text.size());
    for (auto& b : base_symbols)
      if (b.text == rest) return Unit{b.dims, b.exponent10 + p.exponent10};
  }
  return std::nullopt;
}

bool is_symbol_char(std::string_view s) {
  unsigned char c = static_cast<unsigned char>(s.front());
  // Letters, and the lead byte of the two micro signs (0xC2 0xB5, 0xCE 0xBC).
  return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || s.starts_with("\u00b5") ||
         s.starts_with("\u03bc");
}

/// A product of unit symbols with integer powers, at most one "/" after which
/// every factor divides: "kg/m3", "kg/m^3", "g/cm³", "mm/us", "kg m^-3".
std::optional<Unit> parse_unit(std::string_view s) {
  Unit unit;
  int sign = 1;
  bool any = false;
  while (true) {
    while (!s.empty() && (is_blank(s.front()) || s.front() == '*')) s.remove_prefix(1);
    if (s.starts_with("\u00b7")) {  // the middle dot of "N·m"
      s.remove_prefix(2);
      continue;
    }
    if (s.empty()) break;
    if (s.front() == '/') {
      if (sign < 0 || !any) return std::nullopt;
      sign = -1;
      s.remove_prefix(1);
      continue;
    }
    std::size_t n = 0;
    while (n < s.size() && is_symbol_char(s.substr(n)))
      n += static_cast<unsigned char>(s[n]) < 0x80 ? 1 : 2;
    if (n == 0) return std::nullopt;
    auto symbol = lookup_symbol(s.substr(0, n));
    if (!symbol) return std::nullopt;
    s.remove_prefix(n);
    int power = 1;
    if (s.starts_with("\u00b2")) {
      power = 2;
      s.remove_prefix(2);
    } else if (s.starts_with("\u00b3")) {
      power = 3;
      s.remove_prefix(2);
    } else {
      if (!s.empty() && s.front() == '^') s.remove_prefix(1);
      if (!s.empty() && (s.front() == '-' || (s.front() >= '0' && s.front() <= '9'))) {
        auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), power);
        // Powers beyond 9 are typos, and bounding them keeps the sums below from overflowing.
        if (ec != std::errc{} || power == 0 || power < -9 || power > 9) return std::nullopt;
        s.remove_prefix(static_cast<std::size_t>(end - s.data()));
      }
    }
    int p = sign * power;
    unit.dims.length += p * symbol->dims.length;
    unit.dims.mass += p * symbol->dims.mass;
    unit.dims.time += p * symbol->dims.time;
    unit.exponent10 += p * symbol->exponent10;
    any = true;
  }
  if (sign < 0 && !any) return std::nullopt;
  return unit;
}

std::string_view example(Dimension d) {
  switch (d) {
    case Dimension::dimensionless:
      return "0.3";
    case Dimension::length:
      return "0.089 mm";
    case Dimension::time:
      return "4 us";
    case Dimension::mass:
      return "14.2 mg";
    case Dimension::velocity:
      return "600 m/s";
    case Dimension::acceleration:
      return "9.81 m/s2";
    case Dimension::pressure:
      return "2.65 GPa";
    case Dimension::density:
      return "7810 kg/m3";
    case Dimension::energy:
      return "1.5 J";
    case Dimension::specific_energy:
      return "1 kJ/kg";
  }
  return "";
}

[[noreturn]] void fail(std::string_view key, std::string_view problem, Dimension expected) {
  throw InputError(fmt::format("{}: {}; expected {}", key, problem, expected_form(expected)));
}

std::string_view toml_type_name(const toml::node& node) {
  switch (node.type()) {
    case toml::node_type::table:
      return "a table";
    case toml::node_type::array:
      return "an array";
    case toml::node_type::string:
      return "a string";
    case toml::node_type::integer:
      return "an integer";
    case toml::node_type::floating_point:
      return "a number";
    case toml::node_type::boolean:
      return "a boolean";
    case toml::node_type::date:
      return "a date";
    case toml::node_type::time:
      return "a time of day";
    case toml::node_type::date_time:
      return "a date-time";
    case toml::node_type::none:
      break;
  }
  return "nothing";
}

double power_of_ten(int n) { return std::pow(10.0, n); }

}  // namespace

std::string describe(Dimension d) {
  switch (d) {
    case Dimension::dimensionless:
      return "a plain number";
    case Dimension::length:
      return "a length";
    case Dimension::time:
      return "a time";
    case Dimension::mass:
      return "a mass";
    case Dimension::velocity:
      return "a velocity";
    case Dimension::acceleration:
      return "an acceleration";
    case Dimension::pressure:
      return "a pressure";
    case Dimension::density:
      return "a density";
    case Dimension::energy:
      return "an energy";
    case Dimension::specific_energy:
      return "a specific energy";
  }
  return "a quantity";
}

std::string_view si_unit(Dimension d) {
  switch (d) {
    case Dimension::dimensionless:
      return "";
    case Dimension::length:
      return "m";
    case Dimension::time:
      return "s";
    case Dimension::mass:
      return "kg";
    case Dimension::velocity:
      return "m/s";
    case Dimension::acceleration:
      return "m/s2";
    case Dimension::pressure:
      return "Pa";
    case Dimension::density:
      return "kg/m3";
    case Dimension::energy:
      return "J";
    case Dimension::specific_energy:
      return "J/kg";
  }
  return "";
}

std::string expected_form(Dimension d) {
  if (d == Dimension::dimensionless) return "a plain number such as 0.3";
  return fmt::format("{} such as \"{}\" or a number in {}", describe(d), example(d), si_unit(d));
}

double parse_quantity(std::string_view text, Dimension expected, std::string_view key_for_errors) {
  const auto quoted = fmt::format("\"{}\"", text);
  auto s = trim(text);
  if (!s.empty() && s.front() == '+') s.remove_prefix(1);

  // Split off the number first; from_chars also finds where the unit begins.
  double value = 0.0;
  auto [number_end, ec] = std::from_chars(s.data(), s.data() + s.size(), value);
  if (ec == std::errc::invalid_argument)
    fail(key_for_errors, quoted + " is not a quantity", expected);
  auto number = s.substr(0, static_cast<std::size_t>(number_end - s.data()));
  auto unit_text = trim(s.substr(number.size()));
  if (ec == std::errc::result_out_of_range || !std::isfinite(value))
    throw InputError(fmt::format("{}: {} is not a finite number", key_for_errors, quoted));

  auto unit = parse_unit(unit_text);
  if (!unit)
    fail(key_for_errors, fmt::format("{} has an unknown unit \"{}\"", quoted, unit_text), expected);
  if (unit->dims != dims_of(expected)) {
    if (unit_text.empty()) fail(key_for_errors, quoted + " has no unit", expected);
    if (auto found = dimension_of(unit->dims))
      fail(key_for_errors, fmt::format("{} is {}", quoted, describe(*found)), expected);
    fail(key_for_errors, fmt::format("{} is in {}, not {}", quoted, unit_text, describe(expected)),
         expected);
  }
  if (unit->exponent10 == 0) return value;

  // Re-read the digits with the unit's power of ten added to their exponent.
  auto mantissa = number;
  int exponent = 0;
  if (auto e = number.find_first_of("eE"); e != std::string_view::npos) {
    mantissa = number.substr(0, e);
    auto exponent_text = number.substr(e + 1);
    if (!exponent_text.empty() && exponent_text.front() == '+') exponent_text.remove_prefix(1);
    std::from_chars(exponent_text.data(), exponent_text.data() + exponent_text.size(), exponent);
  }
  auto shifted = fmt::format("{}e{}", mantissa, exponent + unit->exponent10);
  double si = 0.0;
  auto result = std::from_chars(shifted.data(), shifted.data() + shifted.size(), si);
  if (result.ec != std::errc{} || !std::isfinite(si))
    throw InputError(fmt::format("{}: {} is not a finite number", key_for_errors, quoted));
  return si;
}

double parse_quantity(const toml::node& node, Dimension expected, std::string_view key_for_errors) {
  if (auto s = node.as_string()) return parse_quantity(s->get(), expected, key_for_errors);
  double value = 0.0;
  if (auto i = node.as_integer()) {
    value = static_cast<double>(i->get());
  } else if (auto f = node.as_floating_point()) {
    value = f->get();
  } else {
    throw InputError(fmt::format("{}: expected {}, got {}", key_for_errors, expected_form(expected),
                                 toml_type_name(node)));
  }
  if (!std::isfinite(value))
    throw InputError(fmt::format("{}: {} is not a finite number", key_for_errors, value));
  return value;
}

std::string format_quantity(double si, Dimension d) {
  struct Choice {
    std::string_view unit;
    int exponent10;
  };
  // Largest first; the first unit not larger than |si| is taken, so 1.8e-2 m
  // shows as "18 mm"; values below the smallest take the smallest, zero the SI unit.
  std::vector<Choice> choices;
  switch (d) {
    case Dimension::dimensionless:
      return fmt::format("{:.6g}", si);
    case Dimension::length:
      choices = {{"m", 0}, {"mm", -3}, {"um", -6}, {"nm", -9}};
      break;
    case Dimension::time:
      choices = {{"s", 0}, {"ms", -3}, {"us", -6}, {"ns", -9}};
      break;
    case Dimension::mass:
      choices = {{"kg", 0}, {"g", -3}, {"mg", -6}};
      break;
    case Dimension::velocity:
      choices = {{"km/s", 3}, {"m/s", 0}};
      break;
    case Dimension::acceleration:
      choices = {{"m/s2", 0}};
      break;
    case Dimension::pressure:
      choices = {{"GPa", 9}, {"MPa", 6}, {"kPa", 3}, {"Pa", 0}};
      break;
    case Dimension::density:
      choices = {{"kg/m3", 0}};
      break;
    case Dimension::energy:
      choices = {{"MJ", 6}, {"kJ", 3}, {"J", 0}, {"mJ", -3}, {"uJ", -6}};
      break;
    case Dimension::specific_energy:
      choices = {{"MJ/kg", 6}, {"kJ/kg", 3}, {"J/kg", 0}};
      break;
  }
  if (choices.empty()) return fmt::format("{:.6g}", si);
  Choice pick = choices.back();
  if (si == 0.0) pick = {si_unit(d), 0};
  for (auto& c : choices) {
    if (std::abs(si) >= power_of_ten(c.exponent10)) {
      pick = c;
      break;
    }
  }
  return fmt::format("{:.6g} {}", si / power_of_ten(pick.exponent10), pick.unit);
}

}  // namespace lamina
