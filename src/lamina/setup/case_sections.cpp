#include "lamina/setup/case_sections.hpp"

#include <cstddef>
#include <string_view>

#include <fmt/format.h>
#include <toml++/toml.h>

#include "lamina/setup/units.hpp"

namespace lamina::reader {

std::string unsafe_file_name(const std::string& name) {
  if (name.empty()) return "is empty";
  if (name == "." || name == "..") return "is a folder reference";
  if (name.starts_with('.')) return "starts with a dot";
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
  assign(run.stop_at_outcome, s.boolean("stop_at_outcome"));
}

void read_checkpoint(const Section& s, CheckpointSettings& checkpoint) {
  assign(checkpoint.interval_steps, s.integer("interval_steps", non_negative));
  assign(checkpoint.interval_wall, s.number("interval_wall", Dimension::time, non_negative));
  assign(checkpoint.keep, s.integer("keep", {.low = 1.0}));
  assign(checkpoint.on_interrupt, s.boolean("on_interrupt"));
}

void read_model(const Context& ctx, const Section& s, ModelSettings& model) {
  model.spacing = s.required_number("spacing", Dimension::length, positive);
  assign(model.symmetry,
         s.enumeration("symmetry", {Symmetry::quarter, Symmetry::half, Symmetry::full}));
  assign(model.smoothing_ratio,
         s.number("smoothing_ratio", Dimension::dimensionless, closed(1.0, 2.0)));
  assign(model.kernel,
         s.enumeration("kernel", {KernelKind::cubic_spline, KernelKind::wendland_c2}));
  assign(model.skin_ratio, s.number("skin_ratio", Dimension::dimensionless, closed(0.0, 1.0)));
  assign(model.lattice_on_axis, s.boolean("lattice_on_axis"));
  assign(model.mirror_plane, s.enumeration("mirror_plane", {MirrorAxis::x, MirrorAxis::y}));
  // Only a half model has one mirror plane to choose (a quarter model has
  // both, a full one none).
  if (s.has("mirror_plane") && model.symmetry != Symmetry::half)
    ctx.fail_at(s.key("mirror_plane"),
                fmt::format("applies only to model.symmetry = \"half\" (the plane x = 0 or y = 0 "
                            "the half model mirrors across), but the model is \"{}\"; remove "
                            "model.mirror_plane or set model.symmetry = \"half\"",
                            to_string(model.symmetry)));
}

void read_sph(const Context& ctx, const Section& s, SphSettings& sph) {
  const auto plain = Dimension::dimensionless;
  assign(sph.viscosity_alpha, s.number("viscosity_alpha", plain, non_negative));
  assign(sph.viscosity_beta, s.number("viscosity_beta", plain, non_negative));
  assign(sph.artificial_stress, s.boolean("artificial_stress"));
  assign(sph.artificial_stress_exponent, s.number("artificial_stress_exponent", plain, positive));
  assign(sph.artificial_stress_mean,
         s.enumeration("artificial_stress_mean",
                       {ArtificialStressMean::particle, ArtificialStressMean::none}));
  // Each pair term's own epsilon where the case gives none (SphSettings).
  if (s.has("artificial_stress_epsilon"))
    assign(sph.artificial_stress_epsilon,
           s.number("artificial_stress_epsilon", plain, non_negative));
  else if (sph.artificial_stress_mean == ArtificialStressMean::none)
    sph.artificial_stress_epsilon = SphSettings::monaghan_epsilon;
  assign(sph.gradient_correction, s.boolean("gradient_correction"));
  assign(sph.correction_min_determinant, s.number("correction_min_determinant", plain, positive));
  assign(sph.density,
         s.enumeration("density", {DensityForm::velocity_gradient, DensityForm::continuity}));
  assign(sph.energy, s.enumeration("energy", {EnergyForm::pair, EnergyForm::strain_rate,
                                              EnergyForm::own_stress}));
  assign(sph.viscosity_speed,
         s.enumeration("viscosity_speed", {ViscositySpeed::directional, ViscositySpeed::largest}));
  assign(sph.viscosity_switch,
         s.enumeration("viscosity_switch", {ViscositySwitch::none, ViscositySwitch::balsara}));
  // The switch is a study of the default energy form only (the force loop
  // has a pass for that pairing alone: sph/pair_loops.cpp).
  if (sph.viscosity_switch == ViscositySwitch::balsara && sph.energy != EnergyForm::pair)
    ctx.fail_at(s.key("viscosity_switch"),
                fmt::format("\"balsara\" runs with sph.energy = \"pair\" only, but the energy "
                            "form is \"{}\"; remove one of the two",
                            to_string(sph.energy)));
  assign(sph.momentum,
         s.enumeration("momentum", {MomentumForm::standard, MomentumForm::corrected}));
  // The corrected form's stress power is each particle's own sigma : D / rho
  // (SphSettings): only the strain_rate energy form books exactly that, and
  // only with the corrected velocity gradient is it the stress update's D.
  if (sph.momentum == MomentumForm::corrected) {
    if (sph.energy != EnergyForm::strain_rate)
      ctx.fail_at(s.key("momentum"),
                  fmt::format("\"corrected\" books each particle's own stress power, "
                              "sph.energy = \"strain_rate\", but the energy form is \"{}\"",
                              to_string(sph.energy)));
    else if (!sph.gradient_correction)
      ctx.fail_at(s.key("momentum"),
                  "\"corrected\" needs sph.gradient_correction = true (its kernel gradients "
                  "are the corrected velocity gradient's)");
  }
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

void read_projectile(const Context& ctx, const Section& s, ProjectileSpec& p) {
  const std::vector<std::string> shapes = {"sphere", "cylinder"};
  if (auto i = s.choice("shape", shapes)) p.shape = shapes[*i];
  p.diameter = s.required_number("diameter", Dimension::length, positive);
  // Angles in degrees, as plain numbers (the lay-up's angles are degrees too;
  // setup/units has no angle dimension).
  assign(p.obliquity, s.number("obliquity", Dimension::dimensionless,
                               {.low = 0.0, .high = 90.0, .high_open = true}));
  assign(p.obliquity_plane,
         s.enumeration("obliquity_plane", {ObliquityPlane::xz, ObliquityPlane::yz}));
  const bool cylinder = p.shape == "cylinder";
  if (!cylinder) {
    for (const char* k : {"length", "nose", "nose_angle"})
      if (s.has(k))
        ctx.fail_at(s.key(k),
                    fmt::format("applies only to projectile.shape = \"cylinder\", but the shape "
                                "is \"{}\"; remove projectile.{}",
                                p.shape, k));
  } else {
    p.length = s.required_number("length", Dimension::length, positive);
    assign(p.nose,
           s.enumeration("nose", {NoseShape::flat, NoseShape::hemispherical, NoseShape::conical}));
    if (p.nose == NoseShape::conical) {
      if (!s.has("nose_angle"))
        s.missing("nose_angle",
                  " (a conical nose's full cone angle in degrees, 0 < nose_angle < 180)");
      p.nose_angle = *s.number("nose_angle", Dimension::dimensionless,
                               {.low = 0.0, .high = 180.0, .low_open = true, .high_open = true});
    } else if (s.has("nose_angle")) {
      ctx.fail_at(s.key("nose_angle"),
                  fmt::format("applies only to projectile.nose = \"conical\", but the nose is "
                              "\"{}\"; remove projectile.nose_angle",
                              to_string(p.nose)));
    }
  }
  p.velocity = s.required_number("velocity", Dimension::velocity, positive);
  p.material = s.required_string("material", material_note);
  // Any finite length: a negative one is refused by check_case, whose message
  // says why (the ball would start inside the plate).
  assign(p.gap, s.number("gap", Dimension::length, Range{}));
}

void read_target(const Context& ctx, const Section& s, TargetSpec& t) {
  const std::vector<std::string> shapes = {"plate", "rigid_wall"};
  if (auto i = s.choice("shape", shapes)) t.shape = shapes[*i];
  if (t.shape == "rigid_wall") {
    // The wall is the plane z = 0, without particles (docs/numerics.md).
    for (const char* k : {"size", "material", "fixed_edge_width"})
      if (s.has(k))
        ctx.fail_at(s.key(k), fmt::format("does not apply to target.shape = \"rigid_wall\" (a "
                                          "rigid plane at z = 0, no particles); remove target.{}",
                                          k));
    assign(t.wall, s.enumeration("wall", {WallModel::penalty, WallModel::mirror}));
    return;
  }
  if (s.has("wall"))
    ctx.fail_at(s.key("wall"),
                "applies only to target.shape = \"rigid_wall\" (how the wall acts); remove "
                "target.wall");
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
  assign(l.matrix_cracks_open, s.boolean("matrix_cracks_open"));
  assign(l.failure_stress,
         s.enumeration("failure_stress", {FailureStress::particle, FailureStress::kernel_average}));
  assign(l.failed_ply_compression_only, s.boolean("failed_ply_compression_only"));
  assign(l.failed_fiber_density_floor, s.boolean("failed_fiber_density_floor"));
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
                              "\"0.8 us\"], got {}",
                              describe_value(*n)));
    output.map_times.clear();
    for (std::size_t i = 0; i < array->size(); ++i)
      output.map_times.push_back(
          s.quantity(*array->get(i), fmt::format("{}[{}]", s.key("map_times"), i),
                     fmt::format("map_times[{}]", i), Dimension::time, non_negative));
  }
}

}  // namespace lamina::reader
