#include "lamina/setup/case_schema.hpp"

#include <algorithm>
#include <cctype>
#include <optional>
#include <string>
#include <utility>
#include <variant>

#include <fmt/format.h>

#include "lamina/setup/case.hpp"
#include "lamina/setup/suggestions.hpp"

namespace lamina::reader {

// ---------------------------------------------------------------------------
// The schema: which keys each section may hold (docs/case-format.md).

const std::vector<SectionSchema>& schema() {
  static const std::vector<SectionSchema> sections = {
      {"run",
       true,
       {"name", "end_time", "output_interval", "cfl", "acceleration_cfl", "max_steps",
        "progress_interval", "energy_error_limit", "bounds_margin", "stop_at_outcome"},
       {"end_time", "output_interval"}},
      {"model",
       true,
       {"spacing", "symmetry", "smoothing_ratio", "kernel", "skin_ratio", "lattice_on_axis",
        "mirror_plane"},
       {"spacing"}},
      {"sph",
       false,
       {"viscosity_alpha", "viscosity_beta", "artificial_stress", "artificial_stress_epsilon",
        "artificial_stress_exponent", "artificial_stress_mean", "gradient_correction",
        "correction_min_determinant", "density", "energy", "integrator", "viscosity_speed",
        "viscosity_switch", "momentum"},
       {}},
      {"contact", false, {"stiffness", "distance_ratio", "damping"}, {}},
      {"projectile",
       true,
       {"shape", "diameter", "velocity", "material", "gap", "obliquity", "obliquity_plane",
        "length", "nose", "nose_angle"},
       {"diameter", "velocity", "material"}},
      {"target",
       true,
       {"shape", "size", "material", "fixed_edge_width", "wall"},
       {"size", "material"}},
      {"laminate",
       false,
       {"layup", "ply_thickness", "ply_material", "interlayer_material", "interlayers", "damage",
        "nonlinear_shear", "delamination_strengths", "delamination_compression",
        "matrix_degrades_e3_g13", "delamination_opens", "matrix_cracks_open", "failure_stress",
        "failed_ply_compression_only", "failed_fiber_density_floor"},
       {"layup", "ply_thickness"}},
      {"output", false, {"vtk", "history", "maps", "map_times", "deformed_maps"}, {}},
      {"checkpoint", false, {"interval_steps", "interval_wall", "keep", "on_interrupt"}, {}},
      {"materials", false, {}, {}},
  };
  return sections;
}

namespace {

void append(std::vector<std::string_view>& to, const auto& keys) {
  to.insert(to.end(), keys.begin(), keys.end());
}

// Each EOS's keys (the parameter struct's `keys`), in EosSpec's order.
template <std::size_t... I>
std::vector<std::vector<std::string_view>> keys_of_eoses(std::index_sequence<I...>) {
  return {std::vector<std::string_view>(std::variant_alternative_t<I, EosSpec>::keys.begin(),
                                        std::variant_alternative_t<I, EosSpec>::keys.end())...};
}
const std::vector<std::vector<std::string_view>> eos_key_lists =
    keys_of_eoses(std::make_index_sequence<std::variant_size_v<EosSpec>>{});

// The keys of one strength model: its parameter struct's own, then those of
// its EOS choice (a deviatoric model, with the Johnson-Cook failure for a
// plastic one) or of its failure criteria and Table 4 (a model with material
// axes), each list from the struct that owns it.
template <class Params>
std::vector<std::string_view> keys_of_model() {
  std::vector<std::string_view> keys;
  append(keys, Params::keys);
  if constexpr (Params::material_axes) {
    keys.push_back("damage");
    append(keys, PlyStrengths::keys);
    append(keys, InterlayerStrengths::keys);
    append(keys, Degradation::keys);
  } else {
    keys.push_back("eos");
    for (const auto& list : eos_key_lists) append(keys, list);
    // A plastic model's optional ductile failure (docs/materials.md).
    if constexpr (plastic_model<Params>) {
      keys.push_back("damage");
      append(keys, JohnsonCookFailure::keys);
    }
  }
  return keys;
}

template <std::size_t... I>
std::vector<std::vector<std::string_view>> keys_of_models(std::index_sequence<I...>) {
  return {keys_of_model<std::variant_alternative_t<I, StrengthSpec>>()...};
}
const std::vector<std::vector<std::string_view>> model_keys =
    keys_of_models(std::make_index_sequence<std::variant_size_v<StrengthSpec>>{});

}  // namespace

const std::vector<std::string_view>& strength_model_keys(std::size_t index) {
  return model_keys.at(index);
}

std::vector<std::string_view> foreign_strength_keys(std::size_t index) {
  const auto& own = model_keys.at(index);
  std::vector<std::string_view> keys;
  for (std::size_t j = 0; j < model_keys.size(); ++j)
    if (j != index)
      for (auto k : model_keys[j])
        if (std::find(own.begin(), own.end(), k) == own.end() &&
            std::find(keys.begin(), keys.end(), k) == keys.end())
          keys.push_back(k);
  return keys;
}

const std::vector<std::string_view>& eos_keys(std::size_t index) { return eos_key_lists.at(index); }

namespace {

/// Every key a [materials.NAME] table may hold.
const std::vector<std::string_view> material_keys = [] {
  std::vector<std::string_view> keys = {"base",  "description",    "density",
                                        "model", "youngs_modulus", "poisson_ratio"};
  for (const auto& list : model_keys)
    for (auto k : list)
      if (std::find(keys.begin(), keys.end(), k) == keys.end()) keys.push_back(k);
  return keys;
}();

bool contains(const std::vector<std::string_view>& list, std::string_view s) {
  return std::find(list.begin(), list.end(), s) != list.end();
}

bool equal_ignoring_case(std::string_view a, std::string_view b) {
  return a.size() == b.size() && std::equal(a.begin(), a.end(), b.begin(), [](char x, char y) {
           return std::tolower(static_cast<unsigned char>(x)) ==
                  std::tolower(static_cast<unsigned char>(y));
         });
}

/// Keys of other sections whose name is `leaf`: a key put in the wrong table.
/// (Compared directly, not by edit distance: that table would be quadratic in
/// the length of an arbitrarily long unknown key.)
std::vector<std::string> misplaced(std::string_view leaf) {
  std::vector<std::string> found;
  for (const auto& s : schema())
    for (auto k : s.keys)
      if (equal_ignoring_case(leaf, k)) found.push_back(fmt::format("{}.{}", s.name, k));
  return found;
}

// ---------------------------------------------------------------------------
// Structure: unknown sections and keys are reported before any value, so a
// typo reads "unknown key ... (did you mean ...)" and not "missing key".

void check_keys(const Context& ctx, const toml::table& table, std::string_view path,
                const std::vector<std::string_view>& known) {
  for (auto&& [k, n] : table) {
    std::string_view name = k.str();
    if (contains(known, name)) continue;
    auto full = fmt::format("{}.{}", path, name);
    std::string hint;
    if (auto near = closest(name, known)) {
      hint = fmt::format(" (did you mean \"{}.{}\"?)", path, *near);
    } else if (auto elsewhere = misplaced(name); !elsewhere.empty()) {
      hint = fmt::format(" (did you mean {}?)", quoted_list(elsewhere));
    } else if (!known.empty()) {
      hint = fmt::format(" (known keys in [{}]: {})", path, quoted_list(known, ", "));
    }
    ctx.fail(fmt::format("unknown key \"{}\"{}{}", full, hint, ctx.origin(full)));
  }
}

}  // namespace

void check_structure(const Context& ctx, const toml::table& root) {
  std::vector<std::string_view> section_names;
  for (const auto& s : schema()) section_names.push_back(s.name);

  for (auto&& [k, n] : root) {
    std::string_view name = k.str();
    if (contains(section_names, name)) continue;
    auto near = closest(name, section_names);
    if (n.is_table()) {
      auto hint = near ? fmt::format(" (did you mean [{}]?)", *near)
                       : fmt::format(" (sections: {})", quoted_list(section_names, ", "));
      ctx.fail(fmt::format("unknown section [{}]{}{}", name, hint, ctx.origin(name)));
    }
    std::string hint;
    if (auto elsewhere = misplaced(name); !elsewhere.empty())
      hint = fmt::format(" (did you mean {}?)", quoted_list(elsewhere));
    ctx.fail(fmt::format("unknown key \"{}\"{}; every setting belongs to a section such as [run]{}",
                         name, hint, ctx.origin(name)));
  }

  for (const auto& s : schema()) {
    auto* n = root.get(s.name);
    if (!n) {
      if (s.required)
        ctx.fail(fmt::format("missing section [{}] (it needs {})", s.name,
                             quoted_list(s.required_keys, " and ")));
      continue;
    }
    if (!n->is_table())
      ctx.fail_at(s.name, fmt::format("expected a table [{}], got {}", s.name, describe_value(*n)));
    if (s.name != "materials") {
      check_keys(ctx, *n->as_table(), s.name, s.keys);
      continue;
    }
    for (auto&& [name, material] : *n->as_table()) {
      auto path = fmt::format("materials.{}", name.str());
      if (!material.is_table())
        ctx.fail_at(path, fmt::format("expected a table [{}] that describes the material, got {}",
                                      path, describe_value(material)));
      check_keys(ctx, *material.as_table(), path, material_keys);
    }
  }
}

}  // namespace lamina::reader
