#pragma once
// Test fixtures: columns of particles with mirror planes on all four sides,
// which is a body in uniaxial strain (laterally infinite).
#include <functional>
#include <vector>

#include "lamina/neighbours/neighbour_list.hpp"
#include "lamina/setup/library.hpp"
#include "lamina/solver/solver.hpp"

namespace lamina::testing {

/// Append an nx x ny x nz column whose top layer is at z_top - dp/2, its
/// lateral faces at x = 0, nx dp and y = 0, ny dp.
inline void add_column(ParticleStore& s, int nx, int ny, int nz, double dp, double z_top,
                       const Material& mat, std::int32_t material, std::int32_t body,
                       const std::function<Vec3(const Vec3&)>& velocity,
                       double smoothing_ratio = 1.2) {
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
  return {{0, 0.0}, {0, nx * dp}, {1, 0.0}, {1, ny * dp}};
}

inline SolverSetup default_setup(std::vector<Material> materials, std::vector<MirrorPlane> planes) {
  SolverSetup setup;
  setup.materials = std::move(materials);
  setup.planes = std::move(planes);
  return setup;
}

inline Material library(const char* name) { return make_material(*library_material(name)); }

/// When a sampled signal first reaches a threshold, interpolated linearly
/// between the samples on either side (a wave front's arrival at a station).
class Arrival {
 public:
  explicit Arrival(double threshold) : threshold_(threshold) {}
  void sample(double t, double value) {
    if (time_ < 0.0 && value >= threshold_)
      time_ =
          previous_time_ + (t - previous_time_) * (threshold_ - previous_) / (value - previous_);
    previous_ = value;
    previous_time_ = t;
  }
  bool seen() const { return time_ >= 0.0; }
  double time() const { return time_; }

 private:
  double threshold_;
  double time_ = -1.0, previous_ = 0.0, previous_time_ = 0.0;
};

/// Drive `s` in a rigid rotation about `centre` for `steps` steps of dt: before
/// each, positions and velocities are set to the mid-step rigid motion and the
/// neighbour lists rebuilt; then `update(lists, dt)` runs.
template <class Update>
void drive_rigid_rotation(ParticleStore& s, const Vec3& centre, const Vec3& axis, double omega,
                          int steps, double dt, Update&& update) {
  const std::vector<Vec3> x0(s.position.begin(), s.position.end());
  NeighbourLists lists;
  for (int k = 0; k < steps; ++k) {
    const Mat3 r = rotation(axis, omega * (k + 0.5) * dt);
    for (std::size_t i = 0; i < s.owned(); ++i) {
      s.position[i] = centre + r * (x0[i] - centre);
      s.velocity[i] = omega * cross(axis, s.position[i] - centre);
    }
    build_neighbour_lists(
        s, {.support = 2.0, .contact_ratio = 1.0, .skin = 0.0, .contact_skin = 0.0}, lists);
    update(lists, dt);
  }
}

}  // namespace lamina::testing
