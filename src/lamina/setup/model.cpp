#include "lamina/setup/model.hpp"

#include <fmt/format.h>

#include <cmath>

#include "lamina/core/error.hpp"
#include "lamina/geometry/builders.hpp"
#include "lamina/geometry/laminate.hpp"
#include "lamina/setup/case_checks.hpp"
#include "lamina/setup/library.hpp"
#include "lamina/setup/units.hpp"

namespace lamina {

std::int32_t material_index(std::vector<Material>& materials, const Case& c,
                            const std::string& name, const std::string& key) {
  for (std::size_t k = 0; k < materials.size(); ++k)
    if (materials[k].spec.name == name) return static_cast<std::int32_t>(k);
  MaterialSpec spec = resolve_material(c, name, key);
  spec.name = name;
  materials.push_back(
      make_material(spec, {.delamination = c.laminate.delamination_strengths,
                           .delamination_compression = c.laminate.delamination_compression,
                           .matrix_degrades_e3_g13 = c.laminate.matrix_degrades_e3_g13,
                           .failed_ply_compression_only = c.laminate.failed_ply_compression_only,
                           .failed_fiber_density_floor = c.laminate.failed_fiber_density_floor,
                           .open_crack_density_floor = c.laminate.matrix_cracks_open}));
  return static_cast<std::int32_t>(materials.size() - 1);
}

namespace {

// The laminate's plies and interlayers on the plate lattice (docs/physics.md 1, 4.2):
// each particle layer gets the ply or interlayer of geometry/laminate's plan,
// its material axes from the ply angle. check_case has refused what does not
// fit (symmetry, thickness, isotropic ply materials, a spacing too coarse).
template <class AddParticle>
void build_laminate(const Case& c, Model& model, const std::vector<Vec3>& plate,
                    AddParticle&& add_particle) {
  const std::string where = c.source.empty() ? "" : c.source + ": ";
  const Layup layup = parse_layup(c.laminate.layup, where + "laminate.layup");
  const double dp = c.model.spacing;
  LaminatePlan plan = plan_laminate(layup, c.laminate.ply_thickness, dp, c.laminate.interlayers,
                                    where + "laminate");
  auto& materials = model.setup.materials;
  const std::int32_t ply_material =
      material_index(materials, c, c.laminate.ply_material, "laminate.ply_material");
  const std::int32_t interlayer_material =
      material_index(materials, c, c.laminate.interlayer_material, "laminate.interlayer_material");
  // Each layer's laminate level (particles/store.hpp, laminate_tag): 2b in
  // the b-th block of plies between interlayers, 2k + 1 in interface k's
  // interlayer.
  if (plan.interfaces.size() > (laminate_level_mask - 1) / 2)
    throw InputError(
        fmt::format("{}laminate.layup: {} interfaces with interlayers; lamina takes at "
                    "most {}",
                    where, plan.interfaces.size(), (laminate_level_mask - 1) / 2));
  std::vector<std::uint32_t> level(plan.layers.size());
  for (std::size_t k = 0, above = 0; k < plan.layers.size(); ++k) {
    if (plan.layers[k].interlayer)
      level[k] = static_cast<std::uint32_t>(2 * above++ + 1);
    else
      level[k] = static_cast<std::uint32_t>(2 * above);
  }
  for (const auto& x : plate) {
    const long k = std::lround(-x.z / dp - 0.5);
    const LaminateLayer& layer = plan.layers.at(static_cast<std::size_t>(k));
    const std::size_t i = add_particle(x, layer.interlayer ? interlayer_material : ply_material);
    auto& s = model.store;
    s.ply[i] = layer.ply;
    s.interface[i] = layer.interlayer ? layer.interface : -1;
    s.material_axes[i] = ply_axes(layer.angle);
    s.ply_angle[i] = static_cast<float>(layer.angle);
    s.laminate_tag[i] = level[static_cast<std::size_t>(k)];
  }
  model.laminate = std::move(plan);
  model.layup = layup;
}

}  // namespace

Model build_model(const Case& c) {
  // The case reader has run these for a case file; a case built in code gets
  // the same refusals, before anything is allocated.
  check_case(c);
  Model model;
  SolverSetup& setup = model.setup;
  setup.run = c.run;
  setup.model = c.model;
  setup.sph = c.sph;
  setup.contact = c.contact;
  setup.planes = symmetry_planes(c.model.symmetry, c.model.mirror_plane);
  model.symmetry_factor = c.model.symmetry == Symmetry::quarter ? 4.0
                          : c.model.symmetry == Symmetry::half  ? 2.0
                                                                : 1.0;
  const double dp = c.model.spacing;
  const double h = c.model.smoothing_ratio * dp;

  const std::int32_t pm =
      material_index(setup.materials, c, c.projectile.material, "projectile.material");
  setup.damage = {.enabled = c.laminate.damage,
                  .nonlinear_shear = c.laminate.nonlinear_shear,
                  .delamination_opens = c.laminate.delamination_opens,
                  .matrix_cracks_open = c.laminate.matrix_cracks_open,
                  .failure_stress = c.laminate.failure_stress};

  // Body 0: the projectile, moving along -z turned by the obliquity
  // (docs/physics.md 1; docs/case-format.md, [projectile]).
  const bool on_axis = c.model.lattice_on_axis;
  const MirrorAxis mirror = c.model.mirror_plane;
  const auto ball = projectile_lattice(c.projectile, dp, c.model.symmetry, on_axis, mirror);
  if (ball.empty())
    throw InputError(
        fmt::format("{}projectile: the {} holds no particle at model.spacing {}; make "
                    "the spacing smaller",
                    c.source.empty() ? "" : c.source + ": ", c.projectile.shape,
                    format_quantity(dp, Dimension::length)));
  {
    const double rho = setup.materials[static_cast<std::size_t>(pm)].spec.density;
    BodyInfo info{"projectile", c.projectile.material, ball.size(), 0, 0.0};
    const auto [dx, dy, dz] = c.projectile.direction();
    const Vec3 velocity{dx * c.projectile.velocity, dy * c.projectile.velocity,
                        dz * c.projectile.velocity};
    for (const auto& x : ball) {
      model.store.add(x, velocity, rho * dp * dp * dp, rho, h, dp, pm, 0);
      info.mass += rho * dp * dp * dp;
    }
    model.bodies.push_back(info);
  }

  // A rigid wall (docs/numerics.md, "Rigid wall"): the plane z = 0 where a
  // plate's top face would be, and no target particles.
  if (c.target.shape == "rigid_wall") {
    if (c.target.wall == WallModel::mirror)
      setup.planes.push_back(MirrorPlane{2, 0.0});  // ghosts across z = 0: the wall's image
    else
      setup.wall = {.present = true, .z = 0.0};
    model.bodies.push_back(BodyInfo{"target", "rigid_wall", 0, 0, 0.0});
    return model;
  }

  // Body 1: the plate, top face at z = 0.
  const auto plate = plate_lattice(c.target.size, dp, c.model.symmetry, on_axis, mirror);
  model.store.reserve(ball.size() + plate.size());
  model.plate_size = built_plate_size(c.target.size, dp, on_axis);
  const double hx = 0.5 * model.plate_size[0], hy = 0.5 * model.plate_size[1];
  const double w = c.target.fixed_edge_width;
  BodyInfo info{"target", c.target.material, plate.size(), 0, 0.0};
  auto add_target_particle = [&](const Vec3& x, std::int32_t material) {
    const double rho = setup.materials[static_cast<std::size_t>(material)].spec.density;
    const std::size_t i = model.store.add(x, {}, rho * dp * dp * dp, rho, h, dp, material, 1);
    info.mass += rho * dp * dp * dp;
    if (w > 0.0 && (std::abs(x.x) > hx - w || std::abs(x.y) > hy - w)) {
      model.store.held[i] = 1;
      ++info.held;
    }
    return i;
  };
  if (!c.laminate.present()) {
    const std::int32_t tm =
        material_index(setup.materials, c, c.target.material, "target.material");
    for (const auto& x : plate) add_target_particle(x, tm);
  } else {
    build_laminate(c, model, plate, add_target_particle);
    info.material = c.laminate.ply_material + " + " + c.laminate.interlayer_material;
  }
  model.bodies.push_back(info);
  return model;
}

}  // namespace lamina
