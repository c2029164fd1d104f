#pragma once
/// From a resolved case to the solver's particles and setup: the projectile
/// (body 0) and the target (body 1) on their lattices, the materials, the
/// symmetry planes and the held regions.
#include <array>
#include <optional>
#include <string>
#include <vector>

#include "lamina/geometry/laminate.hpp"
#include "lamina/setup/case.hpp"
#include "lamina/solver/solver.hpp"

namespace lamina {

struct BodyInfo {
  std::string name;
  std::string material;
  std::size_t particles = 0;
  std::size_t held = 0;
  double mass = 0.0;  ///< kg, of the modelled part
};

struct Model {
  SolverSetup setup;
  ParticleStore store;
  std::vector<BodyInfo> bodies;
  std::array<double, 3> plate_size{};  ///< m, whole plate as built
  /// Factor from the modelled part to the whole system (4 quarter, 2 half, 1 full).
  double symmetry_factor = 1.0;
  /// For a laminated target: the lay-up and the plan of its particle layers.
  std::optional<Layup> layup;
  std::optional<LaminatePlan> laminate;
};

/// Build the model a case describes. Throws InputError for what only shows
/// once the geometry exists (e.g. a body with no particles).
Model build_model(const Case& c);

/// Index of a material in `materials` by name, adding it from the case or library.
std::int32_t material_index(std::vector<Material>& materials, const Case& c,
                            const std::string& name, const std::string& key);

}  // namespace lamina
