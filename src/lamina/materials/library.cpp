#include "lamina/materials/library.hpp"

#include <fmt/format.h>

#include <algorithm>

#include "lamina/core/error.hpp"

namespace lamina {
namespace {

std::vector<MaterialSpec> entries() {
  return {
      // Yashiro et al., Table 2, as printed. Note (physics.md 4.3): c0, Gamma0
      // and s are the aluminium 2024 Hugoniot fit to the digit; the reference
      // case keeps them because that is what reproduces the paper.
      {.name = "steel",
       .description = "steel ball, Yashiro et al. Table 2 as printed (Mie-Gruneisen c0 5.33 km/s, "
                      "Gamma0 2.0, s 1.338)",
       .density = 7810.0,
       .shear_modulus = 81.0e9,
       .eos = MieGruneisenEos{.sound_speed = 5330.0, .gruneisen = 2.0, .hugoniot_slope = 1.338}},
      // Steinberg's 4340 steel fit (physics.md 4.3): a better steel Hugoniot.
      {.name = "steel_4340",
       .description = "4340 steel, Steinberg's Mie-Gruneisen fit (c0 4.578 km/s, Gamma0 1.67, s 1.33)",
       .density = 7810.0,
       .shear_modulus = 81.0e9,
       .eos = MieGruneisenEos{.sound_speed = 4578.0, .gruneisen = 1.67, .hugoniot_slope = 1.33}},
      // Issue 5's comparison plate: rho 1600, E 30 GPa, nu 0.3 with a linear EOS:
      // G = E / (2 (1 + nu)), K = E / (3 (1 - 2 nu)).
      {.name = "iso_plate",
       .description = "isotropic elastic plate for code comparison (rho 1600, E 30 GPa, nu 0.3)",
       .density = 1600.0,
       .shear_modulus = 30.0e9 / (2.0 * 1.3),
       .eos = LinearEos{.bulk_modulus = 30.0e9 / (3.0 * 0.4)}},
  };
}

}  // namespace

std::optional<MaterialSpec> library_material(const std::string& name) {
  for (auto& m : entries())
    if (m.name == name) return m;
  return std::nullopt;
}

std::vector<std::string> library_names() {
  std::vector<std::string> names;
  for (auto& m : entries()) names.push_back(m.name);
  std::sort(names.begin(), names.end());
  return names;
}

MaterialSpec resolve_material(const Case& c, const std::string& name, const std::string& key) {
  if (auto it = c.materials.find(name); it != c.materials.end()) return it->second;
  if (auto m = library_material(name)) return *m;
  std::string known;
  for (auto& n : library_names()) known += (known.empty() ? "" : ", ") + n;
  for (auto& [n, _] : c.materials) known += ", " + n;
  throw InputError(fmt::format("{}{}: unknown material \"{}\" (known: {})",
                               c.source.empty() ? "" : c.source + ": ", key, name, known));
}

}  // namespace lamina
