#pragma once
// Test fixtures: columns of particles with mirror planes on all four sides,
// which is a body in uniaxial strain (laterally infinite).
#include <functional>
#include <vector>

#include "lamina/materials/library.hpp"
#include "lamina/solver/solver.hpp"

namespace lamina::testing {

/// Append an nx x ny x nz column whose top layer is at z_top - dp/2, its
/// lateral faces at x = 0, nx dp and y = 0, ny dp.
inline void add_column(ParticleStore& s, int nx, int ny, int nz, double dp, double z_top,
                       const Material& mat, std::int32_t material, std::int32_t body,
                       const std::function<Vec3(const Vec3&)>& velocity, double smoothing_ratio = 1.2) {
  const double rho = mat.spec.density;
  for (int k = 0; k < nz; ++k)
    for (int j = 0; j < ny; ++j)
      for (int i = 0; i < nx; ++i) {
        const Vec3 x{(i + 0.5) * dp, (j + 0.5) * dp, z_top - (k + 0.5) * dp};
        s.add(x, velocity(x), rho * dp * dp * dp, rho, smoothing_ratio * dp, dp, material, body);
      }
}

/// Mirror planes that close the column laterally.
inline std::vector<MirrorPlane> column_planes(int nx, int ny, double dp) {
  return {{0, 0.0, +1}, {0, nx * dp, -1}, {1, 0.0, +1}, {1, ny * dp, -1}};
}

inline SolverSetup default_setup(std::vector<Material> materials, std::vector<MirrorPlane> planes) {
  SolverSetup setup;
  setup.materials = std::move(materials);
  setup.planes = std::move(planes);
  return setup;
}

inline Material library(const char* name) { return make_material(*library_material(name)); }

}  // namespace lamina::testing
