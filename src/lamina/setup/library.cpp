#include "lamina/setup/library.hpp"

#include <fmt/format.h>

#include <algorithm>

#include "lamina/core/error.hpp"

namespace lamina {
namespace {

// An isotropic EOS material.
MaterialSpec isotropic(std::string name, std::string description, double density, double shear,
                       EosSpec eos) {
  MaterialSpec m;
  m.name = std::move(name);
  m.description = std::move(description);
  m.density = density;
  m.strength = IsotropicElastic{.shear_modulus = shear};
  m.eos = eos;
  return m;
}

// An orthotropic (transversely isotropic) material with a damage role.
MaterialSpec orthotropic(std::string name, std::string description, double density,
                         const OrthotropicElastic& elastic, DamageRole role) {
  MaterialSpec m;
  m.name = std::move(name);
  m.description = std::move(description);
  m.density = density;
  m.strength = elastic;
  m.damage = role;
  return m;
}

std::vector<MaterialSpec> entries() {
  std::vector<MaterialSpec> out;
  // Yashiro et al., Table 2, as printed. Note (docs/physics.md 4.3): c0, Gamma0
  // and s are the aluminium 2024 Hugoniot fit to the digit; the reference
  // case keeps them because that is what reproduces the paper.
  out.push_back(
      isotropic("steel",
                "steel ball, Yashiro et al. Table 2 as printed (Mie-Gruneisen c0 5.33 "
                "km/s, Gamma0 2.0, s 1.338)",
                7810.0, 81.0e9,
                MieGruneisenEos{.sound_speed = 5330.0, .gruneisen = 2.0, .hugoniot_slope = 1.338}));
  // Steinberg's 4340 steel fit (docs/physics.md 4.3): a better steel Hugoniot.
  out.push_back(
      isotropic("steel_4340",
                "4340 steel, Steinberg's Mie-Gruneisen fit (c0 4.578 km/s, Gamma0 1.67, "
                "s 1.33)",
                7810.0, 81.0e9,
                MieGruneisenEos{.sound_speed = 4578.0, .gruneisen = 1.67, .hugoniot_slope = 1.33}));
  // The CFRP lamina T700S/#2521R: Yashiro et al., Table 1 (density here;
  // the elastic constants are t700s_2521r_elastic(), materials/orthotropic.hpp),
  // Table 3a (PlyStrengths' defaults) and Table 4 (Degradation's defaults,
  // damage/chang_chang.hpp): each table written in one place.
  MaterialSpec ply =
      orthotropic("t700s_2521r", "CFRP lamina T700S/#2521R, Yashiro et al. Tables 1, 3a and 4",
                  1600.0, t700s_2521r_elastic(), DamageRole::ply);
  ply.ply_strengths = PlyStrengths{};  // Table 3a
  out.push_back(ply);
  // The virtual interlaminar layer (Yashiro et al., section 3.1): epoxy,
  // E 2.65 GPa, nu 0.36 (epoxy_elastic(), materials/orthotropic.hpp),
  // stresses computed like the plies' (so the orthotropic model with equal
  // constants, G = E / (2 (1 + nu))). Strengths: Table 3b
  // (InterlayerStrengths' defaults). Density (docs/physics.md 4.2, choice):
  // the ply's 1600 kg/m3, because the layer takes the place of a ply layer
  // and so keeps the laminate's areal mass (docs/laminate.md).
  MaterialSpec epoxy = orthotropic(
      "epoxy", "epoxy interlayer, Yashiro et al. section 3.1 and Table 3b (density of the ply)",
      1600.0, epoxy_elastic(), DamageRole::interlayer);
  epoxy.interlayer_strengths = InterlayerStrengths{};  // Table 3b
  out.push_back(epoxy);
  // Issue 5's comparison plate: rho 1600, E 30 GPa, nu 0.3 with a linear EOS:
  // G = E / (2 (1 + nu)), K = E / (3 (1 - 2 nu)).
  out.push_back(isotropic("iso_plate",
                          "isotropic elastic plate for code comparison (rho 1600, E 30 GPa, "
                          "nu 0.3)",
                          1600.0, 30.0e9 / (2.0 * 1.3),
                          LinearEos{.bulk_modulus = 30.0e9 / (3.0 * 0.4)}));
  return out;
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
