#include "lamina/setup/case_writer.hpp"

#include <algorithm>
#include <cctype>
#include <map>

#include <fmt/format.h>

#include "lamina/setup/library.hpp"
#include "lamina/setup/units.hpp"

namespace lamina {
namespace {

/// The shortest text that reads back as the same double, always a TOML float
/// ("300.0", not the integer "300").
std::string toml_float(double v) {
  auto s = fmt::format("{}", v);
  if (s.find_first_of(".eEn") == std::string::npos) s += ".0";
  return s;
}

std::string toml_string(std::string_view s) {
  std::string out = "\"";
  for (char ch : s) {
    auto c = static_cast<unsigned char>(ch);
    switch (ch) {
      case '"':
        out += "\\\"";
        break;
      case '\\':
        out += "\\\\";
        break;
      case '\n':
        out += "\\n";
        break;
      case '\t':
        out += "\\t";
        break;
      case '\r':
        out += "\\r";
        break;
      default:
        if (c < 0x20 || c == 0x7f)
          out += fmt::format("\\u{:04X}", c);
        else
          out += ch;
    }
  }
  return out + "\"";
}

std::string toml_key(std::string_view k) {
  bool bare = !k.empty() && std::all_of(k.begin(), k.end(), [](char c) {
    return std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-';
  });
  return bare ? std::string(k) : toml_string(k);
}

class Writer {
 public:
  void comment(std::string_view text) {
    std::size_t start = 0;
    while (start <= text.size()) {
      auto end = text.find('\n', start);
      auto line = text.substr(start, end == std::string_view::npos ? end : end - start);
      out_ += line.empty() ? "#\n" : fmt::format("# {}\n", line);
      if (end == std::string_view::npos) break;
      start = end + 1;
    }
  }
  void section(std::string_view header) { out_ += fmt::format("\n[{}]\n", header); }
  void entry(std::string_view key, std::string_view value, std::string_view note = {}) {
    auto line = fmt::format("{} = {}", key, value);
    if (!note.empty()) line = fmt::format("{:<40} # {}", line, note);
    out_ += line + "\n";
  }
  void text(std::string_view key, std::string_view value, std::string_view note = {}) {
    entry(key, toml_string(value), note);
  }
  void flag(std::string_view key, bool value, std::string_view note = {}) {
    entry(key, value ? "true" : "false", note);
  }
  void number(std::string_view key, double value, std::string_view note = {}) {
    entry(key, toml_float(value), note);
  }
  /// An SI number with its unit, and the value in a friendlier unit.
  void quantity(std::string_view key, double si, Dimension d, std::string_view note = {}) {
    auto human = format_quantity(si, d);
    auto unit = human.ends_with(fmt::format(" {}", si_unit(d)))
                    ? std::string(si_unit(d))
                    : fmt::format("{} ({})", si_unit(d), human);
    entry(key, toml_float(si), note.empty() ? unit : fmt::format("{}, {}", unit, note));
  }
  std::string take() { return std::move(out_); }

 private:
  std::string out_;
};

void write_material(Writer& w, const MaterialSpec& m) {
  w.section("materials." + toml_key(m.name));
  if (auto library = library_material(m.name); library && *library == m)
    w.comment(fmt::format("the library's \"{}\", written out in full", m.name));
  w.text("description", m.description);
  w.quantity("density", m.density, Dimension::density);
  w.text("model", m.model_name());
  if (m.orthotropic()) {
    const OrthotropicElastic& e = m.elastic();
    w.quantity("e1", e.e1, Dimension::pressure);
    w.quantity("e2", e.e2, Dimension::pressure, "= E3");
    w.quantity("g12", e.g12, Dimension::pressure, "= G13");
    w.quantity("g23", e.g23, Dimension::pressure);
    w.number("nu12", e.nu12, "= nu13");
    w.number("nu23", e.nu23);
    w.text("damage", to_string(m.damage));
    const std::pair<const char*, double> strengths[] = {
        {"fiber_tension_strength", m.ply_strengths.fiber_tension},
        {"fiber_compression_strength", m.ply_strengths.fiber_compression},
        {"transverse_tension_strength", m.ply_strengths.transverse_tension},
        {"transverse_compression_strength", m.ply_strengths.transverse_compression},
        {"fiber_shear_strength", m.ply_strengths.fiber_shear},
        {"longitudinal_shear_strength", m.ply_strengths.longitudinal_shear},
        {"transverse_shear_strength", m.ply_strengths.transverse_shear},
        {"tension_strength", m.interlayer_strengths.tension},
        {"compression_strength", m.interlayer_strengths.compression},
        {"shear_strength", m.interlayer_strengths.shear}};
    for (auto [k, v] : strengths)
      if (v > 0.0) w.quantity(k, v, Dimension::pressure);  // zero: not given
    w.number("fiber_tension_degradation", m.degradation.fiber_tension_e1, "x E1");
    w.number("fiber_compression_degradation", m.degradation.fiber_compression_e1, "x E1");
    w.number("matrix_cracking_degradation", m.degradation.matrix_cracking, "x E2, G12, G23");
    w.number("matrix_crushing_degradation", m.degradation.matrix_crushing, "x E2, G12, G23");
    w.number("delamination_degradation", m.degradation.delamination_e, "x E of the interlayer");
    return;
  }
  if (const auto* jc = std::get_if<JohnsonCook>(&m.strength)) {
    // Johnson & Cook 1983, Eq. 1, and the heating (docs/materials.md).
    w.quantity("shear_modulus", jc->shear_modulus, Dimension::pressure);
    w.quantity("A", jc->A, Dimension::pressure);
    w.quantity("B", jc->B, Dimension::pressure);
    w.number("n", jc->n);
    w.number("C", jc->C);
    w.number("m", jc->m);
    w.number("reference_strain_rate", jc->reference_strain_rate, "1/s");
    w.number("reference_temperature", jc->reference_temperature, "K");
    w.number("melt_temperature", jc->melt_temperature, "K");
    w.number("specific_heat", jc->specific_heat, "J/(kg K)");
    w.number("taylor_quinney", jc->taylor_quinney, "beta");
    w.text("damage", to_string(m.damage));
    if (m.damage == DamageRole::johnson_cook) {
      const JohnsonCookFailure& f = m.johnson_cook_failure;
      w.number("D1", f.D1, "Johnson & Cook 1985, Eq. 2");
      w.number("D2", f.D2);
      w.number("D3", f.D3);
      w.number("D4", f.D4);
      w.number("D5", f.D5);
    }
  } else {
    w.quantity("shear_modulus", m.isotropic().shear_modulus, Dimension::pressure);
  }
  if (auto* linear = std::get_if<LinearEos>(&m.eos)) {
    w.text("eos", LinearEos::name);
    w.quantity("bulk_modulus", linear->bulk_modulus, Dimension::pressure);
  } else {
    auto& mg = std::get<MieGruneisenEos>(m.eos);
    w.text("eos", MieGruneisenEos::name);
    w.quantity("sound_speed", mg.sound_speed, Dimension::velocity, "c0");
    w.number("gruneisen", mg.gruneisen, "Gamma0");
    w.number("hugoniot_slope", mg.hugoniot_slope, "s, the paper's xi");
  }
}

/// A plate target's keys (target.shape = "plate").
void write_plate(Writer& w, const TargetSpec& t) {
  const auto& size = t.size;
  w.entry(
      "size",
      fmt::format("[{}, {}, {}]", toml_float(size[0]), toml_float(size[1]), toml_float(size[2])),
      fmt::format("m, the whole plate ({} x {} x {})", format_quantity(size[0], Dimension::length),
                  format_quantity(size[1], Dimension::length),
                  format_quantity(size[2], Dimension::length)));
  if (!t.material.empty()) w.text("material", t.material);
  w.quantity("fixed_edge_width", t.fixed_edge_width, Dimension::length);
}

}  // namespace

std::string write_case_toml(const Case& c, std::string_view header_comment) {
  Writer w;
  if (!header_comment.empty()) w.comment(header_comment);
  w.comment(
      "The resolved case: every setting with its default filled in, numbers in SI units\n"
      "(m, s, kg, Pa) with the unit in a comment, and every material the case uses.\n"
      "Reading this file again gives the same case.");

  w.section("run");
  w.text("name", c.run.name);
  w.quantity("end_time", c.run.end_time, Dimension::time);
  w.quantity("output_interval", c.run.output_interval, Dimension::time);
  w.number("cfl", c.run.cfl);
  w.number("acceleration_cfl", c.run.acceleration_cfl, "0: off");
  w.entry("max_steps", fmt::format("{}", c.run.max_steps), "0: unlimited");
  w.quantity("progress_interval", c.run.progress_interval, Dimension::time, "wall-clock time");
  w.number("energy_error_limit", c.run.energy_error_limit, "0: off");
  w.quantity("bounds_margin", c.run.bounds_margin, Dimension::length, "0: automatic");
  w.flag("stop_at_outcome", c.run.stop_at_outcome);

  w.section("model");
  w.quantity("spacing", c.model.spacing, Dimension::length);
  w.text("symmetry", to_string(c.model.symmetry));
  w.number("smoothing_ratio", c.model.smoothing_ratio, "h / spacing");
  w.text("kernel", to_string(c.model.kernel));
  w.number("skin_ratio", c.model.skin_ratio, "Verlet skin / kernel support");
  w.flag("lattice_on_axis", c.model.lattice_on_axis);
  // Only where it applies (the reader refuses it elsewhere).
  if (c.model.symmetry == Symmetry::half)
    w.text("mirror_plane", to_string(c.model.mirror_plane), "the plane x = 0 or y = 0");

  w.section("sph");
  w.number("viscosity_alpha", c.sph.viscosity_alpha);
  w.number("viscosity_beta", c.sph.viscosity_beta);
  w.flag("artificial_stress", c.sph.artificial_stress);
  w.number("artificial_stress_epsilon", c.sph.artificial_stress_epsilon);
  w.number("artificial_stress_exponent", c.sph.artificial_stress_exponent);
  w.text("artificial_stress_mean", to_string(c.sph.artificial_stress_mean));
  w.flag("gradient_correction", c.sph.gradient_correction);
  w.number("correction_min_determinant", c.sph.correction_min_determinant);
  w.text("density", to_string(c.sph.density));
  w.text("energy", to_string(c.sph.energy));
  w.text("viscosity_speed", to_string(c.sph.viscosity_speed));
  w.text("viscosity_switch", to_string(c.sph.viscosity_switch));
  w.text("momentum", to_string(c.sph.momentum));
  w.text("integrator", to_string(c.sph.integrator));

  w.section("contact");
  w.number("stiffness", c.contact.stiffness, "x plane-wave modulus x contact distance");
  w.number("distance_ratio", c.contact.distance_ratio, "x mean spacing");
  w.number("damping", c.contact.damping, "fraction of critical damping");

  w.section("projectile");
  w.text("shape", c.projectile.shape);
  w.quantity("diameter", c.projectile.diameter, Dimension::length);
  w.quantity("velocity", c.projectile.velocity, Dimension::velocity, "toward the target (-z)");
  w.text("material", c.projectile.material);
  w.quantity("gap", c.projectile.gap, Dimension::length);
  // Normal incidence is written as before these keys existed, so that the
  // resolved case of an existing case stays the same file.
  if (c.projectile.obliquity != 0.0) {
    w.number("obliquity", c.projectile.obliquity, "degrees from the plate normal");
    w.text("obliquity_plane", to_string(c.projectile.obliquity_plane));
  }
  if (c.projectile.shape == "cylinder") {
    w.quantity("length", c.projectile.length, Dimension::length, "overall, nose included");
    w.text("nose", to_string(c.projectile.nose));
    if (c.projectile.nose == NoseShape::conical)
      w.number("nose_angle", c.projectile.nose_angle, "degrees, the full cone angle");
  }

  w.section("target");
  w.text("shape", c.target.shape);
  if (c.target.shape == "rigid_wall") {
    w.comment("a frictionless rigid plane at z = 0, no particles");
    w.text("wall", to_string(c.target.wall));
  } else {
    write_plate(w, c.target);
  }

  if (c.laminate.present()) {
    w.section("laminate");
    w.text("layup", c.laminate.layup);
    w.quantity("ply_thickness", c.laminate.ply_thickness, Dimension::length);
    w.text("ply_material", c.laminate.ply_material);
    w.text("interlayer_material", c.laminate.interlayer_material);
    w.text("interlayers", to_string(c.laminate.interlayers));
    w.flag("damage", c.laminate.damage);
    w.flag("nonlinear_shear", c.laminate.nonlinear_shear);
    w.text("delamination_strengths", to_string(c.laminate.delamination_strengths));
    w.flag("delamination_compression", c.laminate.delamination_compression);
    w.flag("matrix_degrades_e3_g13", c.laminate.matrix_degrades_e3_g13);
    w.flag("delamination_opens", c.laminate.delamination_opens);
    w.flag("matrix_cracks_open", c.laminate.matrix_cracks_open);
    w.text("failure_stress", to_string(c.laminate.failure_stress));
    w.flag("failed_ply_compression_only", c.laminate.failed_ply_compression_only);
    w.flag("failed_fiber_density_floor", c.laminate.failed_fiber_density_floor);
  }

  w.section("output");
  w.flag("vtk", c.output.vtk);
  w.flag("history", c.output.history);
  w.flag("maps", c.output.maps);
  {
    std::string times;
    for (double t : c.output.map_times) times += (times.empty() ? "" : ", ") + toml_float(t);
    w.entry("map_times", "[" + times + "]", "s after first contact");
  }
  w.flag("deformed_maps", c.output.deformed_maps);

  w.section("checkpoint");
  w.entry("interval_steps", fmt::format("{}", c.checkpoint.interval_steps), "0: not by steps");
  w.quantity("interval_wall", c.checkpoint.interval_wall, Dimension::time,
             "wall-clock time; 0: not by wall time");
  w.entry("keep", fmt::format("{}", c.checkpoint.keep));
  w.flag("on_interrupt", c.checkpoint.on_interrupt);

  // The case's own materials and the library ones it uses, so that the file
  // does not depend on the library of the version that reads it.
  std::map<std::string, MaterialSpec> materials = c.materials;
  materials.emplace(c.projectile.material,
                    resolve_material(c, c.projectile.material, "projectile.material"));
  if (!c.target.material.empty())
    materials.emplace(c.target.material, resolve_material(c, c.target.material, "target.material"));
  if (c.laminate.present()) {
    materials.emplace(c.laminate.ply_material,
                      resolve_material(c, c.laminate.ply_material, "laminate.ply_material"));
    materials.emplace(
        c.laminate.interlayer_material,
        resolve_material(c, c.laminate.interlayer_material, "laminate.interlayer_material"));
  }
  for (const auto& [name, m] : materials) {
    MaterialSpec named = m;
    named.name = name;  // the key is the name the case uses
    write_material(w, named);
  }
  return w.take();
}

}  // namespace lamina
