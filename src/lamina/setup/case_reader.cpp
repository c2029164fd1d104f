#include "lamina/setup/case_reader.hpp"

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <fstream>
#include <limits>
#include <optional>
#include <sstream>
#include <system_error>
#include <utility>

#include <fmt/format.h>
#include <toml++/toml.h>

#include "lamina/core/error.hpp"
#include "lamina/core/text.hpp"
#include "lamina/setup/case_checks.hpp"
#include "lamina/setup/units.hpp"
#include "lamina/materials/library.hpp"

namespace lamina {
namespace {

constexpr double infinity = std::numeric_limits<double>::infinity();

// ---------------------------------------------------------------------------
// The schema: which keys each section may hold (docs/case-format.md).

struct SectionSchema {
  std::string_view name;
  bool required;
  std::vector<std::string_view> keys;
  std::vector<std::string_view> required_keys;  ///< named when the section is missing
};

const std::vector<SectionSchema>& schema() {
  static const std::vector<SectionSchema> sections = {
      {"run",
       true,
       {"name", "end_time", "output_interval", "cfl", "acceleration_cfl", "max_steps",
        "progress_interval", "energy_error_limit", "bounds_margin"},
       {"end_time", "output_interval"}},
      {"model",
       true,
       {"spacing", "symmetry", "smoothing_ratio", "kernel", "skin_ratio"},
       {"spacing"}},
      {"sph",
       false,
       {"viscosity_alpha", "viscosity_beta", "artificial_stress", "artificial_stress_epsilon",
        "artificial_stress_exponent", "artificial_stress_mean", "gradient_correction", "correction_min_determinant",
        "density", "energy", "integrator", "viscosity_speed"},
       {}},
      {"contact", false, {"stiffness", "distance_ratio", "damping"}, {}},
      {"projectile",
       true,
       {"shape", "diameter", "velocity", "material", "gap"},
       {"diameter", "velocity", "material"}},
      {"target", true, {"shape", "size", "material", "fixed_edge_width"}, {"size", "material"}},
      {"laminate",
       false,
       {"layup", "ply_thickness", "ply_material", "interlayer_material", "interlayers", "damage",
        "nonlinear_shear", "delamination_strengths", "delamination_compression",
        "matrix_degrades_e3_g13", "delamination_opens", "failure_stress",
        "failed_ply_compression_only"},
       {"layup", "ply_thickness"}},
      {"output", false, {"vtk", "history", "maps", "map_times", "deformed_maps"}, {}},
      {"checkpoint", false, {"interval_steps", "interval_wall", "keep", "on_interrupt"}, {}},
      {"materials", false, {}, {}},
  };
  return sections;
}

const std::vector<std::string_view> isotropic_keys = {
    "shear_modulus", "eos", "bulk_modulus", "sound_speed", "gruneisen", "hugoniot_slope"};
const std::vector<std::string_view> orthotropic_keys = {
    "e1", "e2", "g12", "g23", "nu12", "nu23", "damage",
    "fiber_tension_strength", "fiber_compression_strength", "transverse_tension_strength",
    "transverse_compression_strength", "fiber_shear_strength", "longitudinal_shear_strength",
    "transverse_shear_strength", "tension_strength", "compression_strength", "shear_strength",
    "fiber_tension_degradation", "fiber_compression_degradation", "matrix_cracking_degradation",
    "matrix_crushing_degradation", "delamination_degradation"};
const std::vector<std::string_view> material_keys = [] {
  std::vector<std::string_view> keys = {"base", "description", "density", "model",
                                        "youngs_modulus", "poisson_ratio"};
  keys.insert(keys.end(), isotropic_keys.begin(), isotropic_keys.end());
  keys.insert(keys.end(), orthotropic_keys.begin(), orthotropic_keys.end());
  return keys;
}();
const std::vector<std::string_view> linear_eos_keys = {"bulk_modulus"};
const std::vector<std::string_view> mie_gruneisen_keys = {"sound_speed", "gruneisen",
                                                          "hugoniot_slope"};

bool contains(const std::vector<std::string_view>& list, std::string_view s) {
  return std::find(list.begin(), list.end(), s) != list.end();
}

// ---------------------------------------------------------------------------
// Suggestions for misspelt names.

/// Optimal-string-alignment distance, case-insensitive: a swap of two
/// neighbouring letters ("modle") costs one edit, as people make that typo.
std::size_t edit_distance(std::string_view a, std::string_view b) {
  auto lower = [](char c) {
    return static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  };
  std::vector<std::vector<std::size_t>> d(a.size() + 1, std::vector<std::size_t>(b.size() + 1));
  for (std::size_t i = 0; i <= a.size(); ++i) d[i][0] = i;
  for (std::size_t j = 0; j <= b.size(); ++j) d[0][j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    for (std::size_t j = 1; j <= b.size(); ++j) {
      std::size_t cost = lower(a[i - 1]) == lower(b[j - 1]) ? 0 : 1;
      d[i][j] = std::min({d[i - 1][j] + 1, d[i][j - 1] + 1, d[i - 1][j - 1] + cost});
      if (i > 1 && j > 1 && lower(a[i - 1]) == lower(b[j - 2]) &&
          lower(a[i - 2]) == lower(b[j - 1]))
        d[i][j] = std::min(d[i][j], d[i - 2][j - 2] + 1);
    }
  }
  return d[a.size()][b.size()];
}

/// The candidate nearest to `word`, if it is near enough to be a typo of it.
template <class Strings>
std::optional<std::string> closest(std::string_view word, const Strings& candidates) {
  const std::size_t limit = std::clamp<std::size_t>(word.size() / 3, 1, 3);
  std::optional<std::string> best;
  std::size_t best_distance = limit + 1;
  for (const auto& c : candidates) {
    std::string_view candidate = c;
    // The length difference bounds the distance from below; skipping saves
    // the quadratic table for long garbage keys.
    if (std::max(word.size(), candidate.size()) - std::min(word.size(), candidate.size()) > limit)
      continue;
    std::size_t d = edit_distance(word, candidate);
    if (d < best_distance) {
      best_distance = d;
      best = std::string(c);
    }
  }
  return best;
}

/// `"a", "b" or "c"`.
template <class Strings>
std::string quoted_list(const Strings& names, std::string_view last_joint = " or ") {
  std::string out;
  std::size_t i = 0;
  for (const auto& n : names) {
    if (i > 0) out += (i + 1 == std::size(names)) ? std::string(last_joint) : std::string(", ");
    out += fmt::format("\"{}\"", n);
    ++i;
  }
  return out;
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
// Where a message points: the file, and --set when the key came from there.

class Context {
 public:
  explicit Context(std::string source) : source_(std::move(source)) {}

  const std::string& source() const { return source_; }
  void note_override(std::string key, std::string text) {
    overrides_.emplace_back(std::move(key), std::move(text));
  }
  /// " (from --set k=v)" when `key`, a table above it or one below it was set
  /// on the command line, so that people look there rather than in the file.
  std::string origin(std::string_view key) const {
    for (const auto& [k, text] : overrides_) {
      std::string_view set = k;
      bool related = key == set || (key.starts_with(set) && key[set.size()] == '.') ||
                     (set.starts_with(key) && set[key.size()] == '.');
      if (related) return fmt::format(" (from --set {})", text);
    }
    return "";
  }
  [[noreturn]] void fail(std::string_view message) const {
    throw InputError(fmt::format("{}: {}", source_, message));
  }
  [[noreturn]] void fail_at(std::string_view key, std::string_view message) const {
    throw InputError(fmt::format("{}: {}: {}{}", source_, key, message, origin(key)));
  }

 private:
  std::string source_;
  std::vector<std::pair<std::string, std::string>> overrides_;
};

/// The TOML value as a message shows it: `an integer (3)`, `a string ("abc")`.
std::string describe_value(const toml::node& n) {
  if (auto s = n.as_string()) return fmt::format("a string (\"{}\")", s->get());
  if (auto i = n.as_integer()) return fmt::format("an integer ({})", i->get());
  if (auto f = n.as_floating_point()) return fmt::format("a number ({})", f->get());
  if (auto b = n.as_boolean()) return fmt::format("a boolean ({})", b->get());
  if (auto a = n.as_array())
    return fmt::format("an array of {} value{}", a->size(), a->size() == 1 ? "" : "s");
  if (n.is_table()) return "a table";
  return "a date or time";
}

// ---------------------------------------------------------------------------
// Allowed ranges, written in messages as relations: "0 < cfl <= 1".

struct Range {
  double low = -infinity;
  double high = infinity;
  bool low_open = false;
  bool high_open = false;

  bool contains(double v) const {
    return (low_open ? v > low : v >= low) && (high_open ? v < high : v <= high);
  }
  std::string relation(std::string_view name, Dimension d) const {
    auto bound = [d](double b) {
      return b == 0.0 || d == Dimension::dimensionless ? fmt::format("{}", b)
                                                       : format_quantity(b, d);
    };
    const bool has_low = std::isfinite(low), has_high = std::isfinite(high);
    if (has_low && has_high)
      return fmt::format("{} {} {} {} {}", bound(low), low_open ? "<" : "<=", name,
                         high_open ? "<" : "<=", bound(high));
    if (has_low) return fmt::format("{} {} {}", name, low_open ? ">" : ">=", bound(low));
    if (has_high) return fmt::format("{} {} {}", name, high_open ? "<" : "<=", bound(high));
    return std::string(name);
  }
};

constexpr Range positive{.low = 0.0, .low_open = true};
constexpr Range non_negative{.low = 0.0};
constexpr Range closed(double low, double high) { return {.low = low, .high = high}; }

// ---------------------------------------------------------------------------
// One table of the case file, read key by key.

class Section {
 public:
  Section(const Context& ctx, const toml::table* table, std::string path)
      : ctx_(ctx), table_(table), path_(std::move(path)) {}

  std::string key(std::string_view k) const { return fmt::format("{}.{}", path_, k); }
  const toml::node* node(std::string_view k) const { return table_ ? table_->get(k) : nullptr; }
  bool has(std::string_view k) const { return node(k) != nullptr; }

  [[noreturn]] void missing(std::string_view k, std::string_view note) const {
    ctx_.fail(fmt::format("missing required key \"{}\"{}", key(k), note));
  }

  /// A quantity checked against its range; `full_key` and `name` (the name in
  /// the range's relation) are separate so that array elements read well.
  double quantity(const toml::node& n, const std::string& full_key, std::string_view name,
                  Dimension d, Range r) const {
    double v = 0.0;
    try {
      v = parse_quantity(n, d, fmt::format("{}: {}", ctx_.source(), full_key));
    } catch (const InputError& e) {
      auto origin = ctx_.origin(full_key);
      if (origin.empty()) throw;
      throw InputError(e.what() + origin);
    }
    if (!r.contains(v)) {
      auto shown =
          n.is_string() ? fmt::format("\"{}\"", n.as_string()->get()) : fmt::format("{}", v);
      ctx_.fail_at(full_key,
                   fmt::format("{} is out of range; expected {}", shown, r.relation(name, d)));
    }
    return v;
  }

  std::optional<double> number(std::string_view k, Dimension d, Range r) const {
    auto* n = node(k);
    if (!n) return std::nullopt;
    return quantity(*n, key(k), k, d, r);
  }
  double required_number(std::string_view k, Dimension d, Range r) const {
    if (auto v = number(k, d, r)) return *v;
    missing(k, fmt::format(" ({})", expected_form(d)));
  }

  std::optional<long> integer(std::string_view k, Range r) const {
    auto* n = node(k);
    if (!n) return std::nullopt;
    double v = 0.0;
    if (auto i = n->as_integer()) {
      v = static_cast<double>(i->get());
    } else if (auto f = n->as_floating_point();
               f && std::isfinite(f->get()) && std::floor(f->get()) == f->get()) {
      // --set run.max_steps=1e6 arrives as a float; a whole one is meant as an integer.
      v = f->get();
    } else {
      ctx_.fail_at(key(k), fmt::format("expected a whole number, got {}", describe_value(*n)));
    }
    if (!r.contains(v) || std::abs(v) > 9.0e18)
      ctx_.fail_at(key(k), fmt::format("{} is out of range; expected {}", v,
                                       r.relation(k, Dimension::dimensionless)));
    return static_cast<long>(v);
  }

  std::optional<bool> boolean(std::string_view k) const {
    auto* n = node(k);
    if (!n) return std::nullopt;
    if (auto b = n->as_boolean()) return b->get();
    ctx_.fail_at(key(k), fmt::format("expected true or false, got {}", describe_value(*n)));
  }

  /// Names must not be empty; free text such as a description may.
  std::optional<std::string> string(std::string_view k, bool may_be_empty = false) const {
    auto* n = node(k);
    if (!n) return std::nullopt;
    auto s = n->as_string();
    if (!s) ctx_.fail_at(key(k), fmt::format("expected a string, got {}", describe_value(*n)));
    if (s->get().empty() && !may_be_empty) ctx_.fail_at(key(k), "expected a non-empty string");
    return s->get();
  }
  std::string required_string(std::string_view k, std::string_view note) const {
    if (auto s = string(k)) return *s;
    missing(k, note);
  }

  /// The index of the value among `names`.
  std::optional<std::size_t> choice(std::string_view k,
                                    const std::vector<std::string>& names) const {
    auto s = string(k);
    if (!s) return std::nullopt;
    auto it = std::find(names.begin(), names.end(), *s);
    if (it != names.end()) return static_cast<std::size_t>(it - names.begin());
    std::string hint;
    if (auto near = closest(*s, names)) hint = fmt::format(" (did you mean \"{}\"?)", *near);
    ctx_.fail_at(key(k), fmt::format("\"{}\" is not {}{}", *s,
                                     names.size() == 1 ? "allowed; expected \"" + names[0] + "\""
                                                       : "one of " + quoted_list(names),
                                     hint));
  }
  /// An enum whose names are case.hpp's to_string of each value.
  template <class E>
  std::optional<E> enumeration(std::string_view k, std::initializer_list<E> values) const {
    std::vector<std::string> names;
    for (auto v : values) names.push_back(to_string(v));
    if (auto i = choice(k, names)) return *(values.begin() + *i);
    return std::nullopt;
  }

 private:
  const Context& ctx_;
  const toml::table* table_;
  std::string path_;
};

template <class T>
void assign(T& target, const std::optional<T>& value) {
  if (value) target = *value;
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

// ---------------------------------------------------------------------------
// Sections.

// Why `name` is not a plain file name (empty when it is): run.name names the
// default output folder out/<run.name>, which must not lie outside out/.
std::string unsafe_file_name(const std::string& name) {
  if (name.empty()) return "is empty";
  if (name == "." || name == "..") return "is a folder reference";
  if (name.front() == '.') return "starts with a dot";
  for (const char ch : name) {
    if (ch == '/') return "contains a path separator";
    if (static_cast<unsigned char>(ch) < 0x20 || ch == 0x7f) return "contains a control character";
  }
  return "";
}

void read_run(const Section& s, RunSettings& run) {
  assign(run.name, s.string("name"));
  run.end_time = s.required_number("end_time", Dimension::time, positive);
  run.output_interval = s.required_number("output_interval", Dimension::time, positive);
  // Above 1 the explicit step is unstable; allowed up to 10 so that the
  // instability diagnosis can be exercised on purpose (docs/case-format.md).
  assign(run.cfl,
         s.number("cfl", Dimension::dimensionless, {.low = 0.0, .high = 10.0, .low_open = true}));
  assign(run.acceleration_cfl,
         s.number("acceleration_cfl", Dimension::dimensionless, non_negative));
  assign(run.max_steps, s.integer("max_steps", non_negative));
  assign(run.progress_interval, s.number("progress_interval", Dimension::time, non_negative));
  assign(run.energy_error_limit,
         s.number("energy_error_limit", Dimension::dimensionless, non_negative));
  assign(run.bounds_margin, s.number("bounds_margin", Dimension::length, non_negative));
}

void read_checkpoint(const Section& s, CheckpointSettings& checkpoint) {
  assign(checkpoint.interval_steps, s.integer("interval_steps", non_negative));
  assign(checkpoint.interval_wall, s.number("interval_wall", Dimension::time, non_negative));
  assign(checkpoint.keep, s.integer("keep", {.low = 1.0}));
  assign(checkpoint.on_interrupt, s.boolean("on_interrupt"));
}

void read_model(const Section& s, ModelSettings& model) {
  model.spacing = s.required_number("spacing", Dimension::length, positive);
  assign(model.symmetry,
         s.enumeration("symmetry", {Symmetry::quarter, Symmetry::half, Symmetry::full}));
  assign(model.smoothing_ratio,
         s.number("smoothing_ratio", Dimension::dimensionless, closed(1.0, 2.0)));
  assign(model.kernel,
         s.enumeration("kernel", {KernelKind::cubic_spline, KernelKind::wendland_c2}));
  assign(model.skin_ratio, s.number("skin_ratio", Dimension::dimensionless, closed(0.0, 1.0)));
}

void read_sph(const Section& s, SphSettings& sph) {
  const auto plain = Dimension::dimensionless;
  assign(sph.viscosity_alpha, s.number("viscosity_alpha", plain, non_negative));
  assign(sph.viscosity_beta, s.number("viscosity_beta", plain, non_negative));
  assign(sph.artificial_stress, s.boolean("artificial_stress"));
  assign(sph.artificial_stress_epsilon, s.number("artificial_stress_epsilon", plain, non_negative));
  assign(sph.artificial_stress_exponent, s.number("artificial_stress_exponent", plain, positive));
  assign(sph.artificial_stress_mean, s.enumeration("artificial_stress_mean", {ArtificialStressMean::particle,
                                                                             ArtificialStressMean::none}));
  assign(sph.gradient_correction, s.boolean("gradient_correction"));
  assign(sph.correction_min_determinant, s.number("correction_min_determinant", plain, positive));
  assign(sph.density,
         s.enumeration("density", {DensityForm::velocity_gradient, DensityForm::continuity}));
  assign(sph.energy, s.enumeration("energy", {EnergyForm::pair, EnergyForm::strain_rate}));
  assign(sph.viscosity_speed,
         s.enumeration("viscosity_speed", {ViscositySpeed::directional, ViscositySpeed::largest}));
  assign(sph.integrator, s.enumeration("integrator", {Integrator::leapfrog}));
}

void read_contact(const Section& s, ContactSettings& contact) {
  assign(contact.stiffness, s.number("stiffness", Dimension::dimensionless, positive));
  assign(contact.distance_ratio,
         s.number("distance_ratio", Dimension::dimensionless, closed(0.5, 2.0)));
  assign(contact.damping, s.number("damping", Dimension::dimensionless, closed(0.0, 1.0)));
}

constexpr std::string_view material_note =
    " (a material name: one of [materials] or of the library)";

void read_projectile(const Section& s, ProjectileSpec& p) {
  if (s.choice("shape", {"sphere"})) p.shape = "sphere";
  p.diameter = s.required_number("diameter", Dimension::length, positive);
  p.velocity = s.required_number("velocity", Dimension::velocity, positive);
  p.material = s.required_string("material", material_note);
  // Any finite length: a negative one is refused by check_case, whose message
  // says why (the ball would start inside the plate).
  assign(p.gap, s.number("gap", Dimension::length, Range{}));
}

void read_target(const Context& ctx, const Section& s, TargetSpec& t) {
  if (s.choice("shape", {"plate"})) t.shape = "plate";
  constexpr std::string_view form =
      "an array of 3 lengths, the whole plate's x, y and z, "
      "such as [\"18 mm\", \"18 mm\", \"1.6 mm\"]";
  auto* n = s.node("size");
  if (!n) s.missing("size", fmt::format(" ({})", form));
  auto* array = n->as_array();
  if (!array || array->size() != 3)
    ctx.fail_at(s.key("size"), fmt::format("expected {}, got {}", form, describe_value(*n)));
  for (std::size_t i = 0; i < 3; ++i) {
    auto element = fmt::format("{}[{}]", s.key("size"), i);
    t.size[i] = s.quantity(*array->get(i), element, fmt::format("size[{}]", i), Dimension::length,
                           positive);
  }
  assign(t.material, s.string("material"));
  assign(t.fixed_edge_width, s.number("fixed_edge_width", Dimension::length, non_negative));
}

// [laminate] (docs/physics.md 1, 4.1, 4.2, 5). The lay-up itself is parsed and
// planned when the model is built (geometry/laminate), with this key in its messages.
void read_laminate(const Section& s, LaminateSpec& l) {
  l.layup = s.required_string("layup", " (a lay-up such as \"[0_4/90_4]s\")");
  l.ply_thickness = s.required_number("ply_thickness", Dimension::length, positive);
  assign(l.ply_material, s.string("ply_material"));
  assign(l.interlayer_material, s.string("interlayer_material"));
  assign(l.interlayers, s.enumeration("interlayers", {InterlayerPlacement::between_angles,
                                                      InterlayerPlacement::every_interface}));
  assign(l.damage, s.boolean("damage"));
  assign(l.nonlinear_shear, s.boolean("nonlinear_shear"));
  assign(l.delamination_strengths,
         s.enumeration("delamination_strengths",
                       {DelaminationStrengths::interlayer, DelaminationStrengths::ply}));
  assign(l.delamination_compression, s.boolean("delamination_compression"));
  assign(l.matrix_degrades_e3_g13, s.boolean("matrix_degrades_e3_g13"));
  assign(l.delamination_opens, s.boolean("delamination_opens"));
  assign(l.failure_stress,
         s.enumeration("failure_stress", {FailureStress::particle, FailureStress::kernel_average}));
  assign(l.failed_ply_compression_only, s.boolean("failed_ply_compression_only"));
}

void read_output(const Context& ctx, const Section& s, OutputSettings& output) {
  assign(output.vtk, s.boolean("vtk"));
  assign(output.history, s.boolean("history"));
  assign(output.maps, s.boolean("maps"));
  assign(output.deformed_maps, s.boolean("deformed_maps"));
  if (auto* n = s.node("map_times")) {
    auto* array = n->as_array();
    if (!array)
      ctx.fail_at(s.key("map_times"),
                  fmt::format("expected an array of times after contact such as [\"0.4 us\", "
                              "\"0.8 us\"], got {}", describe_value(*n)));
    output.map_times.clear();
    for (std::size_t i = 0; i < array->size(); ++i)
      output.map_times.push_back(s.quantity(*array->get(i), fmt::format("{}[{}]", s.key("map_times"), i),
                                            fmt::format("map_times[{}]", i), Dimension::time,
                                            non_negative));
  }
}

// ---------------------------------------------------------------------------
// Materials (docs/physics.md 4.3).

// The orthotropic keys of a material (docs/physics.md 4.1, 4.2, 5): elastic
// constants (or youngs_modulus and poisson_ratio for an isotropic layer that is
// computed like the plies), the damage role, strengths and degradation.
void read_orthotropic(const Context& ctx, const Section& s, MaterialSpec& m, bool have_base,
                      const std::string& base_hint) {
  OrthotropicSpec& e = m.elastic;
  auto youngs = s.number("youngs_modulus", Dimension::pressure, positive);
  auto poisson = s.number("poisson_ratio", Dimension::dimensionless,
                          {.low = -1.0, .high = 0.5, .low_open = true, .high_open = true});
  if (youngs.has_value() != poisson.has_value())
    s.missing(youngs ? "poisson_ratio" : "youngs_modulus", " (youngs_modulus and poisson_ratio go together)");
  if (youngs) {
    for (auto k : {"e1", "e2", "g12", "g23", "nu12", "nu23"})
      if (s.has(k))
        ctx.fail_at(s.key(k), "give either youngs_modulus and poisson_ratio or e1 ... nu23, not both");
    // An isotropic layer in the orthotropic model: E1 = E2, G = E / (2 (1 + nu)).
    e = {.e1 = *youngs, .e2 = *youngs, .g12 = *youngs / (2.0 * (1.0 + *poisson)),
         .g23 = *youngs / (2.0 * (1.0 + *poisson)), .nu12 = *poisson, .nu23 = *poisson};
  } else {
    const Range ratio{.low = -1.0, .high = 1.0, .low_open = true, .high_open = true};
    const std::pair<const char*, double*> moduli[] = {
        {"e1", &e.e1}, {"e2", &e.e2}, {"g12", &e.g12}, {"g23", &e.g23}};
    for (auto [k, target] : moduli) {
      if (auto v = s.number(k, Dimension::pressure, positive)) *target = *v;
      else if (!have_base) s.missing(k, " (a modulus such as \"139 GPa\")" + base_hint);
    }
    const std::pair<const char*, double*> ratios[] = {{"nu12", &e.nu12}, {"nu23", &e.nu23}};
    for (auto [k, target] : ratios) {
      if (auto v = s.number(k, Dimension::dimensionless, ratio)) *target = *v;
      else if (!have_base) s.missing(k, " (a Poisson's ratio such as 0.25)" + base_hint);
    }
  }
  if (auto role = s.enumeration("damage", {DamageRole::none, DamageRole::ply, DamageRole::interlayer}))
    m.damage = *role;
  const std::pair<const char*, double*> strengths[] = {
      {"fiber_tension_strength", &m.ply_strengths.fiber_tension},
      {"fiber_compression_strength", &m.ply_strengths.fiber_compression},
      {"transverse_tension_strength", &m.ply_strengths.transverse_tension},
      {"transverse_compression_strength", &m.ply_strengths.transverse_compression},
      {"fiber_shear_strength", &m.ply_strengths.fiber_shear},
      {"longitudinal_shear_strength", &m.ply_strengths.longitudinal_shear},
      {"transverse_shear_strength", &m.ply_strengths.transverse_shear},
      {"tension_strength", &m.interlayer_strengths.tension},
      {"compression_strength", &m.interlayer_strengths.compression},
      {"shear_strength", &m.interlayer_strengths.shear}};
  for (auto [k, target] : strengths)
    if (auto v = s.number(k, Dimension::pressure, positive)) *target = *v;
  const std::pair<const char*, double*> factors[] = {
      {"fiber_tension_degradation", &m.degradation.fiber_tension},
      {"fiber_compression_degradation", &m.degradation.fiber_compression},
      {"matrix_cracking_degradation", &m.degradation.matrix_cracking},
      {"matrix_crushing_degradation", &m.degradation.matrix_crushing},
      {"delamination_degradation", &m.degradation.delamination}};
  for (auto [k, target] : factors)
    if (auto v = s.number(k, Dimension::dimensionless, closed(0.0, 1.0))) *target = *v;
  // A damage role needs its strengths: from the base or the case.
  const bool ply_ok = m.ply_strengths.fiber_tension > 0 && m.ply_strengths.fiber_compression > 0 &&
                      m.ply_strengths.transverse_tension > 0 &&
                      m.ply_strengths.transverse_compression > 0 &&
                      m.ply_strengths.fiber_shear > 0 && m.ply_strengths.longitudinal_shear > 0 &&
                      m.ply_strengths.transverse_shear > 0;
  const bool interlayer_ok = m.interlayer_strengths.tension > 0 &&
                             m.interlayer_strengths.compression > 0 &&
                             m.interlayer_strengths.shear > 0;
  if (m.damage == DamageRole::ply && !ply_ok)
    ctx.fail_at(s.key("damage"),
                "\"ply\" needs the seven ply strengths (fiber_tension_strength ... "
                "transverse_shear_strength, Table 3a) or a base that has them");
  if (m.damage == DamageRole::interlayer && !interlayer_ok)
    ctx.fail_at(s.key("damage"),
                "\"interlayer\" needs tension_strength, compression_strength and shear_strength "
                "(Table 3b) or a base that has them");
}

MaterialSpec read_material(const Context& ctx, const std::string& name, const toml::table& table) {
  const Section s(ctx, &table, "materials." + name);

  std::optional<MaterialSpec> base;
  if (auto b = s.string("base")) {
    base = library_material(*b);
    if (!base) {
      auto names = library_names();
      auto near = closest(*b, names);
      ctx.fail_at(s.key("base"), fmt::format("\"{}\" is not a library material; expected {}{}", *b,
                                             quoted_list(names),
                                             near ? " (did you mean \"" + *near + "\"?)" : ""));
    }
  }
  MaterialSpec m = base.value_or(MaterialSpec{});
  m.name = name;
  // Without a base every value is needed; a library name suggests the user
  // meant to change a library material.
  const std::string base_hint =
      !base && library_material(name)
          ? fmt::format("; to start from the library's values, add base = \"{}\"", name)
          : "";

  if (auto rho = s.number("density", Dimension::density, positive))
    m.density = *rho;
  else if (!base)
    s.missing("density", fmt::format(" ({}){}", expected_form(Dimension::density), base_hint));

  if (auto model = s.enumeration("model", {MaterialModel::isotropic, MaterialModel::orthotropic}))
    m.model = *model;
  const auto& foreign_keys = m.model == MaterialModel::isotropic ? orthotropic_keys : isotropic_keys;
  for (auto k : foreign_keys)
    if (s.has(k))
      ctx.fail_at(s.key(k), fmt::format("does not apply to model = \"{}\"", to_string(m.model)));
  // Values of the other model stay at their defaults, so that a written case
  // reads back to the same material.
  if (m.model == MaterialModel::orthotropic) {
    m.shear_modulus = 0.0;
    m.eos = LinearEos{};
  } else {
    const MaterialSpec blank;
    m.elastic = blank.elastic;
    m.damage = blank.damage;
    m.ply_strengths = blank.ply_strengths;
    m.interlayer_strengths = blank.interlayer_strengths;
    m.degradation = blank.degradation;
  }
  if (m.model == MaterialModel::orthotropic) {
    read_orthotropic(ctx, s, m, base.has_value() && base->model == MaterialModel::orthotropic,
                     base_hint);
    if (auto d = s.string("description", true)) m.description = *d;
    return m;
  }

  auto shear = s.number("shear_modulus", Dimension::pressure, non_negative);
  auto youngs = s.number("youngs_modulus", Dimension::pressure, positive);
  auto poisson = s.number("poisson_ratio", Dimension::dimensionless,
                          {.low = -1.0, .high = 0.5, .low_open = true, .high_open = true});
  if (shear && (youngs || poisson))
    ctx.fail_at(s.key("shear_modulus"),
                "give either shear_modulus or youngs_modulus and poisson_ratio, not both");
  if (youngs && !poisson) s.missing("poisson_ratio", " (youngs_modulus needs it)");
  if (poisson && !youngs) s.missing("youngs_modulus", " (poisson_ratio needs it)");
  if (shear)
    m.shear_modulus = *shear;
  else if (youngs)
    m.shear_modulus = *youngs / (2.0 * (1.0 + *poisson));  // isotropic: G = E / (2 (1 + nu))
  else if (!base)
    s.missing("shear_modulus",
              " (a pressure such as \"81 GPa\"; or give youngs_modulus and "
              "poisson_ratio)" +
                  base_hint);

  const std::vector<std::string> eos_names = {"linear", "mie_gruneisen"};
  auto chosen = s.choice("eos", eos_names);
  if (!chosen && !base) s.missing("eos", " (\"linear\" or \"mie_gruneisen\")" + base_hint);
  const std::size_t kind = chosen ? *chosen : m.eos.index();
  // The base's EOS values are the starting point only if the EOS stays the same.
  const bool keep = base && base->eos.index() == kind;
  const auto& foreign = kind == 0 ? mie_gruneisen_keys : linear_eos_keys;
  for (auto k : foreign)
    if (s.has(k))
      ctx.fail_at(s.key(k),
                  fmt::format("applies to eos = \"{}\", but this material's eos is \"{}\"",
                              eos_names[1 - kind], eos_names[kind]));

  if (kind == 0) {
    LinearEos eos = keep ? std::get<LinearEos>(base->eos) : LinearEos{};
    auto bulk = s.number("bulk_modulus", Dimension::pressure, positive);
    if (bulk && youngs)
      ctx.fail_at(s.key("bulk_modulus"),
                  "is derived from youngs_modulus and poisson_ratio; give one or the other");
    if (bulk)
      eos.bulk_modulus = *bulk;
    else if (youngs)
      eos.bulk_modulus = *youngs / (3.0 * (1.0 - 2.0 * *poisson));  // K = E / (3 (1 - 2 nu))
    else if (!keep)
      s.missing("bulk_modulus",
                " (a pressure such as \"160 GPa\"; or give youngs_modulus and "
                "poisson_ratio)");
    m.eos = eos;
  } else {
    MieGruneisenEos eos = keep ? std::get<MieGruneisenEos>(base->eos) : MieGruneisenEos{};
    auto read = [&](std::string_view k, Dimension d, Range r, double& target) {
      if (auto v = s.number(k, d, r))
        target = *v;
      else if (!keep)
        s.missing(k, fmt::format(" ({}; needed by eos = \"mie_gruneisen\")", expected_form(d)));
    };
    read("sound_speed", Dimension::velocity, positive, eos.sound_speed);
    read("gruneisen", Dimension::dimensionless, non_negative, eos.gruneisen);
    read("hugoniot_slope", Dimension::dimensionless, non_negative, eos.hugoniot_slope);
    m.eos = eos;
  }

  if (auto d = s.string("description", true)) {
    m.description = *d;
  } else if (base) {
    // Keep the base's source, and say what the case changed.
    std::vector<std::string> changed;
    for (auto&& [k, _] : table)
      if (k.str() != "base") changed.emplace_back(k.str());
    if (!changed.empty())
      m.description =
          fmt::format("{}; changed in the case: {}", base->description, fmt::join(changed, ", "));
  }
  return m;
}

// ---------------------------------------------------------------------------
// Structure, before toml++ sees the text (both found by fuzz/).
//
// toml++ limits nested arrays and inline tables (256) but not tables nested by
// dotted keys, and it walks the finished tree recursively (update_region_ends,
// the destructors): a header such as [a.a.a....] with some 100,000 parts
// overflowed the stack. A case file nests 4 levels at most
// (materials.NAME.key, an array in it), so text nested deeper than this is
// refused with its line before it is parsed.
//
// toml++ 3.3 also assumes (TOML_ASSERT_ASSUME, __builtin_assume in a release
// build) that a table header's name starts with a key character or a quote,
// and that no "}" stands where an array expects a value; "[#", "[=", "[1, }]"
// break those assumptions, so such text is refused here.
constexpr std::size_t max_nesting = 64;

struct StructureProblem {
  std::size_t line;
  std::size_t depth;  ///< nesting depth reached, when that is the problem
  std::string_view syntax;  ///< else the syntax error, for the message
};

/// The first place where `text` nests keys, tables, arrays or inline tables
/// more than max_nesting deep, has a table header that does not start with a
/// name, or closes an array with "}" or an inline table with "]". A small TOML scanner: it tracks strings, comments, headers, keys
/// and value brackets, and stops quietly at anything malformed that toml++
/// reports safely.
std::optional<StructureProblem> structure_problem(std::string_view text) {
  std::size_t i = 0, line = 1;
  std::size_t table_depth = 0;  // of the table that the last header opened
  struct Open {
    char kind;          // '[' array or '{' inline table
    std::size_t depth;  // of the container itself
  };
  std::vector<Open> open;
  bool expect_key = true;     // at a line start outside values, or after '{' / ',' in one
  bool after_equals = false;  // the next value belongs to the key just read
  std::size_t value_depth = 0;
  const auto bare = [](char c) {
    return std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-';
  };
  const auto skip_blank = [&] {
    while (i < text.size() && (text[i] == ' ' || text[i] == '\t')) ++i;
  };
  // A quoted string starting at i (a key or a value); false when unterminated.
  const auto skip_string = [&]() -> bool {
    const char q = text[i];
    const bool multi = text.substr(i, 3) == std::string_view(q == '"' ? "\"\"\"" : "'''");
    i += multi ? 3 : 1;
    while (i < text.size()) {
      const char c = text[i];
      if (c == '\\' && q == '"') {
        if (i + 1 < text.size() && text[i + 1] == '\n') ++line;  // a line-ending backslash
        i += 2;
        continue;
      }
      if (c == '\n') {
        if (!multi) return false;
        ++line;
      }
      if (c == q && (!multi || text.substr(i, 3) == std::string_view(q == '"' ? "\"\"\"" : "'''"))) {
        i += multi ? 3 : 1;
        // A closing run may be followed by up to two more quotes that belong to the string.
        while (multi && i < text.size() && text[i] == q) ++i;
        return true;
      }
      ++i;
    }
    return false;
  };
  // A dotted key starting at i: its number of parts, 0 when malformed.
  const auto key_parts = [&]() -> std::size_t {
    std::size_t parts = 0;
    for (;;) {
      skip_blank();
      if (i >= text.size()) return 0;
      if (text[i] == '"' || text[i] == '\'') {
        if (!skip_string()) return 0;
      } else if (bare(text[i])) {
        while (i < text.size() && bare(text[i])) ++i;
      } else {
        return 0;
      }
      ++parts;
      skip_blank();
      if (i < text.size() && text[i] == '.') {
        ++i;
        continue;
      }
      return parts;
    }
  };
  const auto container_depth = [&] { return open.empty() ? table_depth : open.back().depth; };

  while (i < text.size()) {
    const char c = text[i];
    if (c == ' ' || c == '\t' || c == '\r') {
      ++i;
    } else if (c == '\n') {
      ++i;
      ++line;
      if (open.empty()) expect_key = true;
    } else if (c == '#') {
      while (i < text.size() && text[i] != '\n') ++i;
    } else if (expect_key && open.empty() && c == '[') {
      // A table header [a.b] or an array-of-tables header [[a.b]].
      ++i;
      const bool array_of_tables = i < text.size() && text[i] == '[';
      if (array_of_tables) ++i;
      skip_blank();
      if (i < text.size() && !bare(text[i]) && text[i] != '"' && text[i] != '\'' && text[i] != ']')
        return StructureProblem{line, 0,
                                "a table header needs a name after \"[\", such as [run] or "
                                "[materials.ball]"};
      const std::size_t parts = key_parts();
      if (parts == 0) return std::nullopt;
      table_depth = parts + (array_of_tables ? 1 : 0);
      if (table_depth > max_nesting) return StructureProblem{line, table_depth, {}};
      while (i < text.size() && text[i] == ']') ++i;
    } else if (expect_key && (open.empty() || open.back().kind == '{')) {
      if (open.size() && c == '}') {  // an empty inline table
        open.pop_back();
        ++i;
        expect_key = false;
        continue;
      }
      const std::size_t parts = key_parts();
      if (parts == 0) return std::nullopt;
      value_depth = container_depth() + parts;
      if (value_depth > max_nesting) return StructureProblem{line, value_depth, {}};
      skip_blank();
      if (i >= text.size() || text[i] != '=') return std::nullopt;
      ++i;
      expect_key = false;
      after_equals = true;
    } else if (c == '"' || c == '\'') {
      if (!skip_string()) return std::nullopt;
      after_equals = false;
    } else if (c == '[' || c == '{') {
      const std::size_t depth = after_equals ? value_depth : container_depth() + 1;
      if (depth > max_nesting) return StructureProblem{line, depth, {}};
      open.push_back({c, depth});
      ++i;
      after_equals = false;
      expect_key = c == '{';
    } else if (c == ']' || c == '}') {
      if (open.empty()) return std::nullopt;
      if ((c == '}') != (open.back().kind == '{'))
        return StructureProblem{line, 0,
                                c == '}' ? "\"}\" inside an array, which \"]\" closes"
                                         : "\"]\" inside an inline table, which \"}\" closes"};
      open.pop_back();
      ++i;
    } else if (c == ',') {
      ++i;
      expect_key = !open.empty() && open.back().kind == '{';
    } else {
      // No case value is a date or a time, and toml++ 3.3 asserts on some
      // malformed ones (a "T" not followed by a digit; found by fuzzing):
      // refuse 1979-05-27 and 07:32 before toml++ sees them.
      const auto digits = [&](std::size_t at, std::size_t count) {
        if (at + count > text.size()) return false;
        for (std::size_t k = 0; k < count; ++k)
          if (!std::isdigit(static_cast<unsigned char>(text[at + k]))) return false;
        return true;
      };
      const bool starts = i == 0 || !bare(text[i - 1]);
      if (starts && std::isdigit(static_cast<unsigned char>(c)) &&
          ((digits(i, 4) && i + 4 < text.size() && text[i + 4] == '-' && digits(i + 5, 2)) ||
           (digits(i, 2) && i + 2 < text.size() && text[i + 2] == ':')))
        return StructureProblem{line, 0,
                                "a date or time, which no case key takes (write numbers with "
                                "their unit in quotes, such as \"4 us\")"};
      ++i;  // part of a number, boolean or something toml++ will refuse
      after_equals = false;
    }
  }
  return std::nullopt;
}

// ---------------------------------------------------------------------------
// Characters beyond ASCII, before toml++ sees the text.
//
// toml++ 3.3's test for non-ASCII whitespace reaches __builtin_unreachable
// for most code points from U+00A1 to U+0499 (µ, ±, °, Greek and Cyrillic
// letters) and in two other ranges (found by fuzz/), and it applies that test
// wherever it looks for the end of a value or key, so even text it refuses
// can reach it. TOML 1.0 allows such characters only in strings and
// comments, so the text toml++ parses is made pure ASCII first: in a string
// each one becomes its \u escape (a literal string is rewritten as the basic
// string it stands for), in a comment a '?', and anywhere else it is refused
// with its line and column. Lines stay where they were.

struct Stray {
  std::size_t line, column;
  std::string what;  ///< the character as written and why it cannot stay
};

struct AsciiToml {
  std::string text;            ///< what toml++ parses
  std::optional<Stray> stray;  ///< set when the text cannot be made ASCII
};

AsciiToml ascii_toml(std::string_view text) {
  AsciiToml out;
  out.text.reserve(text.size());
  std::size_t line = 1, line_start = 0;
  const auto byte = [&](std::size_t k) { return static_cast<unsigned char>(text[k]); };
  // The code point of the UTF-8 sequence at i and its length; length 0 when
  // malformed (overlong, a surrogate, beyond U+10FFFF, cut short).
  const auto decode = [&](std::size_t i) -> std::pair<char32_t, std::size_t> {
    const unsigned char lead = byte(i);
    const std::size_t length = lead >= 0xF0 ? 4 : lead >= 0xE0 ? 3 : lead >= 0xC2 ? 2 : 0;
    if (length == 0 || lead > 0xF4 || i + length > text.size()) return {0, 0};
    char32_t cp = lead & (0xFF >> (length + 1));
    for (std::size_t k = 1; k < length; ++k) {
      if ((byte(i + k) & 0xC0) != 0x80) return {0, 0};
      cp = (cp << 6) | (byte(i + k) & 0x3F);
    }
    const bool overlong = (length == 3 && cp < 0x800) || (length == 4 && cp < 0x10000);
    if (overlong || cp > 0x10FFFF || (cp >= 0xD800 && cp <= 0xDFFF)) return {0, 0};
    return {cp, length};
  };
  // `escaping`: it follows a backslash of a basic string.
  const auto stray_at = [&](std::size_t i, bool escaping) {
    std::size_t column = 1;
    for (std::size_t k = line_start; k < i; ++k)
      if ((byte(k) & 0xC0) != 0x80) ++column;
    const auto [cp, length] = decode(i);
    const std::string shown = fmt::format("'{}'", text.substr(i, length));
    out.stray = Stray{
        line, column,
        length == 0 ? fmt::format("the byte 0x{:02X} is not UTF-8; a case file must be UTF-8 text",
                                  byte(i))
        : escaping  ? shown + " after a backslash, which makes no escape sequence"
                    : shown + " outside a quoted string; TOML allows characters beyond ASCII "
                              "only in strings and comments (write units in quotes, e.g. "
                              "\"4 µs\")"};
  };
  const auto escape = [](char32_t cp) {
    return cp <= 0xFFFF ? fmt::format("\\u{:04X}", static_cast<unsigned>(cp))
                        : fmt::format("\\U{:08X}", static_cast<unsigned>(cp));
  };

  for (std::size_t i = 0; i < text.size();) {
    const char c = text[i];
    if (c == '#') {
      for (; i < text.size() && text[i] != '\n'; ++i) {
        if (byte(i) < 0x80)
          out.text += text[i];
        else if ((byte(i) & 0xC0) != 0x80)
          out.text += '?';  // one per character; a comment's content means nothing here
      }
    } else if (c == '"' || c == '\'') {
      const std::string_view triple = c == '"' ? "\"\"\"" : "'''";
      const bool multi = text.substr(i, 3) == triple;
      const std::size_t open = multi ? 3 : 1;
      // The end first, so that a literal string can be rewritten whole.
      std::size_t j = i + open, end = std::string_view::npos;
      while (j < text.size()) {
        if (text[j] == '\\' && c == '"') {
          j += 2;
          continue;
        }
        if (text[j] == '\n' && !multi) break;
        if (text[j] == c && (!multi || text.substr(j, 3) == triple)) {
          end = j;
          if (multi) {
            // Up to two more quotes before the closing three belong to the string.
            std::size_t run = 0;
            while (j + run < text.size() && text[j + run] == c) ++run;
            end = j + std::min<std::size_t>(run, 5) - 3;
          }
          break;
        }
        ++j;
      }
      const bool terminated = end != std::string_view::npos;
      if (!terminated) end = std::min(j, text.size());  // toml++ reports it
      const std::string_view body = text.substr(i + open, end - (i + open));
      const bool ascii = std::all_of(body.begin(), body.end(),
                                     [](char b) { return static_cast<unsigned char>(b) < 0x80; });
      const bool rewrite = !ascii && c == '\'';
      const std::string quote = rewrite ? std::string(open, '"') : std::string(text.substr(i, open));
      out.text += quote;
      bool escaping = false;  // after a backslash of a basic string
      for (std::size_t k = i + open; k < end;) {
        const char b = text[k];
        if (byte(k) < 0x80) {
          if (b == '\n') {
            ++line;
            line_start = k + 1;
          }
          if (rewrite && (b == '\\' || b == '"')) out.text += '\\';
          escaping = c == '"' && b == '\\' && !escaping;
          out.text += b;
          ++k;
          continue;
        }
        const auto [cp, length] = decode(k);
        if (length == 0 || escaping) {
          stray_at(k, escaping);
          return out;
        }
        out.text += escape(cp);
        k += length;
      }
      if (terminated) out.text += quote;
      i = terminated ? end + open : end;
    } else if (c == '\n') {
      out.text += c;
      ++line;
      line_start = ++i;
    } else if (byte(i) >= 0x80) {
      stray_at(i, false);
      return out;
    } else {
      out.text += c;
      ++i;
    }
  }
  return out;
}

/// The case text as toml++ may parse it; refuses what cannot be made ASCII.
std::string checked_ascii(const Context& ctx, std::string_view text) {
  AsciiToml a = ascii_toml(text);
  if (a.stray)
    ctx.fail(fmt::format("TOML syntax error at line {}, column {}: {}", a.stray->line,
                         a.stray->column, a.stray->what));
  return std::move(a.text);
}

void check_text_structure(const Context& ctx, std::string_view text, std::string_view what) {
  const auto problem = structure_problem(text);
  if (!problem) return;
  if (!problem->syntax.empty())
    ctx.fail(fmt::format("{}TOML syntax error at line {}: {}", what, problem->line, problem->syntax));
  ctx.fail(fmt::format("{}line {}: nested {} levels deep (keys, tables, arrays and inline tables "
                       "together); a case file needs at most 4 and lamina reads at most {}",
                       what, problem->line, problem->depth, max_nesting));
}

// ---------------------------------------------------------------------------
// --set overrides.


bool is_bare_key(std::string_view s) {
  return !s.empty() && std::all_of(s.begin(), s.end(), [](char c) {
    return std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-';
  });
}

void apply_override(Context& ctx, toml::table& root, const std::string& text) {
  auto eq = text.find('=');
  auto key = trim(std::string_view(text).substr(0, eq));
  if (eq == std::string::npos || key.empty())
    ctx.fail(
        fmt::format("--set \"{}\": expected key=value, such as --set run.end_time=\"2 us\"", text));
  auto value_text = trim(std::string_view(text).substr(eq + 1));

  std::vector<std::string_view> parts;
  for (std::string_view rest = key;;) {
    auto dot = rest.find('.');
    parts.push_back(rest.substr(0, dot));
    if (dot == std::string_view::npos) break;
    rest.remove_prefix(dot + 1);
  }
  for (auto p : parts)
    if (!is_bare_key(p))
      ctx.fail(
          fmt::format("--set \"{}\": \"{}\" is not a dotted key such as run.end_time", text, key));

  if (parts.size() > max_nesting)
    ctx.fail(fmt::format("--set \"{}\": a key of {} parts; lamina reads at most {}", text.substr(0, 200),
                         parts.size(), max_nesting));

  // The value as TOML if it is one (2e-6, "2 us", true, [1, 2]), else a bare string.
  const std::string value_toml = fmt::format("value = {}", value_text);
  check_text_structure(ctx, value_toml, fmt::format("--set {}: ", key));
  toml::table parsed;
  // Text with characters beyond ASCII outside quotes is not TOML (and would
  // reach toml++'s bug, see above): a bare string such as 4 µs.
  if (AsciiToml ascii = ascii_toml(value_toml); !ascii.stray) {
    try {
      parsed = toml::parse(ascii.text);
    } catch (const toml::parse_error&) {
      parsed = toml::table{};
    }
  }
  if (parsed.size() != 1 || !parsed.contains("value"))
    parsed = toml::table{{"value", std::string(value_text)}};

  toml::table* table = &root;
  std::string path;
  for (std::size_t i = 0; i + 1 < parts.size(); ++i) {
    if (i) path += '.';
    path += parts[i];
    auto* n = table->get(parts[i]);
    if (!n) n = table->insert(parts[i], toml::table{}).first->second.as_table();
    if (!n->is_table())
      ctx.fail(fmt::format("--set \"{}\": \"{}\" is a value, not a table", text, path));
    table = n->as_table();
  }
  parsed["value"].node()->visit([&](auto&& v) { table->insert_or_assign(parts.back(), v); });
  ctx.note_override(std::string(key), text);
}

}  // namespace

Case parse_case(std::string_view toml_text, std::string source_name,
                const std::vector<std::string>& overrides) {
  Context ctx(source_name);
  const std::string ascii = checked_ascii(ctx, toml_text);
  check_text_structure(ctx, ascii, "");
  toml::table root;
  try {
    root = toml::parse(ascii, source_name);
  } catch (const toml::parse_error& e) {
    ctx.fail(fmt::format("TOML syntax error at line {}, column {}: {}", e.source().begin.line,
                         e.source().begin.column, e.description()));
  }
  for (const auto& o : overrides) apply_override(ctx, root, o);
  check_structure(ctx, root);

  auto section = [&](std::string_view name) {
    auto* n = root.get(name);
    return Section(ctx, n ? n->as_table() : nullptr, std::string(name));
  };
  Case c;
  c.source = source_name;
  auto stem = std::filesystem::path(source_name).stem().string();
  c.run.name = stem.empty() ? "case" : stem;
  read_run(section("run"), c.run);
  if (const std::string why = unsafe_file_name(c.run.name); !why.empty())
    ctx.fail_at("run.name", fmt::format("\"{}\" {}: expected a plain file name such as "
                                        "\"paper-600\" (it names the output folder out/<run.name>)",
                                        c.run.name, why));
  read_model(section("model"), c.model);
  read_sph(section("sph"), c.sph);
  read_contact(section("contact"), c.contact);
  read_projectile(section("projectile"), c.projectile);
  read_target(ctx, section("target"), c.target);
  read_output(ctx, section("output"), c.output);
  read_checkpoint(section("checkpoint"), c.checkpoint);
  if (root.get("laminate")) read_laminate(section("laminate"), c.laminate);
  // A laminated target takes its materials from [laminate]; a plain one needs target.material.
  if (c.laminate.present() && !c.target.material.empty())
    ctx.fail_at("target.material",
                "a laminated target takes its materials from [laminate] (ply_material, "
                "interlayer_material); remove target.material");
  if (!c.laminate.present() && c.target.material.empty())
    ctx.fail("missing required key \"target.material\" (a material name: one of [materials] or of "
             "the library; or describe a laminate in [laminate])");
  if (auto* materials = root.get_as<toml::table>("materials"))
    for (auto&& [name, n] : *materials)
      c.materials[std::string(name.str())] =
          read_material(ctx, std::string(name.str()), *n.as_table());

  // The resolved case carries the library materials it uses too, so that it
  // is complete on its own and writes back (setup/case_writer) to the same Case.
  std::vector<std::pair<std::string, const char*>> used = {
      {c.projectile.material, "projectile.material"}};
  if (!c.target.material.empty()) used.emplace_back(c.target.material, "target.material");
  if (c.laminate.present()) {
    used.emplace_back(c.laminate.ply_material, "laminate.ply_material");
    used.emplace_back(c.laminate.interlayer_material, "laminate.interlayer_material");
  }
  for (const auto& [material, key] : used) {
    try {
      c.materials.emplace(material, resolve_material(c, material, key));
    } catch (const InputError& e) {
      auto names = library_names();
      for (const auto& [name, _] : c.materials) names.push_back(name);
      auto near = closest(material, names);
      throw InputError(fmt::format(
          "{}{}{}", e.what(), near ? " (did you mean \"" + *near + "\"?)" : "", ctx.origin(key)));
    }
  }
  // The checks of the whole case (setup/case_checks): here, so that every command
  // refuses the same cases before it allocates or writes anything.
  check_case(c, {.memory = std::nullopt,
                 .origin = [&ctx](std::string_view key) { return ctx.origin(key); }});
  return c;
}

Case read_case(const std::filesystem::path& file, const std::vector<std::string>& overrides) {
  std::error_code ec;
  if (std::filesystem::is_directory(file, ec))
    throw InputError(fmt::format("{}: is a folder, not a case file", file.string()));
  std::ifstream in(file, std::ios::binary);
  if (!in)
    throw InputError(fmt::format("{}: cannot open the case file: {}", file.string(),
                                 std::error_code(errno, std::generic_category()).message()));
  std::ostringstream text;
  text << in.rdbuf();
  if (in.bad()) throw InputError(fmt::format("{}: cannot read the case file", file.string()));
  return parse_case(text.str(), file.string(), overrides);
}

}  // namespace lamina
