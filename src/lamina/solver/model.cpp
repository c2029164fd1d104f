#include "lamina/solver/model.hpp"

#include <fmt/format.h>

#include <cmath>

#include "lamina/core/error.hpp"
#include "lamina/geometry/builders.hpp"
#include "lamina/materials/library.hpp"

namespace lamina {

std::int32_t material_index(std::vector<Material>& materials, const Case& c,
                            const std::string& name, const std::string& key) {
  for (std::size_t k = 0; k < materials.size(); ++k)
    if (materials[k].spec.name == name) return static_cast<std::int32_t>(k);
  MaterialSpec spec = resolve_material(c, name, key);
  spec.name = name;
  materials.push_back(make_material(spec));
  return static_cast<std::int32_t>(materials.size() - 1);
}

Model build_model(const Case& c) {
  Model model;
  SolverSetup& setup = model.setup;
  setup.run = c.run;
  setup.model = c.model;
  setup.sph = c.sph;
  setup.contact = c.contact;
  setup.planes = symmetry_planes(c.model.symmetry);
  model.symmetry_factor = c.model.symmetry == Symmetry::quarter ? 4.0
                          : c.model.symmetry == Symmetry::half  ? 2.0
                                                                : 1.0;
  const double dp = c.model.spacing;
  const double h = c.model.smoothing_ratio * dp;
  const std::string where = c.source.empty() ? "" : c.source + ": ";

  const std::int32_t pm = material_index(setup.materials, c, c.projectile.material, "projectile.material");
  const std::int32_t tm = material_index(setup.materials, c, c.target.material, "target.material");

  // Body 0: the projectile, moving along -z (physics.md 1).
  const auto ball = sphere_lattice(c.projectile.diameter, dp, c.projectile.gap, c.model.symmetry);
  if (ball.empty())
    throw InputError(fmt::format("{}projectile.diameter: {} m holds no particle at model.spacing {} m; "
                                 "make the spacing smaller than the diameter",
                                 where, c.projectile.diameter, dp));
  {
    const double rho = setup.materials[static_cast<std::size_t>(pm)].spec.density;
    BodyInfo info{"projectile", c.projectile.material, ball.size(), 0, 0.0};
    for (const auto& x : ball) {
      model.store.add(x, {0.0, 0.0, -c.projectile.velocity}, rho * dp * dp * dp, rho, h, dp, pm, 0);
      info.mass += rho * dp * dp * dp;
    }
    model.bodies.push_back(info);
  }

  // Body 1: the plate, top face at z = 0.
  const auto plate = plate_lattice(c.target.size, dp, c.model.symmetry);
  model.plate_size = built_plate_size(c.target.size, dp);
  {
    const double rho = setup.materials[static_cast<std::size_t>(tm)].spec.density;
    BodyInfo info{"target", c.target.material, plate.size(), 0, 0.0};
    const double hx = 0.5 * model.plate_size[0], hy = 0.5 * model.plate_size[1];
    const double w = c.target.fixed_edge_width;
    for (const auto& x : plate) {
      const std::size_t i =
          model.store.add(x, {}, rho * dp * dp * dp, rho, h, dp, tm, 1);
      info.mass += rho * dp * dp * dp;
      if (w > 0.0 && (std::abs(x.x) > hx - w || std::abs(x.y) > hy - w)) {
        model.store.held[i] = 1;
        ++info.held;
      }
    }
    model.bodies.push_back(info);
  }
  return model;
}

}  // namespace lamina
