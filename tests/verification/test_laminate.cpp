// The laminate's physics (docs/physics.md 4.1, 4.2, 5, 8): wave speeds of the
// orthotropic plies, material-frame stress under rigid rotation, the paper's
// lattice, and the coarse reference impact.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "column.hpp"
#include "lamina/damage/chang_chang.hpp"
#include "lamina/materials/orthotropic_update.hpp"
#include "lamina/setup/case_reader.hpp"
#include "lamina/setup/model.hpp"
#include "lamina/sph/kernel.hpp"
#include "lamina/sph/operators.hpp"

namespace lamina::testing {
namespace {

Material ply_material() { return make_material(*library_material("t700s_2521r")); }

// Arrival speed of a plane pulse travelling along +x through a block of the
// ply material with axes at `angle`, between x = x1 and x = x2. The pulse is
// launched with its velocity along the quasi-longitudinal polarisation `p`,
// so that only that mode travels; `planes` close the block where that is exact.
double pulse_speed(double angle, Vec3 p, int nx, int ny, int nz, double dp,
                   const std::vector<MirrorPlane>& planes, double x1, double x2,
                   double band_low = 0.24, double band_high = 0.76) {
  const Material mat = ply_material();
  const double v0 = 1.0, pulse = 1.0e-3;
  ParticleStore s;
  const double rho = mat.spec.density;
  for (int k = 0; k < nz; ++k)
    for (int j = 0; j < ny; ++j)
      for (int i = 0; i < nx; ++i) {
        const Vec3 x{(i + 0.5) * dp, (j + 0.5) * dp, -(k + 0.5) * dp};
        const Vec3 v = x.x < pulse ? v0 * p : Vec3{};
        const std::size_t n = s.add(x, v, rho * dp * dp * dp, rho, 1.2 * dp, dp, 0, 0);
        s.material_axes[n] = ply_axes(angle);
      }
  Solver solver(default_setup({mat}, planes), s);
  // Mean velocity along p of the particles of a station, away from any free side.
  auto station = [&](double x) {
    const auto& q = solver.particles();
    double sum = 0.0;
    int count = 0;
    for (std::size_t i = 0; i < q.owned(); ++i)
      if (std::abs(q.initial_position[i].x - x) < 0.5 * dp &&
          q.initial_position[i].y > band_low * ny * dp &&
          q.initial_position[i].y < band_high * ny * dp) {
        sum += dot(q.velocity[i], p);
        ++count;
      }
    return sum / count;
  };
  const double threshold = 0.25 * v0;  // half of the forward half-pulse
  Arrival a1(threshold), a2(threshold);
  while (!a2.seen() && solver.time() < 3.0e-6) {
    solver.step();
    a1.sample(solver.time(), station(x1));
    a2.sample(solver.time(), station(x2));
  }
  EXPECT_GT(a2.time(), a1.time());
  return (x2 - x1) / (a2.time() - a1.time());
}

TEST(LaminateWaveTest, ZeroDegreeBlockCarriesC11AlongAndC22Across) {
  const Material mat = ply_material();
  const Stiffness& c = std::get<OrthotropicStrength>(mat.strength).stiffness[0];
  const double along = std::sqrt(c[0][0] / 1600.0), across = std::sqrt(c[1][1] / 1600.0);
  EXPECT_NEAR(along, 9390.0, 10.0);  // docs/physics.md 8
  EXPECT_NEAR(across, 2700.0, 10.0);
  const double dp = 0.1e-3;
  const int n = 4, length = 100;
  // Uniaxial strain along x: mirror planes on the y and z faces (a 0-degree
  // ply maps onto itself under both).
  const std::vector<MirrorPlane> planes = {{1, 0.0}, {1, n * dp}, {2, 0.0}, {2, -n * dp}};
  const double fibre = pulse_speed(0.0, {1, 0, 0}, length, n, n, dp, planes, 3.05e-3, 8.05e-3);
  // Across the fibres: the same block turned by 90 degrees, pulse along x.
  const double transverse =
      pulse_speed(90.0, {1, 0, 0}, length, n, n, dp, planes, 3.05e-3, 8.05e-3);
  std::printf(
      "0-degree block: along the fibres %.0f m/s (sqrt(C11/rho) %.0f), across %.0f m/s "
      "(sqrt(C22/rho) %.0f)\n",
      fibre, along, transverse, across);
  EXPECT_NEAR(fibre / along, 1.0, 0.02);
  EXPECT_NEAR(transverse / across, 1.0, 0.02);
}

TEST(LaminateWaveTest, ThirtyDegreeBlockGivesTheRotatedStiffnessSpeed) {
  const Material mat = ply_material();
  const Stiffness global =
      rotate_stiffness(std::get<OrthotropicStrength>(mat.strength).stiffness[0], ply_axes(30.0));
  // Christoffel tensor for propagation along x: [[C11, C16], [C16, C66]] in the x-y plane.
  const double a = global[0][0], b = global[0][5], d = global[5][5];
  const double lambda = 0.5 * (a + d) + std::sqrt(0.25 * (a - d) * (a - d) + b * b);
  const double expected = std::sqrt(lambda / 1600.0);
  EXPECT_NEAR(expected, longitudinal_wave_speed(global, 1600.0, {1, 0, 0}), 1e-6 * expected);
  Vec3 p{b, lambda - a, 0.0};
  p = (1.0 / norm(p)) * p;
  // Mirror planes only on the z faces (a rotation about z maps onto itself
  // under a z mirror). The block is wide in y, and the stations watch a band
  // shifted towards +y: energy travels skewed towards the fibres (+30 deg), so
  // the part of the front fed from the y = 0 edge is weaker.
  const double dp = 0.15e-3;
  const int nx = 56, ny = 80, nz = 4;
  const std::vector<MirrorPlane> planes = {{2, 0.0}, {2, -nz * dp}};
  const double measured =
      pulse_speed(30.0, p, nx, ny, nz, dp, planes, 2.475e-3, 6.075e-3, 0.45, 0.75);
  std::printf("30-degree block along x: %.0f m/s (Christoffel %.0f, polarisation %.3f %.3f)\n",
              measured, expected, p.x, p.y);
  EXPECT_NEAR(measured / expected, 1.0, 0.02);
  // Not the 0-degree answer: the rotation mattered.
  EXPECT_LT(
      measured,
      0.93 * std::sqrt(std::get<OrthotropicStrength>(mat.strength).stiffness[0][0][0] / 1600.0));
}

TEST(LaminateRotationTest, RigidSpinKeepsTheMaterialFrameStress) {
  const Material mat = ply_material();
  const Stiffness& c = std::get<OrthotropicStrength>(mat.strength).stiffness[0];
  const double dp = 0.1e-3;
  const int n = 8;
  ParticleStore s;
  add_column(s, n, n, n, dp, 0.0, mat, 0, 0, [](const Vec3&) { return Vec3{}; });
  const Vec3 centre{0.5 * n * dp, 0.5 * n * dp, -0.5 * n * dp};
  const Vec3 axis = (1.0 / std::sqrt(14.0)) * Vec3{3.0, -1.0, 2.0};
  const double omega = 2.0e5;
  const Sym3 s0{300e6, -40e6, 25e6, 10e6, -15e6, 60e6};  // material frame
  const Mat3 q0 = ply_axes(30.0);
  std::vector<Mat3> q(s.owned(), q0);
  std::vector<Sym3> stress(s.owned(), s0);
  const int steps = 400;
  const double dt = 0.5 * std::numbers::pi / omega / steps;
  SphSettings settings;
  drive_rigid_rotation(s, centre, axis, omega, steps, dt,
                       [&](const NeighbourLists& lists, double h) {
                         compute_velocity_gradient<CubicSplineKernel>(s, lists.body, settings);
                         for (std::size_t i = 0; i < s.owned(); ++i) {
                           const OrthotropicStep step =
                               orthotropic_step(c, q[i], stress[i], s.velocity_gradient[i], h);
                           q[i] = step.axes;
                           stress[i] = step.stress;
                         }
                       });
  const Mat3 r = rotation(axis, omega * steps * dt);
  const Sym3 expected_global = rotate(r * q0, s0);
  double worst_material = 0.0, worst_global = 0.0, worst_axes = 0.0;
  for (std::size_t i = 0; i < s.owned(); ++i) {
    const Sym3 global = rotate(q[i], stress[i]);
    for (int comp = 0; comp < 6; ++comp) {
      worst_material = std::max(worst_material, std::abs(stress[i].voigt(comp) - s0.voigt(comp)));
      worst_global =
          std::max(worst_global, std::abs(global.voigt(comp) - expected_global.voigt(comp)));
    }
    const Mat3 qtq = transpose(q[i]) * q[i];
    for (int a = 0; a < 3; ++a)
      for (int b = 0; b < 3; ++b) worst_axes = std::max(worst_axes, std::abs(qtq(a, b) - (a == b)));
  }
  std::printf(
      "laminate rigid quarter turn: material-frame stress change %.3e Pa, global error "
      "%.3e MPa, axes orthonormal to %.1e\n",
      worst_material, worst_global / 1e6, worst_axes);
  EXPECT_LT(worst_material, 1.0);  // Pa, of stresses of hundreds of MPa
  EXPECT_LT(worst_global, 0.5e6);  // the stress turned with the body
  EXPECT_LT(worst_axes, 1e-12);
}

Case reference_case(const char* spacing) {
  return read_case(std::string(LAMINA_SOURCE_DIR) + "/cases/paper-coarse-600.toml",
                   {std::string("model.spacing=\"") + spacing + "\""});
}

TEST(LaminateModelTest, PaperLatticeAt0089And016) {
  {
    const Model m = build_model(reference_case("0.089 mm"));
    ASSERT_TRUE(m.laminate);
    ASSERT_EQ(m.laminate->layers.size(), 18u);
    // 101 x 101 per layer: 4 (0) + interlayer + 8 (90) + interlayer + 4 (0).
    std::array<std::size_t, 18> per_layer{};
    std::size_t interlayer = 0, plate = 0;
    for (std::size_t i = 0; i < m.store.owned(); ++i) {
      if (m.store.body[i] != 1) continue;
      ++plate;
      const long k = std::lround(-m.store.position[i].z / 0.089e-3 - 0.5);
      EXPECT_NEAR(m.store.position[i].z, -(k + 0.5) * 0.089e-3, 1e-12);
      ++per_layer[static_cast<std::size_t>(k)];
      if (m.store.interface[i] >= 0) ++interlayer;
    }
    for (auto count : per_layer) EXPECT_EQ(count, 101u * 101u);
    // Every particle knows its ply and angle: 0 in the outer blocks, 90 in the middle.
    for (std::size_t i = 0; i < m.store.owned(); ++i) {
      if (m.store.body[i] != 1 || m.store.interface[i] >= 0) continue;
      const int ply = m.store.ply[i];
      EXPECT_EQ(m.store.ply_angle[i], (ply >= 4 && ply < 12) ? 90.0f : 0.0f) << ply;
    }
    // Laminate levels (delamination that opens): blocks 0, 2, 4 and the
    // two interlayers 1 and 3, top to bottom; no open bits before damage.
    for (std::size_t i = 0; i < m.store.owned(); ++i) {
      const std::uint32_t tag = m.store.laminate_tag[i];
      if (m.store.body[i] != 1) {
        EXPECT_EQ(tag, 0u);
        continue;
      }
      const long k = std::lround(-m.store.position[i].z / 0.089e-3 - 0.5);
      const std::uint32_t expected = k < 4 ? 0 : k == 4 ? 1 : k < 13 ? 2 : k == 13 ? 3 : 4;
      ASSERT_EQ(tag, expected) << "layer " << k;
    }
    EXPECT_EQ(plate, 183618u);
    EXPECT_EQ(interlayer, 2u * 101u * 101u);
    EXPECT_TRUE(m.laminate->layers[4].interlayer);
    EXPECT_TRUE(m.laminate->layers[13].interlayer);
    // The paper's 184,198 particles, within 1 %.
    EXPECT_NEAR(double(m.store.owned()), 184198.0, 0.01 * 184198.0);
  }
  {
    const Model m = build_model(reference_case("0.16 mm"));
    ASSERT_EQ(m.laminate->layers.size(), 10u);
    std::size_t plies[16] = {}, interlayers[2] = {};
    for (std::size_t i = 0; i < m.store.owned(); ++i) {
      if (m.store.body[i] != 1) continue;
      if (m.store.interface[i] >= 0)
        ++interlayers[m.store.interface[i]];
      else
        ++plies[m.store.ply[i]];
    }
    EXPECT_EQ(interlayers[0], 56u * 56u);
    EXPECT_EQ(interlayers[1], 56u * 56u);
    EXPECT_NEAR(m.laminate->interfaces[0].z_layer, -0.40e-3, 1e-12);
    EXPECT_NEAR(m.laminate->interfaces[1].z_layer, -1.20e-3, 1e-12);
    std::size_t top = 0, middle = 0, bottom = 0;
    for (int p = 0; p < 4; ++p) top += plies[p];
    for (int p = 4; p < 12; ++p) middle += plies[p];
    for (int p = 12; p < 16; ++p) bottom += plies[p];
    EXPECT_EQ(top, 2u * 56u * 56u);
    EXPECT_EQ(middle, 4u * 56u * 56u);
    EXPECT_EQ(bottom, 2u * 56u * 56u);
  }
}

TEST(LaminateImpactTest, CoarseReferenceAt600ReachesEveryDamageMode) {
  Case c = reference_case("0.16 mm");
  c.run.end_time = 2.0e-6;
  Model m = build_model(c);
  Solver solver(m.setup, m.store);
  const double e0 = solver.diagnostics().total();
  while (solver.time() < c.run.end_time) solver.step();  // throws if it goes unstable
  const auto& p = solver.particles();
  std::array<std::size_t, damage_mode_count> counts{};
  std::size_t delamination_outside_interlayers = 0;
  for (std::size_t i = 0; i < p.owned(); ++i) {
    for (int mode = 0; mode < damage_mode_count; ++mode)
      if (p.damage[i] & damage_mode_flag(mode)) ++counts[static_cast<std::size_t>(mode)];
    if ((p.damage[i] & DamageMode::delamination) && p.interface[i] < 0)
      ++delamination_outside_interlayers;
    if (p.damage[i] & DamageMode::delamination) {
      EXPECT_GT(p.damage_time[i][4], 0.0f);
    }
  }
  const double error = std::abs(solver.diagnostics().total() - e0) / e0;
  std::printf(
      "coarse 600 m/s to 2 us: %ld steps; fibre tension %zu, fibre compression %zu, matrix "
      "cracking %zu, crushing %zu, delamination %zu (quarter); energy error %.2f %%; "
      "ball at %.1f m/s\n",
      solver.steps(), counts[0], counts[1], counts[2], counts[3], counts[4], 100 * error,
      solver.diagnostics().projectile_velocity.z);
  for (int mode = 0; mode < damage_mode_count; ++mode)
    EXPECT_GT(counts[static_cast<std::size_t>(mode)], 0u) << damage_mode_name(mode);
  EXPECT_EQ(delamination_outside_interlayers, 0u);
  EXPECT_LT(error, 0.02);
  // The ball slowed down but did not bounce back in 2 us.
  EXPECT_GT(solver.diagnostics().projectile_velocity.z, -600.0 * 0.9);
}

}  // namespace
}  // namespace lamina::testing
